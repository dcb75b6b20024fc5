//! Realism options against analytic results: wind drift under drag, rotor lag's
//! time constant, randomisation and noise statistics, the gusts' Ornstein-Uhlenbeck law.

use drone_buildings::env::RealismState;
use drone_buildings::env::{Env, EnvConfig, Realism, ScenarioSource};
use drone_buildings::model::Params;
use drone_buildings::world::{Bounds, Scenario};

fn field(start_z: f64) -> ScenarioSource {
    ScenarioSource::fixed(
        Scenario::new("open", Bounds { min: [0.0; 3], max: [500.0, 500.0, 12.0] }, [100.0, 250.0, start_z], [450.0, 250.0, 5.0], 5.0, vec![])
            .unwrap(),
    )
}

fn env(realism: Realism, start_z: f64) -> Env {
    let cfg = EnvConfig { realism, lidar_rays: 0, ..Default::default() };
    let mut e = Env::new(cfg, field(start_z)).unwrap();
    e.reset(Some(0)).unwrap();
    e
}

#[test]
fn steady_wind_drifts_the_hovering_drone_at_the_drag_time_constant() {
    // a = -(k / M) (v - w): v(t) = w (1 - exp(-k t / M)); terminal drift speed = wind speed.
    let (w, k) = (3.0, 0.25);
    let mut e = env(Realism { wind_mps: [w, 0.0, 0.0], drag_linear: k, ..Default::default() }, 5.0);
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
    let r = Realism { wind_mps: [1.0, 0.0, 0.0], ..Default::default() }.validated().unwrap();
    assert_eq!(r.drag_linear, drone_buildings::env::DEFAULT_DRAG_LINEAR);
}

#[test]
fn rotor_lag_is_first_order_with_its_time_constant() {
    let tau = 0.05;
    let mut r = RealismState::new(Realism { motor_tau_s: tau, ..Default::default() });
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
        let mut e = env(Realism { motor_tau_s: tau, ..Default::default() }, 0.0);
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
    let mut e = env(Realism { spread_mass: spread, spread_inertia: spread, ..Default::default() }, 0.0);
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
    assert!(mean.abs() < 4.0 * want_sd / (n as f64).sqrt(), "mean {mean}");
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
    let mut e = env(Realism { noise_position: sigma, noise_velocity: 0.05, ..Default::default() }, 0.0);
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
    let s = Scenario::new("ring", Bounds { min: [0.0; 3], max: [500.0, 500.0, 12.0] }, [100.0, 250.0, 0.0], [450.0, 250.0, 5.0], 5.0, walls).unwrap();
    let cfg = EnvConfig { realism: Realism { lidar_dropout: 0.3, ..Default::default() }, lidar_rays: 64, ..Default::default() };
    let mut e = Env::new(cfg, ScenarioSource::fixed(s.clone())).unwrap();
    let mut clean = Env::new(EnvConfig { lidar_rays: 64, ..Default::default() }, ScenarioSource::fixed(s)).unwrap();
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
    let mut r = RealismState::new(Realism { gust_sigma_mps: sigma, gust_tau_s: tau, drag_linear: 0.25, ..Default::default() });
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
    let cov = xs.windows(lag + 1).map(|w| (w[0] - mean) * (w[lag] - mean)).sum::<f64>() / (n - lag) as f64;
    assert!((cov / var - (-1.0f64).exp()).abs() < 0.08, "autocorrelation at tau {}", cov / var);
}

#[test]
fn invalid_values_are_refused() {
    for bad in [
        Realism { gust_sigma_mps: -1.0, ..Default::default() },
        Realism { spread_mass: 1.5, ..Default::default() },
        Realism { motor_tau_s: f64::NAN, ..Default::default() },
        Realism { wind_mps: [f64::INFINITY, 0.0, 0.0], ..Default::default() },
        Realism { lidar_dropout: 1.5, ..Default::default() },
    ] {
        let cfg = EnvConfig { realism: bad, ..Default::default() };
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
        let realism = Realism { noise_attitude: noise, noise_rates: noise, ..Default::default() };
        let cfg = EnvConfig { realism, lidar_rays: 0, action_type: ActionType::Velocity, ..Default::default() };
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
    assert!(differ >= 399, "rotor commands differed on {differ} of 400 steps");
    assert!((vz_clean - 0.5).abs() < 0.1, "noise-free climb {vz_clean} m/s, commanded 0.5");
    assert!((vz_noisy - vz_clean).abs() < 0.05, "mean climb under noise {vz_noisy} m/s, without {vz_clean}");
}
