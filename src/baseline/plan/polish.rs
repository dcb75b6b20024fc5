//! Post-processing of a planned polyline. Not part of the paper; applied identically to the
//! result of every metaheuristic (and switchable off with `PlanOptions::polish = false`), with
//! its work counted in the plan's evaluations.
//!
//! 1. Shortcut: from each kept waypoint, jump to the farthest later waypoint that a straight
//!    leg reaches without crossing a grown footprint (exact segment-against-box test). Every
//!    such test is counted as one evaluation (a conservative count: a leg test is a fraction
//!    of a full cost evaluation).
//! 2. Refinement: a pattern search on the interior waypoints, moving one waypoint at a time by
//!    a step in 8 directions (axes and diagonals), accepting a move when the cost of its two
//!    legs (length + penalty, the same cost as the optimizers see) decreases; the step starts
//!    at `step0_m` (2 m) and halves down to `step_min_m` (1 mm). Every probe is counted as one
//!    evaluation.
//! 3. Shortcut again.
//!
//! The refinement only ever lowers the cost, so it cannot make a collision-free path collide
//! while the penalty factor exceeds 1 (any cut through a footprint costs more than it saves).

use super::cost::PathProblem;

/// Settings of the post-processing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolishParams {
    /// First pattern-search step, m (2).
    pub step0_m: f64,
    /// Smallest step, m (0.001).
    pub step_min_m: f64,
    /// Sweeps over the waypoints at most per step size (20).
    pub max_sweeps: usize,
}

impl Default for PolishParams {
    fn default() -> Self {
        PolishParams {
            step0_m: 2.0,
            step_min_m: 0.001,
            max_sweeps: 20,
        }
    }
}

/// Greedy shortcut of `pts` (see the module docs); returns the leg tests done.
pub fn shortcut(problem: &PathProblem, pts: &mut Vec<[f64; 2]>) -> usize {
    let obs = &problem.obstacles;
    let n = pts.len();
    if n <= 2 {
        return 0;
    }
    let mut tests = 0;
    let mut out = Vec::with_capacity(n);
    out.push(pts[0]);
    let mut i = 0;
    while i < n - 1 {
        let mut j = n - 1;
        while j > i + 1 {
            tests += 1;
            if obs.segment_free(pts[i], pts[j]) {
                break;
            }
            j -= 1;
        }
        out.push(pts[j]);
        i = j;
    }
    *pts = out;
    tests
}

/// Pattern-search refinement of the interior waypoints; returns the probes done.
pub fn refine(problem: &PathProblem, pts: &mut [[f64; 2]], params: &PolishParams) -> usize {
    let n = pts.len();
    if n <= 2 {
        return 0;
    }
    const DIRS: [[f64; 2]; 8] = [
        [1.0, 0.0],
        [-1.0, 0.0],
        [0.0, 1.0],
        [0.0, -1.0],
        [
            std::f64::consts::FRAC_1_SQRT_2,
            std::f64::consts::FRAC_1_SQRT_2,
        ],
        [
            -std::f64::consts::FRAC_1_SQRT_2,
            std::f64::consts::FRAC_1_SQRT_2,
        ],
        [
            std::f64::consts::FRAC_1_SQRT_2,
            -std::f64::consts::FRAC_1_SQRT_2,
        ],
        [
            -std::f64::consts::FRAC_1_SQRT_2,
            -std::f64::consts::FRAC_1_SQRT_2,
        ],
    ];
    let local = |pts: &[[f64; 2]], v: usize, p: [f64; 2]| {
        problem.leg_cost(pts[v - 1], p) + problem.leg_cost(p, pts[v + 1]) + problem.point_cost(p)
    };
    let mut probes = 0;
    let mut step = params.step0_m;
    while step >= params.step_min_m {
        for _ in 0..params.max_sweeps {
            let mut improved = false;
            for v in 1..n - 1 {
                let mut best = local(pts, v, pts[v]);
                probes += 1;
                loop {
                    let mut moved = false;
                    for d in DIRS {
                        let q = [pts[v][0] + step * d[0], pts[v][1] + step * d[1]];
                        let c = local(pts, v, q);
                        probes += 1;
                        if c < best - 1e-12 {
                            best = c;
                            pts[v] = q;
                            moved = true;
                            improved = true;
                            break;
                        }
                    }
                    if !moved {
                        break;
                    }
                }
            }
            if !improved {
                break;
            }
        }
        step *= 0.5;
    }
    probes
}

/// Shortcut, refine, shortcut; returns the evaluations counted.
pub fn polish(problem: &PathProblem, pts: &mut Vec<[f64; 2]>, params: &PolishParams) -> usize {
    let mut evals = shortcut(problem, pts);
    evals += refine(problem, pts, params);
    evals += shortcut(problem, pts);
    evals
}
