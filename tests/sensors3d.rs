//! The 3-D sensors (docs/sensors.md) against an independent cast: every depth pixel and every
//! ring range equals rapier's own ray cast against the colliders (f32, `World::ray_distance`)
//! combined with the ground plane z = 0 solved by hand, to 1 mm, on boxes and polygon prisms
//! (concave ones included, some on raised bases), with the drone yawed, rolled and pitched.
//! Then the env: the rings' slice and the depth image are what the world's casts give, the
//! image is held between frames at `hz`, and snapshots carry both.

use drone_buildings::env::{DepthCamera, Env, EnvConfig, LidarRings, RingFrame, ScenarioSource};
use drone_buildings::world::{
    Bounds, Building, CameraModel, DRONE_RADIUS_M, Nearby, Scenario, World, body_rotation,
    yaw_rotation,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Boxes, rotated rectangles, L-shapes and stars, some on raised bases (a bridge or an
/// overhang), in a 120 x 120 m area.
fn mixed_city(seed: u64, polygons: bool) -> Scenario {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut b = Vec::new();
    for i in 0..4 {
        for j in 0..4 {
            let c = [
                15.0 + 30.0 * i as f64 + rng.random_range(-3.0..3.0),
                15.0 + 30.0 * j as f64 + rng.random_range(-3.0..3.0),
            ];
            let h = rng.random_range(6.0..30.0);
            let base = if rng.random_range(0..4) == 0 {
                rng.random_range(2.0..5.0)
            } else {
                0.0
            };
            let a: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let kind = if polygons { rng.random_range(0..3) } else { 0 };
            match kind {
                0 => {
                    let mut bb = Building::new(c[0] - 7.0, c[1] - 5.0, c[0] + 7.0, c[1] + 5.0, h);
                    bb.base_m = base;
                    b.push(bb);
                }
                1 => {
                    let (s, co) = a.sin_cos();
                    let v: Vec<[f64; 2]> = [[-8.0, -4.0], [8.0, -4.0], [8.0, 4.0], [-8.0, 4.0]]
                        .iter()
                        .map(|p: &[f64; 2]| {
                            [c[0] + co * p[0] - s * p[1], c[1] + s * p[0] + co * p[1]]
                        })
                        .collect();
                    b.push(Building::prism(&v, base, h));
                }
                _ => {
                    let n = rng.random_range(5..10);
                    let v: Vec<[f64; 2]> = (0..n)
                        .map(|k| {
                            let t = std::f64::consts::TAU * (k as f64 + rng.random_range(0.0..0.6))
                                / n as f64;
                            let r = 9.0 * rng.random_range(0.35..1.0);
                            [c[0] + r * t.cos(), c[1] + r * t.sin()]
                        })
                        .collect();
                    b.push(Building::prism(&v, base, h));
                }
            }
        }
    }
    Scenario::new(
        "mixed",
        Bounds {
            min: [-10.0, -10.0, 0.0],
            max: [130.0, 130.0, 40.0],
        },
        [0.0, 0.0, 0.0],
        [120.0, 120.0, 5.0],
        5.0,
        b,
    )
    .expect("a valid city")
}

/// Whether `p` is inside the polygon `v` or on its boundary (crossing number, with the edges
/// themselves counted in), written here independently of the crate's.
fn in_polygon(v: &[[f64; 2]], p: [f64; 2]) -> bool {
    let n = v.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        let cross = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
        let dot = (p[0] - a[0]) * (p[0] - b[0]) + (p[1] - a[1]) * (p[1] - b[1]);
        if cross.abs() < 1e-12 && dot <= 0.0 {
            return true;
        }
        if (a[1] > p[1]) != (b[1] > p[1])
            && p[0] < a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
        {
            inside = !inside;
        }
    }
    inside
}

/// The first hit of the ray on a prism, face by face: each side wall as a vertical rectangle
/// (the ray against the edge's vertical plane, then the edge's extent and the heights), the
/// top and bottom as the polygon in their planes; 0 from inside.
fn prism_faces(v: &[[f64; 2]], base: f64, top: f64, o: [f64; 3], d: [f64; 3], r: f64) -> f64 {
    if o[2] >= base && o[2] <= top && in_polygon(v, [o[0], o[1]]) {
        return 0.0;
    }
    let mut best = r;
    let n = v.len();
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        let e = [b[0] - a[0], b[1] - a[1]];
        let nrm = [e[1], -e[0]];
        let den = nrm[0] * d[0] + nrm[1] * d[1];
        if den == 0.0 {
            continue;
        }
        let t = (nrm[0] * (a[0] - o[0]) + nrm[1] * (a[1] - o[1])) / den;
        if !(0.0..best).contains(&t) {
            continue;
        }
        let p = [o[0] + d[0] * t, o[1] + d[1] * t, o[2] + d[2] * t];
        let s = ((p[0] - a[0]) * e[0] + (p[1] - a[1]) * e[1]) / (e[0] * e[0] + e[1] * e[1]);
        if (0.0..=1.0).contains(&s) && p[2] >= base && p[2] <= top {
            best = t;
        }
    }
    for z in [base, top] {
        if d[2] != 0.0 {
            let t = (z - o[2]) / d[2];
            if (0.0..best).contains(&t) && in_polygon(v, [o[0] + d[0] * t, o[1] + d[1] * t]) {
                best = t;
            }
        }
    }
    best
}

/// The independent cast, m: boxes by rapier's own ray cast (f32, `World::ray_distance` on a
/// world of the boxes alone), prisms face by face ([`prism_faces`]), the ground by hand.
fn reference(w: &(World, Scenario), o: [f64; 3], d: [f64; 3], r: f64) -> f64 {
    let (boxes, s) = w;
    let mut best = boxes.ray_distance(o, d, r);
    for b in &s.buildings {
        if let Some(v) = &b.polygon {
            best = best.min(prism_faces(v, b.base_m, b.height_m, o, d, r));
        }
    }
    if o[2] < 0.0 {
        best = 0.0;
    } else if d[2] < 0.0 {
        best = best.min(-o[2] / d[2]);
    }
    best
}

/// The scenario's boxes alone, in a rapier world (the prisms are cast face by face).
fn boxes_only(s: &Scenario) -> World {
    let mut b = s.clone();
    b.buildings.retain(|x| x.polygon.is_none());
    World::new(&b, DRONE_RADIUS_M)
}

/// Origins clear of every building (the drone is never inside one), with attitudes.
fn poses(w: &World, s: &Scenario, rng: &mut ChaCha8Rng, n: usize) -> Vec<([f64; 3], [f64; 3])> {
    let mut out = Vec::new();
    while out.len() < n {
        let o = [
            rng.random_range(0.0..120.0),
            rng.random_range(0.0..120.0),
            rng.random_range(0.5..20.0),
        ];
        if w.sweep_ball(o, o).is_some()
            || s.buildings.iter().any(|b| {
                o[0] >= b.x0
                    && o[0] <= b.x1
                    && o[1] >= b.y0
                    && o[1] <= b.y1
                    && o[2] >= b.base_m
                    && o[2] <= b.height_m
            })
        {
            continue;
        }
        let att = [
            rng.random_range(-0.6..0.6),
            rng.random_range(-0.6..0.6),
            rng.random_range(-3.1..3.1),
        ];
        out.push((o, att));
    }
    out
}

#[test]
fn depth_pixels_equal_independent_rays() {
    let r = 30.0;
    for (seed, polygons) in [(1, false), (2, true), (3, true)] {
        let s = mixed_city(seed, polygons);
        let w = World::new(&s, DRONE_RADIUS_M);
        let refw = (boxes_only(&s), s.clone());
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut nearby = Nearby::default();
        let mut seen = 0;
        for (k, (o, att)) in poses(&w, &s, &mut rng, 12).into_iter().enumerate() {
            let cam = CameraModel::new(
                48,
                36,
                [60.0, 90.0, 140.0][k % 3],
                [-30.0, 0.0, 20.0][k % 3],
            );
            let m = cam.to_world(att[0], att[1], att[2]);
            let mut out = vec![0f32; 48 * 36];
            w.depth_image(o, &m, &cam, r, &mut out, &mut nearby);
            let mut seen_building = 0usize;
            for (p, &got) in out.iter().enumerate() {
                let d = cam.world_direction(&m, p);
                let want = reference(&refw, o, d, r);
                if want < r && (o[2] + d[2] * want) > 1e-6 {
                    seen_building += 1;
                }
                assert!(
                    (got as f64 - want).abs() < 1e-3,
                    "seed {seed} pose {k} {o:?} {att:?} pixel {p}: {got} vs {want}"
                );
            }
            seen += seen_building;
        }
        assert!(seen > 1000, "seed {seed}: {seen} building pixels");
    }
}

#[test]
fn depth_camera_sees_buildings_and_ground() {
    // looking down at 45 degrees from 10 m with a box ahead: both in the picture
    let s = Scenario::new(
        "one",
        Bounds {
            min: [0.0, 0.0, 0.0],
            max: [100.0, 100.0, 40.0],
        },
        [10.0, 50.0, 0.0],
        [90.0, 90.0, 5.0],
        5.0,
        vec![Building::new(20.0, 45.0, 25.0, 55.0, 30.0)],
    )
    .unwrap();
    let w = World::new(&s, DRONE_RADIUS_M);
    let cam = CameraModel::new(64, 48, 90.0, -20.0);
    let m = cam.to_world(0.0, 0.0, 0.0);
    let mut out = vec![0f32; 64 * 48];
    w.depth_image(
        [10.0, 50.0, 10.0],
        &m,
        &cam,
        30.0,
        &mut out,
        &mut Nearby::default(),
    );
    // centre column, top row: the wall at x = 20 (10 m ahead, up the ray)
    let top = out[32];
    assert!(top < 15.0 && top > 10.0, "{top}");
    // bottom row centre: the ground, 10 m below at 20 + 36.9 degrees down
    let bottom = out[47 * 64 + 32] as f64;
    let d = cam.world_direction(&m, 47 * 64 + 32);
    assert!((bottom - 10.0 / -d[2]).abs() < 1e-4, "{bottom}");
    // level and looking up into the sky: nothing within range reads the range
    let cam = CameraModel::new(8, 8, 40.0, 80.0);
    let m = cam.to_world(0.0, 0.0, 0.0);
    let mut out = vec![0f32; 64];
    w.depth_image(
        [60.0, 50.0, 10.0],
        &m,
        &cam,
        30.0,
        &mut out,
        &mut Nearby::default(),
    );
    assert!(out.iter().all(|&v| v == 30.0));
}

#[test]
fn ring_ranges_equal_independent_rays() {
    let r = 30.0;
    for (seed, polygons) in [(4, false), (5, true)] {
        let s = mixed_city(seed, polygons);
        let w = World::new(&s, DRONE_RADIUS_M);
        let refw = (boxes_only(&s), s.clone());
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut nearby = Nearby::default();
        let rings = LidarRings {
            elevations_deg: vec![-15.0, 0.0, 15.0, -60.0],
            rays: 32,
            frame: RingFrame::Body,
        };
        let dirs = rings.directions();
        for (o, att) in poses(&w, &s, &mut rng, 40) {
            for m in [body_rotation(att[0], att[1], att[2]), yaw_rotation(att[2])] {
                let mut out = vec![0f32; dirs.len()];
                w.ring_scan(o, &m, &dirs, r, &mut out, &mut nearby);
                for (k, l) in dirs.iter().enumerate() {
                    let d = [
                        m[0][0] * l[0] + m[0][1] * l[1] + m[0][2] * l[2],
                        m[1][0] * l[0] + m[1][1] * l[1] + m[1][2] * l[2],
                        m[2][0] * l[0] + m[2][1] * l[1] + m[2][2] * l[2],
                    ];
                    let want = reference(&refw, o, d, r);
                    assert!(
                        (out[k] as f64 * r - want).abs() < 1e-3,
                        "seed {seed} {o:?} {att:?} ray {k}: {} vs {want}",
                        out[k] as f64 * r
                    );
                }
            }
        }
    }
}

fn sensor_config() -> EnvConfig {
    EnvConfig {
        lidar_rings: Some(LidarRings {
            elevations_deg: vec![-15.0, 0.0, 15.0],
            rays: 32,
            frame: RingFrame::Heading,
        }),
        depth_camera: Some(DepthCamera {
            width: 32,
            height: 24,
            fov_deg: 90.0,
            pitch_deg: -10.0,
            hz: 25,
        }),
        ..EnvConfig::default()
    }
}

#[test]
fn env_observes_the_world_casts_and_holds_frames() {
    let cfg = sensor_config();
    let s = Scenario::builtin("case1").unwrap();
    let mut env = Env::new(cfg.clone(), ScenarioSource::fixed(s)).unwrap();
    env.reset(Some(3)).unwrap();
    let layout = cfg.observation_layout();
    assert_eq!(layout.len(), 15 + 16 + 96);
    let dirs = cfg.lidar_rings.as_ref().unwrap().directions();
    let cam = CameraModel::new(32, 24, 90.0, -10.0);
    let mut frame = env.depth_metres().to_vec();
    let mut held = 0;
    for t in 0..60u64 {
        if t > 0 {
            env.step(&[0.3, 0.35, 0.3, 0.35]).unwrap();
            if env.needs_reset() {
                break;
            }
        }
        let st = env.drone().state;
        let o: [f64; 3] = st.pos_world.into();
        // the heading ring at 0 degrees is the horizontal lidar's ring bit for bit (16 of 32 rays)
        let mut rings = vec![0f32; dirs.len()];
        env.world().ring_scan(
            o,
            &yaw_rotation(st.euler.z),
            &dirs,
            30.0,
            &mut rings,
            &mut Nearby::default(),
        );
        assert_eq!(
            &env.observation()[layout.rings_range()],
            &rings[..],
            "step {t}"
        );
        let ranges = &env.observation()[layout.ranges()];
        for k in 0..16 {
            assert!(
                (ranges[k] - rings[32 + 2 * k]).abs() < 1e-6,
                "step {t} ray {k}"
            );
        }
        if t % 4 == 0 {
            let mut want = vec![0f32; 32 * 24];
            let m = cam.to_world(st.euler.x, st.euler.y, st.euler.z);
            env.world()
                .depth_image(o, &m, &cam, 30.0, &mut want, &mut Nearby::default());
            assert_eq!(env.depth_metres(), &want[..], "step {t}");
            frame = want;
        } else {
            assert_eq!(
                env.depth_metres(),
                &frame[..],
                "step {t}: the frame is held between frames"
            );
            held += 1;
        }
        for (q, d) in env.depth_image().iter().zip(env.depth_metres()) {
            assert_eq!(*q, (d * 255.0 / 30.0).round() as u8);
        }
    }
    assert!(held > 10);
}

#[test]
fn snapshots_carry_the_sensors() {
    let cfg = sensor_config();
    let s = Scenario::builtin("case1").unwrap();
    let mut env = Env::new(cfg, ScenarioSource::fixed(s)).unwrap();
    env.reset(Some(1)).unwrap();
    for _ in 0..6 {
        env.step(&[0.2, 0.2, 0.2, 0.2]).unwrap();
    }
    let mut back = Env::from_snapshot(&env.snapshot()).unwrap();
    assert_eq!(back.config(), env.config());
    assert_eq!(back.depth_metres(), env.depth_metres());
    assert_eq!(back.depth_image(), env.depth_image());
    for _ in 0..10 {
        let a = env.step(&[0.2, 0.25, 0.2, 0.25]).unwrap();
        let b = back.step(&[0.2, 0.25, 0.2, 0.25]).unwrap();
        assert_eq!(a, b);
        assert_eq!(env.observation(), back.observation());
        assert_eq!(env.depth_image(), back.depth_image());
    }
    // every truncation of a sensor env's snapshot is refused, and so is a byte more
    let bytes = env.snapshot();
    for cut in 0..bytes.len() {
        let e = Env::from_snapshot(&bytes[..cut]).unwrap_err().to_string();
        assert!(e.contains("snapshot"), "cut at {cut}: {e}");
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(
        Env::from_snapshot(&longer)
            .unwrap_err()
            .to_string()
            .contains("left over")
    );
    // a default env's snapshot has no sensor section
    let mut plain = Env::new(
        EnvConfig::default(),
        ScenarioSource::fixed(Scenario::builtin("case1").unwrap()),
    )
    .unwrap();
    plain.reset(Some(1)).unwrap();
    let bytes = plain.snapshot();
    let back = Env::from_snapshot(&bytes).unwrap();
    assert_eq!(back.config().depth_camera, None);
    assert_eq!(back.snapshot(), bytes);
}

#[test]
fn bad_sensor_settings_are_refused_by_name() {
    let base = EnvConfig::default();
    let cam = |c: DepthCamera| EnvConfig {
        depth_camera: Some(c),
        ..base.clone()
    };
    let d = DepthCamera::default();
    for (c, want) in [
        (DepthCamera { width: 0, ..d }, "width"),
        (DepthCamera { height: 1025, ..d }, "height"),
        (DepthCamera { fov_deg: 0.0, ..d }, "fov_deg"),
        (
            DepthCamera {
                fov_deg: 170.0,
                ..d
            },
            "fov_deg",
        ),
        (DepthCamera { hz: 30, ..d }, "hz"),
        (
            DepthCamera {
                pitch_deg: 91.0,
                ..d
            },
            "pitch_deg",
        ),
    ] {
        let e = cam(c).validate().unwrap_err().to_string();
        assert!(
            e.contains("depth_camera") && e.contains(want) && e.contains("allowed"),
            "{e}"
        );
    }
    let rings = |r: LidarRings| EnvConfig {
        lidar_rings: Some(r),
        ..base.clone()
    };
    let e = rings(LidarRings {
        elevations_deg: vec![],
        rays: 8,
        frame: RingFrame::Heading,
    })
    .validate()
    .unwrap_err()
    .to_string();
    assert!(e.contains("lidar_rings") && e.contains("allowed"), "{e}");
    let e = rings(LidarRings {
        elevations_deg: vec![95.0],
        rays: 8,
        frame: RingFrame::Heading,
    })
    .validate()
    .unwrap_err()
    .to_string();
    assert!(e.contains("lidar_rings") && e.contains("[-90, 90]"), "{e}");
}

#[test]
fn batch_images_do_not_depend_on_threads_and_sensors_start_the_pool_early() {
    use drone_buildings::env::{Autoreset, VecEnv};
    let cfg = sensor_config();
    let src = || ScenarioSource::fixed(Scenario::builtin("case1").unwrap());
    let n = 32;
    let mut one = VecEnv::new(cfg.clone(), src(), n, 1, Autoreset::SameStep).unwrap();
    let mut two = VecEnv::new(cfg.clone(), src(), n, 2, Autoreset::SameStep).unwrap();
    // the pool takes sensor batches far below the default config's 512: 192 pixels a step
    // (a 32 x 24 frame every 4 steps) and 96 ring rays are 19 default steps' work
    assert_eq!(two.parallel_from(), 512 / 19);
    let plain = VecEnv::new(EnvConfig::default(), src(), 2, 2, Autoreset::SameStep).unwrap();
    assert_eq!(plain.parallel_from(), 512);
    one.reset(Some(9)).unwrap();
    two.reset(Some(9)).unwrap();
    let mut single = Env::new(cfg, src()).unwrap();
    single.reset(Some(9 + 5)).unwrap();
    assert_eq!(&one.depth_images()[5 * 768..6 * 768], single.depth_image());
    let acts: Vec<f32> = (0..4 * n).map(|i| 0.1 + 0.03 * (i % 5) as f32).collect();
    for _ in 0..80 {
        one.step(&acts).unwrap();
        two.step(&acts).unwrap();
        assert_eq!(one.observations(), two.observations());
        assert_eq!(one.depth_images(), two.depth_images());
        assert_eq!(one.depth_images().len(), n * 32 * 24);
    }
    assert!(one.rows().iter().any(|r| r.was_reset) || one.rows().iter().all(|r| !r.terminated));
}
