//! Path planning in the plane of flight (the paper's section 3.1). The exact shortest path
//! under a clearance, the reference every planner is measured against, is
//! [`crate::world::shortest_path`].
//!
//! - [`Optimizer`] / [`Problem`]: the object-safe optimizer interface.
//! - [`Cpso`] (Eqs. 13-17), [`Firefly`] (Eqs. 18-20), [`Bees`] (Eq. 21, Table 4) and
//!   [`Hybrid`] (B-CPSO-FF, Eqs. 22-24): the paper's four metaheuristics, Table 5 defaults.
//! - [`PathProblem`]: the path problem (Eq. 12 plus a penalty inside grown footprints).
//! - [`polish()`]: a documented post-processing (shortcut + pattern search), not in the paper,
//!   applied equally to every metaheuristic and counted in its evaluations.
//! - [`plan()`]: one call from a scenario to a checked [`PlanResult`]; [`bench`](mod@bench) runs many.

mod bees;
mod cost;
mod cpso;
mod firefly;
mod hybrid;
mod optimizer;
mod polish;

use std::sync::Arc;
use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::world::{
    Obstacles, scenario_shortest_path, shared_obstacles, shortest_path, shortest_path_within,
};
pub use bees::Bees;
pub use cost::PathProblem;
pub use cpso::Cpso;
pub use firefly::Firefly;
pub use hybrid::Hybrid;
pub use optimizer::{Budget, OptResult, Optimizer, Problem, Sphere};
pub use polish::{PolishParams, polish};

use crate::error::{Error, Result};
use crate::world::Scenario;
use crate::world::polyline_length;

/// A planner.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Algorithm {
    Cpso,
    Firefly,
    Bees,
    Hybrid,
    Visibility,
}

impl Algorithm {
    /// Every planner, in the order of the paper plus the exact reference.
    pub const ALL: [Algorithm; 5] = [
        Algorithm::Cpso,
        Algorithm::Firefly,
        Algorithm::Bees,
        Algorithm::Hybrid,
        Algorithm::Visibility,
    ];
    /// The allowed names.
    pub const NAMES: [&'static str; 5] = ["cpso", "firefly", "bees", "hybrid", "visibility"];

    /// Parses a name (case-insensitive; `b-cpso-ff` is the hybrid, `ff` the firefly).
    pub fn parse(name: &str) -> Result<Self> {
        match name.trim().to_ascii_lowercase().as_str() {
            "cpso" => Ok(Algorithm::Cpso),
            "firefly" | "ff" => Ok(Algorithm::Firefly),
            "bees" | "bee" => Ok(Algorithm::Bees),
            "hybrid" | "b-cpso-ff" => Ok(Algorithm::Hybrid),
            "visibility" | "exact" => Ok(Algorithm::Visibility),
            _ => Err(Error::Config(format!(
                "unknown algorithm {name:?}; allowed: \"cpso\", \"firefly\", \"bees\", \"hybrid\", \"visibility\""
            ))),
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Algorithm::Cpso => "cpso",
            Algorithm::Firefly => "firefly",
            Algorithm::Bees => "bees",
            Algorithm::Hybrid => "hybrid",
            Algorithm::Visibility => "visibility",
        }
    }

    /// The optimizer of a metaheuristic with its Table 5 defaults (`None` for `Visibility`).
    pub fn optimizer(&self) -> Option<Box<dyn Optimizer>> {
        match self {
            Algorithm::Cpso => Some(Box::new(Cpso::default())),
            Algorithm::Firefly => Some(Box::new(Firefly::default())),
            Algorithm::Bees => Some(Box::new(Bees::default())),
            Algorithm::Hybrid => Some(Box::new(Hybrid::default())),
            Algorithm::Visibility => None,
        }
    }
}

impl std::str::FromStr for Algorithm {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Algorithm::parse(s)
    }
}

/// Options of [`plan`]. Every field says its unit and default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanOptions {
    /// Seed of the planner's ChaCha8 stream (0).
    pub seed: u64,
    /// Iterations, the initial population included (50, Table 5). >= 1.
    pub iterations: usize,
    /// Agents per iteration (50, Table 5; the recruited bees RB for `bees`). >= 1.
    pub population: usize,
    /// Clearance around the footprints, m (2.0). >= 0.
    pub clearance_m: f64,
    /// Guide waypoints K (3, i.e. 6 weights; see [`PathProblem`]). 1..=64.
    pub waypoints: usize,
    /// Largest perpendicular offset of a waypoint from the start-target line, as a fraction of
    /// the line's length (0.3). > 0.
    pub spread: f64,
    /// Decode with the repair of [`PathProblem`] (waypoints pushed out of footprints, legs detoured
    /// around the first footprint they cross) (true). `false` is the plain penalty method.
    pub repair: bool,
    /// Penalty per metre inside a grown footprint or outside the area (100). > 1.
    pub penalty_per_m: f64,
    /// Apply the [`polish`] post-processing (true).
    pub polish: bool,
    /// Also compute the exact optimum and the gap (true).
    pub reference: bool,
    /// Half-width of the corridor search after the polish, m (0: none, the default). When
    /// positive, the polished path is refined by the shortest path that bends only at the
    /// corners within this distance of it ([`crate::world::shortest_path_within`]); the
    /// corridor doubles until its corners join start and target, and the shorter
    /// collision-free path of the two is kept; while the search improves the path, up to
    /// [`CORRIDOR_ROUNDS`] more rounds search the same width around the last path found (each
    /// reaches corners the one before did not). Not in the paper: for districts, where a
    /// few guide waypoints cannot follow a route that turns many times (docs/scale.md). >= 0.
    pub corridor_m: f64,
}

impl PlanOptions {
    /// The defaults, the paper's Table 5 budget: declared here once, and read by the bindings'
    /// signatures and by Python (`_core.PLAN_DEFAULTS`).
    pub const DEFAULT: PlanOptions = PlanOptions {
        seed: 0,
        iterations: 50,
        population: 50,
        clearance_m: 2.0,
        waypoints: 3,
        spread: 0.3,
        repair: true,
        penalty_per_m: 100.0,
        polish: true,
        reference: true,
        corridor_m: 0.0,
    };
}

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions::DEFAULT
    }
}

/// Largest planner budget, iterations times population (cost evaluations): 10 million, about
/// 10 s of planning; a larger request is refused before anything is allocated.
pub const MAX_EVALUATIONS: usize = 10_000_000;

impl PlanOptions {
    /// Checks every field; the error says what is allowed.
    pub fn validate(&self) -> Result<()> {
        if self.iterations.saturating_mul(self.population) > MAX_EVALUATIONS {
            return Err(Error::Config(format!(
                "iterations * population = {} * {} exceeds the largest budget, {MAX_EVALUATIONS} evaluations",
                self.iterations, self.population
            )));
        }
        if self.iterations == 0 {
            return Err(Error::Config(
                "iterations must be a positive integer (>= 1), got 0".into(),
            ));
        }
        if self.population == 0 {
            return Err(Error::Config(
                "population must be a positive integer (>= 1), got 0".into(),
            ));
        }
        if !(self.clearance_m.is_finite() && self.clearance_m >= 0.0) {
            return Err(Error::Config(format!(
                "clearance must be a finite number >= 0 m, got {}",
                self.clearance_m
            )));
        }
        if self.waypoints == 0 || self.waypoints > cost::MAX_WAYPOINTS {
            return Err(Error::Config(format!(
                "waypoints must be an integer in 1..={}, got {}",
                cost::MAX_WAYPOINTS,
                self.waypoints
            )));
        }
        if !(self.spread.is_finite() && self.spread > 0.0) {
            return Err(Error::Config(format!(
                "spread must be a finite number > 0, got {}",
                self.spread
            )));
        }
        if !(self.corridor_m.is_finite() && self.corridor_m >= 0.0) {
            return Err(Error::Config(format!(
                "corridor must be a finite number >= 0 m (0: no corridor search), got {}",
                self.corridor_m
            )));
        }
        if !(self.penalty_per_m.is_finite() && self.penalty_per_m > 1.0) {
            return Err(Error::Config(format!(
                "penalty_per_m must be a finite number > 1, got {}",
                self.penalty_per_m
            )));
        }
        Ok(())
    }
}

/// A planned path, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanResult {
    pub algorithm: Algorithm,
    /// From start to target, both included, in the plane of flight, m.
    pub waypoints: Vec<[f64; 2]>,
    /// Length of `waypoints`, m.
    pub length_m: f64,
    /// Cost of the returned path (length + penalties), m.
    pub cost: f64,
    /// Best cost after each iteration of the metaheuristic (empty for `visibility`).
    pub history: Vec<f64>,
    /// Cost evaluations spent up to the end of each iteration.
    pub history_evals: Vec<usize>,
    /// Every improvement of the metaheuristic's best: (evaluations so far, new best cost).
    pub improvements: Vec<(usize, f64)>,
    /// All cost evaluations, the post-processing included.
    pub evaluations: usize,
    /// Of which the post-processing.
    pub polish_evaluations: usize,
    /// Length of the metaheuristic's own best path, before the post-processing, m.
    pub raw_length_m: f64,
    /// Whether the raw path was collision-free.
    pub raw_collision_free: bool,
    /// Exact segment-against-box check of `waypoints` (grown footprints, flight area).
    pub collision_free: bool,
    /// Wall time of the planning (the reference excluded), s.
    pub seconds: f64,
    /// The exact optimum under the same clearance, m (`None` if not asked or unreachable).
    pub optimal_length_m: Option<f64>,
    /// `length_m / optimal_length_m - 1`.
    pub gap: Option<f64>,
}

impl PlanResult {
    /// Evaluations until the best cost of the metaheuristic was within `rel` (0.01) of its
    /// final value, counted to the evaluation (not the iteration).
    pub fn evaluations_to_within(&self, rel: f64) -> usize {
        let Some(&last) = self.history.last() else {
            return 0;
        };
        self.evaluations_to_reach(last * (1.0 + rel)).unwrap_or(0)
    }
}

impl PlanResult {
    /// Evaluations until the metaheuristic's best cost was at most `cost` (`None`: never),
    /// counted to the evaluation.
    pub fn evaluations_to_reach(&self, cost: f64) -> Option<usize> {
        self.improvements
            .iter()
            .find(|(_, c)| *c <= cost)
            .map(|(e, _)| *e)
    }
}

/// Plans a path through `scenario` with `algorithm` (see the module docs).
pub fn plan(scenario: &Scenario, algorithm: Algorithm, opts: &PlanOptions) -> Result<PlanResult> {
    opts.validate()?;
    let obstacles = Arc::new(Obstacles::new(scenario, opts.clearance_m)?);
    plan_on(scenario, obstacles, algorithm, opts)
}

/// [`plan`] on the obstacles the scenario's map shares ([`shared_obstacles`]): a plan on a
/// map already planned on (another pair of ends, another seed) does not build them again,
/// nor the exact search's corners.
pub fn plan_shared(
    scenario: &Arc<Scenario>,
    algorithm: Algorithm,
    opts: &PlanOptions,
) -> Result<PlanResult> {
    opts.validate()?;
    let obstacles = shared_obstacles(scenario, opts.clearance_m)?;
    plan_on(scenario, obstacles, algorithm, opts)
}

fn plan_on(
    scenario: &Scenario,
    obstacles: Arc<Obstacles>,
    algorithm: Algorithm,
    opts: &PlanOptions,
) -> Result<PlanResult> {
    let start = [scenario.start[0], scenario.start[1]];
    let target = [scenario.target[0], scenario.target[1]];
    for (name, p) in [("start", start), ("target", target)] {
        if obstacles.blocked(p) {
            return Err(Error::Plan(format!(
                "the {name} {p:?} lies inside a footprint grown by the clearance {} m, or outside the bounds",
                opts.clearance_m
            )));
        }
    }
    let t_ref = Instant::now();
    let reference = if opts.reference || algorithm == Algorithm::Visibility {
        match shortest_path(&obstacles, start, target) {
            Ok(sp) => Some(sp),
            Err(e) if algorithm == Algorithm::Visibility => return Err(e),
            Err(_) => None,
        }
    } else {
        None
    };
    let optimal = reference.as_ref().map(|r| r.length_m);
    let ref_seconds = t_ref.elapsed().as_secs_f64();
    let t0 = Instant::now();
    let problem = PathProblem::new(
        obstacles,
        start,
        target,
        opts.waypoints,
        opts.spread,
        opts.penalty_per_m,
        opts.repair,
    )?;
    let Some(opt) = algorithm.optimizer() else {
        let sp = reference.expect("visibility computed above");
        let cost = problem.polyline_cost(&sp.waypoints);
        let free = problem.obstacles.path_free(&sp.waypoints);
        return Ok(PlanResult {
            algorithm,
            length_m: sp.length_m,
            cost,
            history: Vec::new(),
            history_evals: Vec::new(),
            improvements: Vec::new(),
            evaluations: 0,
            polish_evaluations: 0,
            raw_length_m: sp.length_m,
            raw_collision_free: free,
            collision_free: free,
            seconds: ref_seconds,
            optimal_length_m: optimal,
            gap: Some(0.0),
            waypoints: sp.waypoints,
        });
    };
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let res = opt.minimize(
        &problem,
        &mut rng,
        Budget {
            iterations: opts.iterations,
            population: opts.population,
        },
    );
    let mut pts = problem.decode(&res.best_x);
    let raw_length_m = polyline_length(&pts);
    let raw_collision_free = problem.obstacles.path_free(&pts);
    let mut polish_evaluations = if opts.polish {
        polish::polish(&problem, &mut pts, &PolishParams::default())
    } else {
        0
    };
    if opts.corridor_m > 0.0 {
        polish_evaluations += corridor_search(&problem.obstacles, &mut pts, opts.corridor_m);
    }
    let seconds = t0.elapsed().as_secs_f64();
    let length_m = polyline_length(&pts);
    let collision_free = problem.obstacles.path_free(&pts);
    Ok(PlanResult {
        algorithm,
        cost: problem.polyline_cost(&pts),
        waypoints: pts,
        length_m,
        history: res.history,
        history_evals: res.history_evals,
        improvements: res.improvements,
        evaluations: res.evaluations + polish_evaluations,
        polish_evaluations,
        raw_length_m,
        raw_collision_free,
        collision_free,
        seconds,
        optimal_length_m: optimal,
        gap: optimal.map(|o| length_m / o - 1.0),
    })
}

/// The corridor search of [`PlanOptions::corridor_m`] on `pts` (start to target): the
/// shortest path bending only at corners within `half_width_m` of `pts`, the corridor doubled
/// until they join the ends or it spans the area; `pts` becomes that path when `pts` is not
/// collision-free or the path is shorter. Returns the exact segment tests done.
fn corridor_search(obstacles: &Obstacles, pts: &mut Vec<[f64; 2]>, half_width_m: f64) -> usize {
    let (Some(&start), Some(&target)) = (pts.first(), pts.last()) else {
        return 0;
    };
    let a = &obstacles.area;
    let span = (a.x1 - a.x0).hypot(a.y1 - a.y0);
    let mut tests = 0;
    let mut w = half_width_m;
    loop {
        let (found, t) = shortest_path_within(obstacles, start, target, pts, w, f64::INFINITY);
        tests += t;
        if let Some(sp) = found {
            if !obstacles.path_free(pts) || sp.length_m < polyline_length(pts) {
                *pts = sp.waypoints;
                // again around the better path: its corridor reaches corners the first did not;
                // only a shorter path counts, and the bound prunes the rest
                for _ in 0..CORRIDOR_ROUNDS {
                    let bound = polyline_length(pts) * (1.0 - 1e-9);
                    let (again, t) = shortest_path_within(obstacles, start, target, pts, w, bound);
                    tests += t;
                    match again {
                        Some(sp) if sp.length_m < bound => {
                            *pts = sp.waypoints;
                        }
                        _ => break,
                    }
                }
            }
            return tests;
        }
        if w >= span {
            return tests;
        }
        w *= 2.0;
    }
}

/// Most further rounds of the corridor search, each around the path the last one found.
pub const CORRIDOR_ROUNDS: usize = 8;

/// Many plans for a benchmark: every scenario x every seed with one algorithm.
pub mod bench {
    use super::*;

    /// One run of a benchmark.
    #[derive(Debug, Clone, PartialEq)]
    pub struct Record {
        pub scenario: usize,
        pub seed: u64,
        pub length_m: f64,
        pub optimal_length_m: f64,
        pub gap: f64,
        pub raw_gap: f64,
        pub collision_free: bool,
        pub raw_collision_free: bool,
        pub evaluations: usize,
        pub evaluations_to_1pct: usize,
        /// Evaluations until the optimizer's best cost was within 1% of the exact optimum
        /// (`None`: never, or no optimum).
        pub evaluations_to_1pct_of_optimum: Option<usize>,
        pub seconds: f64,
    }

    /// Plans every scenario with every seed; the exact optimum of each scenario is computed
    /// once. Runs sequentially (timings are per plan on one core).
    pub fn run(
        scenarios: &[Scenario],
        algorithm: Algorithm,
        seeds: &[u64],
        opts: &PlanOptions,
    ) -> Result<Vec<Record>> {
        let mut out = Vec::with_capacity(scenarios.len() * seeds.len());
        for (si, sc) in scenarios.iter().enumerate() {
            let optimal = scenario_shortest_path(sc, opts.clearance_m)
                .map(|s| s.length_m)
                .unwrap_or(f64::NAN);
            for &seed in seeds {
                let o = PlanOptions {
                    seed,
                    reference: false,
                    ..*opts
                };
                let r = plan(sc, algorithm, &o)?;
                out.push(Record {
                    scenario: si,
                    seed,
                    length_m: r.length_m,
                    optimal_length_m: optimal,
                    gap: r.length_m / optimal - 1.0,
                    raw_gap: r.raw_length_m / optimal - 1.0,
                    collision_free: r.collision_free,
                    raw_collision_free: r.raw_collision_free,
                    evaluations: r.evaluations,
                    evaluations_to_1pct: r.evaluations_to_within(0.01),
                    evaluations_to_1pct_of_optimum: r.evaluations_to_reach(optimal * 1.01),
                    seconds: r.seconds,
                });
            }
        }
        Ok(out)
    }
}
