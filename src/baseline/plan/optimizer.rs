//! The one optimizer interface of the planners (object safe, with an explicit RNG).
//!
//! A [`Problem`] is a box-bounded minimisation problem; an [`Optimizer`] minimises it with a
//! [`Budget`] (iterations x agents, the paper's Table 5: 50 x 50) and a caller-owned
//! `ChaCha8Rng`, so the same seed gives the same result bit for bit.
//!
//! Conventions shared by every optimizer here:
//! - iteration 0 is the random initial population (uniform in the bounds); iterations
//!   `1..budget.iterations` move it. With 50 agents and 50 iterations the swarm-like methods
//!   spend exactly 2,500 evaluations.
//! - `history[k]` is the best cost after iteration `k` and `history_evals[k]` the cost
//!   evaluations spent up to then.
//! - positions leaving the bounds are clamped back onto them.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// A box-bounded minimisation problem. `cost` must be deterministic and must not allocate
/// (it is the hot path).
pub trait Problem: Sync {
    /// Number of decision variables.
    fn dim(&self) -> usize;
    /// Lower bounds, `dim()` long.
    fn lower(&self) -> &[f64];
    /// Upper bounds, `dim()` long.
    fn upper(&self) -> &[f64];
    /// The cost of a point (`x.len() == dim()`).
    fn cost(&self, x: &[f64]) -> f64;
}

/// How much an optimizer may spend: `iterations` (>= 1) of `population` (>= 1) agents.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Budget {
    /// Iterations, including the initial population as iteration 0 (paper: 50).
    pub iterations: usize,
    /// Agents: particles, fireflies; for the bees, the recruited bees per iteration (paper: 50).
    pub population: usize,
}

impl Default for Budget {
    fn default() -> Self {
        Budget {
            iterations: 50,
            population: 50,
        }
    }
}

/// What an optimizer found.
#[derive(Debug, Clone, PartialEq)]
pub struct OptResult {
    pub best_x: Vec<f64>,
    pub best_cost: f64,
    /// Best cost after each iteration, `budget.iterations` long.
    pub history: Vec<f64>,
    /// Cost evaluations spent up to the end of each iteration.
    pub history_evals: Vec<usize>,
    /// Total cost evaluations.
    pub evaluations: usize,
    /// Every improvement of the best: (evaluations so far, new best cost).
    pub improvements: Vec<(usize, f64)>,
}

/// A minimiser. Object safe: planners hold `Box<dyn Optimizer>`.
pub trait Optimizer: Send + Sync {
    /// Short lower-case name: `cpso`, `firefly`, `bees`, `hybrid`.
    fn name(&self) -> &str;
    /// Minimises `problem` within `budget`, drawing every random number from `rng`.
    fn minimize(&self, problem: &dyn Problem, rng: &mut ChaCha8Rng, budget: Budget) -> OptResult;
}

/// Counts evaluations and keeps the best point seen; shared bookkeeping of the optimizers.
pub(crate) struct Tracker<'a> {
    pub problem: &'a dyn Problem,
    pub evaluations: usize,
    pub best_x: Vec<f64>,
    pub best_cost: f64,
    pub history: Vec<f64>,
    pub history_evals: Vec<usize>,
    pub improvements: Vec<(usize, f64)>,
}

impl<'a> Tracker<'a> {
    pub fn new(problem: &'a dyn Problem, iterations: usize) -> Self {
        Tracker {
            problem,
            evaluations: 0,
            best_x: problem.lower().to_vec(),
            best_cost: f64::INFINITY,
            history: Vec::with_capacity(iterations),
            history_evals: Vec::with_capacity(iterations),
            improvements: Vec::with_capacity(64),
        }
    }

    /// Evaluates `x`, counting it and updating the best.
    #[inline]
    pub fn eval(&mut self, x: &[f64]) -> f64 {
        let c = self.problem.cost(x);
        self.evaluations += 1;
        if c < self.best_cost {
            self.best_cost = c;
            self.best_x.copy_from_slice(x);
            self.improvements.push((self.evaluations, c));
        }
        c
    }

    /// Closes an iteration.
    pub fn end_iteration(&mut self) {
        self.history.push(self.best_cost);
        self.history_evals.push(self.evaluations);
    }

    pub fn finish(self) -> OptResult {
        OptResult {
            best_x: self.best_x,
            best_cost: self.best_cost,
            history: self.history,
            history_evals: self.history_evals,
            evaluations: self.evaluations,
            improvements: self.improvements,
        }
    }
}

/// A point drawn uniformly in the bounds.
pub(crate) fn random_point(problem: &dyn Problem, rng: &mut ChaCha8Rng, out: &mut [f64]) {
    for ((o, &lo), &hi) in out.iter_mut().zip(problem.lower()).zip(problem.upper()) {
        *o = lo + (hi - lo) * rng.random::<f64>();
    }
}

/// Clamps `x` into the bounds; where a coordinate was clamped, the matching velocity
/// component (if given) is set to zero.
#[inline]
pub(crate) fn clamp_into(problem: &dyn Problem, x: &mut [f64], v: Option<&mut [f64]>) {
    let (lo, hi) = (problem.lower(), problem.upper());
    match v {
        Some(v) => {
            for t in 0..x.len() {
                if x[t] < lo[t] {
                    x[t] = lo[t];
                    v[t] = 0.0;
                } else if x[t] > hi[t] {
                    x[t] = hi[t];
                    v[t] = 0.0;
                }
            }
        }
        None => {
            for t in 0..x.len() {
                x[t] = x[t].clamp(lo[t], hi[t]);
            }
        }
    }
}

/// One step of the logistic map of Eq. 13, `beta <- mu beta (1 - beta)`, guarded against its
/// absorbing points. In exact arithmetic, with mu = 4, the orbit ends in a fixed point or at 0
/// from beta in {0, 0.25, 0.5, 0.75, 1} (and in floating point it can also collapse onto them
/// after many steps). When the new value is within 1e-9 of any of those points, it is redrawn
/// uniformly in (0.05, 0.95) from `rng`, which keeps the sequence chaotic and deterministic.
#[inline]
pub(crate) fn logistic_step(beta: f64, mu: f64, rng: &mut ChaCha8Rng) -> f64 {
    let next = mu * beta * (1.0 - beta);
    if stuck(next) || !(0.0..=1.0).contains(&next) {
        0.05 + 0.9 * rng.random::<f64>()
    } else {
        next
    }
}

#[inline]
pub(crate) fn stuck(b: f64) -> bool {
    [0.0, 0.25, 0.5, 0.75, 1.0]
        .iter()
        .any(|&p| (b - p).abs() < 1e-9)
}

/// Sum of squares, minimum 0 at the origin: a test function for the optimizers.
pub struct Sphere {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

impl Sphere {
    /// The sphere in `dim` dimensions on `[-half_width, half_width]^dim`, shifted by +1 so
    /// that the optimum (the origin) is not the centre of the box.
    pub fn new(dim: usize, half_width: f64) -> Self {
        Sphere {
            lower: vec![-half_width + 1.0; dim],
            upper: vec![half_width + 1.0; dim],
        }
    }
}

impl Problem for Sphere {
    fn dim(&self) -> usize {
        self.lower.len()
    }
    fn lower(&self) -> &[f64] {
        &self.lower
    }
    fn upper(&self) -> &[f64] {
        &self.upper
    }
    fn cost(&self, x: &[f64]) -> f64 {
        x.iter().map(|v| v * v).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn logistic_map_never_sticks() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for start in [0.0, 0.25, 0.5, 0.75, 1.0, 0.3] {
            let mut b = start;
            let mut seen = Vec::new();
            for _ in 0..2000 {
                b = logistic_step(b, 4.0, &mut rng);
                assert!(b > 0.0 && b < 1.0 && !stuck(b), "start {start}: {b}");
                seen.push(b);
            }
            seen.sort_by(f64::total_cmp);
            seen.dedup();
            assert!(
                seen.len() > 1000,
                "start {start}: only {} distinct values",
                seen.len()
            );
        }
        // Eq. 13 from beta0 = 0.3: 0.84, 0.5376, ...
        let b1 = logistic_step(0.3, 4.0, &mut rng);
        assert!((b1 - 0.84).abs() < 1e-12);
    }
}
