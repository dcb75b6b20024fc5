//! The lazy search over the reduced visibility graph (`shortest_path`) against the reference
//! (`shortest_path_reference`: the whole visibility graph, every pair tested against every
//! obstacle, no index): the same optimum to 1e-6 m on the maps of the test suite (the paper
//! city at four clearances, turned by 30 and 90 degrees, procedural cities plain, turned,
//! walled and shaped, footprints of every shape, the shipped Helsinki town), from the
//! scenarios' own ends and from random ends; the same refusals; the path collision-free. The
//! reachability test (`reachable`) answers as the reference on every pair. The
//! corridor search (`shortest_path_within`) gives the optimum back within a corridor of no
//! width around it and within one as wide as the map, and never a shorter path.

use drone_buildings::world::{
    Bounds, Building, CityParams, Obstacles, Scenario, random_city, reachable, shortest_path,
    shortest_path_reference, shortest_path_within,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn free_point(obs: &Obstacles, rng: &mut ChaCha8Rng) -> [f64; 2] {
    let a = obs.area;
    loop {
        let p = [rng.random_range(a.x0..a.x1), rng.random_range(a.y0..a.y1)];
        if !obs.blocked(p) {
            return p;
        }
    }
}

/// Compares the two on the scenario's ends and `pairs` random ones at each clearance.
fn agree(s: &Scenario, clearances: &[f64], pairs: usize, seed: u64) -> usize {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut compared = 0;
    for &c in clearances {
        let obs = Obstacles::new(s, c).unwrap();
        let mut ends = vec![([s.start[0], s.start[1]], [s.target[0], s.target[1]])];
        for _ in 0..pairs {
            ends.push((free_point(&obs, &mut rng), free_point(&obs, &mut rng)));
        }
        for (a, b) in ends {
            let want = shortest_path_reference(&obs, a, b);
            let got = shortest_path(&obs, a, b);
            assert_eq!(
                reachable(&obs, a, b),
                want.is_ok(),
                "{} clearance {c} {a:?} -> {b:?}: reachable against the reference",
                s.name
            );
            match (&want, &got) {
                (Ok(w), Ok(g)) => {
                    assert!(
                        (w.length_m - g.length_m).abs() <= 1e-6,
                        "{} clearance {c} {a:?} -> {b:?}: lazy {} m, reference {} m",
                        s.name,
                        g.length_m,
                        w.length_m
                    );
                    assert!(obs.path_free(&g.waypoints), "{} {a:?} -> {b:?}", s.name);
                    assert_eq!(g.waypoints.first(), Some(&a));
                    assert_eq!(g.waypoints.last(), Some(&b));
                    let l: f64 = g
                        .waypoints
                        .windows(2)
                        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
                        .sum();
                    assert!((l - g.length_m).abs() < 1e-6);
                    corridor_agrees(s, &obs, a, b, g);
                    compared += 1;
                }
                (Err(_), Err(_)) => {}
                _ => panic!(
                    "{} clearance {c} {a:?} -> {b:?}: lazy {got:?}, reference {want:?}",
                    s.name
                ),
            }
        }
    }
    compared
}

/// The corridor search (`shortest_path_within`) against the optimum `best`: a corridor of no
/// width around the optimal path gives it back, one as wide as the area is the whole search,
/// and a corridor around the straight line gives a collision-free path no shorter.
fn corridor_agrees(
    s: &Scenario,
    obs: &Obstacles,
    a: [f64; 2],
    b: [f64; 2],
    best: &drone_buildings::world::ShortestPath,
) {
    let span = (obs.area.x1 - obs.area.x0).hypot(obs.area.y1 - obs.area.y0);
    for (guide, w) in [(best.waypoints.clone(), 0.0), (vec![a, b], span)] {
        let (got, tests) = shortest_path_within(obs, a, b, &guide, w, f64::INFINITY);
        let got = got.unwrap_or_else(|| panic!("{} {a:?} -> {b:?}: no path within {w} m", s.name));
        assert!(
            (got.length_m - best.length_m).abs() <= 1e-6,
            "{} {a:?} -> {b:?} within {w} m: {} m, optimum {} m",
            s.name,
            got.length_m,
            best.length_m
        );
        assert!(tests > 0 || got.waypoints.len() == 2);
    }
    // a bound: at the optimum's length the whole search still finds it, just below it nothing
    let bounded = |bound: f64| shortest_path_within(obs, a, b, &[a, b], span, bound).0;
    let at = bounded(best.length_m * (1.0 + 1e-9) + 1e-9)
        .unwrap_or_else(|| panic!("{} {a:?} -> {b:?}: none within its length", s.name));
    assert!(
        (at.length_m - best.length_m).abs() <= 1e-6,
        "{} {a:?} -> {b:?}",
        s.name
    );
    assert!(
        bounded(best.length_m * (1.0 - 1e-6) - 1e-6).is_none(),
        "{} {a:?} -> {b:?}: a path below the optimum's length",
        s.name
    );
    let (got, _) = shortest_path_within(obs, a, b, &[a, b], 10.0, f64::INFINITY);
    if let Some(got) = got {
        assert!(
            got.length_m >= best.length_m - 1e-6,
            "{} {a:?} -> {b:?}",
            s.name
        );
        assert!(obs.path_free(&got.waypoints), "{} {a:?} -> {b:?}", s.name);
        assert_eq!(
            (got.waypoints.first(), got.waypoints.last()),
            (Some(&a), Some(&b))
        );
    }
}

#[test]
fn the_paper_city_plain_and_turned() {
    let mut n = 0;
    for case in ["case1", "case2"] {
        let s = Scenario::builtin(case).unwrap();
        n += agree(&s, &[0.0, 1.0, 2.0, 3.0], 10, 1);
        for deg in [30.0, 90.0] {
            n += agree(&s.turned(deg).unwrap(), &[2.0], 10, 2);
        }
    }
    assert!(n > 90, "{n} paths compared");
}

#[test]
fn procedural_cities_of_every_kind() {
    let mut n = 0;
    for seed in 0..12u64 {
        let p = CityParams {
            turn_deg: if seed % 3 == 1 { 25.0 } else { 0.0 },
            shapes: if seed % 2 == 1 { 0.8 } else { 0.0 },
            walls: if seed % 4 == 2 { 0.5 } else { 0.0 },
            ..CityParams::default()
        };
        let s = random_city(seed, &p).unwrap();
        n += agree(&s, &[0.5, 2.0], 6, seed);
    }
    assert!(n > 120, "{n} paths compared");
}

fn footprint(rng: &mut ChaCha8Rng, c: [f64; 2]) -> Vec<[f64; 2]> {
    let a: f64 = rng.random_range(0.0..std::f64::consts::TAU);
    let turn = |p: [f64; 2]| {
        let (s, co) = a.sin_cos();
        [c[0] + co * p[0] - s * p[1], c[1] + s * p[0] + co * p[1]]
    };
    match rng.random_range(0..3) {
        // a star: concave corners of every angle
        0 => {
            let n = rng.random_range(5..11);
            (0..2 * n)
                .map(|k| {
                    let r = if k % 2 == 0 {
                        12.0
                    } else {
                        rng.random_range(4.0..9.0)
                    };
                    let t = std::f64::consts::PI * k as f64 / n as f64;
                    turn([r * t.cos(), r * t.sin()])
                })
                .collect()
        }
        // an L
        1 => [
            [-10.0, -10.0],
            [10.0, -10.0],
            [10.0, -4.0],
            [-4.0, -4.0],
            [-4.0, 10.0],
            [-10.0, 10.0],
        ]
        .iter()
        .map(|&p| turn(p))
        .collect(),
        // a convex polygon with obtuse corners (bevels)
        _ => {
            let n = rng.random_range(5..9);
            (0..n)
                .map(|k| {
                    let t = std::f64::consts::TAU * k as f64 / n as f64;
                    turn([11.0 * t.cos(), 8.0 * t.sin()])
                })
                .collect()
        }
    }
}

#[test]
fn footprints_of_every_shape_touching_and_overlapping() {
    let mut n = 0;
    for seed in 0..6u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut buildings = Vec::new();
        for i in 0..6 {
            for j in 0..6 {
                // 30 m apart: 24 m footprints leave gaps of a few metres, closed by some
                // clearances and not by others
                let c = [
                    20.0 + 30.0 * i as f64 + rng.random_range(-2.0..2.0),
                    20.0 + 30.0 * j as f64 + rng.random_range(-2.0..2.0),
                ];
                let h = rng.random_range(8.0..40.0);
                if rng.random_bool(0.25) {
                    // boxes, some of them touching a neighbour
                    let w = if rng.random_bool(0.5) { 15.0 } else { 8.0 };
                    buildings.push(Building::new(c[0] - w, c[1] - 6.0, c[0] + w, c[1] + 6.0, h));
                } else {
                    buildings.push(Building::prism(&footprint(&mut rng, c), 0.0, h));
                }
            }
        }
        let s = Scenario::new(
            "shapes",
            Bounds {
                min: [-5.0, -5.0, 0.0],
                max: [200.0, 200.0, 12.0],
            },
            [0.0, 0.0, 0.0],
            [195.0, 195.0, 5.0],
            5.0,
            buildings,
        )
        .unwrap();
        n += agree(&s, &[0.0, 1.0, 2.0], 8, seed);
    }
    assert!(n > 100, "{n} paths compared");
}

#[test]
fn the_shipped_helsinki_town() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/python/drone_buildings/data/helsinki.toml"
    ))
    .unwrap();
    let s = Scenario::from_toml(&text).unwrap();
    let n = agree(&s, &[2.0], 4, 3);
    assert!(n >= 4, "{n} paths compared");
}

#[test]
fn blocked_and_unreachable_ends_are_refused_alike() {
    let s = Scenario::builtin("case1").unwrap();
    let obs = Obstacles::new(&s, 2.0).unwrap();
    // inside a building, outside the bounds
    for (a, b) in [([10.0, 15.0], [55.0, 40.0]), ([10.0, 15.0], [400.0, 15.0])] {
        assert!(shortest_path(&obs, a, b).is_err());
        assert!(shortest_path_reference(&obs, a, b).is_err());
    }
    // a target walled in by four boxes
    let walls = vec![
        Building::new(40.0, 40.0, 60.0, 42.0, 20.0),
        Building::new(40.0, 58.0, 60.0, 60.0, 20.0),
        Building::new(40.0, 42.0, 42.0, 58.0, 20.0),
        Building::new(58.0, 42.0, 60.0, 58.0, 20.0),
    ];
    let s = Scenario::new(
        "walled",
        Bounds {
            min: [0.0, 0.0, 0.0],
            max: [100.0, 100.0, 12.0],
        },
        [5.0, 5.0, 0.0],
        [50.0, 50.0, 5.0],
        5.0,
        walls,
    )
    .unwrap();
    let obs = Obstacles::new(&s, 0.5).unwrap();
    let e = shortest_path(&obs, [5.0, 5.0], [50.0, 50.0]).unwrap_err();
    assert!(e.to_string().contains("no collision-free path"), "{e}");
    assert!(shortest_path_reference(&obs, [5.0, 5.0], [50.0, 50.0]).is_err());
}

#[test]
fn obstacles_are_shared_by_scenarios_of_the_same_map() {
    use drone_buildings::world::shared_obstacles;
    use std::sync::Arc;
    let a = Arc::new(Scenario::builtin("case1").unwrap());
    let b = Arc::new(Scenario::builtin("case2").unwrap()); // same city, other ends
    let oa = shared_obstacles(&a, 2.0).unwrap();
    assert!(Arc::ptr_eq(&oa, &shared_obstacles(&b, 2.0).unwrap()));
    assert!(Arc::ptr_eq(&oa, &shared_obstacles(&a, 2.0).unwrap()));
    // another clearance, another map: other obstacles, each the same as built afresh
    let o1 = shared_obstacles(&a, 1.0).unwrap();
    assert!(!Arc::ptr_eq(&oa, &o1) && o1.clearance_m == 1.0);
    let turned = Arc::new(a.turned(90.0).unwrap());
    let ot = shared_obstacles(&turned, 2.0).unwrap();
    assert!(!Arc::ptr_eq(&ot, &oa));
    assert_eq!(ot.polys.len() + ot.rects.len(), turned.buildings.len());
    let fresh = Obstacles::new(&turned, 2.0).unwrap();
    let (s, t) = (
        [turned.start[0], turned.start[1]],
        [turned.target[0], turned.target[1]],
    );
    assert_eq!(
        shortest_path(&ot, s, t).unwrap().length_m,
        shortest_path(&fresh, s, t).unwrap().length_m
    );
}

/// One box or polygon at no clearance, 20 m tall, in `bounds` (x0, y0, x1, y1).
fn one_footprint(footprint: Building, bounds: [f64; 4]) -> Obstacles {
    let s = Scenario::new(
        "one",
        Bounds {
            min: [bounds[0], bounds[1], 0.0],
            max: [bounds[2], bounds[3], 12.0],
        },
        [bounds[0], bounds[1], 0.0],
        [bounds[2], bounds[3], 5.0],
        5.0,
        vec![footprint],
    )
    .unwrap();
    Obstacles::new(&s, 0.0).unwrap()
}

/// The lazy search's length against the reference's, and `reachable` against both.
fn same_optimum(obs: &Obstacles, a: [f64; 2], b: [f64; 2]) {
    let want = shortest_path_reference(obs, a, b).unwrap();
    let got = shortest_path(obs, a, b).unwrap_or_else(|e| panic!("{a:?} -> {b:?}: {e}"));
    assert!(
        (got.length_m - want.length_m).abs() <= 1e-6,
        "{a:?} -> {b:?}: lazy {} m, reference {} m",
        got.length_m,
        want.length_m
    );
    assert!(reachable(obs, a, b));
}

#[test]
fn segments_to_a_corner_that_round_inside_still_touch() {
    // found by an adversarial search over coordinates that are not binary fractions: the
    // segment from (2, -2.5) to the corner (0.1, 0.1) rebuilt its touching point as
    // 0.10000000000000009, inside the box, and was refused. The taut search then gave a path
    // 0.9 m longer, and with the target on a 1 cm box's top edge, none at all
    let square = one_footprint(
        Building::new(0.1, 0.1, 3.0, 3.0, 20.0),
        [-3.0, -3.0, 6.0, 6.0],
    );
    same_optimum(&square, [2.0, -2.5], [-1.0, 3.0]);
    same_optimum(&square, [4.0, -2.5], [-1.0, 2.0]);
    let thin = one_footprint(
        Building::new(8.0, 0.5, 12.5, 0.51, 20.0),
        [-2.5, -2.5, 24.5, 23.5],
    );
    same_optimum(&thin, [5.5, 15.5], [11.0, 0.51]);
}

#[test]
fn a_segment_through_a_concave_vertex_crosses_the_footprint() {
    // a plus-shaped footprint: the leg between two outer corners runs through the top and left
    // arms and the concave vertex (26.5, 33.1) at its middle; that vertex's edge parameter
    // rounded just outside [0, 1], the leg was tested only at its middle (on the boundary) and
    // called free, by the reference too
    let v = [
        [33.1, 29.8],
        [33.1, 33.1],
        [29.8, 33.1],
        [29.8, 36.4],
        [26.5, 36.4],
        [26.5, 33.1],
        [23.2, 33.1],
        [23.2, 29.8],
        [26.5, 29.8],
        [26.5, 26.5],
        [29.8, 26.5],
        [29.8, 29.8],
    ];
    let obs = one_footprint(Building::prism(&v, 0.0, 20.0), [-3.2, 0.1, 59.5, 46.3]);
    let (a, b) = ([29.8, 36.4], [23.2, 29.8]);
    assert!(!obs.segment_free_all(a, b) && !obs.segment_free(a, b));
    same_optimum(&obs, [40.0, 46.3], [10.0, 5.0]);
}
