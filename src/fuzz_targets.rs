//! The bodies of the fuzz targets (`fuzz/`), kept in the library so that the corpus also runs
//! as a regression test on stable Rust (`tests/fuzz_corpus.rs`). Each takes arbitrary bytes
//! and must never panic; what it checks beyond that is an invariant of the env.

use crate::env::{ActionType, Env, EnvConfig, Realism, ScenarioSource};
use crate::world::{CityParams, Scenario};

/// Parses the bytes as scenario TOML; a scenario that parses must round-trip exactly.
pub fn scenario_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(s) = Scenario::from_toml(text) {
        let back = Scenario::from_toml(&s.to_toml()).expect("a valid scenario's TOML parses");
        assert_eq!(back, s, "TOML round trip");
    }
}

/// Parses the bytes as a GeoJSON map, in longitude/latitude and in metres (docs/real-cities.md):
/// it is read or refused with an error, never a panic; every building read has a valid
/// anticlockwise footprint, and a scenario built around the buildings round-trips its TOML.
pub fn geojson(data: &[u8]) {
    use crate::world::{GeoJsonOptions, SiteOptions, buildings_from_geojson, site_scenario};
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    for lonlat in [true, false] {
        let opts = GeoJsonOptions {
            lonlat,
            skip_invalid: data.len().is_multiple_of(2),
            ..Default::default()
        };
        let Ok((buildings, _)) = buildings_from_geojson(text, &opts) else {
            continue;
        };
        for b in &buildings {
            let v = b.vertices();
            let again = crate::world::normalize_footprint(&v, crate::world::MAX_COORD_M)
                .expect("a read footprint is valid");
            assert_eq!(again, v, "a read footprint is normalised");
        }
        let site = SiteOptions {
            start: Some([-1e5, -1e5, 0.0]),
            target: Some([-1e5 + 1.0, -1e5, 1.0]),
            ..Default::default()
        };
        if let Ok(s) = site_scenario(buildings, &site) {
            assert_eq!(
                Scenario::from_toml(&s.to_toml()).expect("its TOML parses"),
                s,
                "TOML round trip"
            );
        }
    }
}

struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn u8(&mut self) -> u8 {
        match self.0.split_first() {
            Some((b, rest)) => {
                self.0 = rest;
                *b
            }
            None => 0,
        }
    }
    fn f32(&mut self) -> f32 {
        f32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }
}

/// Builds an env from the first bytes (scenario, action type, rays, control rate, realism
/// options, possibly invalid), then steps it with the rest as f32 actions (NaN, inf and huge
/// values included). Invalid configs and actions must be refused with an error, never a panic;
/// every observation of a valid env must be finite and inside its bounds.
pub fn env_step(data: &[u8]) {
    let mut b = Bytes(data);
    let scenario = match b.u8() % 3 {
        0 => ScenarioSource::fixed(Scenario::builtin("case1").expect("builtin")),
        1 => ScenarioSource::fixed(Scenario::builtin("case2").expect("builtin")),
        _ => ScenarioSource::Random(CityParams::default()),
    };
    let action_type = [
        ActionType::Rotor,
        ActionType::Attitude,
        ActionType::Velocity,
    ][(b.u8() % 3) as usize];
    let mut cfg = EnvConfig {
        action_type,
        lidar_rays: b.u8() as usize * 2,
        control_hz: [1, 2, 3, 4, 5, 10, 20, 25, 50, 100, 0, 7][(b.u8() % 12) as usize],
        ..Default::default()
    };
    if b.u8() % 2 == 1 {
        cfg.realism = Realism {
            wind_mps: [b.f32() as f64, b.f32() as f64, 0.0],
            gust_sigma_mps: (b.u8() as f64) / 50.0,
            motor_tau_s: (b.u8() as f64) / 500.0,
            spread_mass: (b.u8() as f64) / 300.0,
            noise_position: (b.u8() as f64) / 100.0,
            lidar_dropout: (b.u8() as f64) / 255.0,
            ..Default::default()
        };
    }
    let seed = b.u8() as u64;
    let Ok(mut env) = Env::new(cfg, scenario) else {
        return;
    };
    env.reset(Some(seed)).expect("reset of a valid env");
    let (lo, hi) = env.config().observation_bounds();
    let mut action = [0f32; 4];
    while !b.0.is_empty() {
        for a in action.iter_mut() {
            *a = b.f32();
        }
        match env.step(&action) {
            Ok(out) => {
                for (k, v) in env.observation().iter().enumerate() {
                    assert!(
                        v.is_finite() && *v >= lo[k] && *v <= hi[k],
                        "obs[{k}] = {v}"
                    );
                }
                assert!(out.reward.is_finite());
                if out.terminated || out.truncated {
                    env.reset(None).expect("reset");
                }
            }
            Err(e) => assert!(
                action.iter().any(|a| !a.is_finite()),
                "valid action refused: {e}"
            ),
        }
    }
}

/// Reads the bytes as an env snapshot (what unpickling does with them). Bytes that are not a
/// valid snapshot must be refused with an error; a snapshot that restores must snapshot again
/// to bytes that restore to the same env, and step with finite rewards and observations inside
/// their bounds.
pub fn env_snapshot(data: &[u8]) {
    let Ok(mut env) = Env::from_snapshot(data) else {
        return;
    };
    let again = env.snapshot();
    let twin = Env::from_snapshot(&again).expect("a restored env's snapshot restores");
    assert_eq!(twin.snapshot(), again, "snapshot round trip");
    let (lo, hi) = env.config().observation_bounds();
    let n = env.config().action_type.action_len();
    if env.needs_reset() {
        env.reset(None).expect("reset of a restored env");
    }
    // up to the episode's end: a reset of a random-city env makes a city, up to a second for the
    // largest allowed, which the scenario targets already cover
    for t in 0..50 {
        if env.needs_reset() {
            break;
        }
        let action = [0.1 + 0.01 * t as f32; 4];
        let out = env
            .step(&action[..n])
            .expect("a valid action on a restored env");
        assert!(out.reward.is_finite(), "reward {}", out.reward);
        for (k, v) in env.observation().iter().enumerate() {
            assert!(
                v.is_finite() && *v >= lo[k] && *v <= hi[k],
                "obs[{k}] = {v}"
            );
        }
    }
}
