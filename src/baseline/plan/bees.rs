//! The Bees algorithm, the paper's Eq. 21 and Table 4 (values of Table 5).
//!
//! Table 4's names, as read here:
//! - SB = 20 scout bees: the population of sites, random at the start (global search);
//! - SLB = 5 selected bees: the best sites, searched locally;
//! - RB = 50 recruited bees per iteration, spread evenly over the selected sites (10 each),
//!   placed by Eq. 21 (neighbourhood search);
//! - FB = 10 fittest bees: the best `FB / SLB` = 2 of each patch (site and recruits), kept;
//! - SB - FB = 10 remaining bees: new random scouts (global search).
//!
//! Eq. 21 as printed, `x_recruit = x_selected + 0.1 x_selected random(0, 1)`, scales the patch
//! with the coordinate's value and only ever moves in the + direction (a site at the origin
//! would recruit nothing new). Here the patch is centred: `x_recruit = x_selected + ngh (2 u - 1)`,
//! `u` uniform in [0, 1), with the patch size `ngh` = 0.1 of each dimension's range at the
//! first iteration, as Eq. 21's 0.1, shrinking geometrically to `ngh_end` (0.002 of the range)
//! at the last one (the neighbourhood shrinking of the Bees algorithm the paper cites [29]).
//!
//! Evaluations: SB at iteration 0, then RB + (SB - FB) = 60 per iteration, so 2,960 for the
//! Table 5 budget of 50 iterations (the paper's own setting; reported, not hidden).
//! `Budget::population` sets RB (its default 50 is Table 4's RB).

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::firefly::geometric;
use super::optimizer::{Budget, OptResult, Optimizer, Problem, Tracker, clamp_into, random_point};

/// Bees algorithm (Eq. 21, Table 4). `Default` is the paper's Table 5; the number of recruited
/// bees per iteration is `Budget::population`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bees {
    /// Scout bees, the number of sites (20).
    pub scouts: usize,
    /// Selected sites searched locally (5).
    pub selected: usize,
    /// Fittest bees kept from the patches (10).
    pub fittest: usize,
    /// Patch size as a fraction of each dimension's range, first and last iteration (0.1, 0.002).
    pub ngh0: f64,
    pub ngh_end: f64,
}

impl Default for Bees {
    fn default() -> Self {
        Bees {
            scouts: 20,
            selected: 5,
            fittest: 10,
            ngh0: 0.1,
            ngh_end: 0.002,
        }
    }
}

impl Optimizer for Bees {
    fn name(&self) -> &str {
        "bees"
    }

    fn minimize(&self, problem: &dyn Problem, rng: &mut ChaCha8Rng, budget: Budget) -> OptResult {
        let d = problem.dim();
        let sb = self.scouts.max(1);
        let slb = self.selected.clamp(1, sb);
        let fb = self.fittest.clamp(slb, sb);
        let keep_per_patch = (fb / slb).max(1);
        let rb = budget.population.max(slb);
        let (lo, hi) = (problem.lower(), problem.upper());
        let range: Vec<f64> = lo.iter().zip(hi).map(|(l, h)| h - l).collect();
        let mut tr = Tracker::new(problem, budget.iterations);
        // sites: sb points with their costs
        let mut sites = vec![0.0; sb * d];
        let mut cost = vec![f64::INFINITY; sb];
        for i in 0..sb {
            let xi = &mut sites[i * d..(i + 1) * d];
            random_point(problem, rng, xi);
            cost[i] = tr.eval(xi);
        }
        tr.end_iteration();
        let mut order: Vec<usize> = (0..sb).collect();
        let per_site_max = rb.div_ceil(slb);
        let mut patch = vec![0.0; (per_site_max + 1) * d];
        let mut patch_cost = vec![0.0; per_site_max + 1];
        let mut patch_order: Vec<usize> = Vec::with_capacity(per_site_max + 1);
        let mut next = vec![0.0; sb * d];
        let mut next_cost = vec![f64::INFINITY; sb];
        for k in 1..budget.iterations {
            let ngh = geometric(self.ngh0, self.ngh_end, k, budget.iterations);
            order.sort_by(|&a, &b| cost[a].total_cmp(&cost[b]).then(a.cmp(&b)));
            let mut filled = 0;
            for (s, &site) in order.iter().take(slb).enumerate() {
                // recruits of this patch: rb spread evenly, the first sites get the remainder
                let m = rb / slb + usize::from(s < rb % slb);
                let centre = &sites[site * d..(site + 1) * d];
                patch[..d].copy_from_slice(centre);
                patch_cost[0] = cost[site];
                for r in 1..=m {
                    let xr = &mut patch[r * d..(r + 1) * d];
                    for t in 0..d {
                        xr[t] = centre[t] + ngh * range[t] * (2.0 * rng.random::<f64>() - 1.0); // Eq. 21
                    }
                    clamp_into(problem, xr, None);
                    patch_cost[r] = tr.eval(xr);
                }
                patch_order.clear();
                patch_order.extend(0..=m);
                patch_order
                    .sort_by(|&a, &b| patch_cost[a].total_cmp(&patch_cost[b]).then(a.cmp(&b)));
                for &p in patch_order.iter().take(keep_per_patch) {
                    if filled < sb {
                        next[filled * d..(filled + 1) * d]
                            .copy_from_slice(&patch[p * d..(p + 1) * d]);
                        next_cost[filled] = patch_cost[p];
                        filled += 1;
                    }
                }
            }
            // the remaining SB - FB bees scout at random
            while filled < sb {
                let xi = &mut next[filled * d..(filled + 1) * d];
                random_point(problem, rng, xi);
                next_cost[filled] = tr.eval(xi);
                filled += 1;
            }
            std::mem::swap(&mut sites, &mut next);
            std::mem::swap(&mut cost, &mut next_cost);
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
    fn table_4_budget() {
        // SB at iteration 0, then RB + (SB - FB) = 50 + 10 per iteration
        let p = Sphere::new(4, 3.0);
        let r = Bees::default().minimize(&p, &mut ChaCha8Rng::seed_from_u64(2), Budget::default());
        assert_eq!(r.evaluations, 20 + 49 * 60);
        assert_eq!(r.history_evals[1], 80);
    }
}
