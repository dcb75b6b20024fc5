//! The exact shortest path's search at city scale: A* over the reduced visibility graph,
//! whose edges are found lazily, only around the nodes the search expands (docs/scale.md).
//!
//! - **Reduced graph.** The nodes are start, target and the convex corners of the grown
//!   footprints that lie outside every other grown footprint. An edge leaving or reaching a
//!   corner is kept only when it is tangent there (both outline edges at the corner lie on one
//!   side of its line): a shortest path that bends at a corner wraps around the obstacle, and
//!   one that runs straight through it touches it from one side.
//! - **Lazy edges.** Expanding a node `u` walks the grid cells around it in rings of growing
//!   Chebyshev radius. The obstacles met on the way become occluders: each one hides, beyond its
//!   farthest point from `u`, the open angle it subtends (polygon pieces are first shrunk by
//!   twice [`BOUNDARY_EPS_M`], so that what they hide is really crossed by the exact test). An
//!   occluder counts once every cell still to be walked lies beyond it. A candidate corner
//!   inside the hidden angles is skipped (behind an occluder, or exactly behind one of its
//!   corners, which then is a node on the same straight line), as is a whole cell whose angle
//!   is hidden; the walk stops when the hidden angles close the circle or a whole ring is
//!   hidden. Every other candidate that would improve its distance gets the exact segment test.
//!
//! The search is checked against [`super::shortest_path::shortest_path_reference`] (the whole
//! visibility graph, every pair tested against every obstacle) on every map of the test suite.

use std::collections::BinaryHeap;

use super::geometry::{Rect, dist2};
use super::grid::CellGrid;
use super::polygon::{BOUNDARY_EPS_M, convex, convex_parts};
use super::shortest_path::{Item, Obstacles};

/// Gaps narrower than this (in pseudo-angle, about a radian per unit) between hidden angles
/// count as closed when deciding to stop.
const CLOSE: f64 = 1e-12;

/// The period of [`pseudo`].
const TURN: f64 = 4.0;

/// A direction's pseudo-angle in [0, 4): the diamond angle, increasing with the true angle
/// anticlockwise from +x, with no transcendental function.
#[inline]
fn pseudo(d: [f64; 2]) -> f64 {
    let (x, y) = (d[0], d[1]);
    if y >= 0.0 {
        if x >= 0.0 {
            if x + y == 0.0 { 0.0 } else { y / (x + y) }
        } else {
            1.0 - x / (y - x)
        }
    } else if x < 0.0 {
        2.0 - y / (-x - y)
    } else {
        3.0 + x / (x - y)
    }
}

/// A node: its point and, for a corner, the wedge of its obstacle (two unit directions).
#[derive(Debug, Clone, PartialEq)]
struct Node {
    p: [f64; 2],
    wedge: Option<[[f64; 2]; 2]>,
}

#[inline]
fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// Whether the line of direction `w` through a corner leaves the corner's wedge on one side.
#[inline]
fn tangent(w: [f64; 2], wedge: &[[f64; 2]; 2]) -> bool {
    let (c1, c2) = (cross(w, wedge[0]), cross(w, wedge[1]));
    c1 * c2 >= -1e-12 * (w[0] * w[0] + w[1] * w[1])
}

/// The pseudo-angle turned anticlockwise from `a` to `b`, in [0, TURN).
#[inline]
fn ccw(a: f64, b: f64) -> f64 {
    let d = b - a;
    if d < 0.0 { d + TURN } else { d }
}

/// How far inside its ends [`beyond_taut`]'s angle stops (pseudo-angle): the directions at
/// the ends stay open.
const TAUT_MARGIN: f64 = 1e-9;

/// The directions from corner `u` (its obstacle's `wedge`) that no shortest path arriving
/// from `p` leaves by: a shortest path bends at a corner around the corner's own obstacle,
/// so it leaves between its incoming direction (straight on) and the near edge of the
/// obstacle, on the obstacle's side. The rest of the turn, as a closed pseudo-angle `(lo,
/// hi)` for [`Hidden::add`] held [`TAUT_MARGIN`] inside its ends; `None` when the incoming
/// line does not clearly pass the obstacle on one side.
fn beyond_taut(p: [f64; 2], u: [f64; 2], wedge: &[[f64; 2]; 2]) -> Option<(f64, f64)> {
    let a = [u[0] - p[0], u[1] - p[1]];
    let la = len(a);
    if la == 0.0 {
        return None;
    }
    let a = [a[0] / la, a[1] / la];
    let (c1, c2) = (cross(a, wedge[0]), cross(a, wedge[1]));
    // the obstacle's side of the incoming line: both edges on one side of it
    if c1 * c2 < 0.0 || (c1 + c2).abs() < 1e-9 {
        return None;
    }
    let ta = pseudo(a);
    let (t1, t2) = (pseudo(wedge[0]), pseudo(wedge[1]));
    let (from, to) = if c1 + c2 < 0.0 {
        // on the right: the path turns clockwise, from straight on to the nearer edge
        let near = if ccw(t1, ta) <= ccw(t2, ta) { t1 } else { t2 };
        if ccw(near, ta) > 0.5 * TURN {
            return None;
        }
        (ta, near)
    } else {
        let near = if ccw(ta, t1) <= ccw(ta, t2) { t1 } else { t2 };
        if ccw(ta, near) > 0.5 * TURN {
            return None;
        }
        (near, ta)
    };
    // hidden: anticlockwise from `from` to `to`, the margin inside each end
    let width = ccw(from, to) - 2.0 * TAUT_MARGIN;
    if width <= 0.0 {
        return None;
    }
    let mut lo = from + TAUT_MARGIN;
    if lo >= TURN {
        lo -= TURN;
    }
    Some((lo, lo + width))
}

/// The closed angle `(lo, hi)` (pseudo-angles, `hi` may exceed [`TURN`] when it wraps) that
/// points subtend from `u`, and their farthest distance; `None` when it is half a turn or more
/// (`u` on or in their hull) or the points all sit on `u`. The extreme directions by cross
/// products, then checked against every point.
#[inline]
fn span<I: Iterator<Item = [f64; 2]> + Clone>(u: [f64; 2], pts: I) -> Option<(f64, f64, f64)> {
    let (mut lo, mut hi) = ([0.0_f64; 2], [0.0_f64; 2]);
    let mut far2 = 0.0_f64;
    let mut any = false;
    for p in pts.clone() {
        let d = [p[0] - u[0], p[1] - u[1]];
        let r2 = d[0] * d[0] + d[1] * d[1];
        far2 = far2.max(r2);
        if r2 < 1e-24 {
            continue;
        }
        if !any {
            (lo, hi, any) = (d, d, true);
            continue;
        }
        if cross(hi, d) > 0.0 {
            hi = d;
        }
        if cross(d, lo) > 0.0 {
            lo = d;
        }
    }
    // a span below half a turn: lo to hi anticlockwise, every point between
    // (one direction only, a sliver seen end on, hides nothing either; a span of more than
    // half a turn fails the check below)
    if !any || cross(lo, hi) <= 0.0 {
        return None;
    }
    for p in pts {
        let d = [p[0] - u[0], p[1] - u[1]];
        if d[0] * d[0] + d[1] * d[1] >= 1e-24 && (cross(lo, d) < 0.0 || cross(d, hi) < 0.0) {
            return None;
        }
    }
    let (a, b) = (pseudo(lo), pseudo(hi));
    let far = far2.sqrt() * (1.0 + 1e-12);
    Some((a, if b < a { b + TURN } else { b }, far))
}

/// The closed angle (pseudo-angles, as [`span`]) a box subtends from a point outside it,
/// from its two silhouette corners; `None` when the point is on or in the box.
#[inline]
fn box_span(u: [f64; 2], r: &Rect) -> Option<(f64, f64)> {
    // the silhouette corners (lo, hi) by where u lies: left / inside / right of the x range,
    // below / inside / above the y range
    let (x, y) = (u[0], u[1]);
    let sx = if x < r.x0 {
        0
    } else if x > r.x1 {
        2
    } else {
        1
    };
    let sy = if y < r.y0 {
        0
    } else if y > r.y1 {
        2
    } else {
        1
    };
    let (a, b) = match (sx, sy) {
        (0, 0) => ([r.x1, r.y0], [r.x0, r.y1]),
        (1, 0) => ([r.x1, r.y0], [r.x0, r.y0]),
        (2, 0) => ([r.x1, r.y1], [r.x0, r.y0]),
        (2, 1) => ([r.x1, r.y1], [r.x1, r.y0]),
        (2, 2) => ([r.x0, r.y1], [r.x1, r.y0]),
        (1, 2) => ([r.x0, r.y1], [r.x1, r.y1]),
        (0, 2) => ([r.x0, r.y0], [r.x1, r.y1]),
        (0, 1) => ([r.x0, r.y0], [r.x0, r.y1]),
        _ => return None,
    };
    let (lo, hi) = (pseudo([a[0] - x, a[1] - y]), pseudo([b[0] - x, b[1] - y]));
    Some((lo, if hi < lo { hi + TURN } else { hi }))
}

/// A direction of pseudo-angle `p` in [0, 4] (the inverse of [`pseudo`], up to length).
#[inline]
fn direction(p: f64) -> [f64; 2] {
    if p <= 1.0 {
        [1.0 - p, p]
    } else if p <= 2.0 {
        [1.0 - p, 2.0 - p]
    } else if p <= 3.0 {
        [p - 3.0, 2.0 - p]
    } else {
        [p - 3.0, p - 4.0]
    }
}

/// The range along axis `1 - ax` that the wedge from `u` between directions `a` and `b`
/// (within one quadrant, facing the strip) covers in the strip `s0 <= p[ax] <= s1`: x for a
/// row (`ax = 1`), y for a column (`ax = 0`); unbounded on a side where a ray runs parallel to
/// the strip or away from it.
#[inline]
fn reach(u: [f64; 2], a: [f64; 2], b: [f64; 2], ax: usize, s0: f64, s1: f64) -> (f64, f64) {
    let al = 1 - ax;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for d in [a, b] {
        for sv in [s0, s1] {
            let t = sv - u[ax];
            let x = if d[ax] == 0.0 || t * d[ax] < 0.0 {
                if d[al] > 0.0 {
                    f64::INFINITY
                } else if d[al] < 0.0 {
                    f64::NEG_INFINITY
                } else {
                    u[al]
                }
            } else {
                u[al] + d[al] * t / d[ax]
            };
            lo = lo.min(x);
            hi = hi.max(x);
        }
    }
    (lo, hi)
}

/// The cell index of coordinate `x` on an axis starting at `origin`, saturating for unbounded
/// ends (the callers widen their ranges by a cell on each side).
#[inline]
fn cell_index(x: f64, origin: f64, cell_m: f64) -> isize {
    let f = ((x - origin) / cell_m).floor();
    if f.is_nan() {
        0
    } else {
        f.clamp(-1e9, 1e9) as isize
    }
}

/// Disjoint closed pseudo-angles in [0, TURN], sorted; an angle across 0 is kept as two.
#[derive(Default)]
struct Hidden {
    iv: Vec<(f64, f64)>,
}

impl Hidden {
    fn clear(&mut self) {
        self.iv.clear();
    }

    /// Adds `[lo, hi]`, `lo` in [0, TURN), `hi - lo < TURN`.
    fn add(&mut self, lo: f64, hi: f64) {
        if hi > TURN {
            self.add_in(lo, TURN);
            self.add_in(0.0, hi - TURN);
        } else {
            self.add_in(lo, hi);
        }
    }

    fn add_in(&mut self, mut lo: f64, mut hi: f64) {
        // the run of intervals that touch [lo, hi]
        let i = self.iv.partition_point(|&(_, h)| h < lo);
        let mut j = i;
        while j < self.iv.len() && self.iv[j].0 <= hi {
            lo = lo.min(self.iv[j].0);
            hi = hi.max(self.iv[j].1);
            j += 1;
        }
        if j > i {
            self.iv[i] = (lo, hi);
            self.iv.drain(i + 1..j);
        } else {
            self.iv.insert(i, (lo, hi));
        }
    }

    /// Whether `a` lies strictly inside one interval.
    #[inline]
    fn hides(&self, a: f64) -> bool {
        let i = self.iv.partition_point(|&(l, _)| l < a);
        i > 0 && a < self.iv[i - 1].1
    }

    /// Whether `[lo, hi]` (as in [`Hidden::add`]) lies within the intervals.
    #[inline]
    fn holds(&self, lo: f64, hi: f64) -> bool {
        if hi > TURN {
            return self.holds_in(lo, TURN) && self.holds_in(0.0, hi - TURN);
        }
        self.holds_in(lo, hi)
    }

    #[inline]
    fn holds_in(&self, lo: f64, hi: f64) -> bool {
        let i = self.iv.partition_point(|&(l, _)| l <= lo);
        i > 0 && self.iv[i - 1].1 >= hi
    }

    /// The angles between the intervals (closed, so that a direction at an interval's end is
    /// kept), cut at the axes (the integers) so that each lies within one quadrant.
    fn open_pieces(&self, out: &mut Vec<(f64, f64)>) {
        out.clear();
        let mut push = |a: f64, b: f64| {
            let mut a = a;
            while a < b {
                let next = (a.floor() + 1.0).min(b);
                out.push((a, next));
                a = next;
            }
            if a == b && out.last().is_none_or(|l| l.1 < a) {
                out.push((a, a));
            }
        };
        let mut at = 0.0;
        for &(l, h) in &self.iv {
            if l >= at {
                push(at, l);
            }
            at = at.max(h);
        }
        if at <= TURN {
            push(at, TURN);
        }
    }

    /// Whether the intervals close the circle, up to gaps of [`CLOSE`].
    fn full(&self) -> bool {
        let Some(first) = self.iv.first() else {
            return false;
        };
        if first.0 > CLOSE {
            return false;
        }
        let mut end = first.1;
        for &(l, h) in &self.iv[1..] {
            if l > end + CLOSE {
                return false;
            }
            end = end.max(h);
        }
        end >= TURN - CLOSE
    }
}

/// A convex polygon (anticlockwise) shrunk towards its vertex mean so that every edge moves
/// in by at least `2 BOUNDARY_EPS_M`: its vertices appended to `out`; false when it is too
/// thin for that.
fn push_shrunk(v: &[[f64; 2]], out: &mut Vec<[f64; 2]>) -> bool {
    let m = v.len();
    if m < 3 {
        return false;
    }
    let c = v.iter().fold([0.0, 0.0], |s, p| {
        [s[0] + p[0] / m as f64, s[1] + p[1] / m as f64]
    });
    let mut h = f64::INFINITY;
    for i in 0..m {
        let (a, b) = (v[i], v[(i + 1) % m]);
        let e = [b[0] - a[0], b[1] - a[1]];
        let l = e[0].hypot(e[1]);
        if l > 0.0 {
            h = h.min(cross(e, [c[0] - a[0], c[1] - a[1]]) / l);
        }
    }
    let k = 2.0 * BOUNDARY_EPS_M / h;
    if !(k > 0.0 && k < 0.5) {
        return false;
    }
    let f = 1.0 - k;
    out.extend(
        v.iter()
            .map(|p| [c[0] + (p[0] - c[0]) * f, c[1] + (p[1] - c[1]) * f]),
    );
    true
}

/// The footprints of at most this many vertices hide behind their convex parts; larger ones
/// behind their grown pieces (the ear clipping is cubic at worst).
const MAX_PARTS_VERTICES: usize = 64;

/// What the search needs of the obstacles besides their grid, built once per [`Obstacles`]
/// (it does not depend on the ends): the usable corners with their wedges and their grid, and
/// the convex shapes each polygon hides behind it (all of them inside it).
#[derive(Debug, Clone)]
pub(crate) struct Graph {
    corners: Vec<Node>,
    /// Corner `i` (node `i + 2`) by cell, on the obstacles' grid.
    at: CellGrid,
    /// The shrunk convex shapes: `shape_pts[shape_end[j - 1]..shape_end[j]]`, and each
    /// polygon's run of shapes `j`: its hull when the footprint is convex, else the convex
    /// parts of its footprint (or its grown pieces, for a large footprint or no clearance).
    shape_pts: Vec<[f64; 2]>,
    shape_end: Vec<u32>,
    poly_shapes: Vec<(u32, u32)>,
}

impl Graph {
    pub(crate) fn new(obstacles: &Obstacles) -> Self {
        let rect_corners = par_map(&obstacles.rects, |id, r| {
            let c = r.corners();
            let mut out = Vec::with_capacity(4);
            for i in 0..4 {
                let p = c[i];
                if obstacles.blocked_except(p, id as u32) {
                    continue;
                }
                let unit = |q: [f64; 2]| {
                    let d = [q[0] - p[0], q[1] - p[1]];
                    let l = d[0].hypot(d[1]);
                    [d[0] / l, d[1] / l]
                };
                let wedge = (r.x1 > r.x0 && r.y1 > r.y0)
                    .then(|| [unit(c[(i + 3) % 4]), unit(c[(i + 1) % 4])]);
                out.push(Node { p, wedge });
            }
            out
        });
        let poly_corners = par_map(&obstacles.polys, |j, g| {
            // a convex footprint's corners lie on its outline; a concave one's may lie inside
            // its other pieces
            let own = if convex(&g.footprint) {
                (obstacles.rects.len() + j) as u32
            } else {
                u32::MAX
            };
            g.corners
                .iter()
                .enumerate()
                .filter(|&(_, &p)| !obstacles.blocked_except(p, own))
                .map(|(k, &p)| Node {
                    p,
                    wedge: g.corner_edges.get(k).copied(),
                })
                .collect::<Vec<_>>()
        });
        let corners: Vec<Node> = rect_corners
            .into_iter()
            .chain(poly_corners)
            .flatten()
            .collect();
        let grid = obstacles.grid();
        let points: Vec<Rect> = corners
            .iter()
            .map(|n| Rect::new(n.p[0], n.p[1], n.p[0], n.p[1]))
            .collect();
        let at = CellGrid::new(&obstacles.area, grid.cell_m(), &points);
        debug_assert_eq!(at.dims(), grid.dims());
        // each polygon's shapes, then laid end to end
        let shapes = par_map(&obstacles.polys, |_, gp| {
            let mut pts: Vec<[f64; 2]> = Vec::new();
            let mut ends: Vec<usize> = Vec::new();
            if convex(&gp.footprint) {
                if push_shrunk(&gp.hull, &mut pts) {
                    ends.push(pts.len());
                }
            } else if obstacles.clearance_m > 4.0 * BOUNDARY_EPS_M
                && gp.footprint.len() <= MAX_PARTS_VERTICES
            {
                // the footprint lies inside its grown outline by the clearance: a segment
                // through it crosses the grown pieces around it
                for part in convex_parts(&gp.footprint) {
                    let v: Vec<[f64; 2]> = part.iter().map(|&i| gp.footprint[i]).collect();
                    if push_shrunk(&v, &mut pts) {
                        ends.push(pts.len());
                    }
                }
            } else {
                for pc in &gp.pieces {
                    if push_shrunk(pc.vertices(), &mut pts) {
                        ends.push(pts.len());
                    }
                }
            }
            (pts, ends)
        });
        let mut shape_pts: Vec<[f64; 2]> = Vec::new();
        let mut shape_end: Vec<u32> = Vec::new();
        let mut poly_shapes = Vec::with_capacity(obstacles.polys.len());
        for (pts, ends) in shapes {
            let first = shape_end.len() as u32;
            let base = shape_pts.len();
            shape_pts.extend(pts);
            shape_end.extend(ends.into_iter().map(|e| (base + e) as u32));
            poly_shapes.push((first, shape_end.len() as u32));
        }
        Graph {
            corners,
            at,
            shape_pts,
            shape_end,
            poly_shapes,
        }
    }
}

/// Below this many items [`par_map`] maps on the calling thread (a few seen boxes of the
/// sensed pilot's replans are not worth the pool).
const PAR_MIN_ITEMS: usize = 2048;

/// `f(i, item)` for every item, in order: across rayon's pool for many items. The same result
/// on any number of threads (each item's value depends on it alone).
pub(crate) fn par_map<T: Sync, R: Send>(items: &[T], f: impl Fn(usize, &T) -> R + Sync) -> Vec<R> {
    if items.len() < PAR_MIN_ITEMS {
        items.iter().enumerate().map(|(i, t)| f(i, t)).collect()
    } else {
        use rayon::prelude::*;
        items.par_iter().enumerate().map(|(i, t)| f(i, t)).collect()
    }
}

/// What one expansion keeps between expansions (no allocation once grown).
struct Scratch {
    stamp: Vec<u32>,
    now: u32,
    /// Occluders met but not yet counted, by the ring from which they count: their angles.
    pending: Vec<Vec<(f64, f64)>>,
    hidden: Hidden,
    /// The open angles of the current ring, cut at the axes.
    gaps: Vec<(f64, f64)>,
}

#[inline]
fn len(d: [f64; 2]) -> f64 {
    (d[0] * d[0] + d[1] * d[1]).sqrt()
}

/// The grid cells (row-major, `iy * nx + ix`, on `grid`) whose centre lies within
/// `half_width_m` plus half the cell's diagonal of the polyline `path`: every cell that comes
/// within `half_width_m` of it is marked.
pub(crate) fn corridor_cells(grid: &CellGrid, path: &[[f64; 2]], half_width_m: f64) -> Vec<bool> {
    let (nx, ny) = grid.dims();
    let cell_m = grid.cell_m();
    let reach = half_width_m + cell_m * std::f64::consts::FRAC_1_SQRT_2;
    let mut mask = vec![false; nx * ny];
    let o = grid.cell_rect(0, 0);
    for w in path.windows(2) {
        let (a, b) = (w[0], w[1]);
        let lo = [a[0].min(b[0]) - reach, a[1].min(b[1]) - reach];
        let hi = [a[0].max(b[0]) + reach, a[1].max(b[1]) + reach];
        let (ix0, iy0) = grid.cell_of(lo);
        let (ix1, iy1) = grid.cell_of(hi);
        let d = [b[0] - a[0], b[1] - a[1]];
        let dd = d[0] * d[0] + d[1] * d[1];
        for iy in iy0..=iy1 {
            for ix in ix0..=ix1 {
                let c = [
                    o.x0 + (ix as f64 + 0.5) * cell_m,
                    o.y0 + (iy as f64 + 0.5) * cell_m,
                ];
                let t = if dd > 0.0 {
                    (((c[0] - a[0]) * d[0] + (c[1] - a[1]) * d[1]) / dd).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let q = [a[0] + d[0] * t - c[0], a[1] + d[1] * t - c[1]];
                if q[0] * q[0] + q[1] * q[1] <= reach * reach {
                    mask[iy * nx + ix] = true;
                }
            }
        }
    }
    // (a path of one point still marks its cell)
    if let Some(&p) = path.last() {
        let (ix, iy) = grid.cell_of(p);
        mask[iy * nx + ix] = true;
    }
    mask
}

/// How [`lazy_search_capped`] searches.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Query<'a> {
    /// The heuristic's weight: 1 is A* (the optimum), more a greedy search.
    pub(crate) greed: f64,
    /// The cells whose corners are nodes (`None`: every corner), as [`corridor_cells`] marks.
    pub(crate) allow: Option<&'a [bool]>,
    /// Most node expansions before giving up (`None`: never).
    pub(crate) cap: Option<usize>,
    /// Longest path looked for, m (infinite: any).
    pub(crate) bound: f64,
    /// Whether the A* search (`greed` 1) keeps only taut continuations.
    pub(crate) taut: bool,
}

impl Default for Query<'_> {
    fn default() -> Self {
        Query {
            greed: 1.0,
            allow: None,
            cap: None,
            bound: f64::INFINITY,
            taut: true,
        }
    }
}

/// The shortest path's nodes and length from `start` to `target` (both expected unblocked)
/// as the [`Query`] asks: `None` when the search gave up after `cap` expansions, else its
/// answer, `Some(None)` when the target is unreachable or every path is longer than `bound`.
/// `greed` 1 is A* (the optimum); more finds some collision-free path after fewer expansions
/// (it still explores the whole component before saying none). With `allow` the nodes are
/// only the corners in the cells it marks (as [`corridor_cells`] makes it) and the target; the
/// legs may leave the cells, and every leg gets the exact test against every obstacle near
/// it. Adds the exact segment tests done to `tests`.
///
/// The bound prunes what could only lead to a longer path: a candidate `v` from `u` when
/// `g(u) + |uv| + |v target|` exceeds it, and the walk around `u` beyond the ellipse with
/// foci `u` and the target whose distances sum to `bound - g(u)`. The A* search (`greed` 1,
/// `taut`) also keeps only the taut continuations at a corner ([`beyond_taut`]): each
/// expanded node's path is then a shortest one, and a shortest path bends at a corner only
/// around the corner's own obstacle. Over every corner that loses no shortest path; with
/// `allow` the search finds the shortest *taut* path through the allowed corners (a path that
/// must bend the wrong way at a corner, around an obstacle whose corners are not allowed, is
/// not followed).
#[allow(clippy::type_complexity)]
pub(crate) fn lazy_search_capped(
    obstacles: &Obstacles,
    start: [f64; 2],
    target: [f64; 2],
    query: &Query,
    tests: &mut usize,
) -> Option<Option<(Vec<[f64; 2]>, f64)>> {
    let Query {
        greed,
        allow,
        cap,
        bound,
        taut,
    } = *query;
    let mut expanded = 0usize;
    // the A* search keeps only the taut continuations of the path to an expanded corner (that
    // path is then a shortest one)
    let taut = taut && greed == 1.0;
    let graph = obstacles.graph();
    let grid = obstacles.grid();
    let (nx, ny) = grid.dims();
    let cell_m = grid.cell_m();
    // the first ring k with (k - 1) cell_m > far
    let ring_from = |far: f64| (far / cell_m).floor() as usize + 2;
    let target_cell = grid.cell_of(target);
    let point = |v: usize| match v {
        0 => start,
        1 => target,
        _ => graph.corners[v - 2].p,
    };
    let wedge = |v: usize| {
        if v < 2 {
            None
        } else {
            graph.corners[v - 2].wedge.as_ref()
        }
    };
    let n = graph.corners.len() + 2;
    let mut g = vec![f64::INFINITY; n];
    let mut prev = vec![usize::MAX; n];
    let mut closed = vec![false; n];
    let mut heap = BinaryHeap::new();
    let mut s = Scratch {
        stamp: vec![0; obstacles.rects.len() + obstacles.polys.len()],
        now: 0,
        pending: Vec::new(),
        hidden: Hidden::default(),
        gaps: Vec::new(),
    };
    g[0] = 0.0;
    heap.push(Item {
        f: dist2(start, target),
        node: 0,
    });
    while let Some(Item { node: u, .. }) = heap.pop() {
        if closed[u] {
            continue;
        }
        closed[u] = true;
        if u == 1 {
            break;
        }
        if let Some(c) = cap {
            if expanded >= c {
                return None;
            }
            expanded += 1;
        }
        let pu = point(u);
        let wu = wedge(u);
        // what is left of the bound for the rest of a path through u, and u's distance to the
        // target: the points worth finding from u lie in the ellipse with foci u and the target
        // whose distances sum to `left`
        let left = bound - g[u];
        let ut = [target[0] - pu[0], target[1] - pu[1]];
        let dt = len(ut);
        let bounded = left.is_finite();
        if bounded && left < dt {
            continue;
        }
        // the ellipse's farthest point from u along the unit direction `e`
        let ellipse_reach = |e: [f64; 2]| {
            let c = if dt > 0.0 {
                (e[0] * ut[0] + e[1] * ut[1]) / dt
            } else {
                0.0
            };
            (left * left - dt * dt) / (2.0 * (left - dt * c))
        };
        // whether a closed pseudo-angle holds the target's direction
        let pt = pseudo(ut);
        let toward = |a: f64, b: f64| (a <= pt && pt <= b) || (a <= pt + TURN && pt + TURN <= b);
        s.now += 1;
        s.hidden.clear();
        if taut
            && let Some(wd) = wu
            && prev[u] != usize::MAX
            && let Some((lo, hi)) = beyond_taut(point(prev[u]), pu, wd)
        {
            s.hidden.add(lo, hi);
        }
        let (cx, cy) = grid.cell_of(pu);
        let mut kmax = cx.max(nx - 1 - cx).max(cy).max(ny - 1 - cy);
        if bounded {
            kmax = kmax.min(ring_from(0.5 * (left + dt)));
        }
        for due in s.pending.iter_mut() {
            due.clear();
        }
        if s.pending.len() < kmax + 1 {
            s.pending.resize_with(kmax + 1, Vec::new);
        }
        for k in 0..=kmax {
            // an occluder counts from the first ring whose cells all lie beyond it: ring k's
            // cells are at least (k - 1) cells from u
            if let Some(due) = s.pending.get_mut(k) {
                for &(lo, hi) in due.iter() {
                    s.hidden.add(lo, hi);
                }
                due.clear();
            }
            if s.hidden.full() {
                break;
            }
            let mut open_cells = 0usize;
            let mut visit = |ix: usize, iy: usize, s: &mut Scratch| {
                if k >= 2
                    && let Some((lo, hi)) = box_span(pu, &grid.cell_rect(ix, iy))
                    && s.hidden.holds(lo, hi)
                {
                    return;
                }
                open_cells += 1;
                for &id in grid.cell(ix, iy) {
                    let i = id as usize;
                    if s.stamp[i] == s.now {
                        continue;
                    }
                    s.stamp[i] = s.now;
                    match obstacles.rects.get(i) {
                        Some(r) => {
                            if let Some((lo, hi, far)) = span(pu, r.corners().into_iter())
                                && let Some(due) = s.pending.get_mut(ring_from(far))
                            {
                                due.push((lo, hi));
                            }
                        }
                        None => {
                            let (a, b) = graph.poly_shapes[i - obstacles.rects.len()];
                            for j in a as usize..b as usize {
                                let p0 = if j == 0 { 0 } else { graph.shape_end[j - 1] };
                                let pts = graph.shape_pts[p0 as usize..graph.shape_end[j] as usize]
                                    .iter()
                                    .copied();
                                if let Some((lo, hi, far)) = span(pu, pts)
                                    && let Some(due) = s.pending.get_mut(ring_from(far))
                                {
                                    due.push((lo, hi));
                                }
                            }
                        }
                    }
                }
                let usable = allow.is_none_or(|m| m[iy * nx + ix]);
                let here = graph
                    .at
                    .cell(ix, iy)
                    .iter()
                    .filter(|_| usable)
                    .map(|&id| id as usize + 2);
                let tgt = ((ix, iy) == target_cell).then_some(1);
                for v in here.chain(tgt) {
                    if closed[v] {
                        continue;
                    }
                    let pv = point(v);
                    let w = [pv[0] - pu[0], pv[1] - pu[1]];
                    // the tests without a square root first
                    if let Some(wd) = wu
                        && !tangent(w, wd)
                    {
                        continue;
                    }
                    if let Some(wd) = wedge(v)
                        && !tangent(w, wd)
                    {
                        continue;
                    }
                    let d = g[u] + len(w);
                    if d >= g[v] {
                        continue;
                    }
                    if s.hidden.hides(pseudo(w)) {
                        continue;
                    }
                    let h = len([target[0] - pv[0], target[1] - pv[1]]);
                    if d + h > bound {
                        continue;
                    }
                    *tests += 1;
                    if obstacles.segment_free(pu, pv) {
                        g[v] = d;
                        prev[v] = u;
                        heap.push(Item {
                            f: d + greed * h,
                            node: v,
                        });
                    }
                }
            };
            let (x0, x1) = (cx as isize - k as isize, cx as isize + k as isize);
            let (y0, y1) = (cy as isize - k as isize, cy as isize + k as isize);
            if k == 0 {
                visit(cx, cy, &mut s);
            } else if k == 1 {
                let inx = |x: isize| x >= 0 && (x as usize) < nx;
                let iny = |y: isize| y >= 0 && (y as usize) < ny;
                for x in x0.max(0)..=x1.min(nx as isize - 1) {
                    if iny(y0) {
                        visit(x as usize, y0 as usize, &mut s);
                    }
                    if iny(y1) {
                        visit(x as usize, y1 as usize, &mut s);
                    }
                }
                for y in (y0 + 1).max(0)..=(y1 - 1).min(ny as isize - 1) {
                    if inx(x0) {
                        visit(x0 as usize, y as usize, &mut s);
                    }
                    if inx(x1) {
                        visit(x1 as usize, y as usize, &mut s);
                    }
                }
            } else {
                // only the ring's cells that the angles not yet hidden reach: each open angle
                // cut at the axes, each piece's reach on the two sides of the ring it faces
                let mut gaps = std::mem::take(&mut s.gaps);
                s.hidden.open_pieces(&mut gaps);
                for &(pa, pb) in &gaps {
                    let (da, db) = (direction(pa), direction(pb));
                    if bounded && !toward(pa, pb) {
                        let unit = |d: [f64; 2]| {
                            let l = len(d);
                            [d[0] / l, d[1] / l]
                        };
                        let r = ellipse_reach(unit(da)).max(ellipse_reach(unit(db)));
                        if (k as f64 - 1.0) * cell_m > r {
                            continue;
                        }
                    }
                    let q = (pa.floor() as i32).clamp(0, 3);
                    // rows: above u for quadrants 0 and 1, below for 2 and 3
                    let row = if q <= 1 { y1 } else { y0 };
                    if row >= 0 && (row as usize) < ny {
                        let r = grid.cell_rect(0, row as usize);
                        let (lo, hi) = reach(pu, da, db, 1, r.y0, r.y1);
                        let c0 = (cell_index(lo, grid.cell_rect(0, 0).x0, cell_m) - 1)
                            .max(x0)
                            .max(0);
                        let c1 = (cell_index(hi, grid.cell_rect(0, 0).x0, cell_m) + 1)
                            .min(x1)
                            .min(nx as isize - 1);
                        for x in c0..=c1 {
                            visit(x as usize, row as usize, &mut s);
                        }
                    }
                    // columns: right of u for quadrants 3 and 0, left for 1 and 2
                    let col = if q == 0 || q == 3 { x1 } else { x0 };
                    if col >= 0 && (col as usize) < nx {
                        let r = grid.cell_rect(col as usize, 0);
                        let (lo, hi) = reach(pu, da, db, 0, r.x0, r.x1);
                        let r0 = (cell_index(lo, grid.cell_rect(0, 0).y0, cell_m) - 1)
                            .max(y0 + 1)
                            .max(0);
                        let r1 = (cell_index(hi, grid.cell_rect(0, 0).y0, cell_m) + 1)
                            .min(y1 - 1)
                            .min(ny as isize - 1);
                        for y in r0..=r1 {
                            visit(col as usize, y as usize, &mut s);
                        }
                    }
                }
                s.gaps = gaps;
            }
            // every farther point of the grid is seen through a hidden cell of this ring
            if k >= 2 && open_cells == 0 {
                break;
            }
        }
    }
    if !g[1].is_finite() {
        return Some(None);
    }
    let mut path = vec![target];
    let mut v = 1;
    while v != 0 {
        v = prev[v];
        path.push(point(v));
    }
    path.reverse();
    // the length as the reference sums it (hypot, start to target), so that a straight path is
    // exactly as long as the straight line
    let length = path.windows(2).map(|w| dist2(w[0], w[1])).sum();
    Some(Some((path, length)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pseudo_angles_grow_with_the_angle() {
        let mut last = -1.0;
        for k in 0..3600 {
            let t = std::f64::consts::TAU * k as f64 / 3600.0;
            let p = pseudo([t.cos(), t.sin()]);
            assert!(p > last && (0.0..TURN).contains(&p), "{t} {p}");
            last = p;
        }
        assert_eq!(pseudo([1.0, 0.0]), 0.0);
        assert_eq!(pseudo([0.0, 1.0]), 1.0);
        assert_eq!(pseudo([-1.0, 0.0]), 2.0);
        assert_eq!(pseudo([0.0, -1.0]), 3.0);
    }

    #[test]
    fn hidden_angles_merge_wrap_and_close() {
        let mut h = Hidden::default();
        h.add(0.0, 1.0);
        h.add(2.0, 3.0);
        assert!(h.hides(0.5) && !h.hides(1.5) && !h.hides(1.0));
        h.add(0.9, 2.1);
        assert_eq!(h.iv, vec![(0.0, 3.0)]);
        assert!(h.holds(0.5, 2.5) && !h.holds(2.5, 3.5));
        assert!(!h.full());
        h.add(3.5, 4.2); // across 0
        assert!(h.hides(3.9) && h.hides(0.1) && !h.hides(3.2));
        assert!(!h.full());
        h.add(2.9, 3.6);
        assert!(h.full());
    }

    #[test]
    fn a_span_is_the_angle_a_box_subtends() {
        let r = Rect::new(1.0, -1.0, 3.0, 1.0);
        let (lo, hi, far) = span([0.0, 0.0], r.corners().into_iter()).unwrap();
        assert!((lo - 3.5).abs() < 1e-12);
        assert!((hi - TURN - 0.5).abs() < 1e-12, "{lo} {hi}");
        assert!((far - 10f64.sqrt()).abs() < 1e-9);
        // behind the origin
        let r = Rect::new(-3.0, -1.0, -1.0, 1.0);
        let (lo, hi, _) = span([0.0, 0.0], r.corners().into_iter()).unwrap();
        assert!((lo - 1.5).abs() < 1e-12 && (hi - 2.5).abs() < 1e-12);
        // on an edge: half the circle, no span; at a corner, the corner's wedge
        assert!(span([-2.0, 1.0], r.corners().into_iter()).is_none());
        let (lo, hi, _) = span([-1.0, 1.0], r.corners().into_iter()).unwrap();
        assert!((lo - 2.0).abs() < 1e-12 && (hi - 3.0).abs() < 1e-12);
    }

    #[test]
    fn the_tangent_rule_keeps_lines_that_touch_a_corner() {
        // the corner (0, 0) of the box [0, 1] x [0, 1]: the wedge points +x and +y
        let wedge = [[0.0, 1.0], [1.0, 0.0]];
        assert!(tangent([1.0, -1.0], &wedge)); // touches
        assert!(tangent([1.0, 0.0], &wedge)); // along an edge
        assert!(!tangent([1.0, 1.0], &wedge)); // into the box
        assert!(!tangent([-1.0, -1.0], &wedge)); // the same line, the other way
    }

    #[test]
    fn a_shortest_path_leaves_a_corner_around_its_obstacle() {
        // the corner (0, 0) of the box [0, 1] x [0, 1], passed from (1, -1) going north-west:
        // the box on the right, so a shortest path leaves between straight on (135 degrees)
        // and the box's west edge (90 degrees); all the rest is hidden
        let wedge = [[1.0, 0.0], [0.0, 1.0]];
        let (lo, hi) = beyond_taut([1.0, -1.0], [0.0, 0.0], &wedge).unwrap();
        assert!(
            (lo - 1.5).abs() < 1e-8 && (hi - 5.0).abs() < 1e-8,
            "{lo} {hi}"
        );
        let mut h = Hidden::default();
        h.add(lo, hi);
        for (deg, hidden) in [(90.0, false), (100.0, false), (135.0, false), (136.0, true)] {
            let a = f64::to_radians(deg);
            assert_eq!(h.hides(pseudo([a.cos(), a.sin()])), hidden, "{deg} degrees");
        }
        for deg in [180.0, 270.0, 315.0, 1.0, 45.0, 89.0] {
            let a = f64::to_radians(deg);
            assert!(h.hides(pseudo([a.cos(), a.sin()])), "{deg} degrees");
        }
        // mirrored, from (-1, 1) going south-east with the box on the left: from the south
        // edge (0 degrees) round to straight on (315 degrees) stays open
        let (lo, hi) = beyond_taut([-1.0, 1.0], [0.0, 0.0], &wedge).unwrap();
        let mut h = Hidden::default();
        h.add(lo, hi);
        for deg in [0.0, 330.0, 315.0] {
            let a = f64::to_radians(deg);
            assert!(!h.hides(pseudo([a.cos(), a.sin()])), "{deg} degrees");
        }
        for deg in [314.0, 180.0, 90.0, 1.0] {
            let a = f64::to_radians(deg);
            assert!(h.hides(pseudo([a.cos(), a.sin()])), "{deg} degrees");
        }
        // an incoming line into the box, or along its edge, leaves everything open
        assert!(beyond_taut([-1.0, -1.0], [0.0, 0.0], &wedge).is_none());
        assert!(beyond_taut([-1.0, 0.0], [0.0, 0.0], &wedge).is_none());
    }

    #[test]
    fn a_large_map_builds_the_same_on_any_number_of_threads() {
        use crate::world::{Bounds, Building, Scenario};
        // 3,600 footprints (above PAR_MIN_ITEMS): L shapes, bevelled hexagons and boxes, some
        // touching
        let mut buildings = Vec::new();
        for i in 0..60 {
            for j in 0..60 {
                let c = [20.0 + 30.0 * i as f64, 20.0 + 30.0 * j as f64];
                let at = |p: [f64; 2]| [c[0] + p[0], c[1] + p[1]];
                match (i + 2 * j) % 3 {
                    0 => {
                        let l = [[-10.0, -10.0], [10.0, -10.0], [10.0, -4.0], [-4.0, -4.0]];
                        let l2 = [[-4.0, 10.0], [-10.0, 10.0]];
                        let v: Vec<_> = l.iter().chain(&l2).map(|&p| at(p)).collect();
                        buildings.push(Building::prism(&v, 0.0, 20.0));
                    }
                    1 => {
                        let v: Vec<_> = (0..6)
                            .map(|k| {
                                let t = std::f64::consts::TAU * k as f64 / 6.0;
                                at([11.0 * t.cos(), 8.0 * t.sin()])
                            })
                            .collect();
                        buildings.push(Building::prism(&v, 0.0, 20.0));
                    }
                    _ => buildings.push(Building::new(
                        c[0] - 15.0,
                        c[1] - 6.0,
                        c[0] + 15.0,
                        c[1] + 6.0,
                        20.0,
                    )),
                }
            }
        }
        let s = Scenario::new(
            "large",
            Bounds {
                min: [0.0, 0.0, 0.0],
                max: [1820.0, 1820.0, 30.0],
            },
            [1.0, 1.0, 0.0],
            [1815.0, 1815.0, 5.0],
            5.0,
            buildings,
        )
        .unwrap();
        let build = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let o = Obstacles::new(&s, 2.0).unwrap();
                let g = Graph::new(&o);
                (o.polys, g.corners, g.shape_pts, g.shape_end, g.poly_shapes)
            })
        };
        let (one, two) = (build(1), build(2));
        assert!(one.0.len() > PAR_MIN_ITEMS && one.1.len() > 4 * PAR_MIN_ITEMS);
        assert!(one == two, "the obstacles differ between 1 and 2 threads");
    }
}
