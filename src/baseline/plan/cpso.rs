//! Chaotic particle swarm optimisation, the paper's Eqs. 13-17 with Table 2 / Table 5 values.
//!
//! - Eq. 13: `beta_{k+1} = mu beta_k (1 - beta_k)`, mu = 4, beta_0 = 0.3: one chaotic
//!   sequence, one step per iteration, shared by the swarm. The logistic map at mu = 4 is
//!   absorbed at 0 (from 0, 0.5, 1) and at 0.75 (from 0.25, 0.75); a value within 1e-9 of any
//!   of these is redrawn from the seeded RNG ([`super::optimizer::logistic_step`]).
//! - Eq. 14: `W = W_max - (W_max - W_min) k / k_max`, 0.9 to 0.3 linearly over the iterations.
//! - Eq. 15: `W_new = W beta_{k+1}`.
//! - Eq. 16: `v <- W_new v + c1 r1 (pbest - x) + c2 r2 (gbest - x)`, c1 = c2 = 1.125, with
//!   `r1`, `r2` uniform in [0, 1) drawn per particle and per dimension.
//! - Eq. 17: `x <- x + v`.
//!
//! Not in the paper (standard PSO practice): velocities are clamped to `v_max_frac` (0.2) of
//! each dimension's range, and a particle leaving the bounds is put back on them with that
//! velocity component zeroed. Initial velocities are zero.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::optimizer::{
    Budget, OptResult, Optimizer, Problem, Tracker, clamp_into, logistic_step, random_point,
};

/// Chaotic PSO (Eqs. 13-17). `Default` is the paper's Table 5.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cpso {
    /// Initial value of the chaotic sequence, in (0, 1) (0.3).
    pub beta0: f64,
    /// Logistic-map parameter (4).
    pub mu: f64,
    /// Inertia weight at the first and last iteration (0.9, 0.3).
    pub w_max: f64,
    pub w_min: f64,
    /// Acceleration coefficients (1.125, 1.125).
    pub c1: f64,
    pub c2: f64,
    /// Velocity limit as a fraction of each dimension's range (0.2).
    pub v_max_frac: f64,
}

impl Default for Cpso {
    fn default() -> Self {
        Cpso {
            beta0: 0.3,
            mu: 4.0,
            w_max: 0.9,
            w_min: 0.3,
            c1: 1.125,
            c2: 1.125,
            v_max_frac: 0.2,
        }
    }
}

/// Inertia weight of Eq. 14 at iteration `k` of `k_max` (linear from `w_max` to `w_min`).
#[inline]
pub(crate) fn inertia(w_max: f64, w_min: f64, k: usize, k_max: usize) -> f64 {
    let frac = if k_max <= 1 {
        1.0
    } else {
        k as f64 / (k_max - 1) as f64
    };
    w_max - (w_max - w_min) * frac
}

impl Optimizer for Cpso {
    fn name(&self) -> &str {
        "cpso"
    }

    fn minimize(&self, problem: &dyn Problem, rng: &mut ChaCha8Rng, budget: Budget) -> OptResult {
        let n = budget.population.max(1);
        let d = problem.dim();
        let (lo, hi) = (problem.lower(), problem.upper());
        let vmax: Vec<f64> = lo
            .iter()
            .zip(hi)
            .map(|(l, h)| self.v_max_frac * (h - l))
            .collect();
        let mut tr = Tracker::new(problem, budget.iterations);
        let mut x = vec![0.0; n * d];
        let mut v = vec![0.0; n * d];
        let mut pbest = vec![0.0; n * d];
        let mut pcost = vec![f64::INFINITY; n];
        for i in 0..n {
            let xi = &mut x[i * d..(i + 1) * d];
            random_point(problem, rng, xi);
            pcost[i] = tr.eval(xi);
            pbest[i * d..(i + 1) * d].copy_from_slice(xi);
        }
        tr.end_iteration();
        let mut gbest = tr.best_x.clone();
        let mut beta = self.beta0;
        for k in 1..budget.iterations {
            beta = logistic_step(beta, self.mu, rng); // Eq. 13
            let w_new = inertia(self.w_max, self.w_min, k, budget.iterations) * beta; // Eqs. 14-15
            for i in 0..n {
                let xi = &mut x[i * d..(i + 1) * d];
                let vi = &mut v[i * d..(i + 1) * d];
                let pi = &pbest[i * d..(i + 1) * d];
                for t in 0..d {
                    let r1 = rng.random::<f64>();
                    let r2 = rng.random::<f64>();
                    let vt = w_new * vi[t]
                        + self.c1 * r1 * (pi[t] - xi[t])
                        + self.c2 * r2 * (gbest[t] - xi[t]); // Eq. 16
                    vi[t] = vt.clamp(-vmax[t], vmax[t]);
                    xi[t] += vi[t]; // Eq. 17
                }
                clamp_into(problem, xi, Some(vi));
                let c = tr.eval(xi);
                if c < pcost[i] {
                    pcost[i] = c;
                    pbest[i * d..(i + 1) * d].copy_from_slice(xi);
                }
            }
            gbest.copy_from_slice(&tr.best_x);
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
    fn inertia_goes_linearly_from_w_max_to_w_min() {
        // Eq. 14 over 50 iterations
        assert_eq!(inertia(0.9, 0.3, 0, 50), 0.9);
        assert!((inertia(0.9, 0.3, 49, 50) - 0.3).abs() < 1e-12);
        assert!((inertia(0.9, 0.3, 1, 3) - 0.6).abs() < 1e-12);
    }

    #[test]
    fn spends_population_times_iterations() {
        let p = Sphere::new(4, 3.0);
        let r = Cpso::default().minimize(&p, &mut ChaCha8Rng::seed_from_u64(0), Budget::default());
        assert_eq!(r.evaluations, 2500);
        assert_eq!(r.history_evals[0], 50);
        assert!(r.history.windows(2).all(|w| w[1] <= w[0]));
    }
}
