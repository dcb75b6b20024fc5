//! The exact shortest path in the plane of flight under a clearance: a visibility graph over
//! the corners of the footprints grown by the clearance (docs/scenarios.md), searched with A*.
//!
//! A shortest path among disjoint or overlapping obstacles bends only at their convex corners,
//! so the graph over start, target and every grown corner (a box's four, a polygon's mitre and
//! bevel points, [`GrownPolygon`]) that lies outside all other grown footprints (and inside the
//! bounds) contains it. An edge exists when the segment does not pass
//! through the open interior of any grown box; running along an edge is allowed (the boundary
//! of a grown box is at exactly the clearance).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::error::{Error, Result};
use crate::world::Scenario;
use crate::world::geometry::{Rect, dist2};
use crate::world::polygon::GrownPolygon;

/// The obstacles of a scenario in the plane of flight: the footprints that reach the cruise
/// altitude (height plus clearance above it), grown by the clearance, and the flight area.
#[derive(Debug, Clone)]
pub struct Obstacles {
    /// The box footprints, grown.
    pub rects: Vec<Rect>,
    /// The polygon footprints, grown (docs/scenarios.md's corner rule).
    pub polys: Vec<GrownPolygon>,
    pub area: Rect,
    pub clearance_m: f64,
}

impl Obstacles {
    /// The grown obstacles of `scenario` for a clearance `clearance_m` (>= 0).
    pub fn new(scenario: &Scenario, clearance_m: f64) -> Result<Self> {
        if !(clearance_m.is_finite() && clearance_m >= 0.0) {
            return Err(Error::Config(format!(
                "clearance must be a finite number >= 0 m, got {clearance_m}"
            )));
        }
        let alt = scenario.cruise_altitude_m;
        let reaches = |b: &&crate::world::Building| {
            b.height_m + clearance_m > alt && b.base_m - clearance_m < alt
        };
        let rects = scenario
            .buildings
            .iter()
            .filter(|b| b.polygon.is_none())
            .filter(reaches)
            .map(|b| b.footprint().grown(clearance_m))
            .collect();
        let polys = scenario
            .buildings
            .iter()
            .filter(reaches)
            .filter_map(|b| {
                b.polygon
                    .as_ref()
                    .map(|v| GrownPolygon::new(v, clearance_m))
            })
            .collect();
        let bmin = scenario.bounds.min;
        let bmax = scenario.bounds.max;
        Ok(Obstacles {
            rects,
            polys,
            area: Rect::new(bmin[0], bmin[1], bmax[0], bmax[1]),
            clearance_m,
        })
    }

    /// Whether the point is strictly inside a grown obstacle or outside the area.
    pub fn blocked(&self, p: [f64; 2]) -> bool {
        p[0] < self.area.x0
            || p[0] > self.area.x1
            || p[1] < self.area.y0
            || p[1] > self.area.y1
            || self.rects.iter().any(|r| r.contains_strict(p))
            || self.polys.iter().any(|g| g.contains_strict(p))
    }

    /// Whether the segment stays out of every grown obstacle's interior.
    // a plain loop, always inlined: the visibility search calls it in its inner loop, and LLVM
    // left `iter().any` out of line once this file moved to its own codegen unit (12% more
    // instructions per city reset under callgrind)
    #[inline(always)]
    pub fn segment_free(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        for r in &self.rects {
            if r.segment_crosses(a, b) {
                return false;
            }
        }
        for g in &self.polys {
            if g.segment_crosses(a, b) {
                return false;
            }
        }
        true
    }

    /// Total length of the path's parts inside grown obstacles, m.
    pub fn length_inside(&self, path: &[[f64; 2]]) -> f64 {
        path.windows(2)
            .map(|w| {
                self.rects
                    .iter()
                    .map(|r| r.length_inside(w[0], w[1]))
                    .sum::<f64>()
                    + self
                        .polys
                        .iter()
                        .map(|g| g.length_inside(w[0], w[1]))
                        .sum::<f64>()
            })
            .sum()
    }

    /// Whether a whole polyline is collision-free (exact segment-against-box tests) and
    /// inside the area.
    pub fn path_free(&self, path: &[[f64; 2]]) -> bool {
        path.iter().all(|p| !self.blocked(*p))
            && path.windows(2).all(|w| self.segment_free(w[0], w[1]))
    }
}

/// The exact shortest path.
#[derive(Debug, Clone, PartialEq)]
pub struct ShortestPath {
    /// From start to target, both included.
    pub waypoints: Vec<[f64; 2]>,
    pub length_m: f64,
}

#[derive(Copy, Clone, PartialEq)]
struct Item {
    f: f64,
    node: usize,
}
impl Eq for Item {}
impl Ord for Item {
    fn cmp(&self, o: &Self) -> Ordering {
        o.f.partial_cmp(&self.f)
            .unwrap_or(Ordering::Equal)
            .then_with(|| o.node.cmp(&self.node))
    }
}
impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// The exact shortest path from `start` to `target` among `obstacles` (A* over the visibility
/// graph, edges tested lazily). `Err(Error::Plan)` when an end is blocked or the target is
/// unreachable.
pub fn shortest_path(
    obstacles: &Obstacles,
    start: [f64; 2],
    target: [f64; 2],
) -> Result<ShortestPath> {
    for (name, p) in [("start", start), ("target", target)] {
        if obstacles.blocked(p) {
            return Err(Error::Plan(format!(
                "the {name} {p:?} lies inside a footprint grown by the clearance {} m, or outside the bounds",
                obstacles.clearance_m
            )));
        }
    }
    let mut nodes = vec![start, target];
    for r in &obstacles.rects {
        for c in r.corners() {
            if !obstacles.blocked(c) {
                nodes.push(c);
            }
        }
    }
    for g in &obstacles.polys {
        for &c in &g.corners {
            if !obstacles.blocked(c) {
                nodes.push(c);
            }
        }
    }
    let n = nodes.len();
    let mut g = vec![f64::INFINITY; n];
    let mut prev = vec![usize::MAX; n];
    let mut closed = vec![false; n];
    let mut heap = BinaryHeap::new();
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
        for v in 1..n {
            if closed[v] || v == u {
                continue;
            }
            let d = g[u] + dist2(nodes[u], nodes[v]);
            if d < g[v] && obstacles.segment_free(nodes[u], nodes[v]) {
                g[v] = d;
                prev[v] = u;
                heap.push(Item {
                    f: d + dist2(nodes[v], target),
                    node: v,
                });
            }
        }
    }
    if !g[1].is_finite() {
        return Err(Error::Plan(format!(
            "no collision-free path from {start:?} to {target:?} with clearance {} m",
            obstacles.clearance_m
        )));
    }
    let mut path = vec![target];
    let mut v = 1;
    while v != 0 {
        v = prev[v];
        path.push(nodes[v]);
    }
    path.reverse();
    Ok(ShortestPath {
        waypoints: path,
        length_m: g[1],
    })
}

/// The exact shortest path of a scenario in the plane of flight under `clearance_m`.
pub fn scenario_shortest_path(scenario: &Scenario, clearance_m: f64) -> Result<ShortestPath> {
    let obs = Obstacles::new(scenario, clearance_m)?;
    shortest_path(
        &obs,
        [scenario.start[0], scenario.start[1]],
        [scenario.target[0], scenario.target[1]],
    )
}
