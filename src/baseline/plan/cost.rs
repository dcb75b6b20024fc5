//! The path problem: `K` guide waypoints at the cruise altitude between start and target,
//! cost = polyline length (the paper's Eq. 12 summed over the legs) plus a penalty.
//!
//! Parameterisation (`2 K` weights; default K = 3): waypoint `i` is `(s_i, d_i)`, its position
//! along the start-target line as a fraction of the line's length, `s_i` in its own slot
//! `[i / K, (i + 1) / K]` (so the waypoints are always in order along the line, never a loop;
//! decoding also sorts by `s`, a no-op then), and its signed offset perpendicular to the line,
//! `d_i` in `[-W, W]`, `W = spread x` the line's length (`spread` 0.3), capped by the farthest
//! corner of the flight area.
//!
//! Repair decoding (`repair`, on by default; a standard constraint-handling decoder, not in the
//! paper). With the plain penalty method the paper's budget (2,500 evaluations) is far from
//! enough on these maps: every route of `case1` passes a 6 m or 8 m wide corridor between
//! grown footprints, and without the repair (K = 9, 18 weights, d over the whole area, 30
//! seeds) the best path of CPSO / firefly / bees / hybrid was collision-free in only 10% /
//! 3% / 63% / 10% of the runs on `case1` (60% / 60% / 77% / 77% on `case2`), with median
//! gaps of 25-60%. The decoder therefore
//! 1. clamps a waypoint into the flight area and, if it lies inside a grown footprint, moves it
//!    to the nearest point of that footprint's boundary (up to 4 times, for overlaps);
//! 2. walks the legs in order; a leg that crosses a grown footprint is replaced by the shorter
//!    of the two ways around that footprint's boundary through its corners (1 to 3 corners,
//!    staying in the area), and the new legs are processed the same way (a bounded stack; at
//!    most [`MAX_POINTS`] points in all).
//!
//! The optimizers still do the search: the guide waypoints decide on which side of every
//! building the path goes (the homotopy class) and the order. The decoded polyline is what is
//! costed, returned and checked; whatever the repair could not fix is penalised.
//!
//! Penalty: `penalty_per_m` (100) times the length of the path strictly inside the
//! footprints grown by the clearance ([`Obstacles`]), plus the same factor times the distance
//! by which a waypoint lies outside the flight area. Cost evaluation allocates nothing
//! (stack buffers of [`MAX_POINTS`] points) and tests a leg against a box only when their
//! bounding boxes overlap.

use super::optimizer::Problem;
use crate::error::{Error, Result};
use std::sync::Arc;

use crate::world::Obstacles;
use crate::world::geometry::{Rect, dist2};

/// Largest number of intermediate waypoints.
pub const MAX_WAYPOINTS: usize = 64;
/// Capacity of a decoded polyline (waypoints plus detour corners).
pub const MAX_POINTS: usize = 4 * MAX_WAYPOINTS + 2;
/// At most this many corners in one detour around a polygon footprint's hull.
pub const MAX_DETOUR: usize = 24;

/// The path problem of a scenario (see the module docs).
#[derive(Debug, Clone)]
pub struct PathProblem {
    /// Shared with the map's other plans ([`crate::world::shared_obstacles`]).
    pub obstacles: Arc<Obstacles>,
    pub start: [f64; 2],
    pub target: [f64; 2],
    /// Intermediate waypoints K.
    pub waypoints: usize,
    /// Penalty per metre inside a grown footprint or outside the area (100).
    pub penalty_per_m: f64,
    /// Repair waypoints in decoding (see [`PathProblem::repair`]).
    pub repair: bool,
    dir: [f64; 2],
    normal: [f64; 2],
    line_m: f64,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

/// A box a leg enters: its entry and exit parameters, its id and itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FirstBox<'a> {
    pub(crate) t0: f64,
    pub(crate) t1: f64,
    pub(crate) id: u32,
    pub(crate) rect: &'a Rect,
}

/// The first grown footprint a leg enters ([`PathProblem::first_crossed`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Crossed<'a> {
    Box(FirstBox<'a>),
    /// Its entry parameter and polygon index.
    Polygon(f64, usize),
}

impl PathProblem {
    /// The problem for `waypoints` guide waypoints, offsets up to `spread` times the
    /// start-target distance, penalty `penalty_per_m`, with or without the repair decoder.
    pub fn new(
        obstacles: impl Into<Arc<Obstacles>>,
        start: [f64; 2],
        target: [f64; 2],
        waypoints: usize,
        spread: f64,
        penalty_per_m: f64,
        repair: bool,
    ) -> Result<Self> {
        let obstacles: Arc<Obstacles> = obstacles.into();
        if !(spread.is_finite() && spread > 0.0) {
            return Err(Error::Config(format!(
                "spread must be a finite number > 0, got {spread}"
            )));
        }
        if waypoints == 0 || waypoints > MAX_WAYPOINTS {
            return Err(Error::Config(format!(
                "waypoints must be in 1..={MAX_WAYPOINTS}, got {waypoints}"
            )));
        }
        if !(penalty_per_m.is_finite() && penalty_per_m > 0.0) {
            return Err(Error::Config(format!(
                "penalty_per_m must be a finite number > 0, got {penalty_per_m}"
            )));
        }
        let line_m = dist2(start, target);
        let (dir, normal) = if line_m > 1e-9 {
            let u = [
                (target[0] - start[0]) / line_m,
                (target[1] - start[1]) / line_m,
            ];
            (u, [-u[1], u[0]])
        } else {
            ([1.0, 0.0], [0.0, 1.0])
        };
        let a = &obstacles.area;
        let w = a
            .corners()
            .iter()
            .map(|c| ((c[0] - start[0]) * normal[0] + (c[1] - start[1]) * normal[1]).abs())
            .fold(1.0_f64, f64::max);
        let w = w.min(spread * line_m).max(1.0);
        let mut lower = Vec::with_capacity(2 * waypoints);
        let mut upper = Vec::with_capacity(2 * waypoints);
        for i in 0..waypoints {
            let h = 1.0 / waypoints as f64;
            lower.extend([i as f64 * h, -w]);
            upper.extend([(i + 1) as f64 * h, w]);
        }
        Ok(PathProblem {
            obstacles,
            start,
            target,
            waypoints,
            penalty_per_m,
            repair,
            dir,
            normal,
            line_m,
            lower,
            upper,
        })
    }

    /// Decodes `x` into the polyline start, waypoints sorted by `s`, target; returns the number
    /// of points written into `out` (K + 2).
    #[inline]
    pub fn decode_into(&self, x: &[f64], out: &mut [[f64; 2]]) -> usize {
        let k = self.waypoints;
        let mut s = [0.0_f64; MAX_WAYPOINTS];
        let mut p = [[0.0_f64; 2]; MAX_WAYPOINTS];
        for i in 0..k {
            let (si, di) = (x[2 * i], x[2 * i + 1]);
            let along = si * self.line_m;
            let pi = self.repair([
                self.start[0] + self.dir[0] * along + self.normal[0] * di,
                self.start[1] + self.dir[1] * along + self.normal[1] * di,
            ]);
            // insertion sort by s (stable: equal s keep their order)
            let mut j = i;
            while j > 0 && s[j - 1] > si {
                s[j] = s[j - 1];
                p[j] = p[j - 1];
                j -= 1;
            }
            s[j] = si;
            p[j] = pi;
        }
        if !self.repair {
            out[0] = self.start;
            out[1..=k].copy_from_slice(&p[..k]);
            out[k + 1] = self.target;
            return k + 2;
        }
        // leg detours: an explicit stack of pending targets, corners pushed in reverse
        let mut n = 1;
        out[0] = self.start;
        let mut stack = [[0.0_f64; 2]; 8 + 2 * MAX_DETOUR];
        for (i, q) in p[..k]
            .iter()
            .copied()
            .chain(std::iter::once(self.target))
            .enumerate()
        {
            let mut sp = 1;
            stack[0] = q;
            while sp > 0 {
                let b = stack[sp - 1];
                let a = out[n - 1];
                // room for the detour corners (<= 3 around a box, <= MAX_DETOUR around a
                // polygon) and the remaining targets
                let room = out.len() - n > sp + 4 + (k - i) && sp + 3 <= 8;
                let room_poly =
                    out.len() - n > sp + MAX_DETOUR + 1 + (k - i) && sp + MAX_DETOUR <= stack.len();
                let det = if room || room_poly {
                    self.detour(a, b, room, room_poly)
                } else {
                    None
                };
                match det {
                    Some((c, m)) => {
                        for j in (0..m).rev() {
                            stack[sp] = c[j];
                            sp += 1;
                        }
                    }
                    None => {
                        out[n] = b;
                        n += 1;
                        sp -= 1;
                    }
                }
            }
        }
        n
    }

    /// The first grown footprint leg `a b` enters: the least entry parameter (of `a + t (b -
    /// a)`), of equal entries the lowest id, a box before a polygon, as a loop over every
    /// obstacle in id order finds it (the tests in `first_crossed_tests.rs` compare the two).
    #[inline]
    pub(crate) fn first_crossed(&self, a: [f64; 2], b: [f64; 2]) -> Option<Crossed<'_>> {
        let (xmin, xmax) = if a[0] < b[0] {
            (a[0], b[0])
        } else {
            (b[0], a[0])
        };
        let (ymin, ymax) = if a[1] < b[1] {
            (a[1], b[1])
        } else {
            (b[1], a[1])
        };
        // the obstacles along the leg, column by column from `a`, the first box and the first
        // polygon entered so far; the walk stops once a column starts beyond the earlier of
        // the two, since an obstacle's entry point lies in a cell of its box that the walk
        // has passed by then (the later of the two may then not be the first of its kind; a
        // polygon without a clearance reports an entry of 0 wherever it is crossed: then
        // every obstacle is looked at)
        let mut first: Option<FirstBox<'_>> = None;
        let mut first_poly: Option<(f64, usize)> = None;
        let nr = self.obstacles.rects.len();
        let stops = self.obstacles.clearance_m > 0.0;
        self.obstacles.grid().segment_any_from(a, b, |from, id| {
            if stops {
                let best = first
                    .map_or(f64::INFINITY, |f| f.t0)
                    .min(first_poly.map_or(f64::INFINITY, |f| f.0));
                if from > best + 1e-9 {
                    return true;
                }
            }
            let i = id as usize;
            if let Some(r) = self.obstacles.rects.get(i) {
                if xmax <= r.x0 || xmin >= r.x1 || ymax <= r.y0 || ymin >= r.y1 {
                    return false;
                }
                if let Some((t0, t1)) = r.clip_segment(a, b)
                    && t1 > t0
                    && first.is_none_or(|f| (t0, id) < (f.t0, f.id))
                    && r.segment_crosses(a, b)
                {
                    first = Some(FirstBox {
                        t0,
                        t1,
                        id,
                        rect: r,
                    });
                }
            } else {
                let j = i - nr;
                let g = &self.obstacles.polys[j];
                let bb = &g.bbox;
                if xmax <= bb.x0 || xmin >= bb.x1 || ymax <= bb.y0 || ymin >= bb.y1 {
                    return false;
                }
                if first_poly.is_none_or(|f| j != f.1)
                    && let Some(t) = g.entry(a, b)
                    && first_poly.is_none_or(|f| (t, j) < (f.0, f.1))
                {
                    first_poly = Some((t, j));
                }
            }
            false
        });
        match (first, first_poly) {
            (f, Some((tp, j))) if f.is_none_or(|f| tp < f.t0) => Some(Crossed::Polygon(tp, j)),
            (Some(f), _) => Some(Crossed::Box(f)),
            _ => None,
        }
    }

    /// The detour of leg `a b` around the first grown footprint it crosses: for a box, the
    /// corners (1 to 3, in order) of the shorter way around its boundary that stays in the area;
    /// for a polygon, the shorter way around the convex hull of its grown corners (at most
    /// [`MAX_DETOUR`] corners). `None` when the leg is free or cannot be repaired (an end inside
    /// the footprint or its hull, both ways leaving the area, no room: `room` for a box,
    /// `room_poly` for a polygon).
    #[inline]
    fn detour(
        &self,
        a: [f64; 2],
        b: [f64; 2],
        room: bool,
        room_poly: bool,
    ) -> Option<([[f64; 2]; MAX_DETOUR], usize)> {
        let FirstBox {
            t0, t1, rect: r, ..
        } = match self.first_crossed(a, b)? {
            Crossed::Polygon(_, j) => {
                return if room_poly {
                    self.hull_detour(&self.obstacles.polys[j].hull, a, b)
                } else {
                    None
                };
            }
            Crossed::Box(_) if !room => return None,
            Crossed::Box(f) => f,
        };
        // an end on the boundary is fine (t0 = 0 or t1 = 1): the walk starts or ends there
        if r.contains_strict(a) || r.contains_strict(b) {
            return None;
        }
        let at = |t: f64| [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t];
        let e_in = edge_of(r, at(t0));
        let e_out = edge_of(r, at(t1));
        if e_in == e_out {
            return None;
        }
        let cs = r.corners();
        let area = &self.obstacles.area;
        let in_area =
            |c: [f64; 2]| c[0] >= area.x0 && c[0] <= area.x1 && c[1] >= area.y0 && c[1] <= area.y1;
        // anticlockwise: corners e_in+1 ..= e_out; clockwise: corners e_in, e_in-1, ..., e_out+1
        let n_ccw = (e_out + 4 - e_in) % 4;
        let mut best: Option<([[f64; 2]; MAX_DETOUR], usize, f64)> = None;
        for ccw in [true, false] {
            let m = if ccw { n_ccw } else { 4 - n_ccw };
            let mut c = [[0.0; 2]; MAX_DETOUR];
            let mut ok = true;
            for (j, cj) in c.iter_mut().enumerate().take(m) {
                let idx = if ccw {
                    (e_in + 1 + j) % 4
                } else {
                    (e_in + 4 - j) % 4
                };
                *cj = cs[idx];
                ok &= in_area(*cj);
            }
            if !ok {
                continue;
            }
            let mut len = dist2(a, c[0]) + dist2(c[m - 1], b);
            for j in 1..m {
                len += dist2(c[j - 1], c[j]);
            }
            if best.is_none_or(|bb| len < bb.2) {
                best = Some((c, m, len));
            }
        }
        best.map(|(c, m, _)| (c, m))
    }

    /// The shorter way from `a` to `b` around the anticlockwise convex `hull`, through its
    /// corners in the area: from the tangent corner of `a` along the hull to the tangent
    /// corner of `b`, one way round and the other. `None` when an end lies inside the hull, a
    /// way leaves the area on both sides, or needs more than [`MAX_DETOUR`] corners.
    fn hull_detour(
        &self,
        hull: &[[f64; 2]],
        a: [f64; 2],
        b: [f64; 2],
    ) -> Option<([[f64; 2]; MAX_DETOUR], usize)> {
        let m = hull.len();
        if m < 3 {
            return None;
        }
        let orient = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| {
            (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
        };
        // an end strictly inside the hull cannot go round it
        let inside = |p: [f64; 2]| (0..m).all(|i| orient(hull[i], hull[(i + 1) % m], p) > 0.0);
        if inside(a) || inside(b) {
            return None;
        }
        let area = &self.obstacles.area;
        let in_area =
            |c: [f64; 2]| c[0] >= area.x0 && c[0] <= area.x1 && c[1] >= area.y0 && c[1] <= area.y1;
        let mut best: Option<([[f64; 2]; MAX_DETOUR], usize, f64)> = None;
        for sign in [1.0, -1.0] {
            // the tangent corner of a: the hull lies on the left (sign 1) or right of a -> T
            let side =
                |p: [f64; 2], q: [f64; 2]| hull.iter().all(|&h| sign * orient(p, q, h) >= 0.0);
            let Some(ta) = (0..m).find(|&i| side(a, hull[i])) else {
                continue;
            };
            let mut c = [[0.0; 2]; MAX_DETOUR];
            let mut len = 0usize;
            let mut i = ta;
            let mut ok = false;
            for _ in 0..m {
                let h = hull[i];
                if h != a && h != b {
                    if len == MAX_DETOUR || !in_area(h) {
                        break;
                    }
                    c[len] = h;
                    len += 1;
                }
                if side(h, b) {
                    ok = true;
                    break;
                }
                i = if sign > 0.0 {
                    (i + 1) % m
                } else {
                    (i + m - 1) % m
                };
            }
            if !ok || len == 0 {
                continue;
            }
            let mut l = dist2(a, c[0]) + dist2(c[len - 1], b);
            for j in 1..len {
                l += dist2(c[j - 1], c[j]);
            }
            if best.is_none_or(|bb| l < bb.2) {
                best = Some((c, len, l));
            }
        }
        best.map(|(c, m, _)| (c, m))
    }

    /// The repair of a waypoint: clamped into the flight area, then, while it lies strictly
    /// inside a grown footprint, moved to the nearest point of that footprint's boundary (at
    /// most 4 times, for overlapping footprints).
    #[inline]
    pub fn repair(&self, mut p: [f64; 2]) -> [f64; 2] {
        if !self.repair {
            return p;
        }
        let a = &self.obstacles.area;
        p[0] = p[0].clamp(a.x0, a.x1);
        p[1] = p[1].clamp(a.y0, a.y1);
        for _ in 0..4 {
            // the lowest-id box holding p, else the lowest-id polygon: the grid cell of p holds
            // every obstacle that holds p (ids: boxes first, then polygons)
            let nr = self.obstacles.rects.len();
            let near = self.obstacles.near_point(p);
            let holder = |poly: bool| {
                near.iter()
                    .map(|&i| i as usize)
                    .filter(|&i| {
                        if poly {
                            i >= nr && self.obstacles.polys[i - nr].contains_strict(p)
                        } else {
                            i < nr && self.obstacles.rects[i].contains_strict(p)
                        }
                    })
                    .min()
            };
            let Some(r) = holder(false).map(|i| &self.obstacles.rects[i]) else {
                // a polygon footprint: to the nearest point of its hull's boundary
                let Some(j) = holder(true) else {
                    break;
                };
                p = nearest_on_hull(&self.obstacles.polys[j - nr].hull, p);
                continue;
            };
            let dx0 = p[0] - r.x0;
            let dx1 = r.x1 - p[0];
            let dy0 = p[1] - r.y0;
            let dy1 = r.y1 - p[1];
            let m = dx0.min(dx1).min(dy0).min(dy1);
            if m == dx0 {
                p[0] = r.x0;
            } else if m == dx1 {
                p[0] = r.x1;
            } else if m == dy0 {
                p[1] = r.y0;
            } else {
                p[1] = r.y1;
            }
        }
        p
    }

    /// The polyline of `x`, start to target.
    pub fn decode(&self, x: &[f64]) -> Vec<[f64; 2]> {
        let mut buf = [[0.0; 2]; MAX_POINTS];
        let n = self.decode_into(x, &mut buf);
        buf[..n].to_vec()
    }

    /// Cost of one leg: its length plus the penalty for its length inside grown footprints.
    #[inline]
    pub fn leg_cost(&self, a: [f64; 2], b: [f64; 2]) -> f64 {
        // the obstacles near the leg (the grid), each sum in id order as over all of them: the
        // others add exactly zero
        let (xmin, xmax) = (a[0].min(b[0]), a[0].max(b[0]));
        let (ymin, ymax) = (a[1].min(b[1]), a[1].max(b[1]));
        let nr = self.obstacles.rects.len();
        let (mut rect, mut poly) = (0.0, 0.0);
        self.obstacles.near_segment(a, b, |id| {
            let i = id as usize;
            if let Some(r) = self.obstacles.rects.get(i) {
                if !(xmax <= r.x0 || xmin >= r.x1 || ymax <= r.y0 || ymin >= r.y1) {
                    rect += r.length_inside(a, b);
                }
            } else {
                poly += self.obstacles.polys[i - nr].length_inside(a, b);
            }
        });
        dist2(a, b) + self.penalty_per_m * (rect + poly)
    }

    /// Penalty of a waypoint outside the flight area.
    #[inline]
    pub fn point_cost(&self, p: [f64; 2]) -> f64 {
        let a = &self.obstacles.area;
        let out = (a.x0 - p[0]).max(0.0)
            + (p[0] - a.x1).max(0.0)
            + (a.y0 - p[1]).max(0.0)
            + (p[1] - a.y1).max(0.0);
        self.penalty_per_m * out
    }

    /// Cost of a whole polyline (length + penalties); the cost of the problem is this of the
    /// decoded point.
    pub fn polyline_cost(&self, pts: &[[f64; 2]]) -> f64 {
        let mut c = 0.0;
        for w in pts.windows(2) {
            c += self.leg_cost(w[0], w[1]);
        }
        for p in pts {
            c += self.point_cost(*p);
        }
        c
    }
}

/// The edge of `r` (0 bottom, 1 right, 2 top, 3 left; edge i runs from corner i to corner
/// i + 1 anticlockwise) that point `p` on its boundary is nearest to.
#[inline]
fn edge_of(r: &Rect, p: [f64; 2]) -> usize {
    let d = [
        (p[1] - r.y0).abs(),
        (p[0] - r.x1).abs(),
        (p[1] - r.y1).abs(),
        (p[0] - r.x0).abs(),
    ];
    let mut e = 0;
    for i in 1..4 {
        if d[i] < d[e] {
            e = i;
        }
    }
    e
}

/// The nearest point of the closed polygon `hull`'s boundary to `p`.
fn nearest_on_hull(hull: &[[f64; 2]], p: [f64; 2]) -> [f64; 2] {
    let m = hull.len();
    let mut best = hull[0];
    for i in 0..m {
        let q = crate::world::polygon::segment_closest(hull[i], hull[(i + 1) % m], p);
        if dist2(q, p) < dist2(best, p) {
            best = q;
        }
    }
    best
}

impl Problem for PathProblem {
    fn dim(&self) -> usize {
        2 * self.waypoints
    }
    fn lower(&self) -> &[f64] {
        &self.lower
    }
    fn upper(&self) -> &[f64] {
        &self.upper
    }
    #[inline]
    fn cost(&self, x: &[f64]) -> f64 {
        let mut buf = [[0.0; 2]; MAX_POINTS];
        let n = self.decode_into(x, &mut buf);
        self.polyline_cost(&buf[..n])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::Scenario;

    fn problem() -> PathProblem {
        let s = Scenario::builtin("case1").unwrap();
        let obs = Obstacles::new(&s, 2.0).unwrap();
        PathProblem::new(
            obs,
            [s.start[0], s.start[1]],
            [s.target[0], s.target[1]],
            9,
            1.0,
            100.0,
            false,
        )
        .unwrap()
    }

    #[test]
    fn decode_sorts_and_cost_matches_obstacles() {
        let p = problem();
        let mut x = vec![0.0; 18];
        for i in 0..9 {
            x[2 * i] = 1.0 - (i as f64 + 1.0) / 10.0; // reversed order of s
            x[2 * i + 1] = if i % 2 == 0 { 10.0 } else { -10.0 };
        }
        let pts = p.decode(&x);
        assert_eq!(pts.len(), 11);
        assert_eq!(pts[0], p.start);
        assert_eq!(pts[10], p.target);
        let proj = |q: [f64; 2]| (q[0] - p.start[0]) * p.dir[0] + (q[1] - p.start[1]) * p.dir[1];
        for w in pts.windows(2) {
            assert!(proj(w[0]) <= proj(w[1]) + 1e-9);
        }
        let want =
            crate::world::geometry::polyline_length(&pts) + 100.0 * p.obstacles.length_inside(&pts);
        assert!((p.cost(&x) - want).abs() < 1e-9 * want);
        assert!(p.obstacles.length_inside(&pts) > 0.0);
    }

    #[test]
    fn repair_detours_around_a_crossed_footprint() {
        let s = Scenario::builtin("case1").unwrap();
        let obs = Obstacles::new(&s, 2.0).unwrap();
        let p = PathProblem::new(
            obs,
            [s.start[0], s.start[1]],
            [s.target[0], s.target[1]],
            3,
            0.3,
            100.0,
            true,
        )
        .unwrap();
        // the straight line crosses several footprints; decoded, it goes around them
        let x = [1.0 / 6.0, 0.0, 0.5, 0.0, 5.0 / 6.0, 0.0];
        let pts = p.decode(&x);
        assert!(pts.len() > 5, "{pts:?}");
        assert!(p.obstacles.length_inside(&pts) < 1e-9, "{pts:?}");
        assert!((p.cost(&x) - crate::world::geometry::polyline_length(&pts)).abs() < 1e-9);
        // edges: bottom, right, top, left
        let r = Rect::new(0.0, 0.0, 10.0, 10.0);
        assert_eq!(
            [
                edge_of(&r, [5.0, 0.0]),
                edge_of(&r, [10.0, 5.0]),
                edge_of(&r, [5.0, 10.0]),
                edge_of(&r, [0.0, 5.0])
            ],
            [0, 1, 2, 3]
        );
    }

    #[test]
    fn outside_area_is_penalised() {
        let p = problem();
        let inside = p.polyline_cost(&[p.start, [100.0, 190.0], p.target]);
        let outside = p.polyline_cost(&[p.start, [100.0, 210.0], p.target]);
        assert!(outside > inside + 100.0 * 10.0 - 1e-6);
    }
}

#[cfg(test)]
#[path = "first_crossed_tests.rs"]
mod first_crossed_tests;
