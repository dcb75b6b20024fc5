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
use crate::world::grid::CellGrid;
use crate::world::polygon::GrownPolygon;
use crate::world::visibility::{Graph, Query, lazy_search_capped};
use std::sync::{Arc, Mutex, OnceLock, Weak};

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
    /// Every obstacle by its bounding box: ids `0..rects.len()` are the boxes, then the
    /// polygons.
    grid: CellGrid,
    /// The search's corners and shadows, built by the first search.
    graph: OnceLock<Graph>,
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
        let shaped: Vec<_> = scenario
            .buildings
            .iter()
            .filter(reaches)
            .filter_map(|b| b.polygon.as_ref())
            .collect();
        // each footprint grown on its own, across the pool for a large map, in order
        let polys = super::visibility::par_map(&shaped, |_, v| GrownPolygon::new(v, clearance_m));
        let bmin = scenario.bounds.min;
        let bmax = scenario.bounds.max;
        Ok(Obstacles::from_parts(
            rects,
            polys,
            Rect::new(bmin[0], bmin[1], bmax[0], bmax[1]),
            clearance_m,
        ))
    }

    /// The obstacles of grown boxes and polygons in `area`, indexed.
    pub fn from_parts(
        rects: Vec<Rect>,
        polys: Vec<GrownPolygon>,
        area: Rect,
        clearance_m: f64,
    ) -> Self {
        let boxes: Vec<Rect> = rects
            .iter()
            .copied()
            .chain(polys.iter().map(|g| g.bbox))
            .collect();
        // At most OBSTACLE_CELLS_PER_ITEM cells per obstacle: the lazy search walks empty
        // cells one by one, so a few obstacles over a district (the sensed pilot's seen map)
        // need large cells; a city's buildings are far denser than that bound.
        let cell = CellGrid::cell_size_at_most(&area, &boxes, OBSTACLE_CELLS_PER_ITEM);
        let grid = CellGrid::new(&area, cell, &boxes);
        Obstacles {
            rects,
            polys,
            area,
            clearance_m,
            grid,
            graph: OnceLock::new(),
        }
    }

    /// The corners and shadows of the lazy search, built on first use.
    pub(crate) fn graph(&self) -> &Graph {
        self.graph.get_or_init(|| Graph::new(self))
    }

    /// Whether a search has built the lazy search's corners and shapes yet (a first search on
    /// a large map pays for them; [`shared_obstacles`] keeps them).
    pub fn graph_built(&self) -> bool {
        self.graph.get().is_some()
    }

    /// The grid that indexes the obstacles.
    pub fn grid(&self) -> &CellGrid {
        &self.grid
    }

    #[inline(always)]
    fn item_crosses(&self, id: u32, a: [f64; 2], b: [f64; 2]) -> bool {
        let i = id as usize;
        match self.rects.get(i) {
            Some(r) => r.segment_crosses(a, b),
            None => self.polys[i - self.rects.len()].segment_crosses(a, b),
        }
    }

    #[inline(always)]
    fn item_contains(&self, id: u32, p: [f64; 2]) -> bool {
        let i = id as usize;
        match self.rects.get(i) {
            Some(r) => r.contains_strict(p),
            None => self.polys[i - self.rects.len()].contains_strict(p),
        }
    }

    /// Whether the point is strictly inside a grown obstacle or outside the area.
    pub fn blocked(&self, p: [f64; 2]) -> bool {
        p[0] < self.area.x0
            || p[0] > self.area.x1
            || p[1] < self.area.y0
            || p[1] > self.area.y1
            || self.grid.at(p).iter().any(|&id| self.item_contains(id, p))
    }

    /// [`Obstacles::blocked`] without testing obstacle `id` (a corner of a convex obstacle is
    /// never strictly inside it).
    pub(crate) fn blocked_except(&self, p: [f64; 2], id: u32) -> bool {
        p[0] < self.area.x0
            || p[0] > self.area.x1
            || p[1] < self.area.y0
            || p[1] > self.area.y1
            || self
                .grid
                .at(p)
                .iter()
                .any(|&i| i != id && self.item_contains(i, p))
    }

    /// Calls `f` once on every obstacle id whose grid cells the segment touches (a superset of
    /// those whose bounding box it meets), in increasing id order: the boxes first, then the
    /// polygons, as a loop over all of them would. No allocation below 256 ids.
    #[inline]
    pub fn near_segment(&self, a: [f64; 2], b: [f64; 2], mut f: impl FnMut(u32)) {
        let mut buf = [0u32; 256];
        let mut n = 0usize;
        let mut spill: Vec<u32> = Vec::new();
        self.grid.segment_any(a, b, |id| {
            if n < buf.len() {
                buf[n] = id;
                n += 1;
            } else {
                spill.push(id);
            }
            false
        });
        if spill.is_empty() {
            let ids = &mut buf[..n];
            ids.sort_unstable();
            let mut last = u32::MAX;
            for &id in ids.iter() {
                if id != last {
                    f(id);
                    last = id;
                }
            }
        } else {
            spill.extend_from_slice(&buf);
            spill.sort_unstable();
            spill.dedup();
            spill.into_iter().for_each(f);
        }
    }

    /// The obstacle ids near point `p` (its grid cell), in increasing id order after sorting by
    /// the caller's test: every obstacle holding `p` strictly inside is among them.
    #[inline]
    pub fn near_point(&self, p: [f64; 2]) -> &[u32] {
        self.grid.at(p)
    }

    /// Whether the segment stays out of every grown obstacle's interior: the obstacles of the
    /// grid cells it touches, nearest first, until one is crossed.
    #[inline]
    pub fn segment_free(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        !self
            .grid
            .segment_any(a, b, |id| self.item_crosses(id, a, b))
    }

    /// Whether the segment stays out of every grown obstacle's interior, testing every obstacle
    /// (no index): the reference [`Obstacles::segment_free`] is checked against.
    pub fn segment_free_all(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        self.rects.iter().all(|r| !r.segment_crosses(a, b))
            && self.polys.iter().all(|g| !g.segment_crosses(a, b))
    }

    /// Total length of the path's parts inside grown obstacles, m.
    pub fn length_inside(&self, path: &[[f64; 2]]) -> f64 {
        // summed as a loop over every obstacle sums it (boxes, then polygons, per leg): the
        // obstacles away from a leg add exactly zero
        path.windows(2)
            .map(|w| {
                let (mut rect, mut poly) = (0.0, 0.0);
                self.near_segment(w[0], w[1], |id| {
                    let i = id as usize;
                    match self.rects.get(i) {
                        Some(r) => rect += r.length_inside(w[0], w[1]),
                        None => poly += self.polys[i - self.rects.len()].length_inside(w[0], w[1]),
                    }
                });
                rect + poly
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
pub(crate) struct Item {
    pub(crate) f: f64,
    pub(crate) node: usize,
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

fn check_ends(obstacles: &Obstacles, start: [f64; 2], target: [f64; 2]) -> Result<()> {
    for (name, p) in [("start", start), ("target", target)] {
        if obstacles.blocked(p) {
            return Err(Error::Plan(format!(
                "the {name} {p:?} lies inside a footprint grown by the clearance {} m, or outside the bounds",
                obstacles.clearance_m
            )));
        }
    }
    Ok(())
}

/// The exact shortest path from `start` to `target` among `obstacles`: A* over the reduced
/// visibility graph, its edges found lazily around the expanded nodes through the grid
/// (src/world/visibility.rs, docs/scale.md). `Err(Error::Plan)` when an end is blocked or the
/// target is unreachable.
pub fn shortest_path(
    obstacles: &Obstacles,
    start: [f64; 2],
    target: [f64; 2],
) -> Result<ShortestPath> {
    check_ends(obstacles, start, target)?;
    // a first path, found greedily from both ends in turn (or the answer that there is none),
    // bounds the exact search: what could only lead to a longer path is never looked at
    let Some((_, first)) = first_path(obstacles, start, target, FIRST_PATH_GREED) else {
        return Err(unreachable(obstacles, start, target));
    };
    let bound = first * (1.0 + 1e-9) + 1e-9;
    let query = Query {
        bound,
        ..Query::default()
    };
    let found = lazy_search_capped(obstacles, start, target, &query, &mut 0)
        .flatten()
        // the bound holds a path, so the bounded taut search finds the optimum; should the
        // segment tests' rounding have refused every taut path, the search that keeps every
        // tangent continuation still finds one
        .or_else(|| {
            let every = Query {
                taut: false,
                ..Query::default()
            };
            lazy_search_capped(obstacles, start, target, &every, &mut 0).flatten()
        });
    match found {
        Some((waypoints, length_m)) => Ok(ShortestPath {
            waypoints,
            length_m,
        }),
        None => Err(unreachable(obstacles, start, target)),
    }
}

/// How greedily [`shortest_path`]'s first path is found: more expands fewer corners, less
/// gives a shorter first path and so a tighter bound (on the tiled town of 20,000 buildings,
/// 2-8% above the optimum at 1.3, 7-29% at 2).
const FIRST_PATH_GREED: f64 = 1.3;

/// Some collision-free path from `a` to `b` (both unblocked), found by the lazy search led
/// by `greed` times the distance to the target, from both ends in turn, each search capped
/// and the cap growing fourfold a turn: an end in a pocket (a courtyard, a corner cut off)
/// is exhausted from inside long before a search from outside has explored the rest of the
/// map. `None` when the target is unreachable.
fn first_path(
    obstacles: &Obstacles,
    a: [f64; 2],
    b: [f64; 2],
    greed: f64,
) -> Option<(Vec<[f64; 2]>, f64)> {
    // a free straight segment is a path (the search's first expansion would find it, after
    // sweeping every cell around the start)
    if obstacles.segment_free(a, b) {
        return Some((vec![a, b], dist2(a, b)));
    }
    let mut cap = REACHABLE_FIRST_CAP;
    loop {
        // either answer is the answer (a path is one both ways)
        for (from, to) in [(a, b), (b, a)] {
            let query = Query {
                greed,
                cap: Some(cap),
                ..Query::default()
            };
            let found = lazy_search_capped(obstacles, from, to, &query, &mut 0);
            if let Some(path) = found {
                return path.map(|(mut p, l)| {
                    if from != a {
                        p.reverse();
                    }
                    (p, l)
                });
            }
        }
        cap = cap.saturating_mul(4);
    }
}

/// The shortest taut path from `start` to `target` among `obstacles` that bends only at the
/// corners within `half_width_m` of the polyline `guide` (a corridor around it; its legs are
/// tested exactly against every obstacle and may leave the corridor; taut: it bends at a
/// corner only around the corner's own obstacle, as every shortest path does), and the exact
/// segment tests it took. `None` when an end is blocked or the corridor's corners do not join the
/// ends, or when every such path is longer than `bound_m` (infinite: any path; a finite bound
/// prunes what could only lead to a longer path). With a corridor that holds every corner it
/// is [`shortest_path`]; a narrow one costs only the corners near the guide. The hybrid
/// planner's corridor search (`PlanOptions::corridor_m`, docs/scale.md) refines its path
/// with it.
pub fn shortest_path_within(
    obstacles: &Obstacles,
    start: [f64; 2],
    target: [f64; 2],
    guide: &[[f64; 2]],
    half_width_m: f64,
    bound_m: f64,
) -> (Option<ShortestPath>, usize) {
    let mut tests = 0;
    if obstacles.blocked(start) || obstacles.blocked(target) {
        return (None, tests);
    }
    let mask = super::visibility::corridor_cells(obstacles.grid(), guide, half_width_m);
    let query = Query {
        allow: Some(&mask),
        bound: bound_m,
        ..Query::default()
    };
    let found = lazy_search_capped(obstacles, start, target, &query, &mut tests).flatten();
    (
        found.map(|(waypoints, length_m)| ShortestPath {
            waypoints,
            length_m,
        }),
        tests,
    )
}

/// Whether a collision-free path joins `start` and `target` among `obstacles` (both ends
/// unblocked): the lazy search led greedily by the distance to the target, so that it reaches
/// it after few expansions; the same answer as [`shortest_path`]'s `is_ok`, much faster on a
/// large map.
pub fn reachable(obstacles: &Obstacles, start: [f64; 2], target: [f64; 2]) -> bool {
    if obstacles.blocked(start) || obstacles.blocked(target) {
        return false;
    }
    first_path(obstacles, start, target, REACHABLE_GREED).is_some()
}

/// How greedily [`reachable`] searches (see [`first_path`]).
const REACHABLE_GREED: f64 = 8.0;

/// [`first_path`]'s first cap on a search's node expansions (then four times more each turn).
const REACHABLE_FIRST_CAP: usize = 64;

/// Whether `scenario`'s target is reachable from its start under `clearance_m`.
pub fn scenario_reachable(scenario: &Scenario, clearance_m: f64) -> Result<bool> {
    let obs = Obstacles::new(scenario, clearance_m)?;
    Ok(reachable(
        &obs,
        [scenario.start[0], scenario.start[1]],
        [scenario.target[0], scenario.target[1]],
    ))
}

fn unreachable(obstacles: &Obstacles, start: [f64; 2], target: [f64; 2]) -> Error {
    Error::Plan(format!(
        "no collision-free path from {start:?} to {target:?} with clearance {} m",
        obstacles.clearance_m
    ))
}

/// The exact shortest path from `start` to `target` among `obstacles`, the reference the lazy
/// search is checked against: A* over the whole visibility graph of every usable corner,
/// each expansion testing every other node against every obstacle (no index, no tangent
/// rule). `Err(Error::Plan)` when an end is blocked or the target is unreachable. Quadratic
/// in the corners at best; use [`shortest_path`].
pub fn shortest_path_reference(
    obstacles: &Obstacles,
    start: [f64; 2],
    target: [f64; 2],
) -> Result<ShortestPath> {
    check_ends(obstacles, start, target)?;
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
            if d < g[v] && obstacles.segment_free_all(nodes[u], nodes[v]) {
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
        return Err(unreachable(obstacles, start, target));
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

/// The most grid cells [`Obstacles`] makes per obstacle.
pub const OBSTACLE_CELLS_PER_ITEM: f64 = 64.0;

/// How many obstacle sets [`shared_obstacles`] keeps.
const SHARED_OBSTACLES: usize = 2;

/// A kept obstacle set: the scenario it was built for, its map's fingerprint, the clearance.
type Kept = (Weak<Scenario>, u64, u64, Arc<Obstacles>);

static SHARED: Mutex<Vec<Kept>> = Mutex::new(Vec::new());

/// The clearance under which the loaders (the procedural city's draw, the import's pick of
/// ends) check that start and target are connected, m: the planners' default, so that the
/// obstacles they build serve the first query ([`offer_obstacles`]).
pub(crate) const LOAD_CHECK_CLEARANCE_M: f64 = 2.0;

/// The obstacles a loader built to check its ends ([`offer_obstacles`]), with the scenario
/// they were built for: one slot, claimed by the first scenario of the same map that asks
/// [`shared_obstacles`] under that clearance, else replaced by the next loader's.
type Offered = (Arc<Scenario>, u64, u64, Arc<Obstacles>);

static OFFERED: Mutex<Option<Offered>> = Mutex::new(None);

/// Offers obstacles just built for `scenario` (a loader's check of its start and target:
/// the city's, the imported map's) to the next [`shared_obstacles`] of the same map, so that
/// the first optimum or plan after loading a large map pays for its search only, not for
/// building the obstacles again. Replaces the last offer.
pub(crate) fn offer_obstacles(scenario: Scenario, clearance_m: f64, obstacles: Arc<Obstacles>) {
    let print = map_fingerprint(&scenario);
    let offer = (Arc::new(scenario), print, clearance_m.to_bits(), obstacles);
    let old = OFFERED
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .replace(offer);
    // freed outside the lock (a large map's obstacles take a while)
    drop(old);
}

/// Drops the offered obstacles, if any: a loader withdraws the last offer before building its
/// own, so that two maps' obstacles are not held at once for its sake.
pub(crate) fn withdraw_offer() {
    let old = OFFERED.lock().unwrap_or_else(|e| e.into_inner()).take();
    drop(old);
}

/// The offered obstacles when they are `scenario`'s map's under clearance `key`: taken out of
/// the slot.
fn claim_offered(scenario: &Scenario, print: u64, key: u64) -> Option<Arc<Obstacles>> {
    let mut slot = OFFERED.lock().unwrap_or_else(|e| e.into_inner());
    let fits = slot
        .as_ref()
        .is_some_and(|(s, f, c, _)| *c == key && *f == print && same_map(s, scenario));
    let taken = if fits { slot.take() } else { None };
    drop(slot);
    // the scenario the offer was built for is freed outside the lock
    taken.map(|(_, _, _, o)| o)
}

/// FNV-1a over what the obstacles depend on: the buildings, the bounds' plane and the cruise
/// altitude (not the ends).
fn map_fingerprint(s: &Scenario) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: f64| {
        h ^= x.to_bits();
        h = h.wrapping_mul(0x0100_0000_01b3);
    };
    eat(s.cruise_altitude_m);
    for v in [s.bounds.min, s.bounds.max] {
        v.iter().for_each(|&x| eat(x));
    }
    for b in &s.buildings {
        for x in [b.x0, b.y0, b.x1, b.y1, b.height_m, b.base_m] {
            eat(x);
        }
        if let Some(p) = &b.polygon {
            eat(p.len() as f64);
            p.iter().for_each(|q| {
                eat(q[0]);
                eat(q[1]);
            });
        }
    }
    h
}

fn same_map(a: &Scenario, b: &Scenario) -> bool {
    a.cruise_altitude_m == b.cruise_altitude_m
        && a.bounds.min[..2] == b.bounds.min[..2]
        && a.bounds.max[..2] == b.bounds.max[..2]
        && a.buildings == b.buildings
}

/// The obstacles of `scenario` under `clearance_m`, built once and kept for the last
/// two maps and clearances asked: a scenario with the same buildings, bounds
/// and cruise altitude (another pair of ends on the same map, say) shares them, with the lazy
/// search's graph once a search has built it. A repeated query on a large map then costs only
/// its search (docs/scale.md). The map is recognised by a fingerprint, then compared whole; a
/// set is dropped with the last scenario it was built for.
pub fn shared_obstacles(scenario: &Arc<Scenario>, clearance_m: f64) -> Result<Arc<Obstacles>> {
    let key = clearance_m.to_bits();
    let print = map_fingerprint(scenario);
    let hit = {
        let kept = SHARED.lock().unwrap_or_else(|e| e.into_inner());
        kept.iter()
            .find(|(w, f, c, _)| {
                *c == key
                    && *f == print
                    && w.upgrade()
                        .is_some_and(|s| Arc::ptr_eq(&s, scenario) || same_map(&s, scenario))
            })
            .map(|(_, _, _, o)| o.clone())
    };
    if let Some(o) = hit {
        // an offer of a map already kept (the same map loaded again) is not needed
        drop(claim_offered(scenario, print, key));
        return Ok(o);
    }
    let built = match claim_offered(scenario, print, key) {
        Some(o) => o,
        None => Arc::new(Obstacles::new(scenario, clearance_m)?),
    };
    let mut kept = SHARED.lock().unwrap_or_else(|e| e.into_inner());
    kept.retain(|(w, _, _, _)| w.strong_count() > 0);
    if kept.len() >= SHARED_OBSTACLES {
        kept.remove(0);
    }
    kept.push((Arc::downgrade(scenario), print, key, built.clone()));
    Ok(built)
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
