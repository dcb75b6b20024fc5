//! The sensed-knowledge baseline: the seen map is exact and deterministic, its
//! memory is bounded by the area, and the reactive pilot flies case1 (the case that used to
//! get stuck by a building corner) to the target without contact, reading only observations.

use drone_buildings::baseline::{ReactiveConfig, ReactivePilot};
use drone_buildings::env::{ActionType, Env, EnvConfig, ScenarioSource};
use drone_buildings::env::{ControllerConfig, Gains};
use drone_buildings::world::Rect;
use drone_buildings::world::{Bounds, Scenario};
use drone_buildings::world::{MAX_CELLS, MAX_TILES, SeenMap, TILE};

/// Exact horizontal ray ranges (over `range`) from `p` to the box, `rays` rays at 2 pi k / n.
fn box_ranges(p: [f64; 2], b: Rect, rays: usize, range: f64) -> Vec<f32> {
    box_ranges_yawed(p, b, rays, range, 0.0)
}

fn bounds() -> Bounds {
    Bounds {
        min: [0.0; 3],
        max: [100.0, 100.0, 12.0],
    }
}

#[test]
fn seen_map_marks_exactly_the_hit_cells_and_is_deterministic() {
    let b = Rect {
        x0: 60.0,
        y0: 38.0,
        x1: 70.0,
        y1: 62.0,
    };
    let pos = [50.0, 50.0, 5.0];
    let ranges = box_ranges([pos[0], pos[1]], b, 16, 30.0);
    assert_eq!(
        ranges.iter().filter(|&&r| r < 1.0).count(),
        5,
        "rays at 0, +-22.5, +-45 degrees hit x = 60"
    );
    let mut maps: Vec<SeenMap> = (0..2)
        .map(|_| SeenMap::new(bounds(), 16, 30.0, 1.0).unwrap())
        .collect();
    for m in &mut maps {
        assert_eq!(m.observe(pos, 0.0, &ranges), 5);
    }
    let m = &maps[0];
    assert_eq!(m.origin(), [-0.5, -0.5]);
    assert_eq!(m.shape(), (101, 101));
    // The expected cells, from the hit points.
    let mut want: Vec<(usize, usize)> = m
        .hit_points(pos, 0.0, &ranges)
        .map(|p| {
            assert!((p[0] - 60.0).abs() < 1e-4, "a hit off the face: {p:?}");
            (
                ((p[0] + 0.5) / 1.0).floor() as usize,
                ((p[1] + 0.5) / 1.0).floor() as usize,
            )
        })
        .collect();
    want.sort();
    want.dedup();
    let mut got: Vec<(usize, usize)> = m.cells().iter().map(|c| (c.ix, c.iy)).collect();
    got.sort();
    assert_eq!(got, want);
    for &(ix, iy) in &want {
        assert!(m.occupied(ix, iy));
    }
    assert!(!m.occupied(50, 50));
    // Bit-identical maps and rectangles, all lying on the seen face.
    assert_eq!(maps[0].cells(), maps[1].cells());
    assert_eq!(maps[0].rects(), maps[1].rects());
    for r in maps[0].rects() {
        assert!(
            (r.x0 - 60.0).abs() < 0.02 && (r.x1 - 60.0).abs() < 0.02,
            "{r:?}"
        );
        assert!(r.y0 >= 38.0 - 1e-6 && r.y1 <= 62.0 + 1e-6, "{r:?}");
    }
    // Nothing seen: nothing changes; rotating the heading rotates the rays.
    assert_eq!(maps[0].observe(pos, 0.0, &[1.0; 16]), 0);
    assert_eq!(maps[0].cells().len(), want.len());
    let mut rot = SeenMap::new(bounds(), 16, 30.0, 1.0).unwrap();
    let mut shifted = ranges.clone();
    shifted.rotate_left(4); // heading +90 degrees: ray k now points where ray k + 4 did
    rot.observe(pos, std::f64::consts::FRAC_PI_2, &shifted);
    let mut got_rot: Vec<(usize, usize)> = rot.cells().iter().map(|c| (c.ix, c.iy)).collect();
    got_rot.sort();
    assert_eq!(got_rot, want);
    // The synthetic scenario holds the seen rectangles as buildings.
    let sc = maps[0]
        .scenario("seen", [50.0, 50.0, 0.0], [90.0, 50.0, 5.0], 5.0)
        .unwrap();
    assert_eq!(sc.buildings.len(), maps[0].rects().len());
}

#[test]
fn seen_map_memory_is_bounded_by_the_area() {
    let huge = Bounds {
        min: [0.0; 3],
        max: [1.0e7, 1.0e7, 12.0],
    };
    let m = SeenMap::new(huge, 16, 30.0, 1.0).unwrap();
    let (nx, ny) = m.shape();
    assert!(nx * ny <= MAX_CELLS, "{nx} x {ny}");
    assert!(m.cell_m() > 1.0);
    assert!(
        m.memory_bytes() <= MAX_TILES * 4 + 4096,
        "{}",
        m.memory_bytes()
    );
    assert!(SeenMap::new(bounds(), 16, 30.0, 0.0).is_err());
    assert!(SeenMap::new(bounds(), 16, f64::NAN, 1.0).is_err());
    // Bad readings are ignored.
    let mut m = SeenMap::new(bounds(), 4, 30.0, 1.0).unwrap();
    assert_eq!(
        m.observe(
            [50.0, 50.0, 5.0],
            0.0,
            &[f32::NAN, -1.0, 1.0, f32::INFINITY]
        ),
        0
    );
    assert_eq!(m.observe([f64::NAN, 50.0, 5.0], 0.0, &[0.5; 4]), 0);
}

#[test]
fn a_district_s_seen_map_keeps_its_cells_and_follows_what_it_has_seen() {
    // The same scans over a 200 m area and a 20 km one (same origin; the scans stay inside
    // the smaller): the same occupied
    // cells, hit boxes, rectangles and seen-free cells, at the cells asked for; the large
    // map's memory is its tile table plus the tiles the scans reached, far below a dense grid.
    let small = Bounds {
        min: [0.0; 3],
        max: [200.0, 200.0, 12.0],
    };
    let district = Bounds {
        min: [0.0; 3],
        max: [20_000.0, 20_000.0, 12.0],
    };
    let blocks = [
        Rect {
            x0: 60.0,
            y0: 38.0,
            x1: 70.0,
            y1: 62.0,
        },
        Rect {
            x0: 20.0,
            y0: 70.0,
            x1: 45.0,
            y1: 80.0,
        },
        Rect {
            x0: 30.0,
            y0: 10.0,
            x1: 40.0,
            y1: 30.0,
        },
    ];
    let mut a = SeenMap::new(small, 64, 30.0, 0.5).unwrap();
    let mut b = SeenMap::new(district, 64, 30.0, 0.5).unwrap();
    assert_eq!(b.cell_m(), 0.5);
    let empty = b.memory_bytes();
    for k in 0..40 {
        let p = [10.0 + 2.0 * k as f64, 50.0 + 10.0 * (k as f64 * 0.3).sin()];
        let yaw = 0.1 * k as f64;
        // the nearest box along each ray
        let mut ranges = vec![1.0f32; 64];
        for blk in &blocks {
            for (r, v) in ranges
                .iter_mut()
                .zip(box_ranges_yawed(p, *blk, 64, 30.0, yaw))
            {
                *r = r.min(v);
            }
        }
        let pos = [p[0], p[1], 5.0];
        assert_eq!(a.observe(pos, yaw, &ranges), b.observe(pos, yaw, &ranges));
    }
    assert!(a.cells().len() > 50 && a.free_count() > 1000);
    assert_eq!(a.cells(), b.cells());
    assert_eq!(a.rects(), b.rects());
    assert_eq!(a.free_count(), b.free_count());
    for iy in 0..a.shape().1 {
        for ix in 0..a.shape().0 {
            assert_eq!(a.free_cell(ix, iy), b.free_cell(ix, iy), "cell {ix}, {iy}");
            assert_eq!(a.occupied(ix, iy), b.occupied(ix, iy));
        }
    }
    assert!(!b.free_cell(30_000, 30_000) && !b.occupied(30_000, 30_000));
    assert!(b.consistent());
    // 40,000 x 40,000 cells: a dense grid would hold 6.4 GB; the sparse one its table and the
    // tiles of the 120 m x 100 m seen
    let tiles = b.tiles_made();
    assert!(tiles <= 5 * 5, "{tiles}");
    let cells = std::mem::size_of_val(a.cells());
    assert!(
        b.memory_bytes() <= empty + 2 * (tiles * TILE * TILE * 5 + cells) + 8192,
        "{}",
        b.memory_bytes()
    );
    assert!(b.memory_bytes() < 4 << 20, "{}", b.memory_bytes());
}

/// Flies `scenario` with the reactive pilot through the env (rotor actions at 100 Hz);
/// (reached, contact, replans).
fn fly(scenario: Scenario) -> (bool, bool, usize, f64) {
    let cfg = EnvConfig {
        action_type: ActionType::Rotor,
        control_hz: 100,
        ..EnvConfig::default()
    };
    let mut env = Env::new(cfg.clone(), ScenarioSource::fixed(scenario)).unwrap();
    let obs = env.reset(Some(0)).unwrap().to_vec();
    let ctl = ControllerConfig::default();
    let tf_max = ctl.params.tf_max();
    let rc = ReactiveConfig {
        cruise_altitude_m: obs[2] as f64 + obs[5] as f64,
        ..ReactiveConfig::default()
    };
    let mut pilot = ReactivePilot::new(&obs, Gains::default(), ctl, rc, false).unwrap();
    let mut obs = obs;
    loop {
        let out = pilot.act(&obs).unwrap();
        let a: Vec<f32> = out
            .tf
            .iter()
            .map(|t| ((2.0 * t / tf_max - 1.0) as f32).clamp(-1.0, 1.0))
            .collect();
        let o = env.step(&a).unwrap();
        obs = env.observation().to_vec();
        if o.terminated || o.truncated {
            let max_cpu = pilot.replans().iter().map(|r| r.cpu_s).fold(0.0, f64::max);
            return (
                o.is_success,
                o.collision.is_some(),
                pilot.replans().len(),
                max_cpu,
            );
        }
    }
}

#[test]
fn reactive_pilot_reaches_case1_without_contact() {
    let (reached, contact, replans, max_cpu) = fly(Scenario::builtin("case1").unwrap());
    assert!(!contact);
    assert!(reached, "replans: {replans}");
    assert!(replans >= 2, "it must have replanned around what it saw");
    assert!(replans < 200, "{replans} replans: thrashing");
    assert!(max_cpu < 0.1, "a replan took {max_cpu} s of CPU");
}

/// Seen free: a scan in the open marks the disk it covers; scans of a box from all round never
/// mark a cell whose centre lies in the box (the triangles stop at the hits, less the corner
/// disks); the same scans mark the same cells.
#[test]
fn seen_free_cells_cover_the_open_and_never_a_building() {
    let mut m = SeenMap::new(bounds(), 16, 30.0, 1.0).unwrap();
    let open = vec![1.0f32; 16];
    m.observe([50.0, 50.0, 5.0], 0.0, &open);
    // the polygon of 16 rays of 30 m, pulled in by 0.75 m, holds the disk of its inner radius
    // less the corner disks on each side (radius 29.25 sin(pi/16)), far from the centre
    let inner =
        29.25 * (std::f64::consts::PI / 16.0).cos() - 29.25 * (std::f64::consts::PI / 16.0).sin();
    let o = m.origin();
    for iy in 0..m.shape().1 {
        for ix in 0..m.shape().0 {
            let c = [o[0] + (ix as f64 + 0.5), o[1] + (iy as f64 + 0.5)];
            let r = (c[0] - 50.0).hypot(c[1] - 50.0);
            if r < inner - 0.01 {
                assert!(m.free_cell(ix, iy), "cell at {c:?} ({r:.2} m) not free");
            }
            if r > 29.25 + 0.01 {
                assert!(
                    !m.free_cell(ix, iy),
                    "cell at {c:?} ({r:.2} m) free beyond the range"
                );
            }
        }
    }
    // a box seen from a ring of places round it: no free cell inside it. (A box narrower than
    // the gap between two rays, 0.39 m per metre of range with 16 rays, can slip between them
    // unseen: these are wider than that gap wherever the drone is.)
    for b in [
        Rect::new(60.0, 38.0, 70.0, 62.0),
        Rect::new(42.0, 45.0, 50.0, 80.0),
        Rect::new(30.0, 28.0, 70.0, 36.0),
    ] {
        let mut m = SeenMap::new(bounds(), 16, 30.0, 1.0).unwrap();
        let mut m2 = SeenMap::new(bounds(), 16, 30.0, 1.0).unwrap();
        for k in 0..400 {
            let a = k as f64 * 0.37;
            let r = 6.0 + (k % 23) as f64;
            let p = [52.0 + r * a.cos(), 50.0 + r * a.sin()];
            if b.grown(0.4).contains_strict(p)
                || !(1.0..99.0).contains(&p[0])
                || !(1.0..99.0).contains(&p[1])
            {
                continue;
            }
            let yaw = 0.1 * (k % 7) as f64;
            // ranges in the drone's frame: rotate the exact world-frame ranges by the yaw
            let world = box_ranges_yawed(p, b, 16, 30.0, yaw);
            m.observe([p[0], p[1], 5.0], yaw, &world);
            m2.observe([p[0], p[1], 5.0], yaw, &world);
        }
        assert!(m.free_count() > 1000);
        assert_eq!(m.free_count(), m2.free_count());
        let o = m.origin();
        for iy in 0..m.shape().1 {
            for ix in 0..m.shape().0 {
                let c = [o[0] + (ix as f64 + 0.5), o[1] + (iy as f64 + 0.5)];
                assert!(
                    !(m.free_cell(ix, iy) && b.contains_strict(c)),
                    "cell centre {c:?} inside {b:?} marked free"
                );
                assert_eq!(m.free_cell(ix, iy), m2.free_cell(ix, iy));
            }
        }
    }
}

/// `box_ranges` for a drone yawed by `yaw`: ray k points at `yaw + 2 pi k / n`.
fn box_ranges_yawed(p: [f64; 2], b: Rect, rays: usize, range: f64, yaw: f64) -> Vec<f32> {
    (0..rays)
        .map(|k| {
            let a = yaw + std::f64::consts::TAU * k as f64 / rays as f64;
            let d = [a.cos(), a.sin()];
            let (mut t0, mut t1) = (0.0f64, range);
            for (i, (lo, hi)) in [(b.x0, b.x1), (b.y0, b.y1)].into_iter().enumerate() {
                if d[i].abs() < 1e-12 {
                    if !(lo..=hi).contains(&p[i]) {
                        return 1.0;
                    }
                    continue;
                }
                let (u, v) = ((lo - p[i]) / d[i], (hi - p[i]) / d[i]);
                t0 = t0.max(u.min(v));
                t1 = t1.min(u.max(v));
            }
            if t0 <= t1 && t0 < range {
                (t0 / range) as f32
            } else {
                1.0
            }
        })
        .collect()
}
