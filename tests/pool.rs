//! Scenario pools (`ScenarioSource::Pool`): the entry drawn per reset from the reset seed, the
//! episodes of an entry those of an env on that entry alone, snapshots of pooled envs and
//! batches, and the pools refused.

use drone_buildings::env::{
    Autoreset, Env, EnvConfig, MAX_POOL_ENTRIES, Realism, ScenarioPool, ScenarioSource, StartKind,
    Task, VecEnv,
};
use drone_buildings::world::{CityParams, Scenario};

fn action(step: usize, k: usize) -> [f32; 4] {
    // deterministic, varied; enough thrust to take off and crash now and then
    std::array::from_fn(|j| {
        let x = ((step * 7919 + (k * 4 + j) * 104_729) % 1000) as f32 / 1000.0;
        0.3 * (x - 0.5) + 0.12
    })
}

/// Everything an env reports, as bits.
fn fingerprint(e: &Env) -> Vec<u64> {
    let mut f: Vec<u64> = e.observation().iter().map(|v| v.to_bits() as u64).collect();
    f.extend([
        e.steps(),
        e.max_steps(),
        e.energy_j().to_bits(),
        e.path_length_m().to_bits(),
        e.distance_m().to_bits(),
        e.needs_reset() as u64,
    ]);
    f.extend(e.scenario().target.iter().map(|v| v.to_bits()));
    f
}

/// `steps` steps from step `t0`, resetting without a seed when an episode ends; what the env
/// reported after each call, and how many episodes ended.
fn run(e: &mut Env, t0: usize, steps: usize) -> (Vec<Vec<u64>>, usize) {
    let (mut seen, mut ends) = (Vec::new(), 0);
    for t in t0..t0 + steps {
        let mut f = Vec::new();
        if e.needs_reset() {
            e.reset(None).unwrap();
        } else {
            let out = e.step(&action(t, 0)).unwrap();
            ends += (out.terminated || out.truncated) as usize;
            f.extend([
                out.reward.to_bits(),
                out.terminated as u64,
                out.truncated as u64,
            ]);
        }
        f.extend(fingerprint(e));
        seen.push(f);
    }
    (seen, ends)
}

/// The episode from `reset(Some(seed))`: `steps` steps or until it ends.
fn episode(e: &mut Env, seed: u64, steps: usize) -> Vec<Vec<u64>> {
    e.reset(Some(seed)).unwrap();
    let mut seen = vec![fingerprint(e)];
    for t in 0..steps {
        let out = e.step(&action(t, 1)).unwrap();
        let mut f = vec![out.reward.to_bits(), out.terminated as u64];
        f.extend(fingerprint(e));
        seen.push(f);
        if out.terminated || out.truncated {
            break;
        }
    }
    seen
}

fn mixed_entries() -> Vec<ScenarioSource> {
    vec![
        ScenarioSource::fixed(Scenario::builtin("case1").unwrap()),
        ScenarioSource::Random(CityParams::default()),
        ScenarioSource::fixed(Scenario::builtin("case2").unwrap()),
        ScenarioSource::Random(CityParams {
            turn_deg: 30.0,
            ..CityParams::default()
        }),
    ]
}

/// Realism drawn from the env's generator (randomised parameters, noise), so that the
/// comparison with an env alone covers the draws after the entry's.
fn realism_cfg() -> EnvConfig {
    EnvConfig {
        realism: Realism {
            wind_mps: [1.0, -0.5, 0.0],
            spread_mass: 0.1,
            noise_position: 0.05,
            ..Default::default()
        },
        ..Default::default()
    }
}

fn twelve_cities() -> Vec<ScenarioSource> {
    (0..12)
        .map(|k| ScenarioSource::fixed(Scenario::random(100 + k, &CityParams::default()).unwrap()))
        .collect()
}

#[test]
fn an_entry_flies_the_episode_of_an_env_on_that_entry_alone() {
    let task = Task {
        start: StartKind::Ground,
        target_distance_m: Some((15.0, 40.0)),
    };
    for (name, cfg) in [
        ("default", EnvConfig::default()),
        ("realism", realism_cfg()),
        (
            "realism and a target distance",
            EnvConfig {
                task,
                ..realism_cfg()
            },
        ),
    ] {
        let entries = mixed_entries();
        let mut pool =
            Env::new(cfg.clone(), ScenarioSource::pool(entries.clone()).unwrap()).unwrap();
        let mut alone: Vec<Env> = entries
            .iter()
            .map(|s| Env::new(cfg.clone(), s.clone()).unwrap())
            .collect();
        let mut hits = [0; 4];
        for seed in 0..40 {
            let a = episode(&mut pool, seed, 250);
            let k = pool.pool_entry().unwrap();
            hits[k] += 1;
            let b = episode(&mut alone[k], seed, 250);
            assert_eq!(a, b, "{name}: seed {seed}, entry {k}");
            assert_eq!(
                **pool.scenario(),
                **alone[k].scenario(),
                "{name}: seed {seed}"
            );
        }
        assert!(
            hits.iter().all(|&h| h > 0),
            "{name}: entries drawn {hits:?}"
        );
    }
}

#[test]
fn a_pool_of_one_entry_or_of_one_entry_twice_is_that_entry_across_unseeded_resets() {
    let cfg = realism_cfg();
    for entry in [
        ScenarioSource::fixed(Scenario::builtin("case1").unwrap()),
        ScenarioSource::Random(CityParams::default()),
    ] {
        for copies in [1, 2] {
            let mut pool = Env::new(
                cfg.clone(),
                ScenarioSource::pool(vec![entry.clone(); copies]).unwrap(),
            )
            .unwrap();
            let mut alone = Env::new(cfg.clone(), entry.clone()).unwrap();
            pool.reset(Some(9)).unwrap();
            alone.reset(Some(9)).unwrap();
            let (a, ends) = run(&mut pool, 0, 3000);
            assert_eq!(a, run(&mut alone, 0, 3000).0, "{copies} copies");
            assert!(ends > 2, "the test must cross resets without a seed");
        }
    }
}

#[test]
fn the_draw_covers_every_entry_and_follows_the_seed() {
    let entries = twelve_cities();
    let cfg = EnvConfig::default();
    let draws = |e: &mut Env| {
        (0..200)
            .map(|s| {
                e.reset(Some(s)).unwrap();
                e.pool_entry().unwrap()
            })
            .collect::<Vec<_>>()
    };
    let mut a = Env::new(cfg.clone(), ScenarioSource::pool(entries.clone()).unwrap()).unwrap();
    let first = draws(&mut a);
    let mut counts = [0usize; 12];
    for &k in &first {
        counts[k] += 1;
    }
    assert!(counts.iter().all(|&c| c > 0), "entries drawn {counts:?}");
    // each entry's scenario is the one flown
    a.reset(Some(5)).unwrap();
    let ScenarioSource::Fixed(s, _) = &entries[a.pool_entry().unwrap()] else {
        panic!("a fixed entry")
    };
    assert!(std::sync::Arc::ptr_eq(s, a.scenario()));
    // another env, and the same env again: the same entries from the same seeds
    let mut b = Env::new(cfg, ScenarioSource::pool(entries).unwrap()).unwrap();
    assert_eq!(draws(&mut b), first);
    assert_eq!(draws(&mut a), first);
    // unseeded resets go on from the last seed, the same way each time
    let unseeded = |e: &mut Env| {
        e.reset(Some(77)).unwrap();
        (0..50)
            .map(|_| {
                e.reset(None).unwrap();
                e.pool_entry().unwrap()
            })
            .collect::<Vec<_>>()
    };
    let u = unseeded(&mut a);
    assert_eq!(unseeded(&mut b), u);
    assert!(u.iter().any(|&k| k != u[0]));
}

#[test]
fn a_batch_of_pools_shares_one_pool_and_its_worlds() {
    let entries = twelve_cities();
    let mut v = VecEnv::with_sources(
        EnvConfig::default(),
        vec![
            ScenarioSource::Random(CityParams::default()),
            ScenarioSource::pool(entries.clone()).unwrap(),
        ],
        8,
        1,
        Autoreset::NextStep,
    )
    .unwrap();
    let pool_of = |e: &Env| match e.source() {
        ScenarioSource::Pool(p) => Some(std::sync::Arc::as_ptr(p)),
        _ => None,
    };
    let p = pool_of(&v.envs()[1]).unwrap();
    for (i, e) in v.envs().iter().enumerate() {
        assert_eq!(pool_of(e), (i % 2 == 1).then_some(p), "env {i}");
    }
    let mut flown = std::collections::BTreeSet::new();
    for seed in 0..40 {
        v.reset(Some(seed * 8)).unwrap();
        for e in v.envs().iter().skip(1).step_by(2) {
            let k = e.pool_entry().unwrap();
            let ScenarioSource::Fixed(s, w) = &entries[k] else {
                panic!("a fixed entry")
            };
            assert!(std::sync::Arc::ptr_eq(s, e.scenario()));
            assert!(std::sync::Arc::ptr_eq(w, e.world()));
            flown.insert(k);
        }
    }
    assert_eq!(flown.len(), 12, "entries flown {flown:?}");
}

#[test]
fn a_pooled_env_restored_from_its_snapshot_goes_on_bit_for_bit() {
    for cfg in [EnvConfig::default(), realism_cfg()] {
        let mut a = Env::new(cfg, ScenarioSource::pool(mixed_entries()).unwrap()).unwrap();
        // before the first reset too
        let b = Env::from_snapshot(&a.snapshot()).unwrap();
        assert_eq!(b.pool_entry(), Some(0));
        assert!(b.snapshot() == a.snapshot());
        a.reset(Some(3)).unwrap();
        let mut entries = std::collections::BTreeSet::new();
        for (t0, len) in [(0, 37), (37, 500), (537, 2000)] {
            run(&mut a, t0, len);
            let bytes = a.snapshot();
            let mut b = Env::from_snapshot(&bytes).unwrap();
            assert_eq!(b.pool_entry(), a.pool_entry());
            entries.insert(a.pool_entry().unwrap());
            assert_eq!(fingerprint(&a), fingerprint(&b), "at step {}", t0 + len);
            assert_eq!(**a.scenario(), **b.scenario());
            assert_eq!(
                b.snapshot(),
                bytes,
                "a restored env snapshots to the same bytes"
            );
            let ra = run(&mut a.clone(), t0 + len, 2500);
            let rb = run(&mut b, t0 + len, 2500);
            assert!(ra.1 > 1, "the test must cross resets");
            assert_eq!(ra, rb, "after the snapshot at step {}", t0 + len);
        }
        // cut bytes are refused, never a panic
        let bytes = a.snapshot();
        for cut in (0..bytes.len()).step_by(7).chain([bytes.len() - 1]) {
            let err = Env::from_snapshot(&bytes[..cut]).unwrap_err().to_string();
            assert!(err.contains("snapshot"), "cut at {cut}: {err}");
        }
    }
}

#[test]
fn a_batch_with_pools_restored_from_its_snapshot_goes_on_bit_for_bit() {
    let n = 6;
    for mode in [Autoreset::NextStep, Autoreset::SameStep] {
        let mut a = VecEnv::with_sources(
            EnvConfig::default(),
            vec![
                ScenarioSource::Random(CityParams::default()),
                ScenarioSource::pool(mixed_entries()).unwrap(),
                ScenarioSource::fixed(Scenario::builtin("case1").unwrap()),
            ],
            n,
            1,
            mode,
        )
        .unwrap();
        a.reset(Some(40)).unwrap();
        let acts = |t: usize| (0..n).flat_map(|k| action(t, k)).collect::<Vec<f32>>();
        for t in 0..700 {
            a.step(&acts(t)).unwrap();
        }
        let bytes = a.snapshot();
        let same = VecEnv::from_snapshot(&bytes, None).unwrap();
        assert!(
            same.snapshot() == bytes,
            "a restored batch snapshots to the same bytes"
        );
        let mut b = VecEnv::from_snapshot(&bytes, Some(2)).unwrap();
        for (x, y) in a.envs().iter().zip(b.envs()) {
            assert_eq!(x.pool_entry(), y.pool_entry());
            assert_eq!(fingerprint(x), fingerprint(y));
        }
        let mut resets = 0;
        for t in 700..2000 {
            a.step(&acts(t)).unwrap();
            b.step(&acts(t)).unwrap();
            resets += a.rows()[1].was_reset as usize + a.rows()[4].was_reset as usize;
            assert_eq!(a.rows(), b.rows(), "{mode:?} step {t}");
            assert!(
                a.observations()
                    .iter()
                    .zip(b.observations())
                    .all(|(x, y)| x.to_bits() == y.to_bits())
            );
        }
        assert!(resets > 1, "{mode:?}: the pool envs must cross autoresets");
    }
}

#[test]
fn snapshots_without_pools_carry_no_pool_section() {
    let mut e = Env::new(
        EnvConfig::default(),
        ScenarioSource::fixed(Scenario::builtin("case1").unwrap()),
    )
    .unwrap();
    e.reset(Some(1)).unwrap();
    assert_eq!(
        e.snapshot()[6],
        0,
        "no section follows a default env's body"
    );
    let mut p = Env::new(
        EnvConfig::default(),
        ScenarioSource::pool(vec![ScenarioSource::fixed(
            Scenario::builtin("case1").unwrap(),
        )])
        .unwrap(),
    )
    .unwrap();
    p.reset(Some(1)).unwrap();
    assert_eq!(
        p.snapshot()[6],
        4,
        "the pool draws' section follows a pooled env's body"
    );
}

#[test]
fn bad_pools_are_refused_with_a_config_error() {
    let err = ScenarioPool::new(Vec::new()).unwrap_err().to_string();
    assert!(
        err.contains("0 entries") && err.contains("allowed: 1 to"),
        "{err}"
    );
    let inner = ScenarioSource::pool(vec![ScenarioSource::Random(CityParams::default())]).unwrap();
    let err = ScenarioSource::pool(vec![ScenarioSource::Random(CityParams::default()), inner])
        .unwrap_err()
        .to_string();
    assert!(err.contains("entry 1 is itself a pool"), "{err}");
    let many = vec![ScenarioSource::Random(CityParams::default()); MAX_POOL_ENTRIES + 1];
    let err = ScenarioPool::new(many).unwrap_err().to_string();
    assert!(
        err.contains(&format!("allowed: 1 to {MAX_POOL_ENTRIES}")),
        "{err}"
    );
    assert!(matches!(
        ScenarioPool::new(Vec::new()),
        Err(drone_buildings::Error::Config(_))
    ));
}

#[test]
fn a_pool_bounds_its_time_limit_by_its_longest_entry_and_checks_tasks_on_every_entry() {
    let cfg = EnvConfig::default();
    let entries = mixed_entries();
    let pool = Env::new(cfg.clone(), ScenarioSource::pool(entries.clone()).unwrap()).unwrap();
    let longest = entries
        .iter()
        .map(|s| Env::new(cfg.clone(), s.clone()).unwrap().time_limit_bound())
        .max()
        .unwrap();
    assert_eq!(pool.time_limit_bound(), longest);
    // every episode of the pool ends within the bound
    let mut p = pool.clone();
    for seed in 0..20 {
        p.reset(Some(seed)).unwrap();
        assert!(p.max_steps() <= longest);
    }
    // a target distance beyond a fixed entry's shortest path is refused, by the pool too
    let far = Task {
        start: StartKind::Ground,
        target_distance_m: Some((5000.0, 5000.0)),
    };
    let case1 = Env::new(cfg.clone(), entries[0].clone()).unwrap();
    let want = case1.check_task(&far).unwrap_err().to_string();
    let mut p = pool.clone();
    assert_eq!(p.set_task(far).unwrap_err().to_string(), want);
    assert_eq!(p.task(), Task::default(), "a refused task changes nothing");
    assert!(
        Env::new(
            EnvConfig {
                task: far,
                ..cfg.clone()
            },
            ScenarioSource::pool(entries).unwrap()
        )
        .is_err()
    );
    let near = Task {
        start: StartKind::Air,
        target_distance_m: Some((10.0, 20.0)),
    };
    p.set_task(near).unwrap();
    for seed in 0..10 {
        p.reset(Some(seed)).unwrap();
    }
}
