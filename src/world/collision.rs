//! The collision world in rapier3d: buildings as static cuboid colliders (a polygon prism as a
//! convex polyhedron or a compound of triangle prisms, docs/scenarios.md), the drone's ball
//! swept against them every physics step (a shape cast, so no speed tunnels through a wall),
//! and ray casts for the range sensor.
//!
//! rapier3d 0.36 works in f32 with glam-style types; the conversion from the core's f64
//! stays in this file. f32 resolves 3e-5 m at 300 m, well inside the 1 mm the sensor promises.
//!
//! The env's hot path goes through a [`Nearby`] cache: the buildings around the drone, found
//! by one broad-phase query and reused while the drone stays within [`NEARBY_MARGIN_M`] of
//! where it was made. With it the range scan is an exact f64 slab test against the few boxes
//! in range, and the swept ball is first tested conservatively against the boxes' AABBs: only a
//! step that comes within [`SWEEP_SLACK_M`] of a box asks rapier's shape cast, so every hit is
//! still rapier's.
//!
//! Departure from a plain rapier ray cast per ray (docs/scenarios.md): the env's rays are
//! cast by that f64 slab test against the candidates rapier's broad phase gives, for speed
//! (the batch's step rate); [`World::lidar_scan_rapier`] keeps the rapier scan, used as the
//! fallback and as the reference the tests compare against (tests/world.rs).

use std::sync::atomic::{AtomicU64, Ordering};

use rapier3d::parry::query::{DefaultQueryDispatcher, RayCast, ShapeCastOptions};
use rapier3d::prelude::*;

use std::sync::Arc;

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
        // the broad phase works in f32: ask for a slightly larger box, then keep exactly the
        // boxes that overlap the region in f64
        let grow = |c: f64| 0.01 + 1e-5 * c.abs();
        let q_lo = Vector::new(
            (self.region_lo[0] - grow(self.region_lo[0])) as Real,
            (self.region_lo[1] - grow(self.region_lo[1])) as Real,
            (self.region_lo[2] - grow(self.region_lo[2])) as Real,
        );
        let q_hi = Vector::new(
            (self.region_hi[0] + grow(self.region_hi[0])) as Real,
            (self.region_hi[1] + grow(self.region_hi[1])) as Real,
            (self.region_hi[2] + grow(self.region_hi[2])) as Real,
        );
        self.candidates.clear();
        let (lo, hi) = (self.region_lo, self.region_hi);
        self.candidates.extend(
            world
                .query()
                .intersect_aabb_conservative(Aabb::new(q_lo, q_hi))
                .map(|(_, co)| co.user_data as u32)
                .filter(|&k| world.boxes64[k as usize].overlaps(&lo, &hi)),
        );
        // in building order, whatever order the tree gives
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

/// Static buildings in a rapier3d broad-phase BVH, shared read-only by every env of a scenario.
pub struct World {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    broad_phase: BroadPhaseBvh,
    ball: Ball,
    radius_m: f64,
    /// World-space box of each building, by building index, for the range scan.
    boxes: Vec<Aabb>,
    /// The same boxes in f64, from the scenario's numbers (a polygon's bounding box).
    boxes64: Vec<Box3>,
    /// The polygon footprints (anticlockwise), by building index; `None` for a box.
    polygons: Vec<Option<Arc<[[f64; 2]]>>>,
    /// Whether any building is a polygon (the box-only scan skips their list).
    any_polygon: bool,
    /// The collider of each building.
    handles: Vec<ColliderHandle>,
    /// This world's id (see [`Nearby`]).
    id: u64,
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World")
            .field("buildings", &self.colliders.len())
            .finish()
    }
}

#[inline]
fn v3(p: [f64; 3]) -> Vector {
    Vector::new(p[0] as Real, p[1] as Real, p[2] as Real)
}

impl World {
    /// Builds the colliders of `scenario`'s buildings and a drone ball of `radius_m`.
    pub fn new(scenario: &Scenario, radius_m: f64) -> Self {
        let bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        let mut broad_phase = BroadPhaseBvh::new();
        let params = IntegrationParameters::default();
        let mut boxes = Vec::with_capacity(scenario.buildings.len());
        let mut boxes64 = Vec::with_capacity(scenario.buildings.len());
        let mut polygons = Vec::with_capacity(scenario.buildings.len());
        let mut handles = Vec::with_capacity(scenario.buildings.len());
        for (k, b) in scenario.buildings.iter().enumerate() {
            boxes64.push(Box3 {
                lo: [b.x0, b.y0, b.base_m],
                hi: [b.x1, b.y1, b.height_m],
            });
            polygons.push(b.polygon.clone());
            let co = match &b.polygon {
                None => {
                    let half = [
                        (b.x1 - b.x0) / 2.0,
                        (b.y1 - b.y0) / 2.0,
                        (b.height_m - b.base_m) / 2.0,
                    ];
                    let centre = [
                        (b.x0 + b.x1) / 2.0,
                        (b.y0 + b.y1) / 2.0,
                        (b.base_m + b.height_m) / 2.0,
                    ];
                    ColliderBuilder::cuboid(half[0] as Real, half[1] as Real, half[2] as Real)
                        .translation(v3(centre))
                        .user_data(k as u128)
                        .build()
                }
                Some(v) => {
                    let centre = [(b.x0 + b.x1) / 2.0, (b.y0 + b.y1) / 2.0, b.base_m];
                    ColliderBuilder::new(prism_shape(v, centre, b.height_m - b.base_m))
                        .translation(v3(centre))
                        .user_data(k as u128)
                        .build()
                }
            };
            let aabb = co.compute_aabb();
            boxes.push(aabb);
            let h = colliders.insert(co);
            handles.push(h);
            broad_phase.set_aabb(&params, h, aabb);
        }
        let id = NEXT_WORLD_ID.fetch_add(1, Ordering::Relaxed);
        let any_polygon = polygons.iter().any(|p| p.is_some());
        World {
            bodies,
            colliders,
            broad_phase,
            ball: Ball::new(radius_m as Real),
            radius_m,
            boxes,
            boxes64,
            polygons,
            any_polygon,
            handles,
            id,
        }
    }

    /// Number of buildings.
    pub fn len(&self) -> usize {
        self.colliders.len()
    }

    pub fn is_empty(&self) -> bool {
        self.colliders.is_empty()
    }

    /// The drone ball's radius, m.
    pub fn radius_m(&self) -> f64 {
        self.radius_m
    }

    #[inline]
    fn query(&self) -> QueryPipeline<'_> {
        self.broad_phase.as_query_pipeline(
            &DefaultQueryDispatcher,
            &self.bodies,
            &self.colliders,
            QueryFilter::default(),
        )
    }

    fn building_of(&self, h: ColliderHandle) -> usize {
        self.colliders
            .get(h)
            .map(|c| c.user_data as usize)
            .unwrap_or(usize::MAX)
    }

    /// Sweeps the drone's ball from `from` to `to` (world, m): the first building it touches.
    #[inline]
    pub fn sweep_ball(&self, from: [f64; 3], to: [f64; 3]) -> Option<Hit> {
        let q = self.query();
        let motion = [to[0] - from[0], to[1] - from[1], to[2] - from[2]];
        let opts = ShapeCastOptions {
            max_time_of_impact: 1.0,
            target_distance: 0.0,
            stop_at_penetration: true,
            compute_impact_geometry_on_penetration: false,
        };
        let pose = Pose::from_translation(v3(from));
        q.cast_shape(&pose, v3(motion), &self.ball, opts)
            .map(|(h, hit)| Hit {
                building: self.building_of(h),
                fraction: hit.time_of_impact as f64,
            })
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
            return self.sweep_ball(from, to);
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
            let (sy, cy) = yaw.sin_cos();
            for (k, &(c, s)) in dirs.iter().enumerate() {
                let best = if active.is_empty() {
                    r
                } else {
                    ray_boxes_2d(active, cy * c - sy * s, sy * c + cy * s, r)
                };
                out[k] = ((best / r) as f32).clamp(0.0, 1.0);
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
                for (j, &(c, s)) in dirs.iter().enumerate() {
                    let (dx, dy) = (cy * c - sy * s, sy * c + cy * s);
                    let mut best = if active.is_empty() {
                        r
                    } else {
                        ray_boxes_2d(active, dx, dy, r)
                    };
                    for &(k, inside) in polys.iter() {
                        let b = &self.boxes64[k as usize];
                        let bb = [[b.lo[0] - ox, b.hi[0] - ox, b.lo[1] - oy, b.hi[1] - oy]];
                        if ray_boxes_2d(&bb, dx, dy, best) >= best {
                            continue; // its bounding box is not nearer than the best so far
                        }
                        let v = self.polygons[k as usize]
                            .as_ref()
                            .expect("a polygon building");
                        best = best.min(polygon::ray_distance(v, [ox, oy], inside, dx, dy, best));
                    }
                    out[j] = ((best / r) as f32).clamp(0.0, 1.0);
                }
            })
        });
    }

    /// The scan as it was before [`Nearby`]: one rapier broad-phase query, then parry's f32 ray
    /// cast per box. Used for a non-finite origin and as a reference in tests.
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
        let q = self.query();
        let o = v3(origin);
        let r = range_m as Real;
        let aabb = Aabb::new(o - Vector::new(r, r, 1e-3), o + Vector::new(r, r, 1e-3));
        scratch.clear();
        scratch.extend(
            q.intersect_aabb_conservative(aabb)
                .map(|(_, co)| co.user_data as u32),
        );
        let (sy, cy) = yaw.sin_cos();
        for (k, &(c, s)) in dirs.iter().enumerate() {
            let dir = Vector::new((cy * c - sy * s) as Real, (sy * c + cy * s) as Real, 0.0);
            let ray = Ray::new(o, dir);
            let mut best = r;
            for &k in scratch.iter() {
                let t = if self.polygons[k as usize].is_none() {
                    self.boxes[k as usize].cast_local_ray(&ray, best, true)
                } else {
                    let co = &self.colliders[self.handles[k as usize]];
                    co.shape().cast_ray(co.position(), &ray, best, true)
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
        match self.query().cast_ray(&ray, max_m as Real, true) {
            Some((_, toi)) => (toi as f64).min(max_m),
            None => max_m,
        }
    }
}

/// The collider shape of a prism over the anticlockwise footprint `v` of height `h`, relative
/// to `centre` (x, y and the base): one convex polyhedron for a convex footprint, else the
/// compound of the triangle prisms of an ear-clipping triangulation (exact: the union of the
/// triangles is the footprint).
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
    let parts: Vec<(Pose, SharedShape)> = polygon::triangulate(v)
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

/// Distance to the first of the boxes `(x0, x1, y0, y1)` (relative to the ray's origin) hit
/// by the horizontal ray along `(dx, dy)` (unit), or `max_m`: parry's slab test of
/// `Aabb::cast_local_ray` (closed boxes, solid: 0 from inside), in f64 and in 2-D.
#[inline]
fn ray_boxes_2d(boxes: &[[f64; 4]], dx: f64, dy: f64, max_m: f64) -> f64 {
    let (ix, iy) = (1.0 / dx, 1.0 / dy);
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
