//! The hybrid B-CPSO-FF, the paper's Eqs. 22-24 on top of Eqs. 13-15 (chaotic inertia) and
//! the Bees algorithm's neighbourhood and scout search (Eq. 21, Table 4).
//!
//! CPSO-FF part (Eqs. 22-24): the random factors `r1`, `r2` of the PSO update (Eq. 16) are
//! replaced by the firefly attractiveness (Eq. 19, beta0 = 1) of the particle's own best and
//! of the global best, at the distances of Eqs. 22-23 (measured, as in [`super::firefly`], on
//! coordinates divided by each dimension's range, with gamma = 1):
//!
//! ```text
//! v <- W_new v + c1 exp(-gamma r_pbest) (pbest - x) + c2 exp(-gamma r_gbest) (gbest - x)
//! x <- x + v
//! ```
//!
//! Eq. 24 as printed reads `x <- W_new x + ...`, i.e. the inertia multiplies the *position*,
//! which drags every particle toward the coordinate origin; it is read here as the velocity
//! update of Eq. 16 followed by Eq. 17, the only reading under which the equation is
//! translation invariant. W_new is Eqs. 13-15 exactly as in [`super::cpso`] (same guarded
//! logistic map, same 0.9 -> 0.3 schedule, c1 = c2 = 1.125, same velocity clamp).
//!
//! How the agents are handed between the parts (the paper's Fig. 3 is not available; this is
//! the choice made): of the `population` (50) evaluations of an iteration,
//! - `population - sites * recruits - scouts` (30) go to the CPSO-FF swarm, one per particle;
//! - `sites * recruits` (5 x 2) go to the Bees neighbourhood search: the `sites` best personal
//!   bests (the selected bees) each recruit `recruits` bees by Eq. 21 (centred patch, size 0.05
//!   of the range shrinking geometrically to 0.001, see [`super::bees`]); a recruit better than
//!   its site becomes that particle's personal best, so the swarm follows it;
//! - `scouts` (10) go to the Bees global search: random points; a scout better than the worst
//!   personal best replaces that particle (position, personal best, zero velocity), which is
//!   how stuck particles escape a local minimum.
//!
//! Iteration 0 evaluates `population` random points and keeps the best as the swarm, so the
//! Table 5 budget (50 x 50) is exactly 2,500 evaluations, as for CPSO and the firefly.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::cpso::inertia;
use super::firefly::geometric;
use super::optimizer::{
    Budget, OptResult, Optimizer, Problem, Tracker, clamp_into, logistic_step, random_point,
};

/// B-CPSO-FF (Eqs. 13-15, 21-24). `Default` is the paper's Table 5 plus the hand-over of the
/// module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hybrid {
    pub beta0: f64,
    pub mu: f64,
    pub w_max: f64,
    pub w_min: f64,
    pub c1: f64,
    pub c2: f64,
    /// Absorption coefficient of the attractiveness in Eq. 24 (1).
    pub gamma: f64,
    /// Velocity limit as a fraction of each dimension's range (0.2).
    pub v_max_frac: f64,
    /// Selected sites of the neighbourhood search (5) and recruits per site (2).
    pub sites: usize,
    pub recruits: usize,
    /// Random scouts per iteration (10; with the 10 recruits, the Bees part spends 20 of the
    /// 50 evaluations of an iteration, Table 4's SB = 20).
    pub scouts: usize,
    /// Patch size as a fraction of the range, first and last iteration (0.05, 0.001).
    pub ngh0: f64,
    pub ngh_end: f64,
}

impl Default for Hybrid {
    fn default() -> Self {
        Hybrid {
            beta0: 0.3,
            mu: 4.0,
            w_max: 0.9,
            w_min: 0.3,
            c1: 1.125,
            c2: 1.125,
            gamma: 1.0,
            v_max_frac: 0.2,
            sites: 5,
            recruits: 2,
            scouts: 10,
            ngh0: 0.05,
            ngh_end: 0.001,
        }
    }
}

impl Optimizer for Hybrid {
    fn name(&self) -> &str {
        "hybrid"
    }

    fn minimize(&self, problem: &dyn Problem, rng: &mut ChaCha8Rng, budget: Budget) -> OptResult {
        let pop = budget.population.max(1);
        let d = problem.dim();
        // Shrink the bees' share for tiny populations so that the swarm keeps >= 1 particle.
        let mut sites = self.sites;
        let mut scouts = self.scouts;
        while pop < sites * self.recruits + scouts + 1 && (sites > 0 || scouts > 0) {
            if scouts > 0 {
                scouts -= 1;
            } else {
                sites -= 1;
            }
        }
        let n = pop - sites * self.recruits - scouts;
        let (lo, hi) = (problem.lower(), problem.upper());
        let range: Vec<f64> = lo
            .iter()
            .zip(hi)
            .map(|(l, h)| (h - l).max(1e-300))
            .collect();
        let inv_range: Vec<f64> = range.iter().map(|r| 1.0 / r).collect();
        let vmax: Vec<f64> = range.iter().map(|r| self.v_max_frac * r).collect();
        let mut tr = Tracker::new(problem, budget.iterations);

        // Iteration 0: pop random points, the best n become the swarm.
        let mut init = vec![0.0; pop * d];
        let mut init_cost = vec![0.0; pop];
        for i in 0..pop {
            let xi = &mut init[i * d..(i + 1) * d];
            random_point(problem, rng, xi);
            init_cost[i] = tr.eval(xi);
        }
        let mut order: Vec<usize> = (0..pop).collect();
        order.sort_by(|&a, &b| init_cost[a].total_cmp(&init_cost[b]).then(a.cmp(&b)));
        let mut x = vec![0.0; n * d];
        let mut pcost = vec![0.0; n];
        for (i, &o) in order.iter().take(n).enumerate() {
            x[i * d..(i + 1) * d].copy_from_slice(&init[o * d..(o + 1) * d]);
            pcost[i] = init_cost[o];
        }
        let mut pbest = x.clone();
        let mut v = vec![0.0; n * d];
        tr.end_iteration();

        let mut gbest = tr.best_x.clone();
        let mut beta = self.beta0;
        let mut recruit = vec![0.0; d];
        let mut porder: Vec<usize> = (0..n).collect();
        for k in 1..budget.iterations {
            beta = logistic_step(beta, self.mu, rng); // Eq. 13
            let w_new = inertia(self.w_max, self.w_min, k, budget.iterations) * beta; // Eqs. 14-15
            // CPSO-FF swarm (Eqs. 22-24)
            for i in 0..n {
                let xi = &mut x[i * d..(i + 1) * d];
                let vi = &mut v[i * d..(i + 1) * d];
                let pi = &pbest[i * d..(i + 1) * d];
                let (mut rp2, mut rg2) = (0.0, 0.0);
                for t in 0..d {
                    let a = (pi[t] - xi[t]) * inv_range[t];
                    let b = (gbest[t] - xi[t]) * inv_range[t];
                    rp2 += a * a;
                    rg2 += b * b;
                }
                let ap = self.c1 * (-self.gamma * rp2.sqrt()).exp(); // Eq. 22 in Eq. 24
                let ag = self.c2 * (-self.gamma * rg2.sqrt()).exp(); // Eq. 23 in Eq. 24
                for t in 0..d {
                    let vt = w_new * vi[t] + ap * (pi[t] - xi[t]) + ag * (gbest[t] - xi[t]);
                    vi[t] = vt.clamp(-vmax[t], vmax[t]);
                    xi[t] += vi[t];
                }
                clamp_into(problem, xi, Some(vi));
                let c = tr.eval(xi);
                if c < pcost[i] {
                    pcost[i] = c;
                    pbest[i * d..(i + 1) * d].copy_from_slice(xi);
                }
            }
            // Bees neighbourhood search around the best personal bests (Eq. 21)
            porder.sort_by(|&a, &b| pcost[a].total_cmp(&pcost[b]).then(a.cmp(&b)));
            let ngh = geometric(self.ngh0, self.ngh_end, k, budget.iterations);
            for s in 0..sites {
                let site = porder[s % n];
                for _ in 0..self.recruits {
                    let centre = &pbest[site * d..(site + 1) * d];
                    for t in 0..d {
                        recruit[t] = centre[t] + ngh * range[t] * (2.0 * rng.random::<f64>() - 1.0);
                    }
                    clamp_into(problem, &mut recruit, None);
                    let c = tr.eval(&recruit);
                    if c < pcost[site] {
                        pcost[site] = c;
                        pbest[site * d..(site + 1) * d].copy_from_slice(&recruit);
                    }
                }
            }
            // Bees global search: scouts replace the worst particles they beat
            for _ in 0..scouts {
                random_point(problem, rng, &mut recruit);
                let c = tr.eval(&recruit);
                let worst = (0..n)
                    .max_by(|&a, &b| pcost[a].total_cmp(&pcost[b]).then(b.cmp(&a)))
                    .unwrap_or(0);
                if c < pcost[worst] {
                    pcost[worst] = c;
                    pbest[worst * d..(worst + 1) * d].copy_from_slice(&recruit);
                    x[worst * d..(worst + 1) * d].copy_from_slice(&recruit);
                    v[worst * d..(worst + 1) * d].fill(0.0);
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
    fn spends_exactly_the_table_5_budget_and_handles_tiny_populations() {
        let p = Sphere::new(4, 3.0);
        let r =
            Hybrid::default().minimize(&p, &mut ChaCha8Rng::seed_from_u64(0), Budget::default());
        assert_eq!(r.evaluations, 2500);
        for pop in 1..=21 {
            let r = Hybrid::default().minimize(
                &p,
                &mut ChaCha8Rng::seed_from_u64(0),
                Budget {
                    iterations: 3,
                    population: pop,
                },
            );
            assert_eq!(r.evaluations, 3 * pop, "population {pop}");
        }
    }
}
