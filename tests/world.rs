//! Scenarios, TOML and the rapier collision world.

use drone_buildings::Error;
use drone_buildings::world::{
    Bounds, Building, CityParams, DRONE_RADIUS_M, Nearby, Scenario, World,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn scenario_with(
    buildings: Vec<Building>,
    start: [f64; 3],
    target: [f64; 3],
) -> drone_buildings::Result<Scenario> {
    Scenario::new(
        "t",
        Bounds {
            min: [0.0; 3],
            max: [200.0, 200.0, 12.0],
        },
        start,
        target,
        5.0,
        buildings,
    )
}

#[test]
fn toml_round_trip_is_exact() {
    for name in ["case1", "case2"] {
        let s = Scenario::builtin(name).unwrap();
        let back = Scenario::from_toml(&s.to_toml()).unwrap();
        assert_eq!(s, back);
    }
    let odd = scenario_with(
        vec![Building::new(0.1, 0.2, 10.3, 7.7, 33.3)],
        [50.0, 50.0, 0.0],
        [150.0, 150.0, 5.0],
    )
    .unwrap();
    assert_eq!(Scenario::from_toml(&odd.to_toml()).unwrap(), odd);
}

#[test]
fn design_md_example_parses() {
    let text = r#"
name = "paper-city/case1"
bounds = { min = [0, 0, 0], max = [360, 200, 12] }   # the 12 m ceiling keeps flights between buildings
start = [10, 15, 0]
target = [250, 150, 5]
cruise_altitude = 5.0
[[building]]
footprint = [50, 20, 90, 80]
height = 40
"#;
    let s = Scenario::from_toml(text).unwrap();
    assert_eq!(
        s.buildings,
        vec![Building::new(50.0, 20.0, 90.0, 80.0, 40.0)]
    );
    assert_eq!(s.target, [250.0, 150.0, 5.0]);
}

#[test]
fn bad_scenarios_name_field_and_value() {
    let b = Building::new(50.0, 50.0, 80.0, 80.0, 30.0);
    let cases: Vec<(drone_buildings::Result<Scenario>, &str)> = vec![
        (
            scenario_with(vec![b.clone()], [f64::NAN, 10.0, 0.0], [150.0, 150.0, 5.0]),
            "start[0] = NaN",
        ),
        (
            scenario_with(
                vec![Building::new(50.0, 50.0, 40.0, 80.0, 30.0)],
                [10.0, 10.0, 0.0],
                [150.0, 150.0, 5.0],
            ),
            "building[0].footprint",
        ),
        (
            scenario_with(
                vec![Building::new(50.0, 50.0, 60.0, 80.0, -3.0)],
                [10.0, 10.0, 0.0],
                [150.0, 150.0, 5.0],
            ),
            "building[0].height = -3",
        ),
        (
            scenario_with(vec![b.clone()], [60.0, 60.0, 0.0], [150.0, 150.0, 5.0]),
            "start = [60.0, 60.0, 0.0] is inside building[0]",
        ),
        (
            scenario_with(vec![b.clone()], [10.0, 10.0, 0.0], [80.2, 60.0, 5.0]),
            "target = [80.2, 60.0, 5.0] is inside building[0]",
        ),
        (
            scenario_with(vec![b.clone()], [10.0, 10.0, 0.0], [250.0, 60.0, 5.0]),
            "target = [250.0, 60.0, 5.0] is outside the bounds",
        ),
    ];
    for (r, want) in cases {
        let e = r.unwrap_err();
        assert!(matches!(e, Error::Scenario(_)));
        assert!(e.to_string().contains(want), "{e} should contain {want:?}");
    }
    let unknown = Scenario::from_toml(
        "bounds = { min = [0,0,0], max = [1,1,1] }\nstart=[0,0,0]\ntarget=[1,1,1]\ncolour = 3\n",
    );
    let e = unknown.unwrap_err();
    assert!(
        matches!(e, Error::Toml(_)) && e.to_string().contains("colour"),
        "{e}"
    );
    let e = Scenario::from_toml("start = [0, 0").unwrap_err();
    assert!(matches!(e, Error::Toml(_)), "{e}");
    let e = Scenario::from_toml(
        "bounds = { min = [0,0,0], max = [9,9,9] }\nstart=[1,1,0]\ntarget=[2,2,\"x\"]\n",
    )
    .unwrap_err();
    assert!(e.to_string().contains("target"), "{e}");
}

#[test]
fn ray_ranges_exact_to_a_millimetre() {
    // A box whose near face is at x = 37.25; rays from (10, 50, 5) in +x and at 45 degrees.
    let s = scenario_with(
        vec![Building::new(37.25, 40.0, 60.0, 60.0, 30.0)],
        [10.0, 50.0, 0.0],
        [150.0, 150.0, 5.0],
    )
    .unwrap();
    let w = World::new(&s, DRONE_RADIUS_M);
    let d = w.ray_distance([10.0, 50.0, 5.0], [1.0, 0.0, 0.0], 100.0);
    assert!((d - 27.25).abs() < 1e-3, "{d}");
    // Towards the corner region: hits the face y = 40 at x = 37.25 + ..., analytic distance.
    let origin = [30.0, 30.0, 5.0];
    let d = w.ray_distance(origin, [1.0, 1.0, 0.0], 100.0);
    // The ray x = 30 + t/sqrt2, y = 30 + t/sqrt2 enters the box at x = 37.25 (y = 37.25 < 40, miss)
    // or at y = 40 (x = 40, inside [37.25, 60]): t = 10 sqrt 2.
    assert!((d - 10.0 * 2f64.sqrt()).abs() < 1e-3, "{d}");
    // Over the roof: nothing.
    assert_eq!(
        w.ray_distance([10.0, 50.0, 31.0], [1.0, 0.0, 0.0], 100.0),
        100.0
    );
}

#[test]
fn swept_ball_never_tunnels_up_to_20_m_per_s() {
    // A thin wall 0.1 m thick; steps of 0.01 s at 5 to 20 m/s from every offset.
    let s = scenario_with(
        vec![Building::new(100.0, 0.0, 100.1, 200.0, 30.0)],
        [10.0, 50.0, 0.0],
        [150.0, 150.0, 5.0],
    )
    .unwrap();
    let w = World::new(&s, DRONE_RADIUS_M);
    // rapier's shape cast, and the env's path with its nearby-buildings cache
    let mut nearby = Nearby::default();
    for cached in [false, true] {
        for speed in [5.0, 10.0, 15.0, 20.0] {
            let step = speed * 0.01;
            for k in 0..50 {
                let mut x = 98.0 + k as f64 * step / 50.0;
                let mut hit = None;
                while x < 103.0 && hit.is_none() {
                    let (from, to) = ([x, 50.0, 5.0], [x + step, 50.0, 5.0]);
                    hit = if cached {
                        w.sweep_ball_near(from, to, &mut nearby)
                    } else {
                        w.sweep_ball(from, to)
                    };
                    if let Some(h) = hit {
                        let contact_x = x + h.fraction * step;
                        assert!(
                            (contact_x - (100.0 - DRONE_RADIUS_M)).abs() < 1e-3,
                            "{contact_x}"
                        );
                    }
                    x += step;
                }
                assert!(hit.is_some(), "tunnelled at {speed} m/s (cached: {cached})");
            }
        }
    }
}

/// Worlds to check the env's fast paths on: the paper's two cases and a few procedural cities.
fn test_worlds() -> Vec<(Scenario, World)> {
    let mut out: Vec<Scenario> = vec![
        Scenario::builtin("case1").unwrap(),
        Scenario::builtin("case2").unwrap(),
    ];
    for seed in 0..4 {
        out.push(Scenario::random(seed, &CityParams::default()).unwrap());
    }
    out.into_iter()
        .map(|s| {
            let w = World::new(&s, DRONE_RADIUS_M);
            (s, w)
        })
        .collect()
}

/// A point in (or a little beyond) the scenario's bounds; now and then exactly at a roof's
/// height, on the ground, or right next to a building.
fn random_point(rng: &mut ChaCha8Rng, s: &Scenario) -> [f64; 3] {
    let (lo, hi) = (s.bounds.min, s.bounds.max);
    let mut p = [0.0; 3];
    for i in 0..3 {
        p[i] = rng.random_range(lo[i] - 5.0..hi[i] + 5.0);
    }
    p[2] = p[2].max(0.0);
    match rng.random_range(0..8) {
        0 => p[2] = s.buildings[rng.random_range(0..s.buildings.len())].height_m,
        1 => p[2] = 0.0,
        2 | 3 => {
            let b = &s.buildings[rng.random_range(0..s.buildings.len())];
            let m = 1.5;
            p = [
                rng.random_range(b.x0 - m..b.x1 + m),
                rng.random_range(b.y0 - m..b.y1 + m),
                rng.random_range(0.0..b.height_m + m),
            ];
        }
        _ => {}
    }
    p
}

#[test]
fn lidar_scan_matches_rapier_ray_casts() {
    // The scan's f64 slab test against the cached nearby boxes, ray by ray against rapier's own
    // ray cast through its BVH (an independent reference), and against the scan as it was
    // (rapier's broad phase, then parry's f32 box ray cast), along random walks and jumps.
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut nearby = Nearby::default();
    let (mut checked, mut glancing) = (0usize, 0usize);
    const D: f64 = 1e-4;
    const PERTURB: [[f64; 2]; 8] = [
        [D, 0.0],
        [-D, 0.0],
        [0.0, D],
        [0.0, -D],
        [D, D],
        [D, -D],
        [-D, D],
        [-D, -D],
    ];
    for (s, w) in test_worlds() {
        for (rays, range) in [(16usize, 30.0), (7, 30.0), (64, 80.0)] {
            let dirs: Vec<(f64, f64)> = (0..rays)
                .map(|k| std::f64::consts::TAU * k as f64 / rays as f64)
                .map(|a| (a.cos(), a.sin()))
                .collect();
            let mut out = vec![0f32; rays];
            let mut old = vec![0f32; rays];
            let mut scratch = Vec::new();
            let mut p = random_point(&mut rng, &s);
            for step in 0..1500 {
                if step % 100 == 0 {
                    p = random_point(&mut rng, &s);
                } else {
                    for v in p.iter_mut().take(2) {
                        *v += rng.random_range(-0.5..0.5);
                    }
                    p[2] = (p[2] + rng.random_range(-0.2..0.2)).max(0.0);
                }
                let yaw = if step % 7 == 0 {
                    0.0
                } else {
                    rng.random_range(-10.0..10.0)
                };
                w.lidar_scan(p, yaw, &dirs, range, &mut out, &mut nearby);
                w.lidar_scan_rapier(p, yaw, &dirs, range, &mut old, &mut scratch);
                // a ray exactly in a roof's plane grazes it: the scan's boxes are closed (as
                // parry's box ray cast has them), rapier's cuboid ray cast may miss the roof
                let on_roof = s.buildings.iter().any(|b| b.height_m == p[2]);
                let (sy, cy) = f64::sin_cos(yaw);
                for (k, &(c, sn)) in dirs.iter().enumerate() {
                    let got = out[k] as f64 * range;
                    let dir = [cy * c - sy * sn, sy * c + cy * sn, 0.0];
                    let mut ok = (got - old[k] as f64 * range).abs() < 1e-3;
                    if !on_roof {
                        ok &= (got - w.ray_distance(p, dir, range)).abs() < 1e-3;
                    }
                    if !ok {
                        // rapier works in f32: its answer is that of an origin up to ~1e-4 m
                        // away, and a ray meeting a wall at a glancing angle magnifies that
                        let (lo, hi) = PERTURB.iter().fold(
                            (f64::INFINITY, f64::NEG_INFINITY),
                            |(lo, hi), e| {
                                let d =
                                    w.ray_distance([p[0] + e[0], p[1] + e[1], p[2]], dir, range);
                                (lo.min(d), hi.max(d))
                            },
                        );
                        let near = lo - 1e-3 <= got && got <= hi + 1e-3;
                        assert!(
                            near,
                            "{}: {p:?} yaw {yaw} ray {k}: scan {got}, old scan {}, rapier {}",
                            s.name,
                            old[k] as f64 * range,
                            w.ray_distance(p, dir, range)
                        );
                        glancing += 1;
                    }
                    checked += 1;
                }
            }
        }
    }
    // glancing rays are rare
    assert!(glancing * 1000 < checked, "{glancing} of {checked}");
    assert!(checked > 500_000);
}

#[test]
fn swept_ball_fast_path_matches_rapier_shape_cast() {
    // Every sweep, near buildings or not, short or long: the cached path gives exactly rapier's
    // answer (it asks rapier whenever the grown ball comes near a box).
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut nearby = Nearby::default();
    let (mut hits, mut total) = (0usize, 0usize);
    for (s, w) in test_worlds() {
        let mut p = random_point(&mut rng, &s);
        for step in 0..20_000 {
            if step % 50 == 0 {
                p = random_point(&mut rng, &s);
            }
            let len = if step % 13 == 0 {
                rng.random_range(0.0..5.0)
            } else {
                rng.random_range(0.0..0.25)
            };
            let d: [f64; 3] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().max(1e-9);
            let to = [
                p[0] + d[0] / n * len,
                p[1] + d[1] / n * len,
                p[2] + d[2] / n * len,
            ];
            let want = w.sweep_ball(p, to);
            let got = w.sweep_ball_near(p, to, &mut nearby);
            assert_eq!(got, want, "{}: {p:?} -> {to:?}", s.name);
            hits += want.is_some() as usize;
            total += 1;
            p = if want.is_some() {
                random_point(&mut rng, &s)
            } else {
                to
            };
        }
    }
    // the walks must meet buildings often enough for the comparison to mean something
    assert!(hits > total / 100, "{hits} hits of {total}");
}

#[test]
fn nearby_cache_follows_the_world() {
    // One cache used on two worlds in turn never answers for the other.
    let a = World::new(
        &scenario_with(
            vec![Building::new(20.0, 40.0, 30.0, 60.0, 30.0)],
            [10.0, 50.0, 0.0],
            [150.0, 150.0, 5.0],
        )
        .unwrap(),
        DRONE_RADIUS_M,
    );
    let b = World::new(
        &scenario_with(
            vec![Building::new(150.0, 0.0, 160.0, 10.0, 30.0)],
            [10.0, 50.0, 0.0],
            [100.0, 150.0, 5.0],
        )
        .unwrap(),
        DRONE_RADIUS_M,
    );
    let dirs = [(1.0, 0.0), (-1.0, 0.0)];
    let mut out = [0f32; 2];
    let mut nearby = Nearby::default();
    for _ in 0..3 {
        a.lidar_scan([10.0, 50.0, 5.0], 0.0, &dirs, 30.0, &mut out, &mut nearby);
        assert!(
            (out[0] as f64 * 30.0 - 10.0).abs() < 1e-6 && out[1] == 1.0,
            "{out:?}"
        );
        assert!(
            a.sweep_ball_near([19.0, 50.0, 5.0], [19.8, 50.0, 5.0], &mut nearby)
                .is_some()
        );
        b.lidar_scan([10.0, 50.0, 5.0], 0.0, &dirs, 30.0, &mut out, &mut nearby);
        assert_eq!(out, [1.0, 1.0]);
        assert!(
            b.sweep_ball_near([19.0, 50.0, 5.0], [19.8, 50.0, 5.0], &mut nearby)
                .is_none()
        );
    }
}

/// The scenario with every coordinate on a grid of 2^-10 m: each coordinate less the centre is
/// then exact in f64, so quarter turns are exact.
fn on_grid(s: &Scenario) -> Scenario {
    let g = |v: f64| (v * 1024.0).round() / 1024.0;
    let g3 = |p: [f64; 3]| p.map(g);
    let buildings = s
        .buildings
        .iter()
        .map(|b| match &b.polygon {
            Some(v) => Building::prism(
                &v.iter().map(|q| q.map(g)).collect::<Vec<_>>(),
                g(b.base_m),
                g(b.height_m),
            ),
            None => Building::new(g(b.x0), g(b.y0), g(b.x1), g(b.y1), g(b.height_m)),
        })
        .collect();
    Scenario::new(
        s.name.clone(),
        Bounds {
            min: g3(s.bounds.min),
            max: g3(s.bounds.max),
        },
        g3(s.start),
        g3(s.target),
        s.cruise_altitude_m,
        buildings,
    )
    .unwrap()
}

fn length(s: &Scenario) -> f64 {
    drone_buildings::world::scenario_shortest_path(s, 2.0)
        .unwrap()
        .length_m
}

#[test]
fn four_quarter_turns_give_the_scenario_back_bit_for_bit() {
    let shaped = CityParams {
        shapes: 1.0,
        ..CityParams::default()
    };
    for s in [
        Scenario::builtin("case1").unwrap(),
        on_grid(&Scenario::random(4, &shaped).unwrap()),
    ] {
        for step in [90.0, -90.0, 450.0, -270.0] {
            let mut t = s.clone();
            for _ in 0..4 {
                t = t.turned(step).unwrap();
                assert_eq!(
                    t.buildings.iter().filter(|b| b.polygon.is_none()).count(),
                    s.buildings.iter().filter(|b| b.polygon.is_none()).count()
                );
            }
            assert_eq!(t, s, "{step}");
            assert_eq!(t.to_toml(), s.to_toml(), "{step}"); // the bits, signs of zero included
        }
        assert_eq!(s.turned(0.0).unwrap(), s);
        assert_eq!(s.turned(-720.0).unwrap(), s);
    }
    // a quarter turn by hand: case1's 360 x 200 bounds about (180, 100) become [80, 280] x [-80, 280]
    let t = Scenario::builtin("case1").unwrap().turned(90.0).unwrap();
    assert_eq!(t.name, "paper-city/case1@turn90");
    assert_eq!(
        (t.bounds.min, t.bounds.max),
        ([80.0, -80.0, 0.0], [280.0, 280.0, 12.0])
    );
    assert_eq!(
        t.start,
        [180.0 - (15.0 - 100.0), 100.0 + (10.0 - 180.0), 0.0]
    );
    assert_eq!(
        (
            t.buildings[0].x0,
            t.buildings[0].y0,
            t.buildings[0].x1,
            t.buildings[0].y1
        ),
        (200.0, -30.0, 260.0, 10.0)
    );
    assert_eq!(t.turned(90.0).unwrap().name, "paper-city/case1@turn180");
    assert_eq!(t.turned(-90.0).unwrap().name, "paper-city/case1");
    // off the grid the subtraction of the centre rounds: the round trip is within an ulp or two
    let r = Scenario::random(4, &shaped).unwrap();
    let back = (0..4).fold(r.clone(), |t, _| t.turned(90.0).unwrap());
    let worst = r
        .buildings
        .iter()
        .zip(&back.buildings)
        .flat_map(|(a, b)| a.vertices().into_iter().zip(b.vertices()))
        .map(|(p, q)| (p[0] - q[0]).abs().max((p[1] - q[1]).abs()))
        .fold(0.0, f64::max);
    assert!(worst < 1e-12, "{worst}");
}

#[test]
fn turns_keep_the_exact_shortest_length() {
    let shaped = CityParams {
        shapes: 0.5,
        ..CityParams::default()
    };
    let cases = [
        Scenario::builtin("case1").unwrap(),
        Scenario::builtin("case2").unwrap(),
        Scenario::random(2, &CityParams::default()).unwrap(),
        Scenario::random(5, &shaped).unwrap(),
    ];
    for s in &cases {
        let l = length(s);
        for q in [90.0, 180.0, 270.0, -90.0] {
            let t = s.turned(q).unwrap();
            assert!(
                (length(&t) - l).abs() < 1e-9,
                "{} {q}: {} vs {l}",
                s.name,
                length(&t)
            );
        }
        for deg in [17.0, -33.3, 123.4, 200.0] {
            let t = s.turned(deg).unwrap();
            assert!(t.buildings.iter().all(|b| b.polygon.is_some()));
            // the turned coordinates round at 1e-13 m; the path's corners follow them
            assert!(
                (length(&t) - l).abs() < 1e-6 * l,
                "{} {deg}: {} vs {l}",
                s.name,
                length(&t)
            );
            // the start-to-target line turned by deg
            let bearing = |s: &Scenario| (s.target[1] - s.start[1]).atan2(s.target[0] - s.start[0]);
            let d = (bearing(&t) - bearing(s) - deg.to_radians()).rem_euclid(std::f64::consts::TAU);
            assert!(d < 1e-9 || std::f64::consts::TAU - d < 1e-9, "{deg}: {d}");
        }
    }
}

#[test]
fn reversed_swaps_start_and_target_and_keeps_the_length() {
    for s in [
        Scenario::builtin("case1").unwrap(),
        Scenario::builtin("case2").unwrap(),
        Scenario::random(
            9,
            &CityParams {
                shapes: 1.0,
                ..CityParams::default()
            },
        )
        .unwrap(),
    ] {
        let r = s.reversed().unwrap();
        assert_eq!(r.name, format!("{}@reversed", s.name));
        assert_eq!(r.start, [s.target[0], s.target[1], 0.0]);
        assert_eq!(r.target, [s.start[0], s.start[1], s.cruise_altitude_m]);
        assert_eq!(r.reversed().unwrap(), s);
        assert!(
            (length(&r) - length(&s)).abs() < 1e-9,
            "{}: {} vs {}",
            s.name,
            length(&r),
            length(&s)
        );
    }
    // an airborne start: the new start is the old target itself
    let air = scenario_with(vec![], [10.0, 10.0, 3.0], [150.0, 150.0, 5.0]).unwrap();
    assert_eq!(air.reversed().unwrap().start, [150.0, 150.0, 5.0]);
    // a target above a low building: starting on its roof's footprint is refused
    let roof = scenario_with(
        vec![Building::new(140.0, 140.0, 160.0, 160.0, 3.0)],
        [10.0, 10.0, 0.0],
        [150.0, 150.0, 5.0],
    )
    .unwrap();
    let e = roof.reversed().unwrap_err();
    assert!(
        matches!(e, Error::Scenario(_)) && e.to_string().contains("t@reversed: start"),
        "{e}"
    );
}
