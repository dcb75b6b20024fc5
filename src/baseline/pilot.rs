//! A pilot that flies a [`Trajectory`] through the environment, as an agent does: each call
//! gets the state the env observed and returns rotor commands, recording the flight's metrics
//! with the same [`FlightRecorder`] as [`super::fly`]. With an [`Estimator`]
//! ([`Pilot::with_estimator`]) the loops fly on its estimate of the state rather than on the
//! observation, and feed its disturbance estimate forward; the recorder then records the
//! estimate (what the pilot believes), not the raw observation.

use std::sync::Arc;
use std::time::Instant;

use nalgebra::Vector3;

use std::any::Any;

use super::contract::planner_options::{
    ALGORITHM, CLEARANCE, ITERATIONS, POPULATION, RECORD, SEED, SPEED,
};
use super::contract::{BaselineKind, BaselinePilot, Options};
use super::estimator::{Estimator, EstimatorConfig};
use super::flight::{FlightLog, FlightMetrics, FlightRecorder};
use super::plan::{Algorithm, PlanOptions};
use super::tracking::Controller;
use super::trajectory::Trajectory;
use super::trajectory::{Reference, TrajectoryConfig};
use super::tuning::{OnlineTuning, retune};
use crate::env::{
    ControlOutput, ControllerConfig, DEFAULT_SUCCESS_RADIUS_M, Env, Gains, ObservationLayout,
};
use crate::error::{Error, Result, config_err};
use crate::model::{Params, Quadrotor, State};

/// Trajectory plus controller plus recorder, stepped once per env step.
#[derive(Debug, Clone)]
pub struct Pilot {
    traj: Arc<Trajectory>,
    ctl: Controller,
    cfg: ControllerConfig,
    rec: FlightRecorder,
    online: Option<OnlineTuning>,
    next_tune_s: f64,
    k: u64,
    prev: Option<(Vector3<f64>, ControlOutput)>,
    last_pos: Vector3<f64>,
    est: Option<Estimator>,
    pub tuning_cpu_s: f64,
    pub retunes: usize,
}

impl Pilot {
    pub fn new(
        traj: Arc<Trajectory>,
        gains: Gains,
        cfg: ControllerConfig,
        online: Option<OnlineTuning>,
        record: bool,
    ) -> Result<Self> {
        if let Some(o) = &online {
            o.validate()?;
        }
        let ctl = Controller::new(gains, cfg)?;
        let n = ((traj.duration_s() + 5.0) / cfg.dt_s) as usize;
        let mut rec = FlightRecorder::new(&traj, cfg, record, n);
        rec.log.gains.push((0.0, gains));
        Ok(Pilot {
            traj,
            ctl,
            cfg,
            rec,
            online,
            next_tune_s: 0.0,
            k: 0,
            prev: None,
            last_pos: Vector3::zeros(),
            est: None,
            tuning_cpu_s: 0.0,
            retunes: 0,
        })
    }

    /// Puts an estimator between the observation and the loops; a configuration that does
    /// not filter ([`EstimatorConfig::filters`] false) leaves the pilot as it was.
    pub fn with_estimator(mut self, cfg: EstimatorConfig) -> Result<Self> {
        self.est = if cfg.filters() {
            Some(Estimator::new(cfg, self.cfg.params, self.cfg.dt_s)?)
        } else {
            None
        };
        Ok(self)
    }

    /// The estimator, if any.
    pub fn estimator(&self) -> Option<&Estimator> {
        self.est.as_ref()
    }

    /// Time of the next action, s.
    pub fn time_s(&self) -> f64 {
        self.k as f64 * self.cfg.dt_s
    }

    pub fn trajectory(&self) -> &Arc<Trajectory> {
        &self.traj
    }

    fn observe(&mut self, s: &State) {
        if let Some((from, out)) = self.prev {
            let t = self.time_s();
            self.rec.record(t, &from, s, &self.traj.sample(t), &out);
        }
        self.last_pos = s.pos_world;
    }

    /// The rotor commands for the observed state `s` at the pilot's current time; records the
    /// step that led to `s`.
    pub fn act(&mut self, obs: &State) -> ControlOutput {
        let est = self.est.as_mut().map(|e| e.update(obs));
        let s = est.as_ref().unwrap_or(obs);
        self.observe(s);
        let t = self.time_s();
        if let Some(o) = self.online
            && t >= self.next_tune_s
            && t < self.traj.duration_s()
        {
            let c0 = Instant::now();
            let mut quad = Quadrotor::new(self.cfg.params, s.pos_world);
            quad.state = *s;
            quad.on_ground = s.pos_world.z <= 0.0;
            let g = retune(&self.ctl, &quad, &self.traj, t, &o, self.k);
            self.ctl.set_gains(g);
            self.rec.log.gains.push((t, g));
            self.tuning_cpu_s += c0.elapsed().as_secs_f64();
            self.retunes += 1;
            self.next_tune_s = t + o.period_s;
        }
        let d = self.est.as_ref().and_then(|e| e.disturbance());
        let out = self.ctl.step_with(s, &self.traj.sample(t), d);
        if let Some(e) = self.est.as_mut() {
            e.set_input(&out.tf);
        }
        self.prev = Some((s.pos_world, out));
        self.k += 1;
        out
    }

    /// Records the final observed state (after the last action) and returns the metrics.
    pub fn finish(&mut self, obs: &State, contact: bool) -> FlightMetrics {
        let est = self.est.as_mut().map(|e| e.update(obs));
        self.observe(est.as_ref().unwrap_or(obs));
        self.prev = None;
        self.metrics(contact)
    }

    /// The metrics so far.
    pub fn metrics(&self, contact: bool) -> FlightMetrics {
        let target = self.traj.end();
        let mut m = self.rec.metrics(
            &self.last_pos,
            &target,
            contact,
            self.cfg.dt_s,
            DEFAULT_SUCCESS_RADIUS_M,
        );
        m.tuning_cpu_s = self.tuning_cpu_s;
        m.retunes = self.retunes;
        m
    }

    /// The per-step log (empty when not recording).
    pub fn log(&self) -> &super::flight::FlightLog {
        &self.rec.log
    }

    /// Largest tracking error after take-off so far, m.
    pub fn max_tracking_error_m(&self) -> f64 {
        self.rec.log.metrics.max_tracking_error_m
    }
}

/// The full-knowledge pilot reads the state slices of the observation (its trajectory was
/// planned on the whole map; it reads no lidar).
impl BaselinePilot for Pilot {
    fn act(&mut self, obs: &[f32]) -> Result<ControlOutput> {
        let (s, _, _) = ObservationLayout::new(0).read(obs)?;
        Ok(Pilot::act(self, &s))
    }

    fn finish(&mut self, obs: &[f32], contact: bool) -> Result<FlightMetrics> {
        let (s, _, _) = ObservationLayout::new(0).read(obs)?;
        Ok(Pilot::finish(self, &s, contact))
    }

    fn metrics(&self, contact: bool) -> FlightMetrics {
        Pilot::metrics(self, contact)
    }

    fn log(&self) -> &FlightLog {
        Pilot::log(self)
    }

    fn reference(&self) -> Reference {
        self.trajectory().sample(self.time_s())
    }

    fn time_s(&self) -> f64 {
        Pilot::time_s(self)
    }

    fn estimator(&self) -> Option<&Estimator> {
        Pilot::estimator(self)
    }

    fn as_any(&self) -> &dyn Any {
        self
    }
}

/// The paper's baseline as a row of [`super::contract::BASELINES`]: the planner on the whole
/// map, the trajectory through its waypoints at `speed`, and the six-PID controller with the
/// hand-set gains, told the env's observation noise and, with wind or drag, running the
/// disturbance observer ([`EstimatorConfig::told`]). It is what
/// `PlannerPidPolicy(algorithm, speed, seed=...)` flies, built in one call.
pub const PID_KIND: BaselineKind = BaselineKind {
    name: "pid",
    help: "the paper's method: the planner on the whole map (it knows every building), a trajectory at the cruise speed, the six-PID controller",
    options: &[
        ALGORITHM, SPEED, SEED, ITERATIONS, POPULATION, CLEARANCE, RECORD,
    ],
    build: build_pid,
};

/// The controller settings of a baseline flying the env's drone: the paper's parameters at the
/// env's thrust-to-weight ratio (as the bindings compute it, `tf_max / tf_hover`).
pub(crate) fn controller_for(env: &Env) -> Result<ControllerConfig> {
    let p = env.config().params;
    let mut params = Params::paper();
    params.twr = p.tf_max() / p.tf_hover();
    params.validate()?;
    Ok(ControllerConfig {
        params,
        ..ControllerConfig::default()
    })
}

/// Checks a baseline's cruise speed.
pub(crate) fn checked_speed(speed: f64) -> Result<f64> {
    if speed > 0.0 && speed <= 20.0 {
        Ok(speed)
    } else {
        Err(config_err(format!(
            "speed = {speed} must be in (0, 20] m/s"
        )))
    }
}

fn build_pid(env: &Env, o: &Options<'_>) -> Result<Box<dyn BaselinePilot>> {
    let scenario = env.scenario();
    let algorithm = Algorithm::parse(&o.text("algorithm")?)?;
    let opts = PlanOptions {
        seed: o.count("seed")?,
        iterations: o.count("iterations")? as usize,
        population: o.count("population")? as usize,
        clearance_m: o.number("clearance")?,
        reference: false,
        ..PlanOptions::DEFAULT
    };
    let speed = checked_speed(o.number("speed")?)?;
    let plan = super::plan::plan(scenario, algorithm, &opts)?;
    if !plan.collision_free {
        return Err(Error::Plan(format!(
            "{} found no collision-free path on {}",
            algorithm.name(),
            scenario.name
        )));
    }
    let traj = Trajectory::new(
        scenario,
        &plan.waypoints,
        TrajectoryConfig {
            cruise_speed_mps: speed,
            ..TrajectoryConfig::default()
        },
    )?;
    let pilot = Pilot::new(
        Arc::new(traj),
        Gains::hand_set(),
        controller_for(env)?,
        None,
        o.flag("record")?,
    )?
    .with_estimator(EstimatorConfig::told(&env.realism()))?;
    Ok(Box::new(pilot))
}
