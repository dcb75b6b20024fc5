//! The deconflicting fleet baseline (`baseline::plan_fleet`, `FleetPilot`, `fly_fleet`;
//! docs/fleet-baseline.md): the planned references keep the separation, checked by sampling
//! the flight paths themselves; each delay is the smallest on the grid; a head-on pair on an
//! open map is resolved by waiting where the undelayed flight touches; a fleet of one flies the
//! single-drone exact-planner baseline action for action; the same seed flies the same
//! episode bit for bit; a drone that cannot be placed is a planning error naming both drones;
//! bad input is refused naming what is allowed.

use drone_buildings::Error;
use drone_buildings::baseline::{
    DeconflictConfig, DronePlan, FleetPilot, FleetPlan, TOUCH_DISTANCE_M, build_baseline,
    fly_fleet, plan_fleet,
};
use drone_buildings::env::action::rotor_action;
use drone_buildings::env::{
    ActionType, Collision, Env, EnvConfig, Fleet, Mission, Missions, ScenarioSource, Value,
    draw_missions,
};
use drone_buildings::model::DT_S;
use drone_buildings::world::{Bounds, Scenario};
use nalgebra::Vector3;

fn open_map() -> Scenario {
    Scenario::new(
        "open",
        Bounds {
            min: [0.0, 0.0, 0.0],
            max: [200.0, 200.0, 12.0],
        },
        [20.0, 100.0, 0.0],
        [180.0, 100.0, 5.0],
        5.0,
        Vec::new(),
    )
    .unwrap()
}

/// Two drones swapping the ends of one 60 m street.
fn head_on() -> Vec<Mission> {
    vec![
        Mission {
            start: [20.0, 100.0, 0.0],
            target: [80.0, 100.0, 5.0],
        },
        Mission {
            start: [80.0, 100.0, 0.0],
            target: [20.0, 100.0, 5.0],
        },
    ]
}

fn long_episodes() -> EnvConfig {
    EnvConfig {
        max_episode_s: Some(2000.0),
        ..Default::default()
    }
}

/// Where drone `d` is at physics step `k`, from its flight path sampled afresh (not the plan's
/// own table): resting at its start until its delay, then `sample(t - delay)`; `None` after
/// the end of the flight path.
fn brute_position(d: &DronePlan, k: u64) -> Option<(Vector3<f64>, bool)> {
    let traj = &d.trajectory;
    let t = (k as f64 - d.delay_steps as f64) * DT_S;
    if t > traj.duration_s() + DT_S - 1e-9 {
        return None;
    }
    Some((traj.sample(t.max(0.0)).pos_world, t <= 0.0))
}

/// The smallest distance between drones `a` and `b` of `plan` over every physics step at which
/// both are in the world and not both resting.
fn brute_separation(plan: &FleetPlan, a: usize, b: usize) -> f64 {
    let (da, db) = (&plan.drones[a], &plan.drones[b]);
    let mut best = f64::INFINITY;
    let mut k = 0u64;
    loop {
        match (brute_position(da, k), brute_position(db, k)) {
            (Some((pa, ra)), Some((pb, rb))) => {
                if !(ra && rb) {
                    best = best.min((pa - pb).norm());
                }
            }
            _ => return best,
        }
        k += 1;
    }
}

/// On procedural cities with 4 drones: no two planned references come within the separation
/// (brute-force sampling of the flight paths), every delay is on the grid, and each non-zero
/// delay is the smallest: one grid step less meets a drone before it.
#[test]
fn planned_references_keep_the_separation() {
    let cfg = DeconflictConfig::default();
    let grid = (cfg.delay_step_s / DT_S).round() as u64;
    let mut delayed = 0;
    for seed in 0..4u64 {
        let map = Scenario::random(seed, &Default::default()).unwrap();
        let missions = draw_missions(&map, 4, seed ^ 0xabc).unwrap();
        let plan = plan_fleet(&map, &missions, &cfg).unwrap();
        for i in 0..4 {
            assert_eq!(plan.drones[i].delay_steps % grid, 0);
            for j in i + 1..4 {
                let d = brute_separation(&plan, i, j);
                assert!(
                    d >= cfg.separation_m,
                    "seed {seed}: drones {i}, {j} at {d} m"
                );
            }
            let d = &plan.drones[i];
            if d.delay_steps > 0 {
                delayed += 1;
                let mut earlier = plan.clone();
                earlier.drones[i].delay_steps -= grid;
                let worst = (0..i)
                    .map(|j| brute_separation(&earlier, j, i))
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    worst < cfg.separation_m,
                    "seed {seed}: drone {i}'s delay {} s is not the smallest ({worst} m one step \
                     earlier)",
                    d.delay_s()
                );
            }
        }
        assert!(plan.min_separation_m() >= cfg.separation_m);
        assert!(plan.pairs_within(cfg.separation_m).is_empty());
    }
    assert!(
        delayed > 0,
        "no drone was delayed: the test saw no conflict"
    );
}

/// Head-on on an open map: flown undelayed the two drones touch (both end on `Drone`); the
/// deconflicted plan delays drone 1 until drone 0's flight path has ended at its target
/// (above drone 1's start), and both reach their targets, never closer than the separation.
#[test]
fn head_on_pair_is_resolved_by_waiting() {
    let map = open_map();
    let source = ScenarioSource::fixed(map.clone());
    let mk = || {
        Fleet::new(
            long_episodes(),
            source.clone(),
            Missions::Given(head_on()),
            0,
        )
        .unwrap()
    };
    let undelayed = DeconflictConfig {
        deconflict: false,
        ..Default::default()
    };
    let mut f = mk();
    let flight = fly_fleet(&mut f, Some(0), &undelayed).unwrap();
    assert_eq!(flight.drones[0].collision, Some(Collision::Drone(1)));
    assert_eq!(flight.drones[1].collision, Some(Collision::Drone(0)));
    assert!(flight.min_separation_m <= TOUCH_DISTANCE_M);
    assert!(!flight.plan.pairs_within(2.0).is_empty());

    let cfg = DeconflictConfig::default();
    let mut f = mk();
    let flight = fly_fleet(&mut f, Some(0), &cfg).unwrap();
    assert!(flight.success(), "{:?}", flight.drones);
    assert!(flight.drones.iter().all(|d| d.collision.is_none()));
    let plan = &flight.plan;
    assert_eq!(plan.drones[0].delay_steps, 0);
    // drone 1 climbs under drone 0's target: it waits until it can climb to its cruise
    // altitude without coming within 2 m of drone 0, which is then (nearly) at its target
    let t0 = plan.drones[0].end_step() as f64 * DT_S;
    let d1 = plan.drones[1].delay_s();
    assert!(
        d1 > t0 - 10.0 && d1 <= t0 + 0.25,
        "delay {d1} s, drone 0 ends at {t0} s"
    );
    assert!(
        flight.min_separation_m >= 2.0,
        "{}",
        flight.min_separation_m
    );
    // drone 1 left the ground only after its delay, and ended after drone 0
    assert!(
        flight.drones[1].end_s
            > flight.drones[0].end_s + plan.drones[1].trajectory.duration_s() * 0.5
    );
    assert!((flight.makespan_s - flight.drones[1].end_s).abs() < 1e-12);
}

/// A fleet of one is the single-drone baseline with the exact planner (`pid` with
/// `algorithm="visibility"`): the same rotor action at every step, bit for bit.
#[test]
fn fleet_of_one_flies_the_single_baseline() {
    for (name, seed) in [("case1", 0u64), ("case2", 3)] {
        let map = Scenario::builtin(name).unwrap();
        let cfg = EnvConfig::default();
        let mut env = Env::new(cfg.clone(), ScenarioSource::fixed(map.clone())).unwrap();
        env.reset(Some(seed)).unwrap();
        let given = [("algorithm".to_string(), Value::Str("visibility".into()))];
        let mut single = build_baseline("pid", &env, &given).unwrap();
        let mut fleet = Fleet::new(
            cfg.clone(),
            ScenarioSource::fixed(map),
            Missions::Drawn(1),
            0,
        )
        .unwrap();
        fleet.reset(Some(seed)).unwrap();
        let mut pilot = FleetPilot::new(&fleet, &DeconflictConfig::default()).unwrap();
        let tf_max = cfg.params.tf_max();
        let mut acts = [0.0f32; 4];
        let mut steps = 0;
        loop {
            let a = rotor_action(&single.act(env.observation()).unwrap().tf, tf_max);
            pilot
                .act(fleet.observations(), fleet.live(), &mut acts)
                .unwrap();
            assert_eq!(
                a.map(f32::to_bits),
                acts.map(f32::to_bits),
                "{name} step {steps}"
            );
            let out = env.step(&a).unwrap();
            fleet.step(&acts).unwrap();
            steps += 1;
            if out.terminated || out.truncated {
                assert!(out.is_success, "{name}: {out:?}");
                assert!(fleet.needs_reset());
                break;
            }
        }
        assert!(steps > 10_000, "{name}: {steps} steps");
    }
}

/// The same seed gives the same plan and the same flight, bit for bit; 4 drones on a city all
/// reach their targets with no contact.
#[test]
fn flights_are_deterministic() {
    let cfg = DeconflictConfig {
        speed_mps: 3.0,
        ..Default::default()
    };
    let run = || {
        let mut f = Fleet::new(
            long_episodes(),
            ScenarioSource::Random(Default::default()),
            Missions::Drawn(4),
            0,
        )
        .unwrap();
        fly_fleet(&mut f, Some(5), &cfg).unwrap()
    };
    let (a, b) = (run(), run());
    let key = |f: &drone_buildings::baseline::FleetFlight| {
        let mut v: Vec<u64> = f
            .drones
            .iter()
            .flat_map(|d| [d.end_s.to_bits(), d.flown_m.to_bits(), d.delay_s.to_bits()])
            .collect();
        v.push(f.min_separation_m.to_bits());
        v.push(f.makespan_s.to_bits());
        v
    };
    assert_eq!(key(&a), key(&b));
    assert_eq!(a.drones, b.drones);
    assert!(a.success(), "{:?}", a.drones);
    assert!(a.min_separation_m > TOUCH_DISTANCE_M);
}

fn config_message(r: Result<impl std::fmt::Debug, Error>) -> String {
    match r {
        Err(e @ Error::Argument(_)) | Err(e @ Error::Config(_)) => e.to_string(),
        other => panic!("expected a configuration error, got {other:?}"),
    }
}

/// Bad settings are refused with a configuration error naming what is allowed; a fleet the
/// baseline cannot fly, or one not reset, likewise.
#[test]
fn bad_input_is_refused() {
    let map = open_map();
    let missions = head_on();
    let ok = DeconflictConfig::default();
    for sep in [0.0, -1.0, f64::NAN, f64::INFINITY, 101.0] {
        let msg = config_message(plan_fleet(
            &map,
            &missions,
            &DeconflictConfig {
                separation_m: sep,
                ..ok
            },
        ));
        assert!(
            msg.contains("separation") && msg.contains("allowed"),
            "{msg}"
        );
    }
    for step in [0.0, 0.013, f64::NAN, 61.0] {
        let msg = config_message(plan_fleet(
            &map,
            &missions,
            &DeconflictConfig {
                delay_step_s: step,
                ..ok
            },
        ));
        assert!(
            msg.contains("delay_step") && msg.contains("allowed"),
            "{msg}"
        );
    }
    for speed in [0.0, 25.0, f64::NAN] {
        let msg = config_message(plan_fleet(
            &map,
            &missions,
            &DeconflictConfig {
                speed_mps: speed,
                ..ok
            },
        ));
        assert!(msg.contains("speed") && msg.contains("allowed"), "{msg}");
    }
    let msg = config_message(plan_fleet(&map, &[], &ok));
    assert!(msg.contains("at least one mission"), "{msg}");
    // a velocity fleet
    let cfg = EnvConfig {
        action_type: ActionType::Velocity,
        ..long_episodes()
    };
    let mut f = Fleet::new(
        cfg,
        ScenarioSource::fixed(map.clone()),
        Missions::Given(missions.clone()),
        0,
    )
    .unwrap();
    f.reset(Some(0)).unwrap();
    let msg = config_message(FleetPilot::new(&f, &ok));
    assert!(msg.contains("action_type=\"rotor\""), "{msg}");
    // a time limit shorter than the delayed flight (longer than either drone's alone, 80.4 s)
    let mut f = Fleet::new(
        EnvConfig {
            max_episode_s: Some(100.0),
            ..Default::default()
        },
        ScenarioSource::fixed(map.clone()),
        Missions::Given(missions.clone()),
        0,
    )
    .unwrap();
    f.reset(Some(0)).unwrap();
    let msg = config_message(FleetPilot::new(&f, &ok));
    assert!(msg.contains("max_episode_s"), "{msg}");
    // not reset
    let f = Fleet::new(
        long_episodes(),
        ScenarioSource::fixed(map),
        Missions::Given(missions),
        0,
    )
    .unwrap();
    assert!(matches!(FleetPilot::new(&f, &ok), Err(Error::State(_))));
}

/// The one case waiting cannot solve: with a separation (6 m) above the cruise altitude (5 m),
/// drone 0 taking off 4 m from drone 1's start comes within the separation of drone 1 while it
/// still waits there, and drone 1 cannot leave first either: a planning error naming both.
#[test]
fn unplaceable_drone_is_a_planning_error() {
    let map = open_map();
    let missions = [
        Mission {
            start: [20.0, 100.0, 0.0],
            target: [80.0, 100.0, 5.0],
        },
        Mission {
            start: [24.0, 100.0, 0.0],
            target: [24.0, 160.0, 5.0],
        },
    ];
    let cfg = DeconflictConfig {
        separation_m: 6.0,
        ..Default::default()
    };
    match plan_fleet(&map, &missions, &cfg) {
        Err(Error::Plan(msg)) => {
            assert!(msg.contains("drone 1") && msg.contains("drone 0"), "{msg}");
            assert!(msg.contains("allowed"), "{msg}");
        }
        other => panic!("expected a planning error, got {other:?}"),
    }
    // at the default 2 m the same missions are placed
    assert!(plan_fleet(&map, &missions, &DeconflictConfig::default()).is_ok());
}
