//! The collision world in rapier3d: buildings as static cuboid colliders, the drone's ball
//! swept against them every physics step (a shape cast, so no speed tunnels through a wall),
//! and ray casts for the range sensor.
//!
//! rapier3d 0.36 works in f32 with glam-style types; the conversion from the core's f64
//! stays in this file. f32 resolves 3e-5 m at 300 m, well inside the 1 mm the sensor promises.

use rapier3d::parry::query::{DefaultQueryDispatcher, RayCast, ShapeCastOptions};
use rapier3d::prelude::*;

use super::scenario::Scenario;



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
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World").field("buildings", &self.colliders.len()).finish()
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
        for (k, b) in scenario.buildings.iter().enumerate() {
            let half = [(b.x1 - b.x0) / 2.0, (b.y1 - b.y0) / 2.0, b.height_m / 2.0];
            let centre = [(b.x0 + b.x1) / 2.0, (b.y0 + b.y1) / 2.0, b.height_m / 2.0];
            let co = ColliderBuilder::cuboid(half[0] as Real, half[1] as Real, half[2] as Real)
                .translation(v3(centre))
                .user_data(k as u128)
                .build();
            let aabb = co.compute_aabb();
            boxes.push(aabb);
            let h = colliders.insert(co);
            broad_phase.set_aabb(&params, h, aabb);
        }
        World { bodies, colliders, broad_phase, ball: Ball::new(radius_m as Real), radius_m, boxes }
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
        self.colliders.get(h).map(|c| c.user_data as usize).unwrap_or(usize::MAX)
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
            .map(|(h, hit)| Hit { building: self.building_of(h), fraction: hit.time_of_impact as f64 })
    }

    /// A horizontal range scan at `origin`: ray k points at `yaw + angle_k`, given as
    /// `(cos angle_k, sin angle_k)` in `dirs`; `out[k]` gets the range over `range_m`, in [0, 1].
    ///
    /// One broad-phase query gathers the buildings within range (into `scratch`, reused, so
    /// nothing is allocated once it has grown), then each ray is cast against those buildings'
    /// boxes only (parry's box ray cast, the one its cuboids use), without a BVH walk per ray.
    pub fn lidar_scan(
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
        scratch.extend(q.intersect_aabb_conservative(aabb).map(|(_, co)| co.user_data as u32));
        let (sy, cy) = yaw.sin_cos();
        for (k, &(c, s)) in dirs.iter().enumerate() {
            let dir = Vector::new((cy * c - sy * s) as Real, (sy * c + cy * s) as Real, 0.0);
            let ray = Ray::new(o, dir);
            let mut best = r;
            for &k in scratch.iter() {
                if let Some(t) = self.boxes[k as usize].cast_local_ray(&ray, best, true) {
                    best = best.min(t);
                }
            }
            out[k] = ((best / r) as f32).clamp(0.0, 1.0);
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::scenario::{Bounds, Building};

    fn one_box() -> Scenario {
        Scenario::new(
            "box",
            Bounds { min: [0.0, 0.0, 0.0], max: [100.0, 100.0, 20.0] },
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
        let mut scratch = Vec::new();
        for (origin, yaw) in [([10.0, 50.0, 5.0], 0.3), ([30.0, 30.0, 0.0], -2.0), ([50.0, 20.0, 29.0], 1.0)] {
            w.lidar_scan(origin, yaw, &dirs, 30.0, &mut out, &mut scratch);
            for (k, &(c, s)) in dirs.iter().enumerate() {
                let (sy, cy) = f64::sin_cos(yaw);
                let d = w.ray_distance(origin, [cy * c - sy * s, sy * c + cy * s, 0.0], 30.0);
                assert!((out[k] as f64 * 30.0 - d).abs() < 1e-4, "{origin:?} ray {k}: {} vs {d}", out[k] * 30.0);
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
