//! Realism options against analytic results: wind drift under drag, rotor lag's
//! time constant, randomisation and noise statistics, the gusts' Ornstein-Uhlenbeck law.

use drone_buildings::env::RealismState;
use drone_buildings::env::{Env, EnvConfig, Realism, ScenarioSource};
use drone_buildings::model::Params;
use drone_buildings::world::{Bounds, Scenario};

/// Env arguments as the tests write them: (name, value) pairs.
type Args = Vec<(&'static str, Value)>;

fn field(start_z: f64) -> ScenarioSource {
    ScenarioSource::fixed(
        Scenario::new(
            "open",
            Bounds {
                min: [0.0; 3],
                max: [500.0, 500.0, 12.0],
            },
            [100.0, 250.0, start_z],
            [450.0, 250.0, 5.0],
            5.0,
            vec![],
        )
        .unwrap(),
    )
}

fn env(realism: Realism, start_z: f64) -> Env {
    let cfg = EnvConfig {
        realism,
        lidar_rays: 0,
        ..Default::default()
    };
    let mut e = Env::new(cfg, field(start_z)).unwrap();
    e.reset(Some(0)).unwrap();
    e
}

#[test]
fn steady_wind_drifts_the_hovering_drone_at_the_drag_time_constant() {
    // a = -(k / M) (v - w): v(t) = w (1 - exp(-k t / M)); terminal drift speed = wind speed.
    let (w, k) = (3.0, 0.25);
    let mut e = env(
        Realism {
            wind_mps: [w, 0.0, 0.0],
            drag_linear: k,
            ..Default::default()
        },
        5.0,
    );
    let m = Params::paper().mass_kg;
    for step in 1..=1500 {
        e.step(&[0.0; 4]).unwrap(); // hover thrust at TWR 2
        let t = step as f64 * 0.01;
        let want = w * (1.0 - (-k * t / m).exp());
        let v = e.drone().state.vel_world;
        assert!((v.x - want).abs() < 1e-6, "t = {t}: {} vs {want}", v.x);
        assert!(v.y.abs() < 1e-12 && v.z.abs() < 1e-9);
    }
    assert!((e.drone().state.vel_world.x - w).abs() < 0.01); // 15 s = 5.8 time constants
}

#[test]
fn wind_without_drag_gets_the_default_drag() {
    let r = Realism {
        wind_mps: [1.0, 0.0, 0.0],
        ..Default::default()
    }
    .validated()
    .unwrap();
    assert_eq!(r.drag_linear, drone_buildings::env::DEFAULT_DRAG_LINEAR);
}

#[test]
fn rotor_lag_is_first_order_with_its_time_constant() {
    let tau = 0.05;
    let mut r = RealismState::new(Realism {
        motor_tau_s: tau,
        ..Default::default()
    });
    let cmd = [1000.0, 2000.0, 3000.0, 4000.0];
    for k in 1..=20 {
        let got = r.lag(&cmd, 0.01);
        let frac = 1.0 - (-(k as f64) * 0.01 / tau).exp();
        for i in 0..4 {
            assert!((got[i] - cmd[i] * frac).abs() < 1e-9 * cmd[i]);
        }
        if k == 5 {
            // one time constant: 63.2 %
            assert!((got[0] / cmd[0] - 0.632_120_6).abs() < 1e-6);
        }
    }
    // In the env: with lag, the drone leaves the ground later than without.
    let liftoff = |tau: f64| {
        let mut e = env(
            Realism {
                motor_tau_s: tau,
                ..Default::default()
            },
            0.0,
        );
        let mut k = 0;
        while e.drone().state.pos_world.z == 0.0 {
            e.step(&[0.2; 4]).unwrap();
            k += 1;
        }
        k
    };
    assert!(liftoff(0.2) > liftoff(0.01) + 5);
}

#[test]
fn parameter_spread_has_the_uniform_statistics() {
    let spread = 0.2;
    let mut e = env(
        Realism {
            spread_mass: spread,
            spread_inertia: spread,
            ..Default::default()
        },
        0.0,
    );
    let n = 4000;
    let (mut sum, mut sq) = (0.0, 0.0);
    let m0 = Params::paper().mass_kg;
    for seed in 0..n {
        e.reset(Some(seed)).unwrap();
        let p = e.drone().params;
        let x = p.mass_kg / m0 - 1.0;
        assert!(x.abs() <= spread);
        assert!((p.ixx / Params::paper().ixx - p.izz / Params::paper().izz).abs() < 1e-12);
        sum += x;
        sq += x * x;
    }
    let mean = sum / n as f64;
    let sd = (sq / n as f64 - mean * mean).sqrt();
    let want_sd = spread / 3f64.sqrt();
    assert!(
        mean.abs() < 4.0 * want_sd / (n as f64).sqrt(),
        "mean {mean}"
    );
    assert!((sd / want_sd - 1.0).abs() < 0.05, "sd {sd} vs {want_sd}");
    // the same seed gives the same drone
    e.reset(Some(7)).unwrap();
    let a = e.drone().params;
    e.reset(Some(7)).unwrap();
    assert_eq!(a, e.drone().params);
}

#[test]
fn observation_noise_has_its_standard_deviation() {
    let sigma = 0.1;
    let mut e = env(
        Realism {
            noise_position: sigma,
            noise_velocity: 0.05,
            ..Default::default()
        },
        0.0,
    );
    let n = 4000;
    let (mut sq, mut sq_v) = (0.0, 0.0);
    for seed in 0..n {
        let o = e.reset(Some(seed)).unwrap().to_vec();
        let ex = o[0] as f64 - 100.0;
        sq += ex * ex;
        sq_v += (o[6] as f64).powi(2);
        // target minus position carries the same error
        assert!(((o[0] + o[3]) as f64 - 450.0).abs() < 1e-3);
    }
    assert!(((sq / n as f64).sqrt() / sigma - 1.0).abs() < 0.05);
    assert!(((sq_v / n as f64).sqrt() / 0.05 - 1.0).abs() < 0.05);
}

#[test]
fn lidar_dropout_rate() {
    use drone_buildings::world::Building;
    // the start inside a ring of four walls, all within the 30 m range
    let walls = vec![
        Building::new(80.0, 230.0, 82.0, 270.0, 30.0),
        Building::new(118.0, 230.0, 120.0, 270.0, 30.0),
        Building::new(80.0, 228.0, 120.0, 230.0, 30.0),
        Building::new(80.0, 270.0, 120.0, 272.0, 30.0),
    ];
    let s = Scenario::new(
        "ring",
        Bounds {
            min: [0.0; 3],
            max: [500.0, 500.0, 12.0],
        },
        [100.0, 250.0, 0.0],
        [450.0, 250.0, 5.0],
        5.0,
        walls,
    )
    .unwrap();
    let cfg = EnvConfig {
        realism: Realism {
            lidar_dropout: 0.3,
            ..Default::default()
        },
        lidar_rays: 64,
        ..Default::default()
    };
    let mut e = Env::new(cfg, ScenarioSource::fixed(s.clone())).unwrap();
    let mut clean = Env::new(
        EnvConfig {
            lidar_rays: 64,
            ..Default::default()
        },
        ScenarioSource::fixed(s),
    )
    .unwrap();
    let (mut hits, mut dropped) = (0, 0);
    for seed in 0..300 {
        let o = e.reset(Some(seed)).unwrap().to_vec();
        let c = clean.reset(Some(seed)).unwrap().to_vec();
        for k in 15..o.len() {
            if c[k] < 1.0 {
                hits += 1;
                if o[k] == 1.0 {
                    dropped += 1;
                }
            }
        }
    }
    assert!(hits > 1000, "{hits}");
    let rate = dropped as f64 / hits as f64;
    assert!((rate - 0.3).abs() < 0.03, "{rate}");
}

#[test]
fn gusts_are_ornstein_uhlenbeck_with_their_intensity_and_time_constant() {
    let (sigma, tau) = (2.0, 1.5);
    let mut r = RealismState::new(Realism {
        gust_sigma_mps: sigma,
        gust_tau_s: tau,
        drag_linear: 0.25,
        ..Default::default()
    });
    r.reset(3, &Params::paper());
    let n = 400_000;
    let lag = (tau / 0.01) as usize;
    let mut xs = Vec::with_capacity(n);
    for _ in 0..n {
        r.disturbance(0.01);
        xs.push(r.wind().x);
    }
    let mean = xs.iter().sum::<f64>() / n as f64;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
    assert!((var.sqrt() / sigma - 1.0).abs() < 0.1, "sd {}", var.sqrt());
    let cov = xs
        .windows(lag + 1)
        .map(|w| (w[0] - mean) * (w[lag] - mean))
        .sum::<f64>()
        / (n - lag) as f64;
    assert!(
        (cov / var - (-1.0f64).exp()).abs() < 0.08,
        "autocorrelation at tau {}",
        cov / var
    );
}

#[test]
fn invalid_values_are_refused() {
    for bad in [
        Realism {
            gust_sigma_mps: -1.0,
            ..Default::default()
        },
        Realism {
            spread_mass: 1.5,
            ..Default::default()
        },
        Realism {
            motor_tau_s: f64::NAN,
            ..Default::default()
        },
        Realism {
            wind_mps: [f64::INFINITY, 0.0, 0.0],
            ..Default::default()
        },
        Realism {
            lidar_dropout: 1.5,
            ..Default::default()
        },
    ] {
        let cfg = EnvConfig {
            realism: bad,
            ..Default::default()
        };
        assert!(Env::new(cfg, field(0.0)).is_err(), "{bad:?}");
    }
}

#[test]
fn onboard_loops_fly_on_the_sensed_state() {
    // with attitude noise, the velocity loops see a noisy attitude at every physics step: the
    // rotor commands jitter where the noise-free loops command the same values, yet the loops
    // still hold the commanded climb on the true state
    use drone_buildings::env::ActionType;
    let mk = |noise: f64| {
        let realism = Realism {
            noise_attitude: noise,
            noise_rates: noise,
            ..Default::default()
        };
        let cfg = EnvConfig {
            realism,
            lidar_rays: 0,
            action_type: ActionType::Velocity,
            ..Default::default()
        };
        let mut e = Env::new(cfg, field(5.0)).unwrap();
        e.reset(Some(3)).unwrap();
        e
    };
    let (mut clean, mut noisy) = (mk(0.0), mk(0.02));
    let climb = [0.0, 0.0, 0.25, 0.0]; // 0.5 m/s up
    let mut differ = 0;
    let (mut vz_noisy, mut vz_clean) = (0.0, 0.0);
    for k in 0..400 {
        clean.step(&climb).unwrap();
        noisy.step(&climb).unwrap();
        if clean.rotor_commands() != noisy.rotor_commands() {
            differ += 1;
        }
        if k >= 200 {
            vz_noisy += noisy.drone().state.vel_world.z / 200.0;
            vz_clean += clean.drone().state.vel_world.z / 200.0;
        }
    }
    assert!(
        differ >= 399,
        "rotor commands differed on {differ} of 400 steps"
    );
    assert!(
        (vz_clean - 0.5).abs() < 0.1,
        "noise-free climb {vz_clean} m/s, commanded 0.5"
    );
    assert!(
        (vz_noisy - vz_clean).abs() < 0.05,
        "mean climb under noise {vz_noisy} m/s, without {vz_clean}"
    );
}

// ---- realism drawn per episode (domain randomisation, docs/robustness.md) ----

use drone_buildings::env::{Autoreset, EnvArguments, Value, VecEnv};

fn range(lo: f64, hi: f64) -> Value {
    Value::Vector(vec![lo, hi])
}

fn dict(kv: &[(&str, Value)]) -> Value {
    Value::Dict(kv.iter().map(|(k, v)| (k.to_string(), v.clone())).collect())
}

/// The configuration of these keyword arguments (through the table, as Python gives them).
fn parsed(args: &[(&str, Value)]) -> drone_buildings::Result<EnvConfig> {
    let v: Vec<(String, Value)> = args
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    EnvArguments::parse(&v, &[]).map(|a| EnvConfig {
        lidar_rays: 8,
        ..a.config
    })
}

fn drawing(args: &[(&str, Value)]) -> Env {
    Env::new(parsed(args).unwrap(), field(0.0)).unwrap()
}

/// An action of step `t` for `n` action values: varied, enough to lift off and manoeuvre.
fn act(t: usize, n: usize) -> Vec<f32> {
    (0..n)
        .map(|k| {
            (((t * 7919 + k * 104_729) % 1000) as f32 / 1000.0 - 0.5) * 0.3
                + if k == 0 { 0.2 } else { 0.0 }
        })
        .collect()
}

/// Every observation, reward and flag of `steps` steps from `reset(seed)` then `reset(None)`,
/// as bits.
fn trace(e: &mut Env, seed: u64, steps: usize) -> Vec<u64> {
    let n = e.config().action_type.action_len();
    let mut out = Vec::new();
    for reset in [Some(seed), None] {
        let obs = e.reset(reset).unwrap();
        out.extend(obs.iter().map(|x| x.to_bits() as u64));
        for t in 0..steps {
            let o = e.step(&act(t, n)).unwrap();
            out.extend(e.observation().iter().map(|x| x.to_bits() as u64));
            out.extend([o.reward.to_bits(), o.terminated as u64, o.truncated as u64]);
            out.extend(e.drone().state.pos_world.iter().map(|x| x.to_bits()));
            if o.terminated || o.truncated {
                break;
            }
        }
    }
    out
}

#[test]
fn draws_are_uniform_within_their_ranges() {
    let mut e = drawing(&[
        ("motor_tau", range(0.0, 0.05)),
        (
            "wind",
            dict(&[("gust", range(0.0, 1.5)), ("speed", range(2.0, 6.0))]),
        ),
        ("drag", dict(&[("linear", range(0.1, 0.4))])),
        (
            "obs_noise",
            dict(&[("position", range(0.0, 0.5)), ("lidar", range(0.0, 0.03))]),
        ),
        ("randomize", dict(&[("mass", range(0.0, 0.1))])),
    ]);
    let n = 4000;
    let mut sums = [0.0f64; 6];
    let mut sq = [0.0f64; 6];
    let (mut cos, mut sin) = (0.0, 0.0);
    let ranges = [
        (0.0, 0.05),
        (0.0, 1.5),
        (2.0, 6.0),
        (0.1, 0.4),
        (0.0, 0.5),
        (0.0, 0.1),
    ];
    for seed in 0..n {
        e.reset(Some(seed)).unwrap();
        let r = e.realism();
        let speed = r.wind_mps[0].hypot(r.wind_mps[1]);
        assert_eq!(r.wind_mps[2], 0.0);
        cos += r.wind_mps[0] / speed;
        sin += r.wind_mps[1] / speed;
        let v = [
            r.motor_tau_s,
            r.gust_sigma_mps,
            speed,
            r.drag_linear,
            r.noise_position,
            r.spread_mass,
        ];
        for (k, x) in v.iter().enumerate() {
            let (lo, hi) = ranges[k];
            assert!(
                (lo - 1e-12..=hi + 1e-12).contains(x),
                "value {k} = {x} outside [{lo}, {hi}], seed {seed}"
            );
            sums[k] += x;
            sq[k] += x * x;
        }
        assert!((0.0..=0.03).contains(&r.noise_lidar));
        // a fixed option stays fixed; the drawn ones reach the episode's drone
        assert_eq!(r.gust_tau_s, if r.gust_sigma_mps > 0.0 { 2.0 } else { 0.0 });
        let m = e.drone().params.mass_kg / Params::paper().mass_kg;
        assert!(
            (m - 1.0).abs() <= r.spread_mass * (1.0 + 1e-12),
            "mass {m} beyond the drawn spread {}",
            r.spread_mass
        );
    }
    let nf = n as f64;
    for (k, (lo, hi)) in ranges.iter().enumerate() {
        // uniform: mean (lo + hi) / 2 with standard error (hi - lo) / sqrt(12 n); variance (hi - lo)^2 / 12
        let mean = sums[k] / nf;
        let se = (hi - lo) / (12.0 * nf).sqrt();
        assert!(
            (mean - (lo + hi) / 2.0).abs() < 4.0 * se,
            "value {k}: mean {mean} vs {}",
            (lo + hi) / 2.0
        );
        let var = sq[k] / nf - mean * mean;
        let want = (hi - lo).powi(2) / 12.0;
        assert!(
            (var / want - 1.0).abs() < 0.08,
            "value {k}: variance {var} vs {want}"
        );
    }
    // the direction uniform on the circle: E cos = E sin = 0, each with standard error 1 / sqrt(2 n)
    let se = 1.0 / (2.0 * nf).sqrt();
    assert!(
        (cos / nf).abs() < 4.0 * se && (sin / nf).abs() < 4.0 * se,
        "direction means {} {}",
        cos / nf,
        sin / nf
    );
}

#[test]
fn the_same_seed_gives_the_same_draws_and_episode() {
    let args = [
        ("motor_tau", range(0.0, 0.05)),
        (
            "wind",
            dict(&[("gust", range(0.0, 1.5)), ("speed", range(0.0, 3.0))]),
        ),
        (
            "obs_noise",
            dict(&[("position", range(0.0, 0.5)), ("velocity", range(0.0, 0.2))]),
        ),
    ];
    for action in ["rotor", "attitude", "velocity"] {
        let mut a = args.to_vec();
        a.push(("action_type", Value::Str(action.into())));
        let (mut x, mut y) = (drawing(&a), drawing(&a));
        let t = trace(&mut x, 11, 150);
        assert_eq!(t, trace(&mut y, 11, 150), "{action}");
        assert_ne!(
            t,
            trace(&mut y, 12, 150),
            "{action}: another seed, another episode"
        );
        // the draws themselves: per seed, and the next reset(None) goes on from them
        x.reset(Some(5)).unwrap();
        let first = x.realism();
        x.reset(None).unwrap();
        let second = x.realism();
        y.reset(Some(5)).unwrap();
        assert_eq!(y.realism(), first);
        y.reset(None).unwrap();
        assert_eq!(y.realism(), second);
        assert_ne!(first, second);
    }
}

#[test]
fn a_range_of_one_value_is_the_fixed_value_bit_for_bit() {
    let w = Value::Vector(vec![2.0, -1.0]);
    // (ranged, fixed) pairs; zero ranges included (their fixed form has no realism at all)
    let cases: Vec<(Args, Args)> = vec![
        (
            vec![("motor_tau", range(0.02, 0.02))],
            vec![("motor_tau", Value::Float(0.02))],
        ),
        (vec![("motor_tau", range(0.0, 0.0))], vec![]),
        (
            vec![(
                "obs_noise",
                dict(&[("position", range(0.1, 0.1)), ("rates", range(0.05, 0.05))]),
            )],
            vec![(
                "obs_noise",
                dict(&[
                    ("position", Value::Float(0.1)),
                    ("rates", Value::Float(0.05)),
                ]),
            )],
        ),
        (
            vec![("obs_noise", dict(&[("lidar", range(0.0, 0.0))]))],
            vec![],
        ),
        (
            vec![
                (
                    "wind",
                    dict(&[("velocity", w.clone()), ("gust", range(1.0, 1.0))]),
                ),
                ("drag", range(0.0, 0.0)),
            ],
            vec![(
                "wind",
                dict(&[("velocity", w.clone()), ("gust", Value::Float(1.0))]),
            )],
        ),
        (
            vec![(
                "drag",
                dict(&[("linear", range(0.3, 0.3)), ("angular", range(0.01, 0.01))]),
            )],
            vec![(
                "drag",
                dict(&[
                    ("linear", Value::Float(0.3)),
                    ("angular", Value::Float(0.01)),
                ]),
            )],
        ),
        (
            vec![("randomize", range(0.1, 0.1))],
            vec![("randomize", Value::Float(0.1))],
        ),
        (vec![("wind", dict(&[("gust", range(0.0, 0.0))]))], vec![]),
    ];
    for (ranged, fixed) in cases {
        for action in ["rotor", "attitude", "velocity"] {
            for td in [None, Some(range(50.0, 300.0))] {
                let with = |base: &Vec<(&'static str, Value)>| {
                    let mut a = base.clone();
                    a.push(("action_type", Value::Str(action.into())));
                    if let Some(t) = &td {
                        a.push(("target_distance", t.clone()));
                    }
                    a
                };
                let (mut r, mut f) = (drawing(&with(&ranged)), drawing(&with(&fixed)));
                assert!(r.config().realism_draws.is_some());
                for seed in [0, 3] {
                    assert_eq!(
                        trace(&mut r, seed, 200),
                        trace(&mut f, seed, 200),
                        "{ranged:?} vs {fixed:?}, {action}, seed {seed}"
                    );
                    assert_eq!(r.realism(), f.realism());
                }
            }
        }
    }
}

#[test]
fn speed_draws_a_horizontal_wind_of_that_speed() {
    let mut e = drawing(&[("wind", dict(&[("speed", Value::Float(3.0))]))]);
    let mut seen = Vec::new();
    for seed in 0..20 {
        e.reset(Some(seed)).unwrap();
        let r = e.realism();
        assert!((r.wind_mps[0].hypot(r.wind_mps[1]) - 3.0).abs() < 1e-12 && r.wind_mps[2] == 0.0);
        assert_eq!(r.drag_linear, drone_buildings::env::DEFAULT_DRAG_LINEAR);
        seen.push(r.wind_mps[1].atan2(r.wind_mps[0]));
    }
    seen.sort_by(f64::total_cmp);
    seen.dedup();
    assert_eq!(seen.len(), 20, "a direction per episode");
    // the drone drifts with the episode's wind (hovering thrust: no other horizontal force)
    let mut e = Env::new(
        parsed(&[("wind", dict(&[("speed", Value::Float(3.0))]))]).unwrap(),
        field(5.0),
    )
    .unwrap();
    e.reset(Some(4)).unwrap();
    let w = e.realism().wind_mps;
    for _ in 0..300 {
        e.step(&[0.0; 4]).unwrap();
    }
    let v = e.drone().state.vel_world;
    assert!(v.x * w[0] > 0.0 || w[0].abs() < 1e-9);
    assert!(
        ((v.y / v.x) - (w[1] / w[0])).abs() < 1e-6,
        "drift {v:?} along the wind {w:?}"
    );
}

#[test]
fn snapshots_keep_the_draws() {
    for action in ["rotor", "velocity"] {
        let args = [
            ("action_type", Value::Str(action.into())),
            ("motor_tau", range(0.0, 0.05)),
            ("wind", dict(&[("gust", range(0.0, 1.5))])),
            ("obs_noise", dict(&[("position", range(0.0, 0.5))])),
            ("randomize", dict(&[("mass", range(0.0, 0.1))])),
        ];
        let mut e = drawing(&args);
        let n = e.config().action_type.action_len();
        e.reset(Some(9)).unwrap();
        for t in 0..50 {
            e.step(&act(t, n)).unwrap();
        }
        let bytes = e.snapshot();
        assert_eq!(bytes[6], 2, "the tag says a draws' section follows");
        let mut back = Env::from_snapshot(&bytes).unwrap();
        assert_eq!(back.realism(), e.realism());
        assert_eq!(back.snapshot(), bytes);
        // the rest of the episode and the next episodes' draws (reset(None)) are the same
        let mut a = Vec::new();
        let mut b = Vec::new();
        for (env, out) in [(&mut e, &mut a), (&mut back, &mut b)] {
            for t in 0..100 {
                let o = env.step(&act(t, n)).unwrap();
                out.extend(env.observation().iter().map(|x| x.to_bits() as u64));
                out.push(o.reward.to_bits());
                if o.terminated || o.truncated {
                    break;
                }
            }
            env.reset(None).unwrap();
            let r = env.realism();
            out.extend([
                r.motor_tau_s.to_bits(),
                r.gust_sigma_mps.to_bits(),
                r.noise_position.to_bits(),
            ]);
            out.extend(env.observation().iter().map(|x| x.to_bits() as u64));
        }
        assert_eq!(a, b, "{action}");
        // a draw its ranges cannot give is refused: the range's high bound lowered by hand
        // below the episode's drawn rotor lag
        let tau = e.realism().motor_tau_s;
        let (hi, lower) = (0.05f64.to_le_bytes(), (tau / 2.0).to_le_bytes());
        let at = bytes
            .windows(8)
            .rposition(|w| w == hi)
            .expect("the range's high bound is in the draws' section");
        let mut forged = bytes.clone();
        forged[at..at + 8].copy_from_slice(&lower);
        let err = Env::from_snapshot(&forged).unwrap_err().to_string();
        assert!(err.contains("realism draw"), "{err}");
        let cut = &bytes[..bytes.len() - 3];
        assert!(
            Env::from_snapshot(cut)
                .unwrap_err()
                .to_string()
                .contains("not a valid drone-buildings snapshot")
        );
    }
    // an env without ranges: no section, its bytes as before
    let mut plain = Env::new(
        parsed(&[("motor_tau", Value::Float(0.02))]).unwrap(),
        field(0.0),
    )
    .unwrap();
    plain.reset(Some(1)).unwrap();
    assert_eq!(plain.snapshot()[6], 0);
}

#[test]
fn the_batch_draws_as_single_envs_whatever_the_threads() {
    let cfg = parsed(&[
        ("action_type", Value::Str("attitude".into())),
        ("motor_tau", range(0.0, 0.05)),
        (
            "wind",
            dict(&[("gust", range(0.0, 1.5)), ("speed", range(0.0, 4.0))]),
        ),
        ("obs_noise", dict(&[("position", range(0.0, 0.2))])),
    ])
    .unwrap();
    let n = 5;
    let run = |threads: usize| {
        let mut v = VecEnv::new(cfg.clone(), field(0.0), n, threads, Autoreset::NextStep).unwrap();
        v.reset(Some(40)).unwrap();
        let mut out = vec![v.observations().to_vec()];
        let mut draws = vec![v.envs().iter().map(|e| e.realism()).collect::<Vec<_>>()];
        for t in 0..400 {
            let a: Vec<f32> = (0..n).flat_map(|i| act(t + 31 * i, 4)).collect();
            v.step(&a).unwrap();
            out.push(v.observations().to_vec());
            draws.push(v.envs().iter().map(|e| e.realism()).collect());
        }
        (
            out,
            draws,
            VecEnv::from_snapshot(&v.snapshot(), Some(1))
                .unwrap()
                .snapshot()
                == v.snapshot(),
        )
    };
    let (one, d1, snap_ok) = run(1);
    assert!(snap_ok, "the batch's snapshot round trip");
    let (two, d2, _) = run(2);
    assert!(
        one.iter()
            .flatten()
            .map(|x| x.to_bits())
            .eq(two.iter().flatten().map(|x| x.to_bits()))
    );
    assert_eq!(d1, d2);
    // env i is the single env reset with seed 40 + i, autoresets going on from it
    let mut singles: Vec<Env> = (0..n)
        .map(|_| Env::new(cfg.clone(), field(0.0)).unwrap())
        .collect();
    for (i, e) in singles.iter_mut().enumerate() {
        e.reset(Some(40 + i as u64)).unwrap();
        assert_eq!(e.realism(), d1[0][i]);
        assert!(
            e.observation()
                .iter()
                .map(|x| x.to_bits())
                .eq(one[0][i * e.observation().len()..][..e.observation().len()]
                    .iter()
                    .map(|x| x.to_bits()))
        );
    }
    for t in 0..400 {
        for (i, e) in singles.iter_mut().enumerate() {
            if e.needs_reset() {
                e.reset(None).unwrap();
            } else {
                e.step(&act(t + 31 * i, 4)).unwrap();
            }
            assert_eq!(e.realism(), d1[t + 1][i], "env {i}, step {t}");
            let len = e.observation().len();
            assert!(
                e.observation()
                    .iter()
                    .map(|x| x.to_bits())
                    .eq(one[t + 1][i * len..][..len].iter().map(|x| x.to_bits())),
                "env {i}, step {t}"
            );
        }
    }
    // each env its own draw
    assert!(d1[0].windows(2).all(|w| w[0] != w[1]));
}

#[test]
fn bad_ranges_are_refused_naming_what_is_allowed() {
    let cases: Vec<(Args, &[&str])> = vec![
        (
            vec![("motor_tau", range(0.05, 0.01))],
            &[
                "motor_tau = (0.05, 0.01)",
                "low <= high",
                "0 <= low <= high <= 10",
            ],
        ),
        (
            vec![("motor_tau", Value::Vector(vec![0.0, 0.01, 0.02]))],
            &["motor_tau = (0.0, 0.01, 0.02)", "a range (low, high)"],
        ),
        (
            vec![("motor_tau", range(f64::NAN, 0.01))],
            &["motor_tau = (nan, 0.01)"],
        ),
        (
            vec![("motor_tau", range(0.0, 11.0))],
            &["motor_tau = (0.0, 11.0)", "<= 10"],
        ),
        (
            vec![("obs_noise", dict(&[("lidar", range(0.0, 20.0))]))],
            &[
                "obs_noise[\"lidar\"] = (0.0, 20.0)",
                "0 <= low <= high <= 10",
            ],
        ),
        (
            vec![("obs_noise", dict(&[("lidar_dropout", range(-0.1, 0.5))]))],
            &["obs_noise[\"lidar_dropout\"] = (-0.1, 0.5)", "<= 1"],
        ),
        (
            vec![("drag", range(0.4, 0.1))],
            &["drag = (0.4, 0.1)", "0 <= low <= high <= 100"],
        ),
        (
            vec![("randomize", dict(&[("mass", range(0.0, 0.95))]))],
            &["randomize[\"mass\"] = (0.0, 0.95)", "<= 0.9"],
        ),
        (
            vec![("wind", dict(&[("gust", range(0.0, f64::INFINITY))]))],
            &["wind[\"gust\"] = (0.0, inf)"],
        ),
        (
            vec![("wind", dict(&[("speed", range(0.0, 150.0))]))],
            &["wind[\"speed\"] = (0.0, 150.0)", "<= 100"],
        ),
        (
            vec![("wind", dict(&[("speed", Value::Float(-1.0))]))],
            &["wind[\"speed\"] = -1.0", "from 0 to 100 m/s"],
        ),
        (
            vec![(
                "wind",
                dict(&[
                    ("speed", Value::Float(2.0)),
                    ("velocity", Value::Vector(vec![1.0, 0.0])),
                ]),
            )],
            &["wind = ", "speed", "velocity", "not both"],
        ),
        (
            vec![(
                "wind",
                dict(&[("velocity", range(0.0, 1.0)), ("speed", Value::Float(2.0))]),
            )],
            &["not both"],
        ),
    ];
    for (args, want) in cases {
        let e = parsed(&args).unwrap_err();
        // a bad value of one argument names it: Python's ConfigError.argument
        assert!(
            matches!(&e, drone_buildings::Error::Argument(a) if a.argument == args[0].0),
            "{e:?}"
        );
        let e = e.to_string();
        for w in want {
            assert!(e.contains(w), "{args:?}: {e:?} lacks {w:?}");
        }
    }
    // a fixed wind vector is still a vector, not a range
    let c = parsed(&[("wind", Value::Vector(vec![2.0, 1.0]))]).unwrap();
    assert!(c.realism_draws.is_none() && c.realism.wind_mps == [2.0, 1.0, 0.0]);
}
