//! Fleets (`env::Fleet`, docs/fleets.md): a fleet of one is the single env bit for bit; the
//! swept drone-drone contact against the analytic closing time and a brute-force sampling; the
//! sensors see other drones as balls, checked against an independent ray-sphere construction;
//! drawn missions keep their clearances; bad input is refused with the fleet unharmed.

use drone_buildings::env::{
    ActionType, Collision, DepthCamera, Env, EnvConfig, Fleet, LidarRings, MAX_DRONES,
    MISSION_CLEARANCE_M, Mission, Missions, NEIGHBOUR_LEN, ObservationKind, RingFrame,
    ScenarioSource, StartKind, draw_missions, swept_min_distance,
};
use drone_buildings::world::{Bounds, CityParams, DRONE_RADIUS_M, Scenario, ray_ball};
use nalgebra::Vector3;

fn action(step: usize, k: usize) -> [f32; 4] {
    std::array::from_fn(|j| {
        let x = ((step * 7919 + (k * 4 + j) * 104_729) % 1000) as f32 / 1000.0;
        0.3 * (x - 0.5) + 0.12
    })
}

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

/// The range along the unit ray `d` from the origin to the drone ball centred at `c` (outside
/// it), or `range` when the ray misses it: the closest approach along the ray, then back by the
/// half chord (independent of the core's `ray_ball`).
fn ball_along(c: [f64; 3], d: [f64; 3], range: f64) -> f64 {
    let tc = c[0] * d[0] + c[1] * d[1] + c[2] * d[2];
    let l2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    let h2 = l2 - tc * tc;
    let r2 = DRONE_RADIUS_M * DRONE_RADIUS_M;
    if tc < 0.0 || h2 > r2 {
        range
    } else {
        tc - (r2 - h2).sqrt()
    }
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// A fleet of one flies the single env's episode, bit for bit: observation, reward, ending.
#[test]
fn fleet_of_one_is_the_single_env() {
    let mut cases: Vec<(EnvConfig, ScenarioSource)> = Vec::new();
    let mut cfg = EnvConfig::default();
    cases.push((
        cfg.clone(),
        ScenarioSource::fixed(Scenario::builtin("case1").unwrap()),
    ));
    cfg.action_type = ActionType::Velocity;
    cfg.observation = ObservationKind::Egocentric;
    cfg.lidar_rays = 16;
    cases.push((cfg.clone(), ScenarioSource::Random(CityParams::default())));
    for (cfg, source) in cases {
        for seed in [0u64, 7, 12345] {
            let mut single = Env::new(cfg.clone(), source.clone()).unwrap();
            let mut fleet = Fleet::new(cfg.clone(), source.clone(), Missions::Drawn(1), 0).unwrap();
            single.reset(Some(seed)).unwrap();
            fleet.reset(Some(seed)).unwrap();
            assert_eq!(bits(single.observation()), bits(fleet.observations()));
            for t in 0..400 {
                let a = action(t, seed as usize);
                let out = single.step(&a).unwrap();
                fleet.step(&a).unwrap();
                let f = fleet.outcomes()[0];
                assert_eq!(
                    out.reward.to_bits(),
                    f.reward.to_bits(),
                    "seed {seed} step {t}"
                );
                assert_eq!(out, f);
                assert_eq!(bits(single.observation()), bits(fleet.observations()));
                if out.terminated || out.truncated {
                    assert!(fleet.needs_reset());
                    break;
                }
            }
        }
    }
}

/// The swept distance: head-on at 20 m/s each, 0.2 m per physics step, the contact is found in
/// the step in which the analytic gap (closing at 40 m/s) reaches 0.7 m; and two points that
/// pass through each other within one step (tunnelling) are found though both ends are far.
#[test]
fn swept_contact_is_exact() {
    let touch = 2.0 * DRONE_RADIUS_M;
    let (v, dt, gap0) = (20.0, 0.01, 10.0);
    let analytic = (gap0 - touch) / (2.0 * v); // s
    let mut found = None;
    for k in 0..200 {
        let x = |t: f64| -> (Vector3<f64>, Vector3<f64>) {
            (
                Vector3::new(-gap0 / 2.0 + v * t, 0.0, 5.0),
                Vector3::new(gap0 / 2.0 - v * t, 0.0, 5.0),
            )
        };
        let (a0, b0) = x(k as f64 * dt);
        let (a1, b1) = x((k + 1) as f64 * dt);
        if swept_min_distance(&a0, &a1, &b0, &b1) <= touch {
            found = Some(k);
            break;
        }
    }
    assert_eq!(found, Some((analytic / dt).floor() as usize));
    // through each other in one step: 2 m apart before and after, 0 between
    let a0 = Vector3::new(-1.0, 0.0, 5.0);
    let a1 = Vector3::new(1.0, 0.0, 5.0);
    assert!(swept_min_distance(&a0, &a1, &a1, &a0) < 1e-12);
    // against a fine sampling of random segment pairs
    let mut s = 1u64;
    let mut r = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 4.0 - 2.0
    };
    for _ in 0..500 {
        let p: Vec<Vector3<f64>> = (0..4).map(|_| Vector3::new(r(), r(), r())).collect();
        let exact = swept_min_distance(&p[0], &p[1], &p[2], &p[3]);
        let sampled = (0..=20_000)
            .map(|i| {
                let t = i as f64 / 20_000.0;
                ((p[0] + (p[1] - p[0]) * t) - (p[2] + (p[3] - p[2]) * t)).norm()
            })
            .fold(f64::INFINITY, f64::min);
        assert!(exact <= sampled + 1e-12, "{exact} > {sampled}");
        assert!(sampled - exact < 1e-3, "{exact} vs {sampled}");
    }
}

/// Two drones sent at each other (velocity actions, 5 m/s each) touch: both end with the
/// other's index, in the step where their swept distance first falls to the touching distance.
#[test]
fn head_on_drones_touch_and_end() {
    let map = open_map();
    let missions = Missions::Given(vec![
        Mission {
            start: [90.0, 100.0, 0.0],
            target: [180.0, 100.0, 5.0],
        },
        Mission {
            start: [110.0, 100.0, 0.0],
            target: [20.0, 100.0, 5.0],
        },
    ]);
    let mut cfg = EnvConfig {
        action_type: ActionType::Velocity,
        ..Default::default()
    };
    cfg.task.start = StartKind::Air;
    let mut f = Fleet::new(cfg, ScenarioSource::fixed(map), missions, 1).unwrap();
    f.reset(Some(3)).unwrap();
    let mut ended = false;
    for _ in 0..1000 {
        let before: Vec<_> = f.envs().iter().map(|e| e.drone().state.pos_world).collect();
        f.step(&[1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0]).unwrap();
        let o = f.outcomes();
        if o[0].terminated || o[1].terminated {
            assert_eq!(o[0].collision, Some(Collision::Drone(1)));
            assert_eq!(o[1].collision, Some(Collision::Drone(0)));
            assert!(f.needs_reset());
            assert!(f.min_separation_m() <= 2.0 * DRONE_RADIUS_M);
            // the drones stopped where they touched: within one physics step of 0.7 m
            let d =
                (f.envs()[0].drone().state.pos_world - f.envs()[1].drone().state.pos_world).norm();
            assert!(d <= 2.0 * DRONE_RADIUS_M + 0.2, "{d}");
            ended = true;
            break;
        }
        let d = (before[0] - before[1]).norm();
        assert!(d > 2.0 * DRONE_RADIUS_M);
    }
    assert!(ended, "the drones never touched");
}

/// The lidar of drone 0 sees drone 1 as a ball: the ray pointing at it reads the distance to
/// the ball's surface, as an independent closest-approach construction gives it.
#[test]
fn sensors_see_other_drones() {
    let map = open_map();
    let missions = Missions::Given(vec![
        Mission {
            start: [100.0, 100.0, 0.0],
            target: [180.0, 100.0, 5.0],
        },
        Mission {
            start: [108.0, 100.0, 0.0],
            target: [20.0, 60.0, 5.0],
        },
    ]);
    let mut cfg = EnvConfig {
        lidar_rays: 8,
        ..Default::default()
    };
    cfg.task.start = StartKind::Air;
    let range = cfg.lidar_range_m;
    let mut f = Fleet::new(cfg.clone(), ScenarioSource::fixed(map.clone()), missions, 1).unwrap();
    f.reset(Some(0)).unwrap();
    let layout = cfg.observation_layout();
    let row = f.observation_len();
    let r0 = &f.observations()[layout.ranges()];
    // ray 0 (yaw 0) points along +x at drone 1, 8 m away: 8 - 0.35 m
    assert!(
        (r0[0] as f64 * range - (8.0 - DRONE_RADIUS_M)).abs() < 1e-4,
        "{}",
        r0[0]
    );
    assert!(r0[4] == 1.0); // the ray pointing away sees nothing
    // drone 1's ray 4 (along -x) sees drone 0
    let r1 = &f.observations()[row + layout.ranges().start..row + layout.ranges().end];
    assert!((r1[4] as f64 * range - (8.0 - DRONE_RADIUS_M)).abs() < 1e-4);
    // the neighbour slot: present, 8 m ahead
    let slot = &f.observations()[row - NEIGHBOUR_LEN..row];
    assert_eq!(slot[0], 1.0);
    assert!((slot[1] - 8.0).abs() < 1e-4 && slot[2].abs() < 1e-4);
    // alone, the same drone sees nothing
    let mut single = Env::new(cfg, ScenarioSource::fixed(map)).unwrap();
    single.reset(Some(0)).unwrap();
    assert!(
        single.observation()[layout.ranges()]
            .iter()
            .all(|&v| v == 1.0)
    );
    // ray_ball against the closest-approach construction on random rays
    let mut s = 9u64;
    let mut r = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let mut hits = 0;
    for _ in 0..20_000 {
        let o = [r() * 5.0, r() * 5.0, r() * 5.0];
        let mut d = [r(), r(), r()];
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        d = d.map(|c| c / n);
        let c = [r() * 5.0, r() * 5.0, r() * 5.0];
        let rad = 0.2 + r().abs() * 2.0;
        let got = ray_ball(o, d, c, rad, 30.0);
        // independent: the closest approach along the ray, then back by the half chord
        let oc = [c[0] - o[0], c[1] - o[1], c[2] - o[2]];
        let tc = oc[0] * d[0] + oc[1] * d[1] + oc[2] * d[2];
        let l2 = oc[0] * oc[0] + oc[1] * oc[1] + oc[2] * oc[2];
        let h2 = l2 - tc * tc;
        let want = if l2 <= rad * rad {
            0.0
        } else if tc < 0.0 || h2 > rad * rad {
            30.0
        } else {
            (tc - (rad * rad - h2).sqrt()).min(30.0)
        };
        assert!((got - want).abs() < 1e-9, "{got} vs {want}");
        hits += (want < 30.0) as usize;
    }
    assert!(hits > 200, "too few hits to test: {hits}");
}

/// The lidar rings of drone 0 see drone 1 as a ball: every ring ray reads the nearer of what
/// the same drone alone reads (the ground, for the rays below the horizontal) and the range an
/// independent closest-approach construction gives for the ball.
#[test]
fn rings_see_other_drones() {
    let map = open_map();
    let missions = Missions::Given(vec![
        Mission {
            start: [100.0, 100.0, 0.0],
            target: [180.0, 100.0, 5.0],
        },
        Mission {
            start: [106.0, 103.464_101_615_137_75, 0.0],
            target: [20.0, 60.0, 5.0],
        },
    ]);
    let rings = LidarRings {
        elevations_deg: vec![-10.0, 0.0, 2.0, 20.0],
        rays: 36,
        frame: RingFrame::Heading,
    };
    let mut cfg = EnvConfig {
        lidar_rays: 4,
        lidar_rings: Some(rings.clone()),
        ..Default::default()
    };
    cfg.task.start = StartKind::Air;
    let range = cfg.lidar_range_m;
    let mut f = Fleet::new(cfg.clone(), ScenarioSource::fixed(map.clone()), missions, 1).unwrap();
    f.reset(Some(0)).unwrap();
    let layout = cfg.observation_layout();
    let got = &f.observations()[layout.rings_range()];
    let mut single = Env::new(cfg, ScenarioSource::fixed(map)).unwrap();
    single.reset(Some(0)).unwrap();
    let alone = &single.observation()[layout.rings_range()];
    // both start in the air at the same height and heading 0 (the ring frame is the world's)
    let c = [6.0, 3.464_101_615_137_75, 0.0]; // at azimuth 30 degrees: ray 3 of each ring
    let mut hits = 0;
    for (k, d) in rings.directions().iter().enumerate() {
        let ball = ball_along(c, *d, range);
        let want = ball.min(alone[k] as f64 * range);
        assert!(
            (got[k] as f64 * range - want).abs() < 1e-4,
            "ring ray {k}: {} m, want {want} m",
            got[k] as f64 * range
        );
        hits += (ball < alone[k] as f64 * range) as usize;
    }
    assert!(
        hits >= 2,
        "the rings should see the other drone: {hits} rays"
    );
}

/// The depth camera of drone 0 sees drone 1 as a ball: every pixel reads the nearer of what
/// the same drone alone reads and the range an independent closest-approach construction gives
/// for the ball along the pixel's pinhole ray (built here from the focal length, not from the
/// camera model's directions).
#[test]
fn depth_camera_sees_other_drones() {
    let map = open_map();
    let missions = Missions::Given(vec![
        Mission {
            start: [100.0, 100.0, 0.0],
            target: [180.0, 100.0, 5.0],
        },
        Mission {
            start: [103.0, 100.5, 0.0],
            target: [20.0, 60.0, 5.0],
        },
    ]);
    let (w, h) = (32usize, 24usize);
    let mut cfg = EnvConfig {
        lidar_rays: 4,
        depth_camera: Some(DepthCamera {
            width: w,
            height: h,
            fov_deg: 90.0,
            pitch_deg: 0.0,
            hz: 0,
        }),
        ..Default::default()
    };
    cfg.task.start = StartKind::Air;
    let range = cfg.lidar_range_m;
    let mut f = Fleet::new(cfg.clone(), ScenarioSource::fixed(map.clone()), missions, 1).unwrap();
    f.reset(Some(0)).unwrap();
    let got = f.envs()[0].depth_metres().to_vec();
    assert_eq!(got.len(), w * h);
    let mut single = Env::new(cfg, ScenarioSource::fixed(map)).unwrap();
    single.reset(Some(0)).unwrap();
    let alone = single.depth_metres();
    // both in the air at the same height, level, heading 0: the camera's forward, left and up
    // are the world's x, y and z
    let c = [3.0, 0.5, 0.0];
    let focal = w as f64 / 2.0; // tan(45 degrees) = 1
    let mut hits = 0;
    for i in 0..h {
        for j in 0..w {
            let l = -(j as f64 + 0.5 - w as f64 / 2.0) / focal;
            let u = -(i as f64 + 0.5 - h as f64 / 2.0) / focal;
            let n = (1.0 + l * l + u * u).sqrt();
            let d = [1.0 / n, l / n, u / n];
            let ball = ball_along(c, d, range);
            let p = i * w + j;
            let want = ball.min(alone[p] as f64);
            assert!(
                (got[p] as f64 - want).abs() < 1e-4,
                "pixel ({i}, {j}): {} m, want {want} m",
                got[p]
            );
            hits += (ball < alone[p] as f64) as usize;
        }
    }
    assert!(
        hits >= 6,
        "the camera should see the other drone: {hits} pixels"
    );
    // the image is the frame quantised, as the single env's
    let k = 255.0 / range as f32;
    let image: Vec<u8> = got
        .iter()
        .map(|&d| (d * k).round().clamp(0.0, 255.0) as u8)
        .collect();
    assert_eq!(f.depth_image(0), &image[..]);
    assert_ne!(f.depth_image(0), single.depth_image());
    // after a snapshot, the same images
    let g = Fleet::from_snapshot(&f.snapshot()).unwrap();
    assert_eq!(g.depth_image(0), f.depth_image(0));
    assert_eq!(g.depth_image(1), f.depth_image(1));
}

/// Drawn missions: deterministic, drone 0 the map's own, every point clear of the buildings,
/// the sides and each other by the clearance.
#[test]
fn drawn_missions_keep_their_clearances() {
    let map = Scenario::random(5, &CityParams::default()).unwrap();
    let m = draw_missions(&map, 8, 99).unwrap();
    assert_eq!(m, draw_missions(&map, 8, 99).unwrap());
    assert_ne!(m, draw_missions(&map, 8, 100).unwrap());
    assert_eq!(m[0].start, map.start);
    assert_eq!(m[0].target, map.target);
    let pts: Vec<[f64; 2]> = m
        .iter()
        .flat_map(|x| [[x.start[0], x.start[1]], [x.target[0], x.target[1]]])
        .collect();
    for m in &m {
        let mut s = map.clone();
        s.start = m.start;
        s.target = m.target;
        assert!(drone_buildings::world::scenario_shortest_path(&s, 2.0).is_ok());
    }
    for (i, p) in pts.iter().enumerate().skip(2) {
        for b in &map.buildings {
            assert!(b.distance2(*p) >= MISSION_CLEARANCE_M);
        }
        for (j, q) in pts.iter().enumerate() {
            if i != j {
                assert!((p[0] - q[0]).hypot(p[1] - q[1]) >= MISSION_CLEARANCE_M);
            }
        }
    }
    let mut f = Fleet::new(
        EnvConfig::default(),
        ScenarioSource::Random(CityParams::default()),
        Missions::Drawn(8),
        3,
    )
    .unwrap();
    f.reset(Some(11)).unwrap();
    let first = f.observations().to_vec();
    let missions = f.missions().to_vec();
    f.reset(Some(11)).unwrap();
    assert_eq!(bits(&first), bits(f.observations()));
    assert_eq!(missions, f.missions());
}

/// Bad input: the fleet's size, missions that overlap or start in a building, a wrong action
/// (the fleet unharmed).
#[test]
fn bad_input_is_refused() {
    let map = open_map();
    let src = || ScenarioSource::fixed(open_map());
    let cfg = EnvConfig::default();
    for n in [0, MAX_DRONES + 1] {
        let e = Fleet::new(cfg.clone(), src(), Missions::Drawn(n), 0).unwrap_err();
        assert!(e.to_string().contains("allowed: 1 to 64"), "{e}");
    }
    let m = |s: [f64; 3], t: [f64; 3]| Mission {
        start: s,
        target: t,
    };
    let close = Missions::Given(vec![
        m([20.0, 20.0, 0.0], [150.0, 150.0, 5.0]),
        m([20.5, 20.0, 0.0], [150.0, 120.0, 5.0]),
    ]);
    let e = Fleet::new(cfg.clone(), src(), close, 0).unwrap_err();
    assert!(e.to_string().contains("at least 1 m"), "{e}");
    let mut with_building = map.clone();
    with_building
        .buildings
        .push(drone_buildings::world::Building::new(
            40.0, 40.0, 60.0, 60.0, 10.0,
        ));
    let inside = Missions::Given(vec![m([50.0, 50.0, 0.0], [150.0, 150.0, 5.0])]);
    let e = Fleet::new(cfg.clone(), ScenarioSource::fixed(with_building), inside, 0).unwrap_err();
    assert!(e.to_string().contains("mission 0") && e.to_string().contains("inside building[0]"));
    let random_given = Missions::Given(vec![m([50.0, 50.0, 0.0], [150.0, 150.0, 5.0])]);
    assert!(
        Fleet::new(
            cfg.clone(),
            ScenarioSource::Random(CityParams::default()),
            random_given,
            0
        )
        .is_err()
    );
    let mut f = Fleet::new(cfg, src(), Missions::Drawn(3), 2).unwrap();
    assert!(f.step(&[0.0; 12]).is_err()); // before reset
    f.reset(Some(1)).unwrap();
    let obs = f.observations().to_vec();
    let e = f.step(&[0.0; 8]).unwrap_err();
    assert!(
        e.to_string().contains("expected 3 actions of length 4"),
        "{e}"
    );
    let mut bad = [0.1f32; 12];
    bad[6] = f32::NAN;
    let e = f.step(&bad).unwrap_err();
    assert!(e.to_string().contains("drone 1"), "{e}");
    assert_eq!(bits(&obs), bits(f.observations()));
    assert!(f.envs().iter().all(|e| e.steps() == 0));
}

fn batch(
    threads: usize,
    mode: drone_buildings::env::Autoreset,
) -> drone_buildings::env::FleetBatch {
    drone_buildings::env::FleetBatch::new(
        EnvConfig {
            lidar_rays: 16,
            ..Default::default()
        },
        ScenarioSource::fixed(Scenario::builtin("case1").unwrap()),
        Missions::Drawn(4),
        2,
        (0.0, 2.0),
        6,
        threads,
        mode,
    )
    .unwrap()
}

/// The fleet batch: thread-count independent bit for bit; each fleet's slots are that fleet
/// stepped alone (seed + e) until it ends; an ended drone's slot is idle (zero observation,
/// reward 0, never done) until its fleet resets, in the same step once every drone has ended.
#[test]
fn fleet_batch_is_its_fleets() {
    use drone_buildings::env::Autoreset;
    let mut one = batch(1, Autoreset::SameStep);
    let mut two = batch(2, Autoreset::SameStep);
    let (slots, len) = (one.num_slots(), one.observation_len());
    assert_eq!(slots, 24);
    one.reset(Some(40)).unwrap();
    two.reset(Some(40)).unwrap();
    let mut alone: Vec<Fleet> = one.fleets().to_vec();
    for (e, f) in alone.iter_mut().enumerate() {
        f.reset(Some(40 + e as u64)).unwrap();
    }
    let mut ended_alone = [false; 6];
    let (mut idle_seen, mut resets) = (0, 0);
    for t in 0..1500 {
        let acts: Vec<f32> = (0..slots).flat_map(|k| action(t, k)).collect();
        one.step(&acts).unwrap();
        two.step(&acts).unwrap();
        assert_eq!(
            bits(one.observations()),
            bits(two.observations()),
            "step {t}"
        );
        for (r1, r2) in one.rows().iter().zip(two.rows()) {
            assert_eq!(r1.reward.to_bits(), r2.reward.to_bits());
            assert_eq!((r1.terminated, r1.truncated), (r2.terminated, r2.truncated));
        }
        for (e, f) in alone.iter_mut().enumerate() {
            if ended_alone[e] {
                continue;
            }
            let live: Vec<bool> = f.live().to_vec();
            f.step(&acts[e * 16..(e + 1) * 16]).unwrap();
            for i in 0..4 {
                let s = e * 4 + i;
                let row = &one.rows()[s];
                if !live[i] {
                    assert!(!one.active()[s]);
                    assert_eq!(row.reward, 0.0);
                    assert!(!row.terminated && !row.truncated);
                    if !row.was_reset {
                        assert!(
                            one.observations()[s * len..(s + 1) * len]
                                .iter()
                                .all(|&v| v == 0.0)
                        );
                        idle_seen += 1;
                    }
                    continue;
                }
                assert_eq!(row.reward.to_bits(), f.outcomes()[i].reward.to_bits());
                let done = f.outcomes()[i].terminated || f.outcomes()[i].truncated;
                let want = &f.observations()[i * len..(i + 1) * len];
                let got = if done {
                    &one.final_observations()[s * len..(s + 1) * len]
                } else {
                    &one.observations()[s * len..(s + 1) * len]
                };
                assert_eq!(bits(want), bits(got), "step {t} slot {s}");
            }
            if f.needs_reset() {
                ended_alone[e] = true;
                resets += 1;
                assert!(one.rows()[e * 4..e * 4 + 4].iter().all(|r| r.was_reset));
            }
        }
        if ended_alone.iter().all(|&x| x) {
            break;
        }
    }
    assert!(resets >= 3, "too few fleets ended to test: {resets}");
    assert!(idle_seen > 0, "no idle slot seen");
    let e = one.step(&[0.0; 4]).unwrap_err();
    assert!(
        e.to_string().contains("expected actions of shape (24, 4)"),
        "{e}"
    );
}

/// A fleet snapshot mid-episode steps on exactly as the fleet does; bad bytes are refused.
#[test]
fn fleet_snapshot_round_trips_mid_episode() {
    let cfg = EnvConfig {
        lidar_rays: 16,
        action_type: ActionType::Velocity,
        observation: ObservationKind::Egocentric,
        ..Default::default()
    };
    for source in [
        ScenarioSource::Random(CityParams::default()),
        ScenarioSource::fixed(Scenario::builtin("case2").unwrap()),
    ] {
        let mut f = Fleet::new(cfg.clone(), source, Missions::Drawn(5), 3).unwrap();
        f.set_separation(0.5, 4.0).unwrap();
        f.reset(Some(21)).unwrap();
        let acts = |t: usize| -> Vec<f32> { (0..5).flat_map(|k| action(t, k)).collect() };
        for t in 0..40 {
            f.step(&acts(t)).unwrap();
        }
        let bytes = f.snapshot();
        let mut g = Fleet::from_snapshot(&bytes).unwrap();
        assert_eq!(bits(f.observations()), bits(g.observations()));
        for t in 40..400 {
            if f.needs_reset() {
                f.reset(None).unwrap();
                g.reset(None).unwrap();
            }
            f.step(&acts(t)).unwrap();
            g.step(&acts(t)).unwrap();
            assert_eq!(bits(f.observations()), bits(g.observations()), "step {t}");
            for (a, b) in f.outcomes().iter().zip(g.outcomes()) {
                assert_eq!(a.reward.to_bits(), b.reward.to_bits());
            }
            assert_eq!(f.live(), g.live());
        }
        assert!(Fleet::from_snapshot(&bytes[..bytes.len() - 3]).is_err());
        let mut wrong = bytes.clone();
        wrong[7] = 9;
        let e = Fleet::from_snapshot(&wrong).unwrap_err().to_string();
        assert!(e.contains("layout 9"), "{e}");
    }
}

/// The neighbour slots are the nearest flying drones, nearest first with ties to the lower
/// index, each its relative position and velocity: checked step by step against a sort of every
/// other flying drone by (distance, index), on a grid of starts (equal distances at the start)
/// flown apart, through drones ending and a new episode.
#[test]
fn neighbour_slots_are_the_nearest_flying_drones() {
    let map = open_map();
    let mut given = Vec::new();
    for a in 0..4 {
        for b in 0..3 {
            given.push(Mission {
                start: [60.0 + 10.0 * a as f64, 80.0 + 10.0 * b as f64, 0.0],
                target: [180.0 - 10.0 * b as f64, 20.0 + 40.0 * a as f64, 5.0],
            });
        }
    }
    let n = given.len();
    let k = 5;
    let cfg = EnvConfig::default();
    let mut f = Fleet::new(cfg, ScenarioSource::fixed(map), Missions::Given(given), k).unwrap();
    let (row, single) = (f.observation_len(), f.single_len());
    let (mut checked, mut partial) = (0, 0);
    for episode in 0..2u64 {
        f.reset(Some(episode)).unwrap();
        for t in 0..400 {
            let flying: Vec<bool> = (0..n)
                .map(|i| f.live()[i] && !f.envs()[i].needs_reset())
                .collect();
            partial += flying.iter().any(|&x| !x) as usize;
            for i in 0..n {
                if !f.live()[i] {
                    continue;
                }
                let p = f.envs()[i].drone().state.pos_world;
                let v = f.envs()[i].drone().state.vel_world;
                let mut others: Vec<(f64, usize)> = (0..n)
                    .filter(|&j| j != i && flying[j])
                    .map(|j| ((f.envs()[j].drone().state.pos_world - p).norm_squared(), j))
                    .collect();
                others.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                let slots = &f.observations()[i * row + single..(i + 1) * row];
                for s in 0..k {
                    let got = &slots[s * NEIGHBOUR_LEN..(s + 1) * NEIGHBOUR_LEN];
                    let want: Vec<f32> = match others.get(s) {
                        None => vec![0.0; NEIGHBOUR_LEN],
                        Some(&(_, j)) => {
                            let e = &f.envs()[j].drone().state;
                            let (dp, dv) = (e.pos_world - p, e.vel_world - v);
                            let mut w = vec![1.0f32];
                            w.extend((0..3).map(|a| dp[a] as f32));
                            w.extend((0..3).map(|a| dv[a] as f32));
                            w
                        }
                    };
                    assert_eq!(
                        bits(got),
                        bits(&want),
                        "episode {episode} step {t} drone {i} slot {s}"
                    );
                }
                checked += 1;
            }
            if f.needs_reset() {
                break;
            }
            let acts: Vec<f32> = (0..n).flat_map(|d| action(t, d)).collect();
            f.step(&acts).unwrap();
        }
    }
    assert!(checked > 2000, "{checked} rows checked");
    assert!(
        partial > 20,
        "{partial} steps with a drone ended: the fleet must thin out"
    );
}
