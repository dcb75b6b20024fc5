//! The batched env equals N single envs bit for bit (envpool's alignment check), whatever
//! the thread count, across autoresets; bad batches step nothing.

use drone_buildings::env::{Autoreset, Env, EnvConfig, ScenarioSource, VecEnv};
use drone_buildings::world::{CityParams, Scenario};

fn actions(step: usize, n: usize) -> Vec<f32> {
    // deterministic, varied, enough thrust to fly and crash now and then
    (0..n * 4)
        .map(|k| {
            let x = ((step * 7919 + k * 104_729) % 1000) as f32 / 1000.0;
            0.15 * (x - 0.5) + 0.12
        })
        .collect()
}

fn run_batch(
    source: ScenarioSource,
    n: usize,
    threads: usize,
    mode: Autoreset,
    steps: usize,
) -> Vec<(Vec<u32>, Vec<u64>)> {
    let mut v = VecEnv::new(EnvConfig::default(), source, n, threads, mode).unwrap();
    v.reset(Some(100)).unwrap();
    let mut out = Vec::new();
    for t in 0..steps {
        v.step(&actions(t, n)).unwrap();
        let obs = v.observations().iter().map(|x| x.to_bits()).collect();
        let rows = v
            .rows()
            .iter()
            .flat_map(|r| {
                [
                    r.reward.to_bits(),
                    r.terminated as u64,
                    r.truncated as u64,
                    r.was_reset as u64,
                ]
            })
            .collect();
        out.push((obs, rows));
    }
    out
}

#[test]
fn batch_equals_single_envs_with_next_step_autoreset() {
    let n = 5;
    let steps = 900;
    for source in [
        ScenarioSource::fixed(Scenario::builtin("case1").unwrap()),
        ScenarioSource::Random(CityParams::default()),
    ] {
        let mut v = VecEnv::new(
            EnvConfig::default(),
            source.clone(),
            n,
            2,
            Autoreset::NextStep,
        )
        .unwrap();
        v.reset(Some(100)).unwrap();
        let mut singles: Vec<Env> = (0..n)
            .map(|_| Env::new(EnvConfig::default(), source.clone()).unwrap())
            .collect();
        for (i, e) in singles.iter_mut().enumerate() {
            e.reset(Some(100 + i as u64)).unwrap();
        }
        let mut resets = 0;
        for t in 0..steps {
            let a = actions(t, n);
            v.step(&a).unwrap();
            for (i, e) in singles.iter_mut().enumerate() {
                let row = v.rows()[i];
                if e.needs_reset() {
                    e.reset(None).unwrap();
                    assert!(
                        row.was_reset && row.reward == 0.0 && !row.terminated && !row.truncated
                    );
                    resets += 1;
                } else {
                    let o = e.step(&a[4 * i..4 * i + 4]).unwrap();
                    assert_eq!(o.reward.to_bits(), row.reward.to_bits());
                    assert_eq!((o.terminated, o.truncated), (row.terminated, row.truncated));
                }
                assert_eq!(
                    e.observation(),
                    &v.observations()[i * 31..(i + 1) * 31],
                    "env {i} step {t}"
                );
                assert_eq!(e.scenario().name, v.envs()[i].scenario().name);
            }
        }
        assert!(resets >= 2, "the test must cross autoresets (saw {resets})");
    }
}

#[test]
fn same_step_autoreset_keeps_the_final_observation() {
    let n = 3;
    let source = ScenarioSource::fixed(Scenario::builtin("case2").unwrap());
    let mut v = VecEnv::new(
        EnvConfig::default(),
        source.clone(),
        n,
        1,
        Autoreset::SameStep,
    )
    .unwrap();
    v.reset(Some(0)).unwrap();
    let mut singles: Vec<Env> = (0..n)
        .map(|_| Env::new(EnvConfig::default(), source.clone()).unwrap())
        .collect();
    for (i, e) in singles.iter_mut().enumerate() {
        e.reset(Some(i as u64)).unwrap();
    }
    let mut ends = 0;
    for t in 0..900 {
        let a = actions(t, n);
        v.step(&a).unwrap();
        for (i, e) in singles.iter_mut().enumerate() {
            let o = e.step(&a[4 * i..4 * i + 4]).unwrap();
            let row = v.rows()[i];
            assert_eq!(o.reward.to_bits(), row.reward.to_bits());
            if o.terminated || o.truncated {
                ends += 1;
                assert!(row.was_reset);
                assert_eq!(
                    e.observation(),
                    &v.final_observations()[i * 31..(i + 1) * 31]
                );
                e.reset(None).unwrap();
            }
            assert_eq!(e.observation(), &v.observations()[i * 31..(i + 1) * 31]);
        }
    }
    assert!(ends >= 2);
}

#[test]
fn results_do_not_depend_on_thread_count() {
    let src = ScenarioSource::Random(CityParams::default());
    let one = run_batch(src.clone(), 600, 1, Autoreset::NextStep, 200);
    assert_eq!(
        one,
        run_batch(src.clone(), 600, 2, Autoreset::NextStep, 200)
    );
    assert_eq!(one, run_batch(src, 600, 4, Autoreset::NextStep, 200));
}

#[test]
fn bad_batches_step_nothing() {
    let src = ScenarioSource::fixed(Scenario::builtin("case1").unwrap());
    let mut v = VecEnv::new(EnvConfig::default(), src, 4, 1, Autoreset::NextStep).unwrap();
    v.reset(Some(0)).unwrap();
    v.step(&actions(0, 4)).unwrap();
    let before: Vec<f32> = v.observations().to_vec();
    let steps: Vec<u64> = v.envs().iter().map(|e| e.steps()).collect();
    let mut bad = actions(1, 4);
    bad[13] = f32::NAN;
    assert!(
        v.step(&bad)
            .unwrap_err()
            .to_string()
            .contains("actions[3, 1]")
    );
    assert!(v.step(&actions(1, 3)).is_err());
    assert_eq!(v.observations(), &before[..]);
    assert_eq!(
        v.envs().iter().map(|e| e.steps()).collect::<Vec<_>>(),
        steps
    );
    assert!(
        VecEnv::new(
            EnvConfig::default(),
            ScenarioSource::Random(CityParams::default()),
            0,
            1,
            Autoreset::NextStep
        )
        .is_err()
    );
}

#[test]
fn at_most_2_kib_per_env_beyond_the_shared_world() {
    // the largest env: 16 rays, velocity loops, every realism option, in cities and on case1,
    // after thousands of steps (the nearby-buildings cache grows with the buildings in reach)
    let realism = drone_buildings::env::Realism {
        wind_mps: [2.0, 0.0, 0.0],
        gust_sigma_mps: 1.0,
        spread_mass: 0.1,
        motor_tau_s: 0.03,
        noise_position: 0.01,
        lidar_dropout: 0.1,
        ..Default::default()
    };
    let cfg = EnvConfig {
        action_type: drone_buildings::env::ActionType::Velocity,
        realism,
        ..Default::default()
    };
    for src in [
        ScenarioSource::Random(CityParams::default()),
        ScenarioSource::fixed(Scenario::builtin("case1").unwrap()),
    ] {
        let n = 32;
        let mut v = VecEnv::new(cfg.clone(), src, n, 1, Autoreset::NextStep).unwrap();
        v.reset(Some(0)).unwrap();
        let mut most = v.bytes_per_env();
        for t in 0..3000 {
            // velocity set-points that lean in different directions per env: flights across the map
            let a: Vec<f32> = (0..n)
                .flat_map(|i| {
                    let ang = i as f32 * 0.7 + t as f32 * 1e-3;
                    [0.8 * ang.cos(), 0.8 * ang.sin(), 0.3, 0.0]
                })
                .collect();
            v.step(&a).unwrap();
            most = most.max(v.bytes_per_env());
        }
        eprintln!("largest env: {most} bytes");
        assert!(most <= 2048, "{most} bytes per env");
    }
    let src = ScenarioSource::fixed(Scenario::builtin("case1").unwrap());
    let v = VecEnv::new(EnvConfig::default(), src, 64, 1, Autoreset::NextStep).unwrap();
    // every env shares one world
    let w0 = std::sync::Arc::as_ptr(v.envs()[0].world());
    assert!(
        v.envs()
            .iter()
            .all(|e| std::sync::Arc::as_ptr(e.world()) == w0)
    );
}
