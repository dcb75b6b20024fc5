//! Snapshots (what pickle uses): an env or a batch restored from its bytes mid-episode goes on
//! bit for bit as the original, across resets; bytes that are not a snapshot are refused with
//! an error, never a panic.

use drone_buildings::env::{
    ActionType, Autoreset, Env, EnvConfig, Realism, ScenarioSource, VecEnv,
};
use drone_buildings::world::{CityParams, Scenario};

fn action(step: usize, k: usize, n: usize) -> Vec<f32> {
    // deterministic, varied; enough thrust (rotor) or tilt (attitude, velocity) to crash now and then
    (0..n)
        .map(|j| {
            let x = ((step * 7919 + (k * n + j) * 104_729) % 1000) as f32 / 1000.0;
            0.3 * (x - 0.5) + 0.12
        })
        .collect()
}

fn realism_all_on() -> Realism {
    Realism {
        wind_mps: [2.0, -1.0, 0.0],
        gust_sigma_mps: 1.0,
        spread_mass: 0.1,
        spread_inertia: 0.1,
        motor_tau_s: 0.03,
        noise_position: 0.05,
        noise_lidar: 0.02,
        lidar_dropout: 0.1,
        ..Default::default()
    }
}

/// Everything an env reports, as bits.
fn fingerprint(e: &Env) -> Vec<u64> {
    let mut f: Vec<u64> = e.observation().iter().map(|v| v.to_bits() as u64).collect();
    f.extend([
        e.steps(),
        e.energy_j().to_bits(),
        e.path_length_m().to_bits(),
        e.distance_m().to_bits(),
        e.needs_reset() as u64,
    ]);
    f
}

/// Steps `e` for `steps` steps from step `t0`, resetting (without a seed) when an episode
/// ends; returns what it saw after each call (rewards included) and how many episodes ended.
fn run(e: &mut Env, t0: usize, steps: usize) -> (Vec<Vec<u64>>, usize) {
    let n = e.config().action_type.action_len();
    // velocity set-points that wander around zero keep the drone near its start: lean on x, y
    let lean = if e.config().action_type == ActionType::Velocity {
        0.6
    } else {
        0.0
    };
    let (mut seen, mut ends) = (Vec::new(), 0);
    for t in t0..t0 + steps {
        let mut f = Vec::new();
        if e.needs_reset() {
            e.reset(None).unwrap();
        } else {
            let mut a = action(t, 0, n);
            a[0] += lean;
            a[1] += lean;
            let out = e.step(&a).unwrap();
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

fn configs() -> Vec<(&'static str, EnvConfig, ScenarioSource)> {
    let case1 = ScenarioSource::fixed(Scenario::builtin("case1").unwrap());
    let city = ScenarioSource::Random(CityParams::default());
    vec![
        ("rotor case1", EnvConfig::default(), case1.clone()),
        ("rotor city", EnvConfig::default(), city.clone()),
        (
            "attitude case1 20 Hz",
            EnvConfig {
                action_type: ActionType::Attitude,
                control_hz: 20,
                ..Default::default()
            },
            case1.clone(),
        ),
        (
            "velocity city",
            EnvConfig {
                action_type: ActionType::Velocity,
                ..Default::default()
            },
            city.clone(),
        ),
        (
            "rotor case1 realism",
            EnvConfig {
                realism: realism_all_on(),
                ..Default::default()
            },
            case1,
        ),
        (
            "velocity city realism",
            EnvConfig {
                action_type: ActionType::Velocity,
                realism: realism_all_on(),
                ..Default::default()
            },
            city,
        ),
    ]
}

#[test]
fn restored_env_goes_on_bit_for_bit_across_resets() {
    for (name, cfg, source) in configs() {
        let mut a = Env::new(cfg, source).unwrap();
        a.reset(Some(7)).unwrap();
        let mut resets_crossed = 0;
        for (t0, len) in [(0, 37), (37, 400), (437, 1500)] {
            run(&mut a, t0, len);
            let bytes = a.snapshot();
            let mut b = Env::from_snapshot(&bytes).unwrap();
            assert_eq!(
                fingerprint(&a),
                fingerprint(&b),
                "{name}: restored state at step {}",
                t0 + len
            );
            assert_eq!(
                b.snapshot(),
                bytes,
                "{name}: a restored env snapshots to the same bytes"
            );
            let ra = run(&mut a.clone(), t0 + len, 1200);
            let rb = run(&mut b, t0 + len, 1200);
            resets_crossed += ra.1;
            assert_eq!(ra, rb, "{name}: after the snapshot at step {}", t0 + len);
        }
        assert!(
            resets_crossed > 0,
            "{name}: the test must cross episode ends"
        );
    }
}

#[test]
fn snapshot_before_reset_needs_reset_and_then_replays_the_seed() {
    let e = Env::new(
        EnvConfig::default(),
        ScenarioSource::fixed(Scenario::builtin("case2").unwrap()),
    )
    .unwrap();
    let mut b = Env::from_snapshot(&e.snapshot()).unwrap();
    assert!(b.needs_reset());
    assert!(b.step(&[0.0; 4]).is_err());
    let mut a = e.clone();
    a.reset(Some(3)).unwrap();
    b.reset(Some(3)).unwrap();
    assert_eq!(run(&mut a, 0, 300), run(&mut b, 0, 300));
}

#[test]
fn a_restored_city_keeps_its_buildings() {
    let mut a = Env::new(
        EnvConfig::default(),
        ScenarioSource::Random(CityParams::default()),
    )
    .unwrap();
    a.reset(Some(11)).unwrap();
    let b = Env::from_snapshot(&a.snapshot()).unwrap();
    assert_eq!(**a.scenario(), **b.scenario());
    assert_eq!(a.world().len(), b.world().len());
}

#[test]
fn bad_bytes_are_refused_with_an_error_not_a_panic() {
    let mut e = Env::new(
        EnvConfig {
            realism: realism_all_on(),
            ..Default::default()
        },
        ScenarioSource::Random(CityParams::default()),
    )
    .unwrap();
    e.reset(Some(5)).unwrap();
    run(&mut e, 0, 50);
    let bytes = e.snapshot();
    // every truncation
    for cut in 0..bytes.len() {
        let err = Env::from_snapshot(&bytes[..cut]).unwrap_err().to_string();
        assert!(err.contains("snapshot"), "cut at {cut}: {err}");
    }
    // trailing bytes, another tag, another layout version, empty input
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(
        Env::from_snapshot(&longer)
            .unwrap_err()
            .to_string()
            .contains("left over")
    );
    let mut other = bytes.clone();
    other[0] = b'X';
    assert!(
        Env::from_snapshot(&other)
            .unwrap_err()
            .to_string()
            .contains("tag")
    );
    let mut version = bytes.clone();
    version[7] = 99;
    assert!(
        Env::from_snapshot(&version)
            .unwrap_err()
            .to_string()
            .contains("layout 99")
    );
    assert!(Env::from_snapshot(&[]).is_err());
    // a batch snapshot is not an env snapshot
    let v = VecEnv::new(
        EnvConfig::default(),
        ScenarioSource::Random(CityParams::default()),
        2,
        1,
        Autoreset::NextStep,
    )
    .unwrap();
    assert!(
        Env::from_snapshot(&v.snapshot())
            .unwrap_err()
            .to_string()
            .contains("tag")
    );
    // flipped bytes: any outcome but a panic; what restores must step
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    let (mut refused, mut restored) = (0, 0);
    for _ in 0..3000 {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let mut b = bytes.clone();
        let i = 8 + (x as usize) % (b.len() - 8);
        b[i] ^= 1 << ((x >> 32) % 8);
        match Env::from_snapshot(&b) {
            Ok(mut r) => {
                restored += 1;
                if !r.needs_reset() {
                    let _ = r.step(&[0.1; 4]);
                    assert!(r.observation().iter().all(|v| v.is_finite()));
                }
            }
            Err(err) => {
                refused += 1;
                assert!(err.to_string().contains("snapshot"), "{err}");
            }
        }
    }
    assert!(
        refused > 0 && restored > 0,
        "refused {refused}, restored {restored}"
    );
}

#[test]
fn restored_batch_goes_on_bit_for_bit_with_any_thread_count() {
    let n = 600; // above the size from which the pool steps the batch
    for mode in [Autoreset::NextStep, Autoreset::SameStep] {
        for source in [
            ScenarioSource::fixed(Scenario::builtin("case1").unwrap()),
            ScenarioSource::Random(CityParams::default()),
        ] {
            let mut a = VecEnv::new(
                EnvConfig {
                    lidar_rays: 8,
                    ..Default::default()
                },
                source,
                n,
                2,
                mode,
            )
            .unwrap();
            a.reset(Some(40)).unwrap();
            let acts = |t: usize| (0..n).flat_map(|k| action(t, k, 4)).collect::<Vec<f32>>();
            for t in 0..150 {
                a.step(&acts(t)).unwrap();
            }
            let bytes = a.snapshot();
            let mut b = VecEnv::from_snapshot(&bytes, Some(1)).unwrap();
            assert_eq!(b.num_threads(), 1);
            assert_eq!(a.observations(), b.observations());
            assert_eq!(a.rows(), b.rows());
            let mut resets = 0;
            for t in 150..400 {
                a.step(&acts(t)).unwrap();
                b.step(&acts(t)).unwrap();
                resets += a.rows().iter().filter(|r| r.was_reset).count();
                assert_eq!(a.rows(), b.rows(), "{mode:?} step {t}");
                assert!(
                    a.observations()
                        .iter()
                        .zip(b.observations())
                        .all(|(x, y)| x.to_bits() == y.to_bits())
                );
                if mode == Autoreset::SameStep {
                    assert_eq!(a.final_observations(), b.final_observations());
                }
            }
            assert!(resets > 0, "{mode:?}: the test must cross autoresets");
            assert!(VecEnv::from_snapshot(&bytes[..bytes.len() - 1], None).is_err());
        }
    }
}
