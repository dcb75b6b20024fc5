//! Polygon buildings (docs/scenarios.md): the TOML form and its refusals, exact collision and
//! lidar on prisms (concave corners included) against rapier's own answers, and the exact
//! shortest path against the paper city's lengths, rotated.

use drone_buildings::world::{
    Bounds, Building, DRONE_RADIUS_M, Nearby, Obstacles, Scenario, World, scenario_shortest_path,
    shortest_path,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn rot(p: [f64; 2], a: f64, c: [f64; 2]) -> [f64; 2] {
    let (s, co) = a.sin_cos();
    let (x, y) = (p[0] - c[0], p[1] - c[1]);
    [c[0] + co * x - s * y, c[1] + s * x + co * y]
}

/// An L-shaped footprint of arm length `l`, arm width `w`, at `o`, rotated by `a`.
fn l_shape(o: [f64; 2], l: f64, w: f64, a: f64) -> Vec<[f64; 2]> {
    [[0.0, 0.0], [l, 0.0], [l, w], [w, w], [w, l], [0.0, l]]
        .iter()
        .map(|p| rot([o[0] + p[0], o[1] + p[1]], a, o))
        .collect()
}

/// A random star-shaped (mostly concave) polygon of `n` vertices around `c`.
fn star(rng: &mut ChaCha8Rng, c: [f64; 2], r: f64, n: usize) -> Vec<[f64; 2]> {
    (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * (k as f64 + rng.random_range(0.0..0.6)) / n as f64;
            let rr = r * rng.random_range(0.35..1.0);
            [c[0] + rr * a.cos(), c[1] + rr * a.sin()]
        })
        .collect()
}

/// A seeded map of rotated L-shapes, stars, rotated boxes and a few axis-aligned boxes in a
/// 200 x 200 m area, start and target on the ground clear of them.
pub fn polygon_city(seed: u64) -> Scenario {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut buildings = Vec::new();
    for i in 0..5 {
        for j in 0..5 {
            let c = [
                20.0 + 40.0 * i as f64 + rng.random_range(-3.0..3.0),
                20.0 + 40.0 * j as f64 + rng.random_range(-3.0..3.0),
            ];
            let h = rng.random_range(8.0..40.0);
            let a = rng.random_range(0.0..std::f64::consts::TAU);
            match rng.random_range(0..4) {
                0 => buildings.push(Building::prism(
                    &l_shape(
                        [c[0] - 10.0, c[1] - 10.0],
                        22.0,
                        rng.random_range(3.0..9.0),
                        a,
                    ),
                    0.0,
                    h,
                )),
                1 => {
                    let n = rng.random_range(5..12);
                    buildings.push(Building::prism(&star(&mut rng, c, 14.0, n), 0.0, h));
                }
                2 => {
                    let (w, d) = (rng.random_range(6.0..20.0), rng.random_range(4.0..14.0));
                    let v: Vec<[f64; 2]> = [[-w, -d], [w, -d], [w, d], [-w, d]]
                        .iter()
                        .map(|p| rot([c[0] + p[0] / 2.0, c[1] + p[1] / 2.0], a, c))
                        .collect();
                    buildings.push(Building::prism(&v, 0.0, h));
                }
                _ => buildings.push(Building::new(
                    c[0] - 8.0,
                    c[1] - 6.0,
                    c[0] + 8.0,
                    c[1] + 6.0,
                    h,
                )),
            }
        }
    }
    Scenario::new(
        "polygons",
        Bounds {
            min: [-10.0, -10.0, 0.0],
            max: [210.0, 210.0, 12.0],
        },
        [0.0, 0.0, 0.0],
        [200.0, 200.0, 5.0],
        5.0,
        buildings,
    )
    .expect("a valid polygon city")
}

#[test]
fn polygon_toml_round_trip_and_refusals() {
    let text = r#"
name = "poly"
bounds = { min = [0, 0, 0], max = [100, 100, 12] }
start = [5, 5, 0]
target = [90, 90, 5]
[[building]]
footprint = [[20, 20], [40, 20], [40, 30], [30, 30], [30, 40], [20, 40]]
height = 25
[[building]]
footprint = [[60, 60], [60, 70], [70, 70]]
height = 10
base = 4
[[building]]
footprint = [50, 10, 60, 20]
height = 30
"#;
    let s = Scenario::from_toml(text).unwrap();
    assert_eq!(s.buildings.len(), 3);
    assert!(s.buildings[0].polygon.is_some() && s.buildings[2].polygon.is_none());
    assert_eq!(s.buildings[1].base_m, 4.0);
    // the clockwise triangle was stored anticlockwise
    let v = s.buildings[1].vertices();
    let a2: f64 = (0..3)
        .map(|i| v[i][0] * v[(i + 1) % 3][1] - v[(i + 1) % 3][0] * v[i][1])
        .sum();
    assert!(a2 > 0.0);
    assert_eq!(Scenario::from_toml(&s.to_toml()).unwrap(), s);
    // a box keeps its form
    assert!(
        s.to_toml().contains("footprint = [50.0, 10.0, 60.0, 20.0]"),
        "{}",
        s.to_toml()
    );
    let bad = |fp: &str, extra: &str| {
        let t = text
            .replace("footprint = [[60, 60], [60, 70], [70, 70]]", fp)
            .replace("base = 4", extra);
        Scenario::from_toml(&t).unwrap_err().to_string()
    };
    assert!(
        bad("footprint = [[60, 60], [70, 70]]", "")
            .contains("building[1].footprint has 2 distinct vertices")
    );
    assert!(
        bad("footprint = [[60, 60], [65, 65], [70, 70]]", "")
            .contains("building[1].footprint has zero area")
    );
    assert!(
        bad("footprint = [[60, 60], [70, 70], [70, 60], [60, 70]]", "")
            .contains("building[1].footprint is self-intersecting")
    );
    assert!(
        bad("footprint = [[60, 60], [60, 70], [7e6, 70]]", "")
            .contains("building[1].footprint vertex 2")
    );
    assert!(
        bad("footprint = [[60, 60], [60, 70], [70, 70]]", "base = 11")
            .contains("building[1].base = 11")
    );
    // a start inside a concave footprint's arm is refused; one in its notch is fine
    let inside = text.replace("start = [5, 5, 0]", "start = [25, 35, 0]");
    assert!(
        Scenario::from_toml(&inside)
            .unwrap_err()
            .to_string()
            .contains("start = [25.0, 35.0, 0.0] is inside building[0]")
    );
    let notch = text.replace("start = [5, 5, 0]", "start = [35, 35, 0]");
    assert!(Scenario::from_toml(&notch).is_ok());
}

#[test]
fn swept_ball_never_tunnels_into_concave_corners() {
    // A thin L wall (0.1 m thick, rotated by 0.4 rad); the ball flies into its concave inner
    // corner and into its arms at 5 to 20 m/s in steps of 0.01 s, from many offsets.
    let l = l_shape([50.0, 50.0], 40.0, 0.1, 0.4);
    let s = Scenario::new(
        "l",
        Bounds {
            min: [0.0; 3],
            max: [200.0, 200.0, 12.0],
        },
        [10.0, 10.0, 0.0],
        [150.0, 150.0, 5.0],
        5.0,
        vec![Building::prism(&l, 0.0, 30.0)],
    )
    .unwrap();
    let w = World::new(&s, DRONE_RADIUS_M);
    let b = &s.buildings[0];
    let mut nearby = Nearby::default();
    // the inner corner is at (50.1, 50.1) before rotation; fly at it along the bisector and at
    // the arms from inside the L
    let corner = rot([50.1, 50.1], 0.4, [50.0, 50.0]);
    let mut flights = 0;
    for cached in [false, true] {
        for speed in [5.0, 10.0, 15.0, 20.0] {
            let step = speed * 0.01;
            for heading in [
                0.4 + 0.25 * std::f64::consts::PI,
                0.4 + 0.5 * std::f64::consts::PI - 0.05,
                0.4 + 0.05,
                0.4 + 1.1,
            ] {
                let d = [-heading.cos(), -heading.sin()];
                for k in 0..25 {
                    let mut p = [
                        corner[0] - 15.0 * d[0] + k as f64 * step / 25.0 * d[0],
                        corner[1] - 15.0 * d[1] + k as f64 * step / 25.0 * d[1],
                        5.0,
                    ];
                    let mut hit = None;
                    for _ in 0..20_000 {
                        let to = [p[0] + step * d[0], p[1] + step * d[1], 5.0];
                        hit = if cached {
                            w.sweep_ball_near(p, to, &mut nearby)
                        } else {
                            w.sweep_ball(p, to)
                        };
                        if let Some(h) = hit {
                            let c = [
                                p[0] + h.fraction * step * d[0],
                                p[1] + h.fraction * step * d[1],
                                5.0,
                            ];
                            let gap = b.distance3(c);
                            // rapier's shape cast on convex prisms stops up to a few mm early, never late
                            assert!(
                                gap > DRONE_RADIUS_M - 1e-3 && gap < DRONE_RADIUS_M + 5e-3,
                                "contact at {c:?}: {gap} from the wall"
                            );
                            break;
                        }
                        assert!(
                            b.distance3(to) > DRONE_RADIUS_M - 1e-3,
                            "tunnelled to {to:?} at {speed} m/s"
                        );
                        p = to;
                    }
                    assert!(hit.is_some(), "no contact at {speed} m/s heading {heading}");
                    flights += 1;
                }
            }
        }
    }
    assert_eq!(flights, 2 * 4 * 4 * 25);
}

#[test]
fn polygon_lidar_matches_rapier_to_a_millimetre() {
    // The scan's exact f64 ray-edge test against rapier's ray cast on the convex prisms (an
    // independent computation in f32) and against the scan through rapier's per-shape casts.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut nearby = Nearby::default();
    let (mut checked, mut glancing) = (0usize, 0usize);
    let mut worst = 0.0_f64;
    for seed in 0..4 {
        let s = polygon_city(seed);
        let w = World::new(&s, DRONE_RADIUS_M);
        let rays = 32;
        let range = 40.0;
        let dirs: Vec<(f64, f64)> = (0..rays)
            .map(|k| std::f64::consts::TAU * k as f64 / rays as f64)
            .map(|a| (a.cos(), a.sin()))
            .collect();
        let mut out = vec![0f32; rays];
        let mut old = vec![0f32; rays];
        let mut scratch = Vec::new();
        for step in 0..3000 {
            let p = if step % 3 == 0 {
                // near a building, sometimes inside its footprint's bounding box
                let b = &s.buildings[rng.random_range(0..s.buildings.len())];
                [
                    rng.random_range(b.x0 - 3.0..b.x1 + 3.0),
                    rng.random_range(b.y0 - 3.0..b.y1 + 3.0),
                    rng.random_range(0.5..11.0),
                ]
            } else {
                [
                    rng.random_range(-10.0..210.0),
                    rng.random_range(-10.0..210.0),
                    rng.random_range(0.5..11.0),
                ]
            };
            let yaw = rng.random_range(-4.0..4.0);
            w.lidar_scan(p, yaw, &dirs, range, &mut out, &mut nearby);
            w.lidar_scan_rapier(p, yaw, &dirs, range, &mut old, &mut scratch);
            let (sy, cy) = f64::sin_cos(yaw);
            for (k, &(c, sn)) in dirs.iter().enumerate() {
                let got = out[k] as f64 * range;
                let dir = [cy * c - sy * sn, sy * c + cy * sn, 0.0];
                let want = w.ray_distance(p, dir, range);
                let at = |t: f64| [p[0] + t * dir[0], p[1] + t * dir[1]];
                let gap = |t: f64| {
                    s.buildings
                        .iter()
                        .filter(|b| b.base_m <= p[2] && p[2] <= b.height_m)
                        .map(|b| b.distance2(at(t)))
                        .fold(f64::INFINITY, f64::min)
                };
                // the scan's hit point lies on a footprint (exact f64; the f32 output rounds it)
                if got < range - 1e-6 {
                    assert!(
                        gap(got) < 1e-5,
                        "{p:?} dir {dir:?}: the scan's hit at {got} is {} from every footprint",
                        gap(got)
                    );
                }
                if (got - want).abs() >= 1e-3 || (got - old[k] as f64 * range).abs() >= 1e-3 {
                    // rapier's ray cast on a convex polyhedron is GJK's, in f32, to a tolerance:
                    // its hit points lie within a few mm of the exact faces (3.6 mm at most here)
                    // and a glancing ray magnifies that along the ray; the exact reference is
                    // tests/test_polygons.py's (shapely, f64, 1e-6 m)
                    worst = worst.max(gap(want));
                    assert!(
                        want < range && gap(want) < 5e-3,
                        "{p:?} dir {dir:?} ray {k}: scan {got}, rapier {want} ({} from the footprints), old {}",
                        gap(want),
                        old[k] as f64 * range
                    );
                    glancing += 1;
                }
                checked += 1;
            }
        }
    }
    assert!(glancing * 100 < checked, "{glancing} of {checked}");
    println!(
        "{glancing} of {checked} rays differ from rapier's by 1 mm or more; rapier's hit points within {worst} m of the faces"
    );
}

#[test]
fn polygon_sweep_fast_path_matches_rapier() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut nearby = Nearby::default();
    let (mut hits, mut total) = (0usize, 0usize);
    for seed in 0..3 {
        let s = polygon_city(seed);
        let w = World::new(&s, DRONE_RADIUS_M);
        let mut p = [
            rng.random_range(0.0..200.0),
            rng.random_range(0.0..200.0),
            5.0,
        ];
        for step in 0..20_000 {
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
                (p[2] + d[2] / n * len).clamp(0.5, 11.0),
            ];
            let want = w.sweep_ball(p, to);
            assert_eq!(w.sweep_ball_near(p, to, &mut nearby), want);
            hits += want.is_some() as usize;
            total += 1;
            p = if want.is_some() || step % 40 == 0 {
                [
                    rng.random_range(0.0..200.0),
                    rng.random_range(0.0..200.0),
                    5.0,
                ]
            } else {
                to
            };
        }
    }
    assert!(hits > total / 200, "{hits} of {total}");
}

/// The paper city with every box given as a polygon, rotated by `a` about (180, 100).
fn rotated_paper(case: &str, a: f64) -> Scenario {
    let s = Scenario::builtin(case).unwrap();
    let c = [180.0, 100.0];
    let bs = s
        .buildings
        .iter()
        .map(|b| {
            Building::prism(
                &b.vertices()
                    .iter()
                    .map(|p| rot(*p, a, c))
                    .collect::<Vec<_>>(),
                0.0,
                b.height_m,
            )
        })
        .collect();
    let r = |p: [f64; 3]| {
        let q = rot([p[0], p[1]], a, c);
        [q[0], q[1], p[2]]
    };
    Scenario::new(
        case,
        Bounds {
            min: [-300.0, -300.0, 0.0],
            max: [600.0, 500.0, 12.0],
        },
        r(s.start),
        r(s.target),
        5.0,
        bs,
    )
    .unwrap()
}

#[test]
fn rotated_paper_city_keeps_its_optimal_lengths() {
    // A grown polygon box is the grown box (mitred corners); rotated, the whole map keeps its
    // lengths: 309.80 m and 336.47 m at 2 m clearance (docs/scenarios.md), at every clearance.
    // The bounds are widened so that the rotated area does not cut the paths; the box form's
    // optimum with the same wide bounds is the reference.
    for case in ["case1", "case2"] {
        let base = Scenario::builtin(case).unwrap();
        let wide = Scenario::new(
            case,
            Bounds {
                min: [-300.0, -300.0, 0.0],
                max: [600.0, 500.0, 12.0],
            },
            base.start,
            base.target,
            5.0,
            base.buildings.clone(),
        )
        .unwrap();
        for c in [0.0, 1.0, 2.0, 3.0] {
            let want = scenario_shortest_path(&wide, c).unwrap().length_m;
            for a in [0.0, 0.3, 1.0, 2.5] {
                let got = scenario_shortest_path(&rotated_paper(case, a), c).unwrap();
                assert!(
                    (got.length_m - want).abs() < 1e-6,
                    "{case} c {c} rotated {a}: {} vs {want}",
                    got.length_m
                );
                let obs = Obstacles::new(&rotated_paper(case, a), c).unwrap();
                assert!(obs.path_free(&got.waypoints));
            }
        }
    }
    let s = Scenario::builtin("case1").unwrap();
    assert!((scenario_shortest_path(&s, 2.0).unwrap().length_m - 309.80).abs() < 0.005);
}

#[test]
fn polygon_shortest_paths_are_free_and_no_longer_than_detours() {
    // On random polygon maps the optimum is collision-free, no shorter than the straight line,
    // and no longer than any of many random free polylines through the graph's corners.
    for seed in 0..6 {
        let s = polygon_city(seed);
        let obs = Obstacles::new(&s, 2.0).unwrap();
        let (a, b) = ([s.start[0], s.start[1]], [s.target[0], s.target[1]]);
        let sp = shortest_path(&obs, a, b).unwrap();
        assert!(obs.path_free(&sp.waypoints), "seed {seed}");
        assert!(sp.length_m >= s.straight_line_m() - 1e-9);
        // every bend is a grown convex corner of some footprint
        for p in &sp.waypoints[1..sp.waypoints.len() - 1] {
            let on_corner = obs.polys.iter().any(|g| g.corners.iter().any(|c| c == p))
                || obs.rects.iter().any(|r| r.corners().iter().any(|c| c == p));
            assert!(on_corner, "seed {seed}: bend {p:?}");
        }
    }
}

#[test]
fn triangulations_cover_random_footprints() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for _ in 0..2000 {
        let n = rng.random_range(3..40);
        let v =
            drone_buildings::world::normalize_footprint(&star(&mut rng, [0.0, 0.0], 10.0, n), 1e6);
        let Ok(v) = v else { continue };
        let t = drone_buildings::world::triangulate(&v);
        let area = |p: &[[f64; 2]]| {
            (0..p.len())
                .map(|i| p[i][0] * p[(i + 1) % p.len()][1] - p[(i + 1) % p.len()][0] * p[i][1])
                .sum::<f64>()
        };
        let sum: f64 = t.iter().map(|t| area(&[v[t[0]], v[t[1]], v[t[2]]])).sum();
        assert!(
            (sum - area(&v)).abs() < 1e-9 * area(&v).abs().max(1.0),
            "{v:?}: {} triangles, {sum} vs {}",
            t.len(),
            area(&v)
        );
        assert_eq!(t.len(), v.len() - 2, "{v:?}");
    }
}
