//! Gain tuning by chaotic PSO (the paper's Eqs. 26-27, i.e. its CPSO of Eqs. 13-17 over the
//! 18 gains) within Table 6's search box ([`Gains::table6_bounds`]).
//!
//! Fitness: the mean-squared 3-D tracking error of a closed-loop simulation of the model
//! (RK4 at 100 Hz, the same controller, no world, no rendering), over the whole trajectory or
//! a window of it, multiplied by `1 + 100 f` and plus `1e-4 f` where `f` is the fraction of
//! saturated steps (so a saturating gain set never wins), and `1e3` plus the remaining steps if
//! the error exceeds 5 m (diverged; the simulation stops there).
//!
//! The optimizer is the planners' [`Cpso`] through the object-safe
//! [`Optimizer`] trait, with a `ChaCha8Rng` seeded from the caller's seed: the same seed gives
//! the same gains bit for bit.
//!
//! Online mode ([`OnlineTuning`], the paper's "on-line" tuning): during a flight, every
//! `period_s` the gains are re-tuned by a small CPSO over a receding horizon of `horizon_s`
//! simulated from the current state and controller state; the new gains replace the current
//! ones only if they score better on that horizon. [`super::FlightMetrics::tuning_cpu_s`]
//! reports the CPU cost.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::plan::{Budget, Cpso, Optimizer, Problem};
use super::tracking::Controller;
use super::trajectory::Trajectory;
use crate::env::{ControllerConfig, Gains};
use crate::error::{Result, config_err};
use crate::model::{DT_S, Quadrotor, State};
use crate::world::Scenario;

/// Offline tuning settings. Every field says its unit and default.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TuneOptions {
    pub controller: ControllerConfig,
    /// Simulated time window `(t0, t1)` of the trajectory, s; for `t0 > 0` the drone starts
    /// airborne on the reference (its position and velocity at `t0`, level). `None` (default):
    /// the whole trajectory from rest on the ground at `t = 0`.
    pub window_s: Option<(f64, f64)>,
}

/// What tuning found.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneResult {
    pub gains: Gains,
    /// Fitness (tracking MSE, m^2, with the saturation penalty) of `gains`.
    pub cost: f64,
    /// Fitness of [`Gains::hand_set`] on the same simulation.
    pub hand_set_cost: f64,
    /// Best cost after each CPSO iteration.
    pub history: Vec<f64>,
    pub evaluations: usize,
}

/// Online tuning settings. Every field says its unit and default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnlineTuning {
    /// Re-tune every `period_s` of flight, s. Default 5.0.
    pub period_s: f64,
    /// Receding horizon simulated per fitness evaluation, s. Default 2.0.
    pub horizon_s: f64,
    /// CPSO iterations per re-tune. Default 4.
    pub iterations: usize,
    /// CPSO particles per re-tune. Default 6.
    pub population: usize,
    /// Seed of the re-tunes (each one mixes in its step index). Default 0.
    pub seed: u64,
}

impl Default for OnlineTuning {
    fn default() -> Self {
        OnlineTuning {
            period_s: 5.0,
            horizon_s: 2.0,
            iterations: 4,
            population: 6,
            seed: 0,
        }
    }
}

impl OnlineTuning {
    pub fn validate(&self) -> Result<()> {
        if !(self.period_s >= DT_S && self.period_s.is_finite()) {
            return Err(config_err(format!(
                "period_s must be >= {DT_S}, got {}",
                self.period_s
            )));
        }
        if !(self.horizon_s >= DT_S && self.horizon_s <= 60.0) {
            return Err(config_err(format!(
                "horizon_s must be in [{DT_S}, 60], got {}",
                self.horizon_s
            )));
        }
        if self.iterations == 0 || self.population == 0 {
            return Err(config_err("iterations and population must be >= 1"));
        }
        Ok(())
    }
}

/// The closed-loop tracking problem over the 18 gains.
struct GainProblem<'a> {
    traj: &'a Trajectory,
    ctl: Controller,
    quad: Quadrotor,
    t0: f64,
    steps: usize,
    lower: [f64; 18],
    upper: [f64; 18],
}

impl GainProblem<'_> {
    fn simulate(&self, gains: &Gains) -> f64 {
        let mut ctl = self.ctl.clone();
        ctl.set_gains(*gains);
        let mut q = self.quad.clone();
        let (mut sq, mut sat) = (0.0, 0usize);
        for k in 0..self.steps {
            let t = self.t0 + k as f64 * DT_S;
            let out = ctl.step(&q.state, &self.traj.sample(t));
            q.step(&out.tf, DT_S);
            if out.saturated {
                sat += 1;
            }
            let e2 = (self.traj.sample(t + DT_S).pos_world - q.state.pos_world).norm_squared();
            if !(e2 <= 25.0) {
                return 1e3 + (self.steps - k) as f64;
            }
            sq += e2;
        }
        let n = self.steps.max(1) as f64;
        let f = sat as f64 / n;
        sq / n * (1.0 + 100.0 * f) + 1e-4 * f
    }
}

impl Problem for GainProblem<'_> {
    fn dim(&self) -> usize {
        18
    }
    fn lower(&self) -> &[f64] {
        &self.lower
    }
    fn upper(&self) -> &[f64] {
        &self.upper
    }
    fn cost(&self, x: &[f64]) -> f64 {
        let a: [f64; 18] = std::array::from_fn(|i| x[i]);
        self.simulate(&Gains::from_array(&a))
    }
}

fn bounds() -> ([f64; 18], [f64; 18]) {
    let b = Gains::table6_bounds();
    (
        std::array::from_fn(|i| b[i].0),
        std::array::from_fn(|i| b[i].1),
    )
}

fn run_cpso(
    problem: &GainProblem,
    seed: u64,
    iterations: usize,
    population: usize,
) -> (Gains, f64, Vec<f64>, usize) {
    let opt: Box<dyn Optimizer> = Box::new(Cpso::default());
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let r = opt.minimize(
        problem,
        &mut rng,
        Budget {
            iterations,
            population,
        },
    );
    let a: [f64; 18] = std::array::from_fn(|i| r.best_x[i]);
    (Gains::from_array(&a), r.best_cost, r.history, r.evaluations)
}

/// Tunes the 18 gains for flying `trajectory` in `scenario` by chaotic PSO (`iterations` x
/// `population`, seeded by `seed`) over Table 6's box. Deterministic for a seed.
pub fn tune_pid(
    scenario: &Scenario,
    trajectory: &Trajectory,
    seed: u64,
    iterations: usize,
    population: usize,
    opts: &TuneOptions,
) -> Result<TuneResult> {
    if iterations == 0 || population == 0 {
        return Err(config_err("iterations and population must be >= 1"));
    }
    opts.controller.validate()?;
    let (t0, t1) = opts.window_s.unwrap_or((0.0, trajectory.duration_s()));
    if !(t0 >= 0.0 && t1 > t0 && t1.is_finite()) {
        return Err(config_err(format!(
            "window_s must satisfy 0 <= t0 < t1, got ({t0}, {t1})"
        )));
    }
    let mut quad = Quadrotor::new(
        opts.controller.params,
        nalgebra::Vector3::from(scenario.start),
    );
    if t0 > 0.0 {
        // Start airborne on the reference: its position and velocity at t0, level.
        let r = trajectory.sample(t0);
        quad.state = State {
            pos_world: r.pos_world,
            vel_world: r.vel_world,
            ..Default::default()
        };
        quad.on_ground = false;
    }
    let (lower, upper) = bounds();
    let problem = GainProblem {
        traj: trajectory,
        ctl: Controller::new(Gains::hand_set(), opts.controller)?,
        quad,
        t0,
        steps: ((t1 - t0) / DT_S).round() as usize,
        lower,
        upper,
    };
    let (gains, cost, history, evaluations) = run_cpso(&problem, seed, iterations, population);
    let hand_set_cost = problem.simulate(&Gains::hand_set());
    Ok(TuneResult {
        gains,
        cost,
        hand_set_cost,
        history,
        evaluations,
    })
}

/// One online re-tune at time `t` from the current controller and drone: the better of the
/// current gains and the CPSO's best over the receding horizon.
pub(crate) fn retune(
    ctl: &Controller,
    quad: &Quadrotor,
    traj: &Trajectory,
    t: f64,
    o: &OnlineTuning,
    salt: u64,
) -> Gains {
    let (lower, upper) = bounds();
    let problem = GainProblem {
        traj,
        ctl: ctl.clone(),
        quad: quad.clone(),
        t0: t,
        steps: (o.horizon_s / DT_S).round().max(1.0) as usize,
        lower,
        upper,
    };
    let seed = o.seed ^ salt.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    let (g, c, _, _) = run_cpso(&problem, seed, o.iterations, o.population);
    if c < problem.simulate(&ctl.gains) {
        g
    } else {
        ctl.gains
    }
}
