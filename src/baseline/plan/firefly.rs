//! The firefly algorithm, the paper's Eqs. 18-20 with Table 3 / Table 5 values.
//!
//! - Eq. 20: `r_ij` is the Euclidean distance between fireflies `i` and `j`, computed here on
//!   coordinates divided by each dimension's range (so `gamma` means the same on any map; the
//!   paper gives gamma in [0.1, 10] without units).
//! - Eq. 19: attractiveness `beta = beta0 exp(-gamma r_ij)`, beta0 = 1, gamma = 1.
//! - Eq. 18: each firefly moves toward every brighter (lower-cost) one:
//!   `x_i <- x_i + beta (x_j - x_i)`. The paper prints `(x_i - x_j)`, which would move a
//!   firefly *away* from brighter ones; the sign here is that of the firefly algorithm it
//!   cites [27, 28].
//! - Eq. 18's random term `alpha (rand - 0.5)` is added once per firefly per iteration (not
//!   once per attraction), scaled by each dimension's range, with `alpha` in [0, 1] decreasing
//!   geometrically from `alpha0` (0.2) at the first move to `alpha_end` (0.002) at the last,
//!   the usual annealed-alpha variant; the brightest firefly moves by this term only.
//!
//! Moves of one iteration use the brightness and positions at its start (so the result does
//! not depend on the order of the loop), and each firefly is evaluated once per iteration:
//! with 50 fireflies and 50 iterations, 2,500 evaluations.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::optimizer::{Budget, OptResult, Optimizer, Problem, Tracker, clamp_into, random_point};

/// Firefly algorithm (Eqs. 18-20). `Default` is the paper's Table 5.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Firefly {
    /// Maximum attractiveness (1).
    pub beta0: f64,
    /// Absorption coefficient, in [0.1, 10] (1).
    pub gamma: f64,
    /// Random-step size at the first and last iteration, in [0, 1] (0.2, 0.002).
    pub alpha0: f64,
    pub alpha_end: f64,
}

impl Default for Firefly {
    fn default() -> Self {
        Firefly {
            beta0: 1.0,
            gamma: 1.0,
            alpha0: 0.2,
            alpha_end: 0.002,
        }
    }
}

/// `a0 (a_end / a0)^(k / (k_max - 1))` for k in 1..k_max: geometric decay.
#[inline]
pub(crate) fn geometric(a0: f64, a_end: f64, k: usize, k_max: usize) -> f64 {
    if k_max <= 2 || a0 <= 0.0 {
        return a0;
    }
    let f = (k - 1) as f64 / (k_max - 2) as f64;
    a0 * (a_end / a0).powf(f)
}

impl Optimizer for Firefly {
    fn name(&self) -> &str {
        "firefly"
    }

    fn minimize(&self, problem: &dyn Problem, rng: &mut ChaCha8Rng, budget: Budget) -> OptResult {
        let n = budget.population.max(1);
        let d = problem.dim();
        let (lo, hi) = (problem.lower(), problem.upper());
        let range: Vec<f64> = lo
            .iter()
            .zip(hi)
            .map(|(l, h)| (h - l).max(1e-300))
            .collect();
        let inv_range: Vec<f64> = range.iter().map(|r| 1.0 / r).collect();
        let mut tr = Tracker::new(problem, budget.iterations);
        let mut x = vec![0.0; n * d];
        let mut cost = vec![f64::INFINITY; n];
        for i in 0..n {
            let xi = &mut x[i * d..(i + 1) * d];
            random_point(problem, rng, xi);
            cost[i] = tr.eval(xi);
        }
        tr.end_iteration();
        let mut old = x.clone();
        let mut old_cost = cost.clone();
        for k in 1..budget.iterations {
            old.copy_from_slice(&x);
            old_cost.copy_from_slice(&cost);
            let alpha = geometric(self.alpha0, self.alpha_end, k, budget.iterations);
            for i in 0..n {
                let xi = &mut x[i * d..(i + 1) * d];
                for j in 0..n {
                    if old_cost[j] < old_cost[i] {
                        let xj = &old[j * d..(j + 1) * d];
                        let mut r2 = 0.0;
                        for t in 0..d {
                            let dt = (xi[t] - xj[t]) * inv_range[t];
                            r2 += dt * dt;
                        }
                        let beta = self.beta0 * (-self.gamma * r2.sqrt()).exp(); // Eqs. 19-20
                        for t in 0..d {
                            xi[t] += beta * (xj[t] - xi[t]); // Eq. 18, attraction
                        }
                    }
                }
                for t in 0..d {
                    xi[t] += alpha * (rng.random::<f64>() - 0.5) * range[t]; // Eq. 18, random walk
                }
                clamp_into(problem, xi, None);
                cost[i] = tr.eval(xi);
            }
            tr.end_iteration();
        }
        tr.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::super::optimizer::Sphere;
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn alpha_decays_geometrically_between_its_ends() {
        assert_eq!(geometric(0.2, 0.002, 1, 50), 0.2);
        assert!((geometric(0.2, 0.002, 49, 50) - 0.002).abs() < 1e-15);
        assert!(geometric(0.2, 0.002, 25, 50) < 0.2 && geometric(0.2, 0.002, 25, 50) > 0.002);
    }

    #[test]
    fn one_evaluation_per_firefly_and_iteration() {
        let p = Sphere::new(3, 2.0);
        let r = Firefly::default().minimize(
            &p,
            &mut ChaCha8Rng::seed_from_u64(1),
            Budget {
                iterations: 10,
                population: 7,
            },
        );
        assert_eq!(r.evaluations, 70);
    }
}
