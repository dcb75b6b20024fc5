//! Distance to the target along the exact shortest path, from anywhere in the plane of flight:
//! the visibility graph of [`super::shortest_path`] searched once from the target (Dijkstra
//! over every grown corner), then, for a point, the least `|p - corner| + distance(corner)` over
//! the corners (and the target) the point sees. The env's `progress="path"` reward reads it
//! (docs/learning.md); the task options place a target at a distance along the shortest path
//! with [`point_along`].

use super::Scenario;
use super::geometry::dist2;
use super::shortest_path::{Obstacles, scenario_shortest_path};
use crate::error::Result;

/// Clearance of the path-progress distance, m: the drone's radius, so that the distance is
/// defined wherever the drone can be without touching a building.
pub const GEODESIC_CLEARANCE_M: f64 = super::scenario::DRONE_RADIUS_M;

/// The exact shortest-path distance to one target, from any point (see the module docs).
#[derive(Debug, Clone)]
pub struct Geodesic {
    obstacles: Obstacles,
    /// The target first, then the grown corners outside every other grown box.
    nodes: Vec<[f64; 2]>,
    /// Shortest-path distance from each node to the target (infinite when unreachable).
    dist: Vec<f64>,
}

impl Geodesic {
    /// The distance field of `scenario`'s target among its buildings grown by `clearance_m`.
    pub fn new(scenario: &Scenario, clearance_m: f64) -> Result<Self> {
        let obstacles = Obstacles::new(scenario, clearance_m)?;
        let target = [scenario.target[0], scenario.target[1]];
        let mut nodes = vec![target];
        for r in &obstacles.rects {
            for c in r.corners() {
                if !obstacles.blocked(c) {
                    nodes.push(c);
                }
            }
        }
        let n = nodes.len();
        let mut dist = vec![f64::INFINITY; n];
        let mut done = vec![false; n];
        dist[0] = 0.0;
        // dense Dijkstra: the graph is complete up to visibility, so O(n^2) without a heap
        for _ in 0..n {
            let mut u = usize::MAX;
            let mut best = f64::INFINITY;
            for (i, &d) in dist.iter().enumerate() {
                if !done[i] && d < best {
                    best = d;
                    u = i;
                }
            }
            if u == usize::MAX {
                break;
            }
            done[u] = true;
            for v in 0..n {
                if done[v] {
                    continue;
                }
                let d = best + dist2(nodes[u], nodes[v]);
                if d < dist[v] && obstacles.segment_free(nodes[u], nodes[v]) {
                    dist[v] = d;
                }
            }
        }
        Ok(Geodesic {
            obstacles,
            nodes,
            dist,
        })
    }

    /// Nodes of the graph (target and usable corners).
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Never empty: the target is a node.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Shortest-path distance from `p` to the target in the plane, m; `None` when `p` is inside
    /// a grown building or outside the area, or sees no node. `scratch` is the caller's buffer
    /// (no allocation once it has grown to the graph's size). Exact: the nodes are tried in
    /// increasing order of the lower bound `|p - node| + distance(node)`, and the first visible
    /// one is the answer.
    pub fn distance(&self, p: [f64; 2], scratch: &mut Vec<f64>) -> Option<f64> {
        if self.obstacles.blocked(p) {
            return None;
        }
        scratch.clear();
        scratch.extend(
            self.nodes
                .iter()
                .zip(&self.dist)
                .map(|(q, d)| dist2(p, *q) + d),
        );
        loop {
            let mut k = usize::MAX;
            let mut best = f64::INFINITY;
            for (i, &b) in scratch.iter().enumerate() {
                if b < best {
                    best = b;
                    k = i;
                }
            }
            if k == usize::MAX {
                return None;
            }
            if self.obstacles.segment_free(p, self.nodes[k]) {
                return Some(best);
            }
            scratch[k] = f64::INFINITY;
        }
    }
}

/// The point at `distance_m` along the exact shortest path of `scenario` under
/// `clearance_m`, and the path's length; `distance_m` beyond the length gives the target.
pub fn point_along(
    scenario: &Scenario,
    clearance_m: f64,
    distance_m: f64,
) -> Result<([f64; 2], f64)> {
    let path = scenario_shortest_path(scenario, clearance_m)?;
    let mut left = distance_m.max(0.0);
    for w in path.waypoints.windows(2) {
        let l = dist2(w[0], w[1]);
        if left <= l && l > 0.0 {
            let t = left / l;
            return Ok((
                [
                    w[0][0] + t * (w[1][0] - w[0][0]),
                    w[0][1] + t * (w[1][1] - w[0][1]),
                ],
                path.length_m,
            ));
        }
        left -= l;
    }
    let last = *path
        .waypoints
        .last()
        .expect("a path holds its start and target");
    Ok((last, path.length_m))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{CityParams, shortest_path};
    use rand::{RngExt, SeedableRng};

    #[test]
    fn distance_is_the_exact_shortest_path_from_anywhere() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut scratch = Vec::new();
        let cases = [
            Scenario::builtin("case1").unwrap(),
            Scenario::builtin("case2").unwrap(),
            Scenario::random(3, &CityParams::default()).unwrap(),
        ];
        for s in &cases {
            for clearance in [GEODESIC_CLEARANCE_M, 2.0] {
                let g = Geodesic::new(s, clearance).unwrap();
                let obs = Obstacles::new(s, clearance).unwrap();
                let target = [s.target[0], s.target[1]];
                let mut checked = 0;
                while checked < 40 {
                    let p = [
                        rng.random_range(s.bounds.min[0]..s.bounds.max[0]),
                        rng.random_range(s.bounds.min[1]..s.bounds.max[1]),
                    ];
                    let want = shortest_path(&obs, p, target).ok().map(|r| r.length_m);
                    let got = g.distance(p, &mut scratch);
                    match (want, got) {
                        (Some(w), Some(d)) => assert!(
                            (w - d).abs() < 1e-6 * w.max(1.0),
                            "{} at {p:?}: {d} vs {w}",
                            s.name
                        ),
                        (None, None) => {}
                        (w, d) => panic!("{} at {p:?}: {d:?} vs {w:?}", s.name),
                    }
                    checked += 1;
                }
            }
        }
    }

    #[test]
    fn point_along_lies_at_its_path_distance() {
        let s = Scenario::builtin("case1").unwrap();
        let full = scenario_shortest_path(&s, 2.0).unwrap().length_m;
        for d in [1.0, 25.0, 100.0, 250.0, full - 1.0] {
            let (p, l) = point_along(&s, 2.0, d).unwrap();
            assert!((l - full).abs() < 1e-9);
            let mut t = s.clone();
            t.target = [p[0], p[1], s.target[2]];
            let sub = scenario_shortest_path(&t, 2.0).unwrap().length_m;
            assert!((sub - d).abs() < 1e-6, "{d}: {sub}");
        }
        let (p, _) = point_along(&s, 2.0, full + 10.0).unwrap();
        assert_eq!(p, [s.target[0], s.target[1]]);
    }
}
