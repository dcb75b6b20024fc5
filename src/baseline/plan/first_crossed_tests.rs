//! [`PathProblem::first_crossed`], which stops its walk along a leg at the first footprint it
//! can be sure of, against a loop over every obstacle in id order: the same footprint on maps
//! of every kind and on legs built to catch rounding at the grid's borders (the last two tests
//! were written in a review of the walk; the first of them found the column's start rounded
//! too late on nearly vertical legs).

use super::*;
use crate::world::{CityParams, GrownPolygon, Scenario, random_city};
use rand::{Rng, RngExt, SeedableRng};

/// The footprint a leg enters first, as [`PathProblem::detour`] acts on it.
#[derive(Debug, PartialEq)]
enum Winner {
    None,
    /// Entry and exit parameters, id.
    Box(f64, f64, u32),
    /// Entry parameter, polygon index.
    Polygon(f64, usize),
}

fn winner(c: Option<Crossed<'_>>) -> Winner {
    match c {
        None => Winner::None,
        Some(Crossed::Box(f)) => Winner::Box(f.t0, f.t1, f.id),
        Some(Crossed::Polygon(t, j)) => Winner::Polygon(t, j),
    }
}

/// [`PathProblem::first_crossed`] as a loop over every obstacle in id order: the first box and
/// the first polygon, then the earlier of the two, the box on a tie.
fn first_crossed_all(p: &PathProblem, a: [f64; 2], b: [f64; 2]) -> Winner {
    let mut first: Option<(f64, f64, u32)> = None;
    for (i, r) in p.obstacles.rects.iter().enumerate() {
        if let Some((t0, t1)) = r.clip_segment(a, b)
            && t1 > t0
            && first.is_none_or(|f| t0 < f.0)
            && r.segment_crosses(a, b)
        {
            first = Some((t0, t1, i as u32));
        }
    }
    let mut first_poly: Option<(f64, usize)> = None;
    for (j, g) in p.obstacles.polys.iter().enumerate() {
        if let Some(t) = g.entry(a, b)
            && first_poly.is_none_or(|f| t < f.0)
        {
            first_poly = Some((t, j));
        }
    }
    match (first, first_poly) {
        (f, Some((tp, j))) if f.is_none_or(|f| tp < f.0) => Winner::Polygon(tp, j),
        (Some((t0, t1, id)), _) => Winner::Box(t0, t1, id),
        _ => Winner::None,
    }
}

fn problem(obs: Obstacles) -> PathProblem {
    let ar = obs.area;
    let s = [ar.x0 + 0.1 * (ar.x1 - ar.x0), ar.y0 + 0.1 * (ar.y1 - ar.y0)];
    let t = [ar.x0 + 0.9 * (ar.x1 - ar.x0), ar.y0 + 0.9 * (ar.y1 - ar.y0)];
    PathProblem::new(obs, s, t, 3, 0.3, 100.0, true).unwrap()
}

/// The mismatch between the walk and the loop on leg `a b`, if any.
fn check(p: &PathProblem, a: [f64; 2], b: [f64; 2]) -> Option<String> {
    let got = winner(p.first_crossed(a, b));
    let want = first_crossed_all(p, a, b);
    (got != want).then(|| format!("a={a:?} b={b:?} got={got:?} want={want:?}"))
}

#[test]
fn the_first_footprint_a_leg_crosses_is_the_one_a_loop_over_all_finds() {
    let town = Scenario::from_toml(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/python/drone_buildings/data/helsinki.toml"
        ))
        .unwrap(),
    )
    .unwrap();
    let shapes = CityParams {
        shapes: 0.8,
        turn_deg: 25.0,
        ..CityParams::default()
    };
    let maps = [
        (Scenario::builtin("case1").unwrap(), 2.0),
        (
            Scenario::builtin("case2").unwrap().turned(30.0).unwrap(),
            1.0,
        ),
        (random_city(3, &CityParams::default()).unwrap(), 2.0),
        (random_city(4, &shapes).unwrap(), 2.0),
        (random_city(5, &shapes).unwrap(), 0.0),
        (town, 2.0),
    ];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut crossed = 0;
    for (s, clearance) in maps {
        let b = s.bounds;
        let p = problem(Obstacles::new(&s, clearance).unwrap());
        let mut point = |snap: bool| {
            let mut q = [
                rng.random_range(b.min[0]..b.max[0]),
                rng.random_range(b.min[1]..b.max[1]),
            ];
            // a third of the ends on a footprint's corner, where ties and touches are
            if snap && !p.obstacles.rects.is_empty() && rng.random_bool(0.3) {
                let r = &p.obstacles.rects[rng.random_range(0..p.obstacles.rects.len())];
                q = r.corners()[rng.random_range(0..4)];
            } else if snap && !p.obstacles.polys.is_empty() && rng.random_bool(0.3) {
                let g = &p.obstacles.polys[rng.random_range(0..p.obstacles.polys.len())];
                q = g.corners[rng.random_range(0..g.corners.len())];
            }
            q
        };
        for k in 0..600 {
            let a = point(k % 2 == 0);
            let b = point(true);
            let want = first_crossed_all(&p, a, b);
            assert_eq!(
                winner(p.first_crossed(a, b)),
                want,
                "{} {a:?} {b:?}",
                s.name
            );
            crossed += usize::from(want != Winner::None);
        }
    }
    assert!(crossed > 2000, "{crossed} legs crossed a footprint");
}

/// The smallest float x with grid column k (searching near `x`).
fn first_x_of_col(obs: &Obstacles, mut x: f64, k: usize) -> f64 {
    let g = obs.grid();
    let y = obs.area.y0 + 1.0;
    while g.cell_of([x, y]).0 < k {
        x = x.next_up();
    }
    while g.cell_of([x.next_down(), y]).0 >= k {
        x = x.next_down();
    }
    x
}

/// A nearly vertical leg crossing a column border just where a box `O` (registered only in the
/// column right of the border) begins, and a box `B` straddling the border entered just after
/// `O`: the column's start parameter, computed in grid units, rounded past both entries before
/// it was held a billionth of a cell early (607 of 617 such legs found `B`).
#[test]
fn a_nearly_vertical_leg_across_a_column_border_stops_no_earlier() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut fails = Vec::new();
    let mut tried = 0;
    for _ in 0..2000 {
        let x00 = rng.random_range(-3000.0..3000.0_f64);
        let y00 = rng.random_range(-3000.0..3000.0_f64);
        let w = rng.random_range(300.0..2000.0_f64);
        let area = Rect::new(x00, y00, x00 + w, y00 + w);
        let hb = rng.random_range(20.0..90.0_f64);
        // sizes decide the cell; positions do not
        let sized = |ox: f64, bx: f64, by: f64| {
            vec![
                Rect::new(ox, y00 - 10.0, ox + 10.0, y00 + 200.0),
                Rect::new(bx - 5.0, by, bx + 5.0, by + hb),
            ]
        };
        let probe = Obstacles::from_parts(sized(x00, x00, y00), vec![], area, 2.0);
        let (nx, _) = probe.grid().dims();
        if nx < 3 {
            continue;
        }
        let cell = probe.grid().cell_m();
        let k = rng.random_range(1..nx - 1);
        let x0 = first_x_of_col(&probe, x00 + k as f64 * cell, k);
        let e1 = rng.random_range(1e-10..1e-7_f64);
        let e2 = rng.random_range(5e-9..1e-7_f64);
        let ya = y00 + 1.0;
        let l = 100.0;
        let a = [x0 - e1, ya];
        let b = [x0 + e2, ya + l];
        // O's entry and the column's start
        let o = Obstacles::from_parts(sized(x0, x0, y00 + 400.0), vec![], area, 2.0);
        let t_o = o.rects[0].clip_segment(a, b).unwrap().0;
        // the column's start as the commit's segment_any_from computes it
        let inv = 1.0 / cell;
        let (ua, ub) = ((a[0] - x00) * inv, (b[0] - x00) * inv);
        let from_k = ((k as f64 - ua) / (ub - ua)).clamp(0.0, 1.0);
        if from_k <= t_o + 2e-9 {
            continue;
        }
        let t_b = t_o + 0.5 * (from_k - t_o - 1e-9);
        let by = ya + t_b * l;
        let obs = Obstacles::from_parts(sized(x0, x0, by), vec![], area, 2.0);
        if obs.grid().cell_m() != cell {
            continue;
        }
        tried += 1;
        let p = problem(obs);
        if let Some(m) = check(&p, a, b) {
            fails.push(format!("cell {cell} k {k} t_o {t_o} from_k {from_k}: {m}"));
        }
    }
    eprintln!("{tried} tried, {} mismatches", fails.len());
    for f in fails.iter().take(3) {
        eprintln!("{f}");
    }
    assert!(fails.is_empty(), "{} mismatches", fails.len());
}

/// A random anticlockwise star-shaped footprint around `c` of radius up to `r`.
fn star(rng: &mut impl Rng, c: [f64; 2], r: f64) -> Vec<[f64; 2]> {
    let n = rng.random_range(3..9);
    let ang: Vec<f64> = (0..n)
        .map(|i| (i as f64 + rng.random_range(0.0..0.4)) / n as f64 * std::f64::consts::TAU)
        .collect();
    ang.iter()
        .map(|&t| {
            let rr = r * rng.random_range(0.4..1.0);
            [c[0] + rr * t.cos(), c[1] + rr * t.sin()]
        })
        .collect()
}

/// Random maps with boxes and polygons snapped to cell borders (some huge, some tiny, some
/// beyond the area), and legs on borders, vertical, nearly so, zero-length, short, from inside
/// a box, to corners.
#[test]
fn adversarial_maps_and_legs_find_the_same_footprint() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let mut fails: Vec<String> = Vec::new();
    let (mut legs, mut crossed) = (0usize, 0usize);
    for m in 0..60 {
        let x00 = rng.random_range(-500.0..500.0_f64).round();
        let y00 = rng.random_range(-500.0..500.0_f64).round();
        let w = rng.random_range(200.0..600.0_f64).round();
        let area = Rect::new(x00, y00, x00 + w, y00 + w);
        let clearance = [0.0, 0.5, 2.0][m % 3];
        let nb = rng.random_range(5..60);
        let np = rng.random_range(0..30);
        // box sizes: some huge (many cells), some tiny
        let sizes: Vec<(f64, f64)> = (0..nb)
            .map(|_| {
                if rng.random_bool(0.1) {
                    (rng.random_range(50.0..300.0), rng.random_range(50.0..300.0))
                } else if rng.random_bool(0.1) {
                    (rng.random_range(0.01..0.5), rng.random_range(0.01..0.5))
                } else {
                    (rng.random_range(3.0..25.0), rng.random_range(3.0..25.0))
                }
            })
            .collect();
        let polys0: Vec<GrownPolygon> = (0..np)
            .map(|_| {
                let r = if rng.random_bool(0.1) { 150.0 } else { 12.0 };
                GrownPolygon::new(&star(&mut rng, [0.0, 0.0], r), clearance)
            })
            .collect();
        let probe_rects: Vec<Rect> = sizes
            .iter()
            .map(|&(sx, sy)| Rect::new(0.0, 0.0, sx, sy))
            .collect();
        let probe = Obstacles::from_parts(probe_rects, polys0.clone(), area, clearance);
        let cell = probe.grid().cell_m();
        let (nx, ny) = probe.grid().dims();
        let snap = |rng: &mut rand_chacha::ChaCha8Rng, v: f64, o: f64, n: usize| -> f64 {
            if rng.random_bool(0.4) {
                let k = rng.random_range(0..=n) as f64;
                let mut s = o + k * cell;
                for _ in 0..rng.random_range(0..3) {
                    s = if rng.random_bool(0.5) {
                        s.next_up()
                    } else {
                        s.next_down()
                    };
                }
                s
            } else {
                v
            }
        };
        // boxes placed with a side on a cell border often; some beyond the area
        let rects: Vec<Rect> = sizes
            .iter()
            .map(|&(sx, sy)| {
                let x = rng.random_range(x00 - 30.0..x00 + w + 30.0);
                let y = rng.random_range(y00 - 30.0..y00 + w + 30.0);
                let x = snap(&mut rng, x, x00, nx);
                let y = snap(&mut rng, y, y00, ny);
                if rng.random_bool(0.5) {
                    Rect::new(x, y, x + sx, y + sy)
                } else {
                    Rect::new(x - sx, y - sy, x, y)
                }
            })
            .collect();
        // polygons shifted so that a bbox side sits on a border often
        let polys: Vec<GrownPolygon> = (0..np)
            .map(|_| {
                let r = if rng.random_bool(0.1) { 150.0 } else { 12.0 };
                let v = star(&mut rng, [0.0, 0.0], r);
                let bb = crate::world::polygon::bbox(&v);
                let vx = rng.random_range(x00..x00 + w);
                let tx = snap(&mut rng, vx, x00, nx) - bb.x0;
                let vy = rng.random_range(y00..y00 + w);
                let ty = snap(&mut rng, vy, y00, ny) - bb.y1;
                let v: Vec<[f64; 2]> = v.iter().map(|q| [q[0] + tx, q[1] + ty]).collect();
                GrownPolygon::new(&v, clearance)
            })
            .collect();
        // the probe's sizes: polygon sizes differ; rebuild the grid from the real boxes
        let obs = Obstacles::from_parts(rects, polys, area, clearance);
        let cell = obs.grid().cell_m();
        let (nx, ny) = obs.grid().dims();
        let p = problem(obs);
        let ob = &p.obstacles;
        let pick = |rng: &mut rand_chacha::ChaCha8Rng| -> [f64; 2] {
            let choice = rng.random_range(0..10);
            let bx =
                |rng: &mut rand_chacha::ChaCha8Rng| x00 + rng.random_range(0..=nx) as f64 * cell;
            let by =
                |rng: &mut rand_chacha::ChaCha8Rng| y00 + rng.random_range(0..=ny) as f64 * cell;
            let rx =
                |rng: &mut rand_chacha::ChaCha8Rng| rng.random_range(x00 - 40.0..x00 + w + 40.0);
            let ry =
                |rng: &mut rand_chacha::ChaCha8Rng| rng.random_range(y00 - 40.0..y00 + w + 40.0);
            match choice {
                0 => [bx(rng), ry(rng)],
                1 => [rx(rng), by(rng)],
                2 => [bx(rng), by(rng)],
                3 if !ob.rects.is_empty() => {
                    ob.rects[rng.random_range(0..ob.rects.len())].corners()[rng.random_range(0..4)]
                }
                4 if !ob.polys.is_empty() => {
                    let g = &ob.polys[rng.random_range(0..ob.polys.len())];
                    if rng.random_bool(0.5) {
                        g.corners[rng.random_range(0..g.corners.len())]
                    } else {
                        g.footprint[rng.random_range(0..g.footprint.len())]
                    }
                }
                5 if !ob.rects.is_empty() => {
                    // inside a box
                    let r = ob.rects[rng.random_range(0..ob.rects.len())];
                    [rng.random_range(r.x0..=r.x1), rng.random_range(r.y0..=r.y1)]
                }
                _ => [rx(rng), ry(rng)],
            }
        };
        for _ in 0..3000 {
            let a = pick(&mut rng);
            let kind = rng.random_range(0..8);
            let b = match kind {
                0 => a,                         // zero length
                1 => [a[0], pick(&mut rng)[1]], // vertical
                2 => [pick(&mut rng)[0], a[1]], // horizontal
                3 => {
                    // nearly vertical / horizontal drift
                    let q = pick(&mut rng);
                    let e = rng.random_range(-1e-7..1e-7);
                    if rng.random_bool(0.5) {
                        [a[0] + e, q[1]]
                    } else {
                        [q[0], a[1] + e]
                    }
                }
                4 => {
                    // short leg
                    let e = 10f64.powf(rng.random_range(-6.0..0.0));
                    [
                        a[0] + e * rng.random_range(-1.0..1.0),
                        a[1] + e * rng.random_range(-1.0..1.0),
                    ]
                }
                _ => pick(&mut rng),
            };
            let (a, b) = if rng.random_bool(0.5) { (a, b) } else { (b, a) };
            legs += 1;
            let want = first_crossed_all(&p, a, b);
            crossed += usize::from(want != Winner::None);
            if let Some(msg) = check(&p, a, b) {
                fails.push(format!(
                    "map {m} c {clearance} cell {cell} kind {kind}: {msg}"
                ));
            }
        }
    }
    eprintln!("{legs} legs, {crossed} crossed, {} mismatches", fails.len());
    for f in fails.iter().take(5) {
        eprintln!("{f}");
    }
    assert!(fails.is_empty(), "{} mismatches", fails.len());
}
