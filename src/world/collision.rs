//! The collision world: buildings as static shapes of rapier3d's geometry library, parry
//! (a box as a cuboid, a polygon prism as a convex polyhedron or a compound of convex prisms,
//! docs/scenarios.md), the drone's ball swept against them every physics step (parry's shape
//! cast, so no speed tunnels through a wall), and ray casts for the range sensor.
//!
//! rapier3d 0.36 works in f32 with glam-style types; the conversion from the core's f64
//! stays in this file. f32 resolves 3e-5 m at 300 m, well inside the 1 mm the sensor promises.
//!
//! The candidates of every query come from one uniform grid over the buildings' footprints
//! ([`CellGrid`], the index the planners use), not from rapier's broad phase; each candidate
//! is then asked exactly as rapier's query pipeline asks a collider (the same pose, the same
//! parry call), so a hit is parry's own answer. A polygon's parry shape is built the first time
//! a query reaches it and kept for the world's life (shared by every env of the scenario, the
//! same shape whichever thread builds it): a district of tens of thousands of buildings costs
//! what its footprints cost, not what their polyhedra would, until a drone flies near them
//! (docs/scale.md).
//!
//! The env's hot path goes through a [`Nearby`] cache: the buildings around the drone, found
//! by one grid query and reused while the drone stays within [`NEARBY_MARGIN_M`] of
//! where it was made. With it the range scan is an exact f64 slab test against the few boxes
//! in range, and the swept ball is first tested conservatively against the boxes' AABBs: only a
//! step that comes within [`SWEEP_SLACK_M`] of a box asks parry's shape cast, so every hit is
//! still parry's.
//!
//! Departure from a plain parry ray cast per ray (docs/scenarios.md): the env's rays are
//! cast by that f64 slab test against the candidates the grid gives, for speed
//! (the batch's step rate); [`World::lidar_scan_rapier`] keeps the parry scan, used as the
//! fallback and as the reference the tests compare against (tests/world.rs).

use std::sync::atomic::{AtomicU64, Ordering};

use rapier3d::parry::query::{
    DefaultQueryDispatcher, QueryDispatcher, RayCast, ShapeCastHit, ShapeCastOptions,
};
use rapier3d::prelude::*;

use std::sync::{Arc, OnceLock};

use super::geometry::Rect;
use super::grid::CellGrid;
use super::polygon;
use super::scenario::Scenario;

/// How far the drone may move from where its [`Nearby`] cache was made before it is made
/// again, m (each axis).
pub const NEARBY_MARGIN_M: f64 = 2.0;

/// The conservative swept-ball test grows the ball by this much (plus 1e-6 of the largest
/// coordinate) before it decides that rapier need not be asked, m: far more than rapier's f32
/// rounding.
pub const SWEEP_SLACK_M: f64 = 0.01;

/// A building's box in f64, world frame, m.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Box3 {
    lo: [f64; 3],
    hi: [f64; 3],
}

impl Box3 {
    /// Whether the closed boxes overlap.
    #[inline]
    fn overlaps(&self, lo: &[f64; 3], hi: &[f64; 3]) -> bool {
        self.lo[0] <= hi[0]
            && self.hi[0] >= lo[0]
            && self.lo[1] <= hi[1]
            && self.hi[1] >= lo[1]
            && self.lo[2] <= hi[2]
            && self.hi[2] >= lo[2]
    }
}

/// Each [`World`] gets its own id, so a [`Nearby`] made for one world is never used on another.
static NEXT_WORLD_ID: AtomicU64 = AtomicU64::new(1);

/// The buildings near a point, per env: every building whose box overlaps `region`, reused
/// until a query needs more than `region` holds. A cache only (its default is empty and
/// belongs to no world); nothing is allocated once its lists have grown.
#[derive(Debug, Clone, Default)]
pub struct Nearby {
    /// Id of the world the lists belong to (0: none).
    world_id: u64,
    /// The box of space, m, for which `candidates` holds every overlapping building.
    region_lo: [f64; 3],
    region_hi: [f64; 3],
    /// The largest reach asked so far, m: a rebuilt region reaches this plus the margin.
    reach_m: f64,
    candidates: Vec<u32>,
}

thread_local! {
    /// Scan scratch: the boxes in range of one scan, relative to its origin (x0, x1, y0, y1).
    /// One per thread, not per env (it lives only during a scan): the envs' memory stays within
    /// the batch's 2 KiB per env in dense cities, and nothing is allocated once it has grown.
    static ACTIVE: std::cell::RefCell<Vec<[f64; 4]>> = const { std::cell::RefCell::new(Vec::new()) };
    /// Scan scratch for polygon footprints in range: building index and whether the origin is
    /// inside the footprint.
    static ACTIVE_POLY: std::cell::RefCell<Vec<(u32, bool)>> = const { std::cell::RefCell::new(Vec::new()) };
}

impl Nearby {
    /// Heap bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.candidates.capacity() * std::mem::size_of::<u32>()
    }

    /// Forgets the lists (the next query makes them again).
    pub fn clear(&mut self) {
        self.world_id = 0;
        self.candidates.clear();
    }

    #[inline]
    fn covers(&self, world: &World, lo: &[f64; 3], hi: &[f64; 3]) -> bool {
        self.world_id == world.id
            && lo[0] >= self.region_lo[0]
            && lo[1] >= self.region_lo[1]
            && lo[2] >= self.region_lo[2]
            && hi[0] <= self.region_hi[0]
            && hi[1] <= self.region_hi[1]
            && hi[2] <= self.region_hi[2]
    }

    /// Makes sure the lists hold every building overlapping `[lo, hi]` (finite, within
    /// `reach_m` of `centre` on each axis): rebuilt around `centre` when they do not. Returns
    /// false when even the rebuilt lists do not cover it (a move longer than the margin).
    #[inline]
    fn ensure(
        &mut self,
        world: &World,
        centre: [f64; 3],
        reach_m: f64,
        lo: &[f64; 3],
        hi: &[f64; 3],
    ) -> bool {
        if self.covers(world, lo, hi) {
            return true;
        }
        self.rebuild(world, centre, reach_m);
        self.covers(world, lo, hi)
    }

    #[cold]
    fn rebuild(&mut self, world: &World, centre: [f64; 3], reach_m: f64) {
        if self.world_id != world.id {
            self.reach_m = 0.0;
        }
        self.reach_m = self.reach_m.max(reach_m);
        let half = self.reach_m + NEARBY_MARGIN_M;
        self.region_lo = centre.map(|c| c - half);
        self.region_hi = centre.map(|c| c + half);
        self.world_id = world.id;
        self.candidates.clear();
        let (lo, hi) = (self.region_lo, self.region_hi);
        world.candidates_2d(lo[0], lo[1], hi[0], hi[1], |k| {
            if world.boxes64[k as usize].overlaps(&lo, &hi) {
                self.candidates.push(k);
            }
        });
        // in building order, whatever order the grid gives
        self.candidates.sort_unstable();
    }
}

/// What the drone's ball met during a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Index of the building in the scenario.
    pub building: usize,
    /// Fraction of the step's motion at which contact begins, in [0, 1].
    pub fraction: f64,
}

/// Static buildings on a grid, with their parry shapes, shared read-only by every env of a
/// scenario.
pub struct World {
    ball: Ball,
    radius_m: f64,
    /// World-space box of each building, by building index, for the range scan.
    boxes: Vec<Aabb>,
    /// The same boxes in f64, from the scenario's numbers (a polygon's bounding box).
    boxes64: Vec<Box3>,
    /// The polygon footprints (anticlockwise), by building index; `None` for a box (shared
    /// with the scenario's).
    polygons: Vec<Option<Arc<[[f64; 2]]>>>,
    /// Whether any building is a polygon (the box-only scan skips their list).
    any_polygon: bool,
    /// Each building's pose: the translation to its centre (a box's middle; a polygon's
    /// bounding-box middle at its base), f32 as rapier's collider would hold it.
    poses: Vec<Pose>,
    /// A box's half extents (f32); unused for a polygon.
    halves: Vec<Vector>,
    /// A polygon's parry shape, built on first use ([`prism_shape`]).
    shapes: Vec<OnceLock<SharedShape>>,
    /// Every building by its footprint's box, and the grid cell of its box's low corner (where
    /// a query over several cells counts it once).
    grid: CellGrid,
    first_cell: Vec<(u32, u32)>,
    /// This world's id (see [`Nearby`]).
    id: u64,
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World")
            .field("buildings", &self.boxes64.len())
            .finish()
    }
}

#[inline]
fn v3(p: [f64; 3]) -> Vector {
    Vector::new(p[0] as Real, p[1] as Real, p[2] as Real)
}

impl World {
    /// Indexes `scenario`'s buildings and makes a drone ball of `radius_m`. No polygon's
    /// shape is built yet (see the module docs).
    pub fn new(scenario: &Scenario, radius_m: f64) -> Self {
        let n = scenario.buildings.len();
        let mut boxes = Vec::with_capacity(n);
        let mut boxes64 = Vec::with_capacity(n);
        let mut polygons = Vec::with_capacity(n);
        let mut poses = Vec::with_capacity(n);
        let mut halves = Vec::with_capacity(n);
        let mut footprints = Vec::with_capacity(n);
        for b in &scenario.buildings {
            boxes64.push(Box3 {
                lo: [b.x0, b.y0, b.base_m],
                hi: [b.x1, b.y1, b.height_m],
            });
            footprints.push(Rect::new(b.x0, b.y0, b.x1, b.y1));
            polygons.push(b.polygon.clone());
            let (centre, half) = match &b.polygon {
                None => (
                    [
                        (b.x0 + b.x1) / 2.0,
                        (b.y0 + b.y1) / 2.0,
                        (b.base_m + b.height_m) / 2.0,
                    ],
                    [
                        (b.x1 - b.x0) / 2.0,
                        (b.y1 - b.y0) / 2.0,
                        (b.height_m - b.base_m) / 2.0,
                    ],
                ),
                Some(_) => (
                    [(b.x0 + b.x1) / 2.0, (b.y0 + b.y1) / 2.0, b.base_m],
                    [0.0; 3],
                ),
            };
            let pose = Pose::from_translation(v3(centre));
            let half = Vector::new(half[0] as Real, half[1] as Real, half[2] as Real);
            // the box's AABB as rapier computes a cuboid collider's; a polygon's from its
            // footprint's box (the prism's AABB up to f32 rounding; only the rapier scan reads it)
            boxes.push(match &b.polygon {
                None => Cuboid::new(half).compute_aabb(&pose),
                Some(_) => Aabb::new(v3([b.x0, b.y0, b.base_m]), v3([b.x1, b.y1, b.height_m])),
            });
            poses.push(pose);
            halves.push(half);
        }
        let b = &scenario.bounds;
        let area = Rect::new(b.min[0], b.min[1], b.max[0], b.max[1]);
        let grid = CellGrid::new(&area, CellGrid::cell_size(&area, &footprints), &footprints);
        let first_cell = footprints
            .iter()
            .map(|r| {
                let (ix, iy) = grid.cell_of([r.x0, r.y0]);
                (ix as u32, iy as u32)
            })
            .collect();
        let id = NEXT_WORLD_ID.fetch_add(1, Ordering::Relaxed);
        let any_polygon = polygons.iter().any(|p| p.is_some());
        World {
            ball: Ball::new(radius_m as Real),
            radius_m,
            boxes,
            boxes64,
            shapes: (0..n).map(|_| OnceLock::new()).collect(),
            polygons,
            any_polygon,
            poses,
            halves,
            grid,
            first_cell,
            id,
        }
    }

    /// Calls `f` once on every building whose footprint's box may meet the closed rectangle
    /// `[x0, x1] x [y0, y1]` (all those that do, and others in the same grid cells), in grid
    /// order.
    #[inline]
    fn candidates_2d(&self, x0: f64, y0: f64, x1: f64, y1: f64, mut f: impl FnMut(u32)) {
        let (ix0, iy0) = self.grid.cell_of([x0, y0]);
        let (ix1, iy1) = self.grid.cell_of([x1, y1]);
        for iy in iy0..=iy1 {
            for ix in ix0..=ix1 {
                for &k in self.grid.cell(ix, iy) {
                    // counted in the first cell of the query that holds it
                    let (fx, fy) = self.first_cell[k as usize];
                    if (fx as usize).max(ix0) == ix && (fy as usize).max(iy0) == iy {
                        f(k);
                    }
                }
            }
        }
    }

    /// Building `k`'s parry shape (a polygon's built on first use) and pose.
    #[inline]
    fn with_shape<R>(&self, k: usize, f: impl FnOnce(&dyn Shape, &Pose) -> R) -> R {
        match &self.polygons[k] {
            None => f(&Cuboid::new(self.halves[k]), &self.poses[k]),
            Some(v) => {
                let shape = self.shapes[k].get_or_init(|| {
                    let b = &self.boxes64[k];
                    let centre = [
                        (b.lo[0] + b.hi[0]) / 2.0,
                        (b.lo[1] + b.hi[1]) / 2.0,
                        b.lo[2],
                    ];
                    prism_shape(v, centre, b.hi[2] - b.lo[2])
                });
                f(shape.as_ref(), &self.poses[k])
            }
        }
    }

    /// How many polygon shapes have been built so far (see the module docs).
    pub fn shapes_built(&self) -> usize {
        self.shapes.iter().filter(|s| s.get().is_some()).count()
    }

    /// Number of buildings.
    pub fn len(&self) -> usize {
        self.boxes64.len()
    }

    pub fn is_empty(&self) -> bool {
        self.boxes64.is_empty()
    }

    /// The drone ball's radius, m.
    pub fn radius_m(&self) -> f64 {
        self.radius_m
    }

    /// The first hit of the ball moving from `from` by `motion` among the buildings `ks`
    /// (increasing): each asked as rapier's query pipeline asks a collider (the ball's pose
    /// relative to the building's, parry's shape cast), the earliest contact kept (the lowest
    /// index on a tie).
    #[inline]
    fn cast_ball(
        &self,
        from: [f64; 3],
        motion: [f64; 3],
        ks: impl Iterator<Item = u32>,
    ) -> Option<Hit> {
        let opts = ShapeCastOptions {
            max_time_of_impact: 1.0,
            target_distance: 0.0,
            stop_at_penetration: true,
            compute_impact_geometry_on_penetration: false,
        };
        let pose = Pose::from_translation(v3(from));
        let vel = v3(motion);
        let mut best: Option<(usize, ShapeCastHit)> = None;
        for k in ks {
            let k = k as usize;
            let hit = self.with_shape(k, |shape, at| {
                let o = ShapeCastOptions {
                    max_time_of_impact: best
                        .map_or(opts.max_time_of_impact, |(_, h)| h.time_of_impact),
                    ..opts
                };
                DefaultQueryDispatcher
                    .cast_shapes(
                        &at.inv_mul(&pose),
                        at.rotation.inverse() * vel,
                        shape,
                        &self.ball,
                        o,
                    )
                    .ok()
                    .flatten()
            });
            if let Some(h) = hit
                && best.is_none_or(|(_, b)| h.time_of_impact < b.time_of_impact)
            {
                best = Some((k, h));
            }
        }
        best.map(|(k, h)| Hit {
            building: k,
            fraction: h.time_of_impact as f64,
        })
    }

    /// The buildings whose boxes overlap the ball's swept box from `from` to `to`, grown by
    /// [`SWEEP_SLACK_M`] (and 1e-6 of the largest coordinate) beyond the ball, increasing.
    fn swept_candidates(&self, from: [f64; 3], to: [f64; 3]) -> Vec<u32> {
        let mut lo = [0.0; 3];
        let mut hi = [0.0; 3];
        let mut big = 0.0_f64;
        for i in 0..3 {
            lo[i] = from[i].min(to[i]);
            hi[i] = from[i].max(to[i]);
            big = big.max(lo[i].abs()).max(hi[i].abs());
        }
        let grow = self.radius_m + SWEEP_SLACK_M + 1e-6 * big;
        for i in 0..3 {
            lo[i] -= grow;
            hi[i] += grow;
        }
        let mut out = Vec::new();
        self.candidates_2d(lo[0], lo[1], hi[0], hi[1], |k| {
            if self.boxes64[k as usize].overlaps(&lo, &hi) {
                out.push(k);
            }
        });
        out.sort_unstable();
        out
    }

    /// Sweeps the drone's ball from `from` to `to` (world, m): the first building it touches.
    #[inline]
    pub fn sweep_ball(&self, from: [f64; 3], to: [f64; 3]) -> Option<Hit> {
        let motion = [to[0] - from[0], to[1] - from[1], to[2] - from[2]];
        if !(from.iter().chain(to.iter()).all(|v| v.is_finite())) {
            // no box to bound a non-finite motion: every building
            return self.cast_ball(from, motion, 0..self.len() as u32);
        }
        let ks = self.swept_candidates(from, to);
        self.cast_ball(from, motion, ks.into_iter())
    }

    /// [`World::sweep_ball`] with the buildings near the drone cached in `nearby`: the same
    /// answer, but a step whose ball (grown by [`SWEEP_SLACK_M`]) is clear of every nearby box's
    /// AABB returns `None` without asking rapier.
    #[inline]
    pub fn sweep_ball_near(
        &self,
        from: [f64; 3],
        to: [f64; 3],
        nearby: &mut Nearby,
    ) -> Option<Hit> {
        let mut lo = [0.0; 3];
        let mut hi = [0.0; 3];
        let mut finite = true;
        let mut big = 0.0_f64;
        for i in 0..3 {
            finite &= from[i].is_finite() && to[i].is_finite();
            lo[i] = from[i].min(to[i]);
            hi[i] = from[i].max(to[i]);
            big = big.max(lo[i].abs()).max(hi[i].abs());
        }
        if !finite {
            return self.sweep_ball(from, to);
        }
        let grow = self.radius_m + SWEEP_SLACK_M + 1e-6 * big;
        for i in 0..3 {
            lo[i] -= grow;
            hi[i] += grow;
        }
        if !nearby.ensure(self, from, grow, &lo, &hi) {
            return self.sweep_ball(from, to); // a move longer than the cache's margin
        }
        let boxes = &self.boxes64;
        if nearby
            .candidates
            .iter()
            .any(|&k| boxes[k as usize].overlaps(&lo, &hi))
        {
            let motion = [to[0] - from[0], to[1] - from[1], to[2] - from[2]];
            let ks = nearby
                .candidates
                .iter()
                .copied()
                .filter(|&k| boxes[k as usize].overlaps(&lo, &hi));
            return self.cast_ball(from, motion, ks);
        }
        None
    }

    /// A horizontal range scan at `origin`: ray k points at `yaw + angle_k`, given as
    /// `(cos angle_k, sin angle_k)` in `dirs`; `out[k]` gets the range over `range_m`, in [0, 1].
    ///
    /// The buildings within range come from `nearby` (made again only when the drone has moved
    /// [`NEARBY_MARGIN_M`]; nothing is allocated once its lists have grown); each ray is then
    /// cast against the boxes that reach the ray's height and come within range, with the slab
    /// test of parry's box ray cast done in f64.
    pub fn lidar_scan(
        &self,
        origin: [f64; 3],
        yaw: f64,
        dirs: &[(f64, f64)],
        range_m: f64,
        out: &mut [f32],
        nearby: &mut Nearby,
    ) {
        let r = range_m;
        let lo = [origin[0] - r, origin[1] - r, origin[2]];
        let hi = [origin[0] + r, origin[1] + r, origin[2]];
        let finite = origin.iter().all(|v| v.is_finite()) && yaw.is_finite();
        if !(finite && nearby.ensure(self, origin, r, &lo, &hi)) {
            return self.lidar_scan_rapier(origin, yaw, dirs, range_m, out, &mut Vec::new());
        }
        // the boxes at the ray's height within range, relative to the origin
        if self.any_polygon {
            return self.lidar_scan_polygons(origin, yaw, dirs, range_m, out, nearby);
        }
        ACTIVE.with_borrow_mut(|active| {
            active.clear();
            let (ox, oy, oz) = (origin[0], origin[1], origin[2]);
            for &k in nearby.candidates.iter() {
                if let Some(b) = box_in_reach(&self.boxes64[k as usize], ox, oy, oz, r) {
                    active.push(b);
                }
            }
            if active.is_empty() {
                // every ray at its full range
                let best = r;
                out[..dirs.len()].fill(((best / r) as f32).clamp(0.0, 1.0));
                return;
            }
            let (sy, cy) = yaw.sin_cos();
            for (chunk, o) in dirs.chunks(RAY_LANES).zip(out.chunks_mut(RAY_LANES)) {
                let best = ray_boxes_2d_lanes(active, &lane_directions(chunk, sy, cy), r);
                for (o, b) in o.iter_mut().zip(best) {
                    *o = ((b / r) as f32).clamp(0.0, 1.0);
                }
            }
        });
    }

    /// [`World::lidar_scan`] in a world with polygon footprints: the boxes by the slab test as
    /// before, each polygon in range by the exact ray-edge test of [`polygon::ray_distance`]
    /// (after the slab test of its bounding box), in f64. Kept out of line so that the box-only
    /// scan compiles as before.
    #[inline(never)]
    fn lidar_scan_polygons(
        &self,
        origin: [f64; 3],
        yaw: f64,
        dirs: &[(f64, f64)],
        range_m: f64,
        out: &mut [f32],
        nearby: &mut Nearby,
    ) {
        let r = range_m;
        ACTIVE.with_borrow_mut(|active| {
            ACTIVE_POLY.with_borrow_mut(|polys| {
                active.clear();
                polys.clear();
                let (ox, oy, oz) = (origin[0], origin[1], origin[2]);
                for &k in nearby.candidates.iter() {
                    let Some(b) = box_in_reach(&self.boxes64[k as usize], ox, oy, oz, r) else {
                        continue;
                    };
                    match &self.polygons[k as usize] {
                        None => active.push(b),
                        Some(v) => polys.push((k, polygon::contains_closed(v, [ox, oy]))),
                    }
                }
                let (sy, cy) = yaw.sin_cos();
                for (chunk, o) in dirs.chunks(RAY_LANES).zip(out.chunks_mut(RAY_LANES)) {
                    let d = lane_directions(chunk, sy, cy);
                    let boxes_best = if active.is_empty() {
                        [r; RAY_LANES]
                    } else {
                        ray_boxes_2d_lanes(active, &d, r)
                    };
                    for (j, o) in o.iter_mut().enumerate() {
                        let (dx, dy) = (d[0][j], d[1][j]);
                        let best = self.polygons_ray(polys, [ox, oy], dx, dy, boxes_best[j]);
                        *o = ((best / r) as f32).clamp(0.0, 1.0);
                    }
                }
            })
        });
    }

    /// The nearest of `best` and the polygons `polys` (building, whether the origin is
    /// inside) hit by the horizontal ray from `(ox, oy)` along `(dx, dy)` (unit): each by the
    /// exact ray-edge test after its bounding box's slab test.
    #[inline]
    fn polygons_ray(&self, polys: &[(u32, bool)], o: [f64; 2], dx: f64, dy: f64, best: f64) -> f64 {
        let [ox, oy] = o;
        let mut best = best;
        for &(k, inside) in polys.iter() {
            let b = &self.boxes64[k as usize];
            let bb = [[b.lo[0] - ox, b.hi[0] - ox, b.lo[1] - oy, b.hi[1] - oy]];
            if ray_boxes_2d(&bb, dx, dy, best) >= best {
                continue; // its bounding box is not nearer than the best so far
            }
            let v = self.polygons[k as usize]
                .as_ref()
                .expect("a polygon building");
            best = best.min(polygon::ray_distance(v, o, inside, dx, dy, best));
        }
        best
    }

    /// The scan as it was before [`Nearby`]: one query of the buildings in range, then parry's
    /// f32 ray cast per building (a box's AABB, a polygon's prism). Used for a non-finite origin
    /// and as a reference in tests.
    #[doc(hidden)]
    pub fn lidar_scan_rapier(
        &self,
        origin: [f64; 3],
        yaw: f64,
        dirs: &[(f64, f64)],
        range_m: f64,
        out: &mut [f32],
        scratch: &mut Vec<u32>,
    ) {
        let o = v3(origin);
        let r = range_m as Real;
        let aabb = Aabb::new(o - Vector::new(r, r, 1e-3), o + Vector::new(r, r, 1e-3));
        scratch.clear();
        if origin.iter().all(|v| v.is_finite()) && range_m.is_finite() {
            let m = 0.01 + 1e-5 * (origin[0].abs().max(origin[1].abs()) + range_m);
            self.candidates_2d(
                origin[0] - range_m - m,
                origin[1] - range_m - m,
                origin[0] + range_m + m,
                origin[1] + range_m + m,
                |k| {
                    if self.boxes[k as usize].intersects(&aabb) {
                        scratch.push(k);
                    }
                },
            );
        }
        let (sy, cy) = yaw.sin_cos();
        for (k, &(c, s)) in dirs.iter().enumerate() {
            let dir = Vector::new((cy * c - sy * s) as Real, (sy * c + cy * s) as Real, 0.0);
            let ray = Ray::new(o, dir);
            let mut best = r;
            for &k in scratch.iter() {
                let t = if self.polygons[k as usize].is_none() {
                    self.boxes[k as usize].cast_local_ray(&ray, best, true)
                } else {
                    self.with_shape(k as usize, |shape, at| shape.cast_ray(at, &ray, best, true))
                };
                if let Some(t) = t {
                    best = best.min(t);
                }
            }
            out[k] = (best / r).clamp(0.0, 1.0);
        }
    }

    /// The buildings whose boxes may overlap `[lo, hi]` (within `reach_m` of `centre`), from
    /// the cache (made again when it does not cover them); `None` when even a rebuilt cache
    /// does not. For the 3-D sensors (super::sensor).
    pub(crate) fn nearby_candidates<'a>(
        &self,
        centre: [f64; 3],
        reach_m: f64,
        lo: &[f64; 3],
        hi: &[f64; 3],
        nearby: &'a mut Nearby,
    ) -> Option<&'a [u32]> {
        nearby
            .ensure(self, centre, reach_m, lo, hi)
            .then_some(nearby.candidates.as_slice())
    }

    /// Building `k`'s box (a polygon's bounding box), world, m: (low corner, high corner).
    #[inline(always)]
    pub(crate) fn building_box(&self, k: usize) -> ([f64; 3], [f64; 3]) {
        let b = &self.boxes64[k];
        (b.lo, b.hi)
    }

    /// Building `k`'s polygon footprint (anticlockwise), `None` for a box.
    #[inline(always)]
    pub(crate) fn building_polygon(&self, k: usize) -> Option<&[[f64; 2]]> {
        self.polygons[k].as_deref()
    }

    /// Distance (m) along the ray from `origin` in direction `dir` (need not be unit) to the first
    /// building, or `max_m` when none is nearer.
    #[inline]
    pub fn ray_distance(&self, origin: [f64; 3], dir: [f64; 3], max_m: f64) -> f64 {
        let n = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
        if n == 0.0 || !n.is_finite() {
            return max_m;
        }
        let d = [dir[0] / n, dir[1] / n, dir[2] / n];
        let ray = Ray::new(v3(origin), v3(d));
        let mut best: Option<Real> = None;
        if origin.iter().all(|v| v.is_finite()) && max_m.is_finite() {
            // the buildings whose footprints' boxes meet the ray's reach in the plane, each cast
            // as rapier's query pipeline casts a collider
            let end = [origin[0] + d[0] * max_m, origin[1] + d[1] * max_m];
            let m = 0.01 + 1e-5 * (origin[0].abs().max(origin[1].abs()) + max_m);
            let (x0, x1) = (origin[0].min(end[0]) - m, origin[0].max(end[0]) + m);
            let (y0, y1) = (origin[1].min(end[1]) - m, origin[1].max(end[1]) + m);
            let mut ks = Vec::new();
            self.candidates_2d(x0, y0, x1, y1, |k| ks.push(k));
            ks.sort_unstable();
            for k in ks {
                let limit = best.unwrap_or(max_m as Real);
                if let Some(t) = self.with_shape(k as usize, |shape, at| {
                    shape.cast_ray(at, &ray, limit, true)
                }) {
                    best = Some(best.map_or(t, |b| b.min(t)));
                }
            }
        }
        match best {
            Some(toi) => (toi as f64).min(max_m),
            None => max_m,
        }
    }
}

/// The collider shape of a prism over the anticlockwise footprint `v` of height `h`, relative
/// to `centre` (x, y and the base): one convex polyhedron for a convex footprint, else the
/// compound of the prisms over its convex parts ([`polygon::convex_parts`]: ear-clipping
/// triangles merged while convex; exact, the union of the parts is the footprint). Merging
/// keeps a district's colliders small: one polyhedron per part instead of one per triangle.
fn prism_shape(v: &[[f64; 2]], centre: [f64; 3], h: f64) -> SharedShape {
    let p = |q: [f64; 2], z: f64| {
        Vector::new(
            (q[0] - centre[0]) as Real,
            (q[1] - centre[1]) as Real,
            z as Real,
        )
    };
    let n = v.len();
    let convex = (0..n).all(|i| {
        let (a, b, c) = (v[i], v[(i + 1) % n], v[(i + 2) % n]);
        (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]) >= 0.0
    });
    if convex {
        let pts: Vec<Vector> = v.iter().flat_map(|&q| [p(q, 0.0), p(q, h)]).collect();
        if let Some(s) = SharedShape::convex_hull(&pts) {
            return s;
        }
    }
    let parts: Vec<(Pose, SharedShape)> = polygon::convex_parts(v)
        .into_iter()
        .filter_map(|t| {
            let pts: Vec<Vector> = t.iter().flat_map(|&i| [p(v[i], 0.0), p(v[i], h)]).collect();
            SharedShape::convex_hull(&pts).map(|s| (Pose::IDENTITY, s))
        })
        .collect();
    SharedShape::compound(parts)
}

/// Narrows the ray's interval `[tmin, tmax]` to one axis' slab `[lo, hi]` (relative to the
/// ray's origin), for a direction component `d` with inverse `inv`; false when the ray misses
/// the slab (a ray parallel to it misses unless its origin lies between `lo` and `hi`).
#[inline(always)]
fn clip_slab(lo: f64, hi: f64, d: f64, inv: f64, tmin: &mut f64, tmax: &mut f64) -> bool {
    if d == 0.0 {
        return lo <= 0.0 && 0.0 <= hi;
    }
    let (mut a, mut z) = (lo * inv, hi * inv);
    if a > z {
        std::mem::swap(&mut a, &mut z);
    }
    *tmin = tmin.max(a);
    *tmax = tmax.min(z);
    *tmin <= *tmax
}

/// The box `b` relative to `(ox, oy)` as `[x0, x1, y0, y1]`, if its height span holds `oz` and
/// its footprint comes within `r` of the origin: a horizontal lidar ray from there may hit it.
#[inline(always)]
fn box_in_reach(b: &Box3, ox: f64, oy: f64, oz: f64, r: f64) -> Option<[f64; 4]> {
    if oz < b.lo[2] || oz > b.hi[2] {
        return None;
    }
    let (x0, x1, y0, y1) = (b.lo[0] - ox, b.hi[0] - ox, b.lo[1] - oy, b.hi[1] - oy);
    let dx = x0.max(-x1).max(0.0);
    let dy = y0.max(-y1).max(0.0);
    (dx * dx + dy * dy <= r * r).then_some([x0, x1, y0, y1])
}

/// Rays cast together by [`ray_boxes_2d_lanes`]: a few vector registers' worth, so that the
/// loop over a scan's boxes runs once per eight rays instead of once per ray.
const RAY_LANES: usize = 8;

/// The unit directions `(dx, dy)` of up to [`RAY_LANES`] scan rays `dirs` (`(cos, sin)` of
/// each ray's angle from the heading) turned by the heading `(sin, cos)`, as the scans turn
/// them; lanes past the rays hold a diagonal (a direction the fast path takes, its value
/// unused).
#[inline]
fn lane_directions(dirs: &[(f64, f64)], sy: f64, cy: f64) -> [[f64; RAY_LANES]; 2] {
    let mut d = [[std::f64::consts::FRAC_1_SQRT_2; RAY_LANES]; 2];
    for (k, &(c, s)) in dirs.iter().enumerate().take(RAY_LANES) {
        d[0][k] = cy * c - sy * s;
        d[1][k] = sy * c + cy * s;
    }
    d
}

/// [`ray_boxes_2d`] for [`RAY_LANES`] rays at once (directions `d[0][k]`, `d[1][k]`): the
/// same value for each ray, bit for bit (the same operations in the same order
/// per ray; `tests::lanes_are_the_scalar_test_bit_for_bit`), with the loop over the boxes
/// outside the loop over the rays so that the rays fill the vector lanes. A ray along an axis
/// takes the scalar test's clipped path.
#[inline]
fn ray_boxes_2d_lanes(
    boxes: &[[f64; 4]],
    d: &[[f64; RAY_LANES]; 2],
    max_m: f64,
) -> [f64; RAY_LANES] {
    let mut ix = [0.0; RAY_LANES];
    let mut iy = [0.0; RAY_LANES];
    for k in 0..RAY_LANES {
        ix[k] = 1.0 / d[0][k];
        iy[k] = 1.0 / d[1][k];
    }
    let mut best = [max_m; RAY_LANES];
    for b in boxes {
        for k in 0..RAY_LANES {
            let (p, q) = (b[0] * ix[k], b[1] * ix[k]);
            let (a, z) = if p > q { (q, p) } else { (p, q) };
            let (p, q) = (b[2] * iy[k], b[3] * iy[k]);
            let (c, w) = if p > q { (q, p) } else { (p, q) };
            let tmin = 0.0_f64.max(a).max(c);
            let tmax = max_m.min(z).min(w);
            best[k] = if tmin <= tmax {
                best[k].min(tmin)
            } else {
                best[k]
            };
        }
    }
    for k in 0..RAY_LANES {
        if d[0][k] == 0.0 || d[1][k] == 0.0 {
            best[k] = ray_boxes_2d(boxes, d[0][k], d[1][k], max_m);
        }
    }
    best
}

/// Distance to the first of the boxes `(x0, x1, y0, y1)` (relative to the ray's origin) hit
/// by the horizontal ray along `(dx, dy)` (unit), or `max_m`: parry's slab test of
/// `Aabb::cast_local_ray` (closed boxes, solid: 0 from inside), in f64 and in 2-D.
#[inline]
fn ray_boxes_2d(boxes: &[[f64; 4]], dx: f64, dy: f64, max_m: f64) -> f64 {
    let (ix, iy) = (1.0 / dx, 1.0 / dy);
    if dx != 0.0 && dy != 0.0 {
        // without a branch per box: each box's entry and exit against the range alone, the
        // nearest entry of those hit kept. The same value as the clipped test below: a box
        // hit within the range but beyond a nearer hit does not lower the minimum, and the
        // two slabs' clips in one step miss exactly when either misses (they only narrow)
        let mut best = max_m;
        for b in boxes {
            let (mut a, mut z) = (b[0] * ix, b[1] * ix);
            if a > z {
                std::mem::swap(&mut a, &mut z);
            }
            let (mut c, mut w) = (b[2] * iy, b[3] * iy);
            if c > w {
                std::mem::swap(&mut c, &mut w);
            }
            let tmin = 0.0_f64.max(a).max(c);
            let tmax = max_m.min(z).min(w);
            best = if tmin <= tmax { best.min(tmin) } else { best };
        }
        return best;
    }
    let mut best = max_m;
    for b in boxes {
        let (mut tmin, mut tmax) = (0.0_f64, best);
        if !clip_slab(b[0], b[1], dx, ix, &mut tmin, &mut tmax)
            || !clip_slab(b[2], b[3], dy, iy, &mut tmin, &mut tmax)
        {
            continue;
        }
        best = best.min(tmin);
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::scenario::{Bounds, Building};

    fn one_box() -> Scenario {
        Scenario::new(
            "box",
            Bounds {
                min: [0.0, 0.0, 0.0],
                max: [100.0, 100.0, 20.0],
            },
            [10.0, 50.0, 0.0],
            [90.0, 90.0, 5.0],
            5.0,
            vec![Building::new(40.0, 40.0, 60.0, 60.0, 30.0)],
        )
        .unwrap()
    }

    /// The world as it was built before its grid: every building a rapier collider in
    /// rapier's broad phase, asked through rapier's query pipeline.
    struct RapierWorld {
        bodies: RigidBodySet,
        colliders: ColliderSet,
        broad_phase: BroadPhaseBvh,
    }

    impl RapierWorld {
        fn new(scenario: &Scenario) -> Self {
            let bodies = RigidBodySet::new();
            let mut colliders = ColliderSet::new();
            let mut broad_phase = BroadPhaseBvh::new();
            let params = IntegrationParameters::default();
            for (k, b) in scenario.buildings.iter().enumerate() {
                let co = match &b.polygon {
                    None => ColliderBuilder::cuboid(
                        ((b.x1 - b.x0) / 2.0) as Real,
                        ((b.y1 - b.y0) / 2.0) as Real,
                        ((b.height_m - b.base_m) / 2.0) as Real,
                    )
                    .translation(v3([
                        (b.x0 + b.x1) / 2.0,
                        (b.y0 + b.y1) / 2.0,
                        (b.base_m + b.height_m) / 2.0,
                    ])),
                    Some(v) => {
                        let c = [(b.x0 + b.x1) / 2.0, (b.y0 + b.y1) / 2.0, b.base_m];
                        ColliderBuilder::new(prism_shape(v, c, b.height_m - b.base_m))
                            .translation(v3(c))
                    }
                }
                .user_data(k as u128)
                .build();
                let aabb = co.compute_aabb();
                let h = colliders.insert(co);
                broad_phase.set_aabb(&params, h, aabb);
            }
            RapierWorld {
                bodies,
                colliders,
                broad_phase,
            }
        }

        fn sweep(&self, from: [f64; 3], to: [f64; 3]) -> Option<(usize, f32)> {
            let q = self.broad_phase.as_query_pipeline(
                &DefaultQueryDispatcher,
                &self.bodies,
                &self.colliders,
                QueryFilter::default(),
            );
            let opts = ShapeCastOptions {
                max_time_of_impact: 1.0,
                target_distance: 0.0,
                stop_at_penetration: true,
                compute_impact_geometry_on_penetration: false,
            };
            let motion = [to[0] - from[0], to[1] - from[1], to[2] - from[2]];
            q.cast_shape(
                &Pose::from_translation(v3(from)),
                v3(motion),
                &Ball::new(0.35),
                opts,
            )
            .map(|(h, hit)| (self.colliders[h].user_data as usize, hit.time_of_impact))
        }

        fn ray(&self, origin: [f64; 3], dir: [f64; 3], max_m: f64) -> f64 {
            let q = self.broad_phase.as_query_pipeline(
                &DefaultQueryDispatcher,
                &self.bodies,
                &self.colliders,
                QueryFilter::default(),
            );
            let n = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
            let ray = Ray::new(v3(origin), v3([dir[0] / n, dir[1] / n, dir[2] / n]));
            match q.cast_ray(&ray, max_m as Real, true) {
                Some((_, toi)) => (toi as f64).min(max_m),
                None => max_m,
            }
        }
    }

    #[test]
    fn the_grid_world_answers_as_rapier_s_pipeline() {
        // cities of boxes and polygons (rotated blocks, L/T/U shapes, courtyards), sweeps of
        // every length and direction from near the buildings, and rays: the hit building and
        // the contact time bit for bit, the ray's range to the f32 bit
        use crate::world::{CityParams, random_city};
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut hits = 0;
        for seed in 0..6u64 {
            let p = CityParams {
                shapes: if seed < 2 { 0.0 } else { 1.0 },
                turn_deg: if seed % 2 == 0 { 0.0 } else { 30.0 },
                ..CityParams::default()
            };
            let sc = random_city(seed, &p).unwrap();
            let w = World::new(&sc, 0.35);
            let reference = RapierWorld::new(&sc);
            let b = sc.bounds;
            let mut nearby = Nearby::default();
            for _ in 0..1500 {
                let from = [
                    rng.random_range(b.min[0]..b.max[0]),
                    rng.random_range(b.min[1]..b.max[1]),
                    rng.random_range(0.5..b.max[2]),
                ];
                let len = [0.05, 1.0, 30.0][rng.random_range(0..3usize)];
                let a: f64 = rng.random_range(0.0..std::f64::consts::TAU);
                let to = [
                    from[0] + len * a.cos(),
                    from[1] + len * a.sin(),
                    from[2] + rng.random_range(-0.3..0.3) * len,
                ];
                let want = reference.sweep(from, to);
                let got = w.sweep_ball(from, to);
                assert_eq!(
                    got.map(|h| (h.building, h.fraction as f32)),
                    want,
                    "{} from {from:?} to {to:?}",
                    sc.name
                );
                if len < 2.0 {
                    let near = w.sweep_ball_near(from, to, &mut nearby);
                    assert_eq!(near, got, "near, from {from:?} to {to:?}");
                }
                hits += want.is_some() as usize;
                let dir = [a.cos(), a.sin(), rng.random_range(-0.2..0.2)];
                assert_eq!(
                    w.ray_distance(from, dir, 60.0).to_bits(),
                    reference.ray(from, dir, 60.0).to_bits(),
                    "ray from {from:?} along {dir:?}"
                );
            }
            // polygon shapes are built only for polygons, and only once a query reaches one
            let polys = sc.buildings.iter().filter(|b| b.polygon.is_some()).count();
            assert!(w.shapes_built() <= polys, "{} of {polys}", w.shapes_built());
            if polys > 0 {
                assert!(w.shapes_built() > 0, "{polys} polygons, none built");
            }
        }
        assert!(hits > 500, "{hits} hits: the sweeps must meet buildings");
    }

    #[test]
    fn lanes_are_the_scalar_test_bit_for_bit() {
        // boxes around, touching, containing and behind the origin (signed zeros, faces on the
        // origin, degenerate boxes), rays in every direction and along both axes (either sign
        // of zero): each lane's value is the one-ray test's, to the bit
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let pick = |rng: &mut rand_chacha::ChaCha8Rng| -> f64 {
            match rng.random_range(0..8u32) {
                0 => 0.0,
                1 => -0.0,
                2 => rng.random_range(-1.0..1.0) * 1e-9,
                _ => rng.random_range(-40.0..40.0),
            }
        };
        let mut hits = 0;
        for round in 0..4000 {
            let n = rng.random_range(0..12usize);
            let boxes: Vec<[f64; 4]> = (0..n)
                .map(|_| {
                    let (a, b) = (pick(&mut rng), pick(&mut rng));
                    let (c, d) = (pick(&mut rng), pick(&mut rng));
                    [a.min(b), a.max(b), c.min(d), c.max(d)]
                })
                .collect();
            let mut d = [[0.0; RAY_LANES]; 2];
            for k in 0..RAY_LANES {
                let (dy, dx) = match rng.random_range(0..6u32) {
                    0 => (0.0, 1.0),
                    1 => (-0.0, -1.0),
                    2 => (1.0, 0.0),
                    3 => (-1.0, -0.0),
                    _ => rng.random_range(0.0..std::f64::consts::TAU).sin_cos(),
                };
                (d[0][k], d[1][k]) = (dx, dy);
            }
            let max_m = [20.0, 1e-3, 0.0, 1e6][round % 4];
            let best = ray_boxes_2d_lanes(&boxes, &d, max_m);
            for k in 0..RAY_LANES {
                let want = ray_boxes_2d(&boxes, d[0][k], d[1][k], max_m);
                assert_eq!(
                    best[k].to_bits(),
                    want.to_bits(),
                    "lane {k}: {} against {want}, boxes {boxes:?}, ray ({}, {}), range {max_m}",
                    best[k],
                    d[0][k],
                    d[1][k]
                );
                hits += (want < max_m) as usize;
            }
        }
        assert!(hits > 5000, "{hits} hits: the rays must meet boxes");
    }

    #[test]
    fn ray_range_exact() {
        let w = World::new(&one_box(), 0.35);
        let d = w.ray_distance([10.0, 50.0, 5.0], [1.0, 0.0, 0.0], 100.0);
        assert!((d - 30.0).abs() < 1e-3, "{d}");
        let d = w.ray_distance([10.0, 50.0, 5.0], [-1.0, 0.0, 0.0], 25.0);
        assert_eq!(d, 25.0);
    }

    #[test]
    fn scan_equals_single_rays() {
        let w = World::new(&one_box(), 0.35);
        let n = 64;
        let dirs: Vec<(f64, f64)> = (0..n)
            .map(|k| (std::f64::consts::TAU * k as f64 / n as f64).sin_cos())
            .map(|(s, c)| (c, s))
            .collect();
        let mut out = vec![0f32; n];
        let mut nearby = Nearby::default();
        for (origin, yaw) in [
            ([10.0, 50.0, 5.0], 0.3),
            ([30.0, 30.0, 0.0], -2.0),
            ([50.0, 20.0, 29.0], 1.0),
        ] {
            w.lidar_scan(origin, yaw, &dirs, 30.0, &mut out, &mut nearby);
            for (k, &(c, s)) in dirs.iter().enumerate() {
                let (sy, cy) = f64::sin_cos(yaw);
                let d = w.ray_distance(origin, [cy * c - sy * s, sy * c + cy * s, 0.0], 30.0);
                assert!(
                    (out[k] as f64 * 30.0 - d).abs() < 1e-4,
                    "{origin:?} ray {k}: {} vs {d}",
                    out[k] * 30.0
                );
            }
        }
    }

    #[test]
    fn fast_ball_does_not_tunnel() {
        let w = World::new(&one_box(), 0.35);
        // 20 m/s for a 0.01 s step is 0.2 m; a step of 30 m also must not tunnel.
        let hit = w.sweep_ball([10.0, 50.0, 5.0], [70.0, 50.0, 5.0]).unwrap();
        assert_eq!(hit.building, 0);
        assert!((hit.fraction * 60.0 - (30.0 - 0.35)).abs() < 1e-3);
        assert!(w.sweep_ball([10.0, 50.0, 5.0], [20.0, 50.0, 5.0]).is_none());
    }
}
