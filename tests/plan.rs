//! The planners' public behaviour: determinism, truthful collision checks, gaps to the exact
//! optimum on the paper's cases, rejected inputs, and the optimizers on a known function.

use drone_buildings::Error;
use drone_buildings::baseline::plan::{
    Algorithm, Bees, Budget, Cpso, Firefly, Hybrid, Optimizer, PlanOptions, Sphere, plan,
};
use drone_buildings::world::Obstacles;
use drone_buildings::world::Scenario;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const METAHEURISTICS: [Algorithm; 4] = [
    Algorithm::Cpso,
    Algorithm::Firefly,
    Algorithm::Bees,
    Algorithm::Hybrid,
];

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn same_seed_same_plan_bit_for_bit() {
    let s = Scenario::builtin("case1").unwrap();
    for alg in METAHEURISTICS {
        let o = PlanOptions {
            seed: 7,
            ..Default::default()
        };
        let a = plan(&s, alg, &o).unwrap();
        let b = plan(&s, alg, &o).unwrap();
        assert_eq!(a.waypoints, b.waypoints, "{alg:?}");
        assert_eq!(a.history, b.history, "{alg:?}");
        assert_eq!(a.evaluations, b.evaluations, "{alg:?}");
        assert_eq!(a.length_m.to_bits(), b.length_m.to_bits(), "{alg:?}");
        let c = plan(
            &s,
            alg,
            &PlanOptions {
                seed: 8,
                ..Default::default()
            },
        )
        .unwrap();
        assert_ne!(
            a.history, c.history,
            "{alg:?}: seeds 7 and 8 gave the same run"
        );
    }
}

#[test]
fn collision_free_is_reported_truthfully() {
    let s = Scenario::builtin("case2").unwrap();
    let obs = Obstacles::new(&s, 2.0).unwrap();
    // With the repair decoder and without it (the plain penalty method often fails).
    for repair in [true, false] {
        for alg in METAHEURISTICS {
            for seed in 0..3 {
                let o = PlanOptions {
                    seed,
                    repair,
                    polish: repair,
                    ..Default::default()
                };
                let r = plan(&s, alg, &o).unwrap();
                assert_eq!(
                    r.collision_free,
                    obs.path_free(&r.waypoints),
                    "{alg:?} seed {seed} repair {repair}"
                );
                assert_eq!(r.waypoints[0], [s.start[0], s.start[1]]);
                assert_eq!(*r.waypoints.last().unwrap(), [s.target[0], s.target[1]]);
            }
        }
    }
}

#[test]
fn every_planner_lands_near_the_exact_optimum() {
    for (case, optimum) in [("case1", 309.80), ("case2", 336.47)] {
        let s = Scenario::builtin(case).unwrap();
        for alg in METAHEURISTICS {
            let runs: Vec<_> = (0..9)
                .map(|seed| {
                    plan(
                        &s,
                        alg,
                        &PlanOptions {
                            seed,
                            ..Default::default()
                        },
                    )
                    .unwrap()
                })
                .collect();
            for r in &runs {
                assert!(r.collision_free, "{case} {alg:?}: a path collides");
                assert!((r.optimal_length_m.unwrap() - optimum).abs() < 0.01);
                assert!(
                    r.gap.unwrap() > -1e-9,
                    "{case} {alg:?}: shorter than the optimum yet collision-free?"
                );
                assert_eq!(r.history.len(), 50);
                assert!(
                    r.history.windows(2).all(|w| w[1] <= w[0]),
                    "history must not increase"
                );
            }
            let med = median(runs.iter().map(|r| r.gap.unwrap()).collect());
            let limit = if alg == Algorithm::Hybrid {
                0.005
            } else {
                0.07
            };
            assert!(
                med <= limit,
                "{case} {alg:?}: median gap {:.2}% > {:.1}%",
                100.0 * med,
                100.0 * limit
            );
        }
        let v = plan(&s, Algorithm::Visibility, &PlanOptions::default()).unwrap();
        assert!((v.length_m - optimum).abs() < 0.01 && v.gap == Some(0.0) && v.collision_free);
    }
}

#[test]
fn bad_inputs_are_rejected_saying_what_is_allowed() {
    let e = Algorithm::parse("pso").unwrap_err();
    let Error::Config(msg) = e else {
        panic!("not a config error")
    };
    for name in ["cpso", "firefly", "bees", "hybrid", "visibility"] {
        assert!(msg.contains(name), "{msg}");
    }
    assert_eq!(Algorithm::parse("B-CPSO-FF").unwrap(), Algorithm::Hybrid);
    let s = Scenario::builtin("case1").unwrap();
    for (o, what) in [
        (
            PlanOptions {
                iterations: 0,
                ..Default::default()
            },
            "iterations",
        ),
        (
            PlanOptions {
                population: 0,
                ..Default::default()
            },
            "population",
        ),
        (
            PlanOptions {
                clearance_m: -1.0,
                ..Default::default()
            },
            "clearance",
        ),
        (
            PlanOptions {
                clearance_m: f64::NAN,
                ..Default::default()
            },
            "clearance",
        ),
        (
            PlanOptions {
                waypoints: 0,
                ..Default::default()
            },
            "waypoints",
        ),
    ] {
        match plan(&s, Algorithm::Hybrid, &o) {
            Err(Error::Config(m)) => assert!(
                m.contains(what) && (m.contains(">=") || m.contains("1..=")),
                "{m}"
            ),
            other => panic!("{what}: expected a config error, got {other:?}"),
        }
    }
}

#[test]
fn optimizers_minimise_the_sphere() {
    let p = Sphere::new(6, 5.0);
    let opts: [Box<dyn Optimizer>; 4] = [
        Box::new(Cpso::default()),
        Box::new(Firefly::default()),
        Box::new(Bees::default()),
        Box::new(Hybrid::default()),
    ];
    for o in &opts {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let r = o.minimize(&p, &mut rng, Budget::default());
        assert!(r.best_cost < 1e-2, "{}: {}", o.name(), r.best_cost);
        assert_eq!(r.history.len(), 50);
        assert_eq!(*r.history_evals.last().unwrap(), r.evaluations);
        assert!(r.best_cost >= 0.0 && (p.lower.iter().zip(&r.best_x).all(|(l, x)| x >= l)));
    }
}

#[test]
fn tiny_budgets_work() {
    let s = Scenario::builtin("case1").unwrap();
    for alg in METAHEURISTICS {
        let r = plan(
            &s,
            alg,
            &PlanOptions {
                iterations: 1,
                population: 1,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(r.history.len(), 1);
        assert!(
            !r.collision_free || r.length_m >= 309.79,
            "{alg:?}: {}",
            r.length_m
        );
    }
}
