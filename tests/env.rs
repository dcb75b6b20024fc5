//! The environment's rules: termination reasons, determinism, bad actions.

use drone_buildings::Error;
use drone_buildings::env::{Collision, Env, EnvConfig, ScenarioSource};
use drone_buildings::world::{Bounds, Building, Scenario};

fn env_for(s: Scenario, cfg: EnvConfig) -> Env {
    let mut e = Env::new(cfg, ScenarioSource::fixed(s)).unwrap();
    e.reset(Some(0)).unwrap();
    e
}

fn open_field(target: [f64; 3], buildings: Vec<Building>) -> Scenario {
    Scenario::new(
        "t",
        Bounds {
            min: [0.0; 3],
            max: [100.0, 100.0, 12.0],
        },
        [50.0, 50.0, 0.0],
        target,
        5.0,
        buildings,
    )
    .unwrap()
}

/// Action for rotor commands `k * TF_hover` with TWR 2: a = 2 TF / TF_max - 1 = k - 1.
fn rotors(k: [f64; 4]) -> [f32; 4] {
    k.map(|v| (v - 1.0) as f32)
}

#[test]
fn climbing_reaches_a_target_overhead() {
    let mut e = env_for(open_field([50.0, 50.0, 5.0], vec![]), EnvConfig::default());
    let mut total = 0.0;
    for _ in 0..1000 {
        let o = e.step(&rotors([1.1; 4])).unwrap();
        total += o.reward;
        if o.terminated {
            assert!(o.is_success && o.collision.is_none());
            // Reward: progress 4 m (5 -> 1), small effort cost, +100.
            assert!((total - 104.0).abs() < 0.1, "{total}");
            // z = 0.4905 t^2 reaches 4 m at t = 2.856 s.
            assert!((e.time_s() - 2.86).abs() < 0.011, "{}", e.time_s());
            return;
        }
    }
    panic!("never reached the target");
}

#[test]
fn flying_into_a_building_names_it() {
    let b = vec![
        Building::new(10.0, 10.0, 20.0, 20.0, 30.0),
        Building::new(53.0, 40.0, 60.0, 60.0, 30.0),
    ];
    let mut e = env_for(open_field([90.0, 90.0, 5.0], b), EnvConfig::default());
    // Climb, then rotor 3 (-x) faster than rotor 1 pitches the nose down towards +x.
    for _ in 0..100 {
        assert!(!e.step(&rotors([1.2; 4])).unwrap().terminated);
    }
    for _ in 0..1000 {
        let o = e.step(&rotors([1.05, 1.1, 1.15, 1.1])).unwrap();
        if o.terminated {
            assert_eq!(o.collision, Some(Collision::Building(1)));
            assert_eq!(o.collision.unwrap().describe(), "building 1");
            assert!(o.reward < -90.0);
            assert!(
                e.step(&[0.0; 4]).is_err(),
                "stepping after the end needs a reset"
            );
            return;
        }
    }
    panic!("never hit the building");
}

#[test]
fn leaving_the_ceiling_and_falling_to_the_ground_terminate() {
    let mut e = env_for(open_field([90.0, 90.0, 5.0], vec![]), EnvConfig::default());
    let mut end = None;
    for _ in 0..1000 {
        let o = e.step(&[1.0; 4]).unwrap();
        if o.terminated {
            end = o.collision;
            break;
        }
    }
    assert_eq!(end, Some(Collision::OutOfBounds));
    assert!(e.drone().state.pos_world.z > 12.0);

    e.reset(Some(1)).unwrap();
    for _ in 0..100 {
        e.step(&rotors([1.2; 4])).unwrap();
    }
    let mut end = None;
    for _ in 0..1000 {
        let o = e.step(&[-1.0; 4]).unwrap();
        if o.terminated {
            end = o.collision;
            break;
        }
    }
    assert_eq!(end, Some(Collision::Ground));
}

#[test]
fn time_limit_truncates() {
    let cfg = EnvConfig {
        max_episode_s: Some(1.0),
        control_hz: 20,
        ..Default::default()
    };
    let mut e = env_for(open_field([90.0, 90.0, 5.0], vec![]), cfg);
    assert_eq!(e.max_steps(), 20);
    for k in 1..=20 {
        let o = e.step(&[0.0; 4]).unwrap();
        assert_eq!(o.truncated, k == 20);
        assert!(!o.terminated);
    }
    // The default limit for case1: 1.5 * 275.36 + 5 / 0.5 + 60 s at 100 Hz.
    let e = env_for(Scenario::builtin("case1").unwrap(), EnvConfig::default());
    assert_eq!(
        e.max_steps(),
        ((1.5 * 275.36238 + 10.0 + 60.0) * 100.0_f64).ceil() as u64
    );
}

#[test]
fn bad_actions_leave_the_episode_unharmed() {
    let mut a = env_for(Scenario::builtin("case1").unwrap(), EnvConfig::default());
    let mut b = a.clone();
    let act = [0.2f32, 0.1, 0.2, 0.1];
    for _ in 0..50 {
        a.step(&act).unwrap();
        b.step(&act).unwrap();
    }
    for bad in [
        vec![f32::NAN, 0.0, 0.0, 0.0],
        vec![0.0, f32::INFINITY, 0.0, 0.0],
        vec![0.0; 3],
        vec![0.0; 5],
    ] {
        let e = a.step(&bad).unwrap_err();
        assert!(matches!(e, Error::Action(_)), "{e}");
    }
    for _ in 0..50 {
        let x = a.step(&act).unwrap();
        let y = b.step(&act).unwrap();
        assert_eq!(x, y);
        assert_eq!(a.observation(), b.observation());
    }
    let mut fresh = Env::new(
        EnvConfig::default(),
        ScenarioSource::fixed(Scenario::builtin("case1").unwrap()),
    )
    .unwrap();
    assert!(matches!(fresh.step(&act).unwrap_err(), Error::State(_)));
}

#[test]
fn same_seed_same_episode_bit_for_bit() {
    let run = |seed: u64| {
        let mut e = Env::new(
            EnvConfig::default(),
            ScenarioSource::Random(Default::default()),
        )
        .unwrap();
        e.reset(Some(seed)).unwrap();
        let mut trace = Vec::new();
        for k in 0..300 {
            let t = k as f32 * 0.01;
            let o = e.step(&[0.3 * t.sin(), 0.25, 0.3 * t.cos(), 0.2]).unwrap();
            trace.push((
                o.reward.to_bits(),
                e.observation()
                    .iter()
                    .map(|v| v.to_bits())
                    .collect::<Vec<_>>(),
            ));
            if o.terminated || o.truncated {
                break;
            }
        }
        (e.scenario().name.clone(), trace)
    };
    assert_eq!(run(7), run(7));
    assert_ne!(run(7).0, run(8).0);
}

#[test]
fn lidar_sees_a_wall_at_the_right_range() {
    let b = vec![Building::new(60.0, 0.0, 70.0, 100.0, 30.0)];
    let cfg = EnvConfig {
        lidar_rays: 4,
        ..Default::default()
    };
    let e = env_for(open_field([20.0, 90.0, 5.0], b), cfg);
    let o = e.observation();
    // Ray 0 points along +x (yaw 0): the wall is 10 m away, range 30 m.
    assert!((o[15] - 10.0 / 30.0).abs() < 1e-4, "{:?}", &o[15..]);
    assert_eq!(&o[16..], &[1.0, 1.0, 1.0]);
}

#[test]
fn velocity_actions_climb_and_move_at_the_set_speed() {
    use drone_buildings::env::ActionType;
    let cfg = EnvConfig {
        action_type: ActionType::Velocity,
        ..Default::default()
    };
    let mut e = env_for(open_field([90.0, 90.0, 5.0], vec![]), cfg);
    // climb at 0.5 m/s (a_z = 0.5 / 2 m/s) for 6 s, then +x at 1 m/s (a_x = 1 / 5 m/s) for 8 s
    for _ in 0..600 {
        assert!(!e.step(&[0.0, 0.0, 0.25, 0.0]).unwrap().terminated);
    }
    let s = e.drone().state;
    assert!((s.vel_world.z - 0.5).abs() < 0.05, "{:?}", s.vel_world);
    assert!(
        s.pos_world.z > 2.0 && s.pos_world.z < 3.0,
        "{:?}",
        s.pos_world
    );
    for _ in 0..800 {
        assert!(!e.step(&[0.2, 0.0, 0.0, 0.0]).unwrap().terminated);
    }
    let s = e.drone().state;
    assert!(
        (s.vel_world.x - 1.0).abs() < 0.05 && s.vel_world.z.abs() < 0.05,
        "{:?}",
        s.vel_world
    );
    assert!(s.vel_world.y.abs() < 0.05);
}

#[test]
fn attitude_actions_hold_the_set_angles() {
    use drone_buildings::env::ActionType;
    let cfg = EnvConfig {
        action_type: ActionType::Attitude,
        ..Default::default()
    };
    let mut e = env_for(open_field([90.0, 90.0, 5.0], vec![]), cfg);
    // 1.1 x hover thrust, level: the climb z = 0.4905 t^2 of the rotor test, nearly
    for _ in 0..100 {
        e.step(&[0.1, 0.0, 0.0, 0.0]).unwrap();
    }
    let z = e.drone().state.pos_world.z;
    assert!((z - 0.4905).abs() < 0.02, "{z}");
    // roll set-point 0.05 rad (a = 0.1): reached within a second; rolling right moves -y
    for _ in 0..100 {
        e.step(&[0.0, 0.1, 0.0, 0.0]).unwrap();
    }
    let s = e.drone().state;
    assert!((s.euler.x - 0.05).abs() < 0.005, "{:?}", s.euler);
    assert!(s.vel_world.y < 0.0);
}
