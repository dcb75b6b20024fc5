//! Reactive flight: the planner + six-PID baseline that knows only what its range
//! sensor has seen. It starts knowing no building, plans toward the target treating unseen space
//! as free, and replans with its metaheuristic whenever the current trajectory meets newly seen
//! obstacles within a look-ahead.
//!
//! - Map: a [`SeenMap`] filled from every observation's lidar ranges, position and yaw.
//! - Conflict: after each scan, the cells that are new (or whose hit box grew) are checked
//!   against the rest of the current trajectory, sampled every `check_step_m`; a sample closer
//!   than `trigger_m` to a seen hit box is a conflict. A conflict within `lookahead_m` of path
//!   ahead of the reference starts a replan.
//! - Speed governor: the reference runs along the current trajectory on its own clock `tau`,
//!   advanced at a rate `w` in [0, 1] (`tau' = w`, so the reference velocity is `w` times the
//!   trajectory's and its acceleration `w^2 a + w' v`). Every step `w` is steered (time constant
//!   [`GOVERNOR_LAG_S`], deceleration at most `brake_accel`, speed-up at most half of it) toward
//!   the largest speed from which the reference can still stop, braking at `brake_accel`,
//!   [`FREE_AHEAD_M`] before the first trajectory sample ahead that is not seen free
//!   ([`SeenMap::is_free`]) and
//!   before a conflict (less [`STOP_MARGIN_M`]), and slow enough for every sample it must pass
//!   on the way (lateral acceleration at most `turn_accel` in turns). So the committed stopping
//!   path never leaves space the lidar has seen free: the braking distance stays within what
//!   the sensor covered, the speed drops near unseen space and in turns.
//! - Replan, continuous in position, velocity and acceleration: the governor brakes the
//!   reference along the current trajectory to rest (peak deceleration `brake_accel`); then the
//!   planner runs on the synthetic scenario of the seen map ([`SeenMap::scenario`]) from the stop
//!   point to the target, and the new [`Trajectory`] (which starts at rest with zero
//!   acceleration) takes over. If the planner finds no collision-free path at `clearance_m`, it
//!   tries smaller clearances (down to the trajectory's own margin), then the exact planner, and
//!   otherwise holds the stop point and retries every [`RETRY_S`] with the next seed. Once a replan has spent half of
//!   [`REPLAN_BUDGET_S`] of CPU, only the exact planner is tried.
//! - Escape: a stop point closer than the clearance to a seen obstacle (a face seen late, e.g.
//!   round a building's corner) first steps straight out to the clearance: away from the nearest
//!   obstacle, or else along the clear direction closest to the target, never getting closer on
//!   the way; if the stop point is inside the trajectory's own margin, the new trajectory is
//!   built with the margin it has (and, closer than half the check's sample step allows, with
//!   a finer step). The seen boxes the planning scenario leaves out (within the drone's radius
//!   of the stop point) count for the escape too, and the plan then starts from the escape
//!   point, where they are back in the scenario. On that leg a newly seen hit conflicts only
//!   within `ESCAPE_FLOOR_M`, or within the stop point's own distance if that is less
//!   (otherwise the hits of the wall being left, growing at every scan, would restart the plan
//!   at every step), and a cell holding hits does not stop the governor (unseen space does).
//! - CPU time is the thread's (`CLOCK_THREAD_CPUTIME_ID` on Linux), so background load does
//!   not count; wall time is recorded too.
//! - Layout: the governor is in `governor.rs`, the replanning, escape and conflict check in
//!   `replan.rs`; this file holds the pilot, its settings and its step (`act`).
//! - Everything reads only the observation (state, target offset, lidar) and the mission's
//!   known flight volume and cruise altitude; nothing reads the scenario being flown.

use std::sync::Arc;
use std::time::Instant;

use nalgebra::Vector3;

use std::any::Any;

use super::contract::planner_options::{
    ALGORITHM, CLEARANCE, ITERATIONS, POPULATION, RECORD, SEED, SPEED,
};
use super::contract::{BaselineKind, BaselineOption, BaselinePilot, Options};
use super::estimator::{Estimator, EstimatorConfig};
use super::flight::{FlightLog, FlightMetrics, FlightRecorder};
use super::plan::{Algorithm, PlanOptions};
use super::tracking::Controller;
use super::trajectory::{Reference, Trajectory, TrajectoryConfig};
use crate::env::{
    ControlOutput, ControllerConfig, DEFAULT_SUCCESS_RADIUS_M, DefaultValue, Env, Gains,
    ObservationLayout,
};
use crate::error::{Error, Result};
use crate::model::State;
use crate::world::{Bounds, Rect, Scenario, SeenMap};

mod governor;
mod replan;

pub use governor::{FREE_AHEAD_M, GOVERNOR_LAG_S, STALL_S, STOP_MARGIN_M};
use replan::Segment;
pub use replan::{REPLAN_BUDGET_S, RETRY_S, Replan};

/// Settings of the reactive pilot. Every field says its unit and default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReactiveConfig {
    /// The planner used for every (re)plan. Default hybrid (B-CPSO-FF).
    pub algorithm: Algorithm,
    /// Planner options; `clearance_m` is the first clearance tried (default: Table 5 budget,
    /// 2 m clearance, no exact reference).
    pub plan: PlanOptions,
    /// Trajectory settings (default: cruise 1 m/s, margin 0.5 m).
    pub trajectory: TrajectoryConfig,
    /// The flight volume (known to the mission). Default: the paper city's.
    pub bounds: Bounds,
    /// Cruise altitude, m. Default 5.
    pub cruise_altitude_m: f64,
    /// Lidar: rays and range, m (16, 30).
    pub lidar_rays: usize,
    pub lidar_range_m: f64,
    /// Occupancy cell side, m (1.0).
    pub cell_m: f64,
    /// Path ahead of the reference within which a conflict starts a replan, m (8.0; at least
    /// twice the braking distance plus 2 m is used).
    pub lookahead_m: f64,
    /// A trajectory sample closer than this to a newly seen hit is a conflict, m (0.85: below
    /// the 0.9 m a trajectory keeps from what was seen when it was built).
    pub trigger_m: f64,
    /// Peak deceleration of the speed governor and of the braking before a replan, m/s^2
    /// (2.0: a tilt of about 0.2 rad, well inside the controller's 0.5 rad limit).
    pub brake_accel_mps2: f64,
    /// Largest lateral acceleration the governor allows in turns, m/s^2 (2.0).
    pub turn_accel_mps2: f64,
    /// Spacing of the conflict samples along the trajectory, m (0.25).
    pub check_step_m: f64,
    /// Replan in flight through a quintic transition (true); braking to rest first is the
    /// fallback, and the only way when false.
    pub flying_replan: bool,
}

impl Default for ReactiveConfig {
    fn default() -> Self {
        ReactiveConfig {
            algorithm: Algorithm::Hybrid,
            plan: PlanOptions {
                reference: false,
                ..PlanOptions::default()
            },
            trajectory: TrajectoryConfig::default(),
            bounds: Bounds {
                min: [0.0, 0.0, 0.0],
                max: [360.0, 200.0, 12.0],
            },
            cruise_altitude_m: 5.0,
            lidar_rays: 16,
            lidar_range_m: 30.0,
            cell_m: 1.0,
            lookahead_m: DEFAULT_LOOKAHEAD_M,
            trigger_m: 0.85,
            brake_accel_mps2: 2.0,
            turn_accel_mps2: 2.0,
            check_step_m: 0.25,
            flying_replan: true,
        }
    }
}

impl ReactiveConfig {
    pub fn validate(&self) -> Result<()> {
        self.plan.validate()?;
        self.trajectory.validate()?;
        for (name, v) in [
            ("lookahead_m", self.lookahead_m),
            ("trigger_m", self.trigger_m),
            ("brake_accel_mps2", self.brake_accel_mps2),
            ("turn_accel_mps2", self.turn_accel_mps2),
            ("check_step_m", self.check_step_m),
            ("cruise_altitude_m", self.cruise_altitude_m),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 1.0e4) {
                return Err(Error::Config(format!(
                    "{name} must be in (0, 1e4], got {v}"
                )));
            }
        }
        Ok(())
    }
}

/// CPU time of the calling thread, s (Linux: `CLOCK_THREAD_CPUTIME_ID` through the `libc`
/// crate, whose `timespec` has the platform's layout; elsewhere wall time since the first
/// call). Background load does not inflate it the way wall time is.
pub fn thread_cpu_s() -> f64 {
    #[cfg(target_os = "linux")]
    {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `ts` is a valid, writable timespec of the platform's own layout, and the
        // clock id is one Linux defines; clock_gettime writes only `ts`.
        if unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) } == 0 {
            return ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9;
        }
    }
    static T0: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
    T0.get_or_init(Instant::now).elapsed().as_secs_f64()
}

/// The reactive planner + PID pilot, stepped by the env's observations.
#[derive(Debug, Clone)]
pub struct ReactivePilot {
    cfg: ReactiveConfig,
    ctl_cfg: ControllerConfig,
    map: SeenMap,
    target: [f64; 3],
    ctl: Controller,
    rec: FlightRecorder,
    seg: Segment,
    /// The governor: segment clock, s; its rate; the rate's derivative, 1/s; whether it is
    /// braking to rest for a replan.
    tau: f64,
    w: f64,
    wdot: f64,
    hold: bool,
    /// Since when the governor has held the reference at rest short of unseen space, s.
    stalled_since: Option<f64>,
    /// The reference the last `act` tracked.
    last_ref: Reference,
    /// Samples of the current segment: segment time, path length from its start, (x, y), and
    /// the speed the turn allows there (lateral acceleration `turn_accel`; infinite on straights).
    samples: Vec<Sample>,
    /// Per chunk of `CHUNK` samples: its bounding box.
    chunks: Vec<Rect>,
    /// Earliest conflict found on the current segment: path length from its start.
    conflict_s: Option<f64>,
    /// A replan is due at this time (the braking's end, or a retry).
    replan_at: Option<f64>,
    replans: Vec<Replan>,
    k: u64,
    prev: Option<(Vector3<f64>, ControlOutput)>,
    last_pos: Vector3<f64>,
    plans: u64,
    /// The escape leg of the current trajectory: (path length, m; a sample on it conflicts only
    /// closer than this, m).
    exempt_s: (f64, f64),
    /// The state estimator between the observation and everything else (map, governor, loops),
    /// as the full-knowledge pilot's ([`ReactivePilot::with_estimator`]).
    est: Option<Estimator>,
    /// With a noisy position, the pilot first sits on the ground, rotors idle, for this long
    /// while its filter settles, then plans from the estimate, s (0: no wait).
    settle_until_s: f64,
}

/// One sample of the current segment (see `ReactivePilot::samples`).
#[derive(Debug, Clone, Copy)]
struct Sample {
    tau: f64,
    s: f64,
    xy: [f64; 2],
    v_turn: f64,
}

const CHUNK: usize = 32;
/// The default look-ahead of the conflict check, m ([`ReactiveConfig::lookahead_m`]).
pub const DEFAULT_LOOKAHEAD_M: f64 = 8.0;
/// How long the pilot sits on the ground for its filter when told of position noise, s.
pub const SETTLE_S: f64 = 1.0;

impl ReactivePilot {
    /// A pilot for the mission seen in the first observation: the state and target from
    /// the observation's state slices, the lidar from its ranges. Plans the first trajectory from what that scan
    /// shows.
    pub fn new(
        obs: &[f32],
        gains: Gains,
        ctl_cfg: ControllerConfig,
        cfg: ReactiveConfig,
        record: bool,
    ) -> Result<Self> {
        cfg.validate()?;
        let (s, target, ranges) = parse_obs(obs, cfg.lidar_rays)?;
        let map = SeenMap::new(cfg.bounds, cfg.lidar_rays, cfg.lidar_range_m, cfg.cell_m)?;
        let ctl = Controller::new(gains, ctl_cfg)?;
        let start = [
            s.pos_world.x,
            s.pos_world.y,
            s.pos_world.z.clamp(0.0, cfg.cruise_altitude_m),
        ];
        // A placeholder until the first plan (replaced below).
        let sc = Scenario::new(
            "sensed",
            cfg.bounds,
            start,
            target,
            cfg.cruise_altitude_m,
            Vec::new(),
        )?;
        let traj = Arc::new(Trajectory::new(
            &sc,
            &[[start[0], start[1]], [target[0], target[1]]],
            cfg.trajectory,
        )?);
        let rec = FlightRecorder::new(&traj, ctl_cfg, record, 0);
        let mut p = ReactivePilot {
            cfg,
            ctl_cfg,
            map,
            target,
            ctl,
            rec,
            seg: Segment {
                traj,
                t0: 0.0,
                trans: None,
            },
            tau: 0.0,
            w: 1.0,
            wdot: 0.0,
            hold: false,
            stalled_since: None,
            last_ref: Reference {
                pos_world: Vector3::from(start),
                ..Default::default()
            },
            samples: Vec::new(),
            chunks: Vec::new(),
            conflict_s: None,
            replan_at: None,
            replans: Vec::new(),
            k: 0,
            prev: None,
            last_pos: s.pos_world,
            plans: 0,
            exempt_s: (0.0, 0.0),
            est: None,
            settle_until_s: 0.0,
        };
        p.rec.log.gains.push((0.0, gains));
        p.map.observe(s.pos_world.into(), s.euler.z, ranges);
        if !p.replan(
            0.0,
            Reference {
                pos_world: Vector3::from(start),
                ..Default::default()
            },
            false,
        ) {
            return Err(Error::Plan("the first plan failed".into()));
        }
        p.rec = FlightRecorder::new(
            &p.seg.traj,
            ctl_cfg,
            record,
            ((p.seg.traj.duration_s() + 5.0) / ctl_cfg.dt_s) as usize,
        );
        p.rec.log.gains.push((0.0, gains));
        Ok(p)
    }

    /// Time of the next action, s.
    pub fn time_s(&self) -> f64 {
        self.k as f64 * self.ctl_cfg.dt_s
    }

    /// Puts a state estimator between the observation and the pilot: the seen map is filled
    /// from the estimated position and heading, and the loops fly on the estimate with its
    /// disturbance fed forward (the full-knowledge pilot's filter, docs/robustness.md). A
    /// configuration that does not filter leaves the pilot as it was. Call before the first
    /// `act`; the first plan was made from the first observation as given.
    pub fn with_estimator(mut self, cfg: EstimatorConfig) -> Result<Self> {
        self.est = if cfg.filters() {
            Some(Estimator::new(cfg, self.ctl_cfg.params, self.ctl_cfg.dt_s)?)
        } else {
            None
        };
        // The first plan started at the first observation's position, off by the noise: with a
        // noisy position the pilot waits on the ground for its filter, then plans again.
        self.settle_until_s = if self.est.is_some() && cfg.noise.position > 0.0 {
            SETTLE_S
        } else {
            0.0
        };
        Ok(self)
    }

    /// The estimator, if any.
    pub fn estimator(&self) -> Option<&Estimator> {
        self.est.as_ref()
    }

    /// Whether the pilot is still sitting on the ground waiting for its filter (tracking
    /// nothing yet).
    pub fn settling(&self) -> bool {
        self.time_s() < self.settle_until_s - 1e-9
    }

    /// The reference the next `act` will track if it does not replan: the current segment at
    /// the governor's clock and rate.
    pub fn reference(&self) -> Reference {
        self.seg.warped(self.tau, self.w, self.wdot)
    }

    /// The reference the last `act` tracked.
    pub fn last_reference(&self) -> Reference {
        self.last_ref
    }

    /// The governor's clock rate `w` (1: the trajectory's own speed, 0: at rest).
    pub fn rate(&self) -> f64 {
        self.w
    }

    pub fn map(&self) -> &SeenMap {
        &self.map
    }

    pub fn replans(&self) -> &[Replan] {
        &self.replans
    }

    /// The current trajectory and its start time, s.
    pub fn trajectory(&self) -> (&Arc<Trajectory>, f64) {
        (&self.seg.traj, self.seg.t0)
    }

    /// Whether the reference is braking toward a replan.
    pub fn braking(&self) -> bool {
        self.hold
    }

    /// The target from the first observation, m.
    pub fn target(&self) -> [f64; 3] {
        self.target
    }

    /// The rotor commands for the observation `obs` at the pilot's current time; records the
    /// step that led to it, adds the scan to the map, replans if needed and advances the
    /// governor.
    pub fn act(&mut self, obs: &[f32]) -> Result<ControlOutput> {
        let (raw, _, ranges) = parse_obs(obs, self.cfg.lidar_rays)?;
        let s = match self.est.as_mut() {
            Some(e) => e.update(&raw),
            None => raw,
        };
        if self.settling() {
            // rotors idle on the ground while the filter settles; no scan is mapped yet
            let out = ControlOutput {
                tf: [0.0; 4],
                saturated: false,
                euler_des: Vector3::zeros(),
                thrust_n: 0.0,
            };
            if let Some(e) = self.est.as_mut() {
                // the ground carries the weight as hover thrust would: the filter's model must
                // not read the ground's push as a disturbance to feed forward at lift-off
                e.set_input(&[self.ctl_cfg.params.tf_hover(); 4]);
            }
            self.last_pos = s.pos_world;
            self.k += 1;
            if !self.settling() {
                self.settle_until_s = 0.0;
                self.start_from(s.pos_world);
            }
            return Ok(out);
        }
        self.observe(&s);
        let t = self.time_s();
        if self.map.observe(s.pos_world.into(), s.euler.z, ranges) > 0 {
            self.check_conflicts(false);
        }
        if !self.hold
            && self.replan_at.is_none()
            && let Some(cs) = self.conflict_s
        {
            let s_now = self.samples[self.i_now()].s;
            let v = self
                .reference()
                .vel_world
                .norm()
                .max(self.seg.traj.cruise_speed_mps());
            if cs - s_now
                <= self
                    .cfg
                    .lookahead_m
                    .max(2.0 * self.stop_distance_m(v) + 2.0)
            {
                let r = self.reference();
                let flying =
                    r.pos_world.z >= self.cfg.cruise_altitude_m - 0.01 && r.vel_world.norm() > 0.05;
                if !(flying && self.cfg.flying_replan && self.replan(t, r, true)) {
                    // brake to rest along the current path, then replan
                    self.hold = true;
                }
            }
        }
        // Stalled short of space that stays unseen (inside a building, or in a shadow the drone
        // at rest cannot see into): after STALL_S, that space counts as an obstacle, and the
        // pilot replans around it.
        if !self.hold && self.w == 0.0 && self.replan_at.is_none() {
            let since = *self.stalled_since.get_or_insert(t);
            if t - since >= STALL_S {
                self.stalled_since = None;
                // (not within a metre of the drone: that is where it is, and its rays see it)
                if let Some(q) = self.first_unseen() {
                    let p = self.reference().pos_world;
                    if (q[0] - p.x).hypot(q[1] - p.y) > FREE_AHEAD_M {
                        self.map.block(q);
                    }
                }
                self.hold = true;
            }
        } else {
            self.stalled_since = None;
        }
        if self.hold && self.replan_at.is_none() && self.w == 0.0 {
            self.replan_at = Some(t);
        }
        if let Some(tr) = self.replan_at
            && t >= tr - 1e-9
        {
            let from = Reference {
                pos_world: self.reference().pos_world,
                ..Default::default()
            };
            if !self.replan(t, from, false) {
                // Hold the stop point; retry in a second.
                self.replan_at = Some(t + RETRY_S);
            }
        }
        let r = self.reference();
        let d = self.est.as_ref().and_then(|e| e.disturbance());
        let out = self.ctl.step_with(&s, &r, d);
        if let Some(e) = self.est.as_mut() {
            e.set_input(&out.tf);
        }
        self.last_ref = r;
        self.prev = Some((s.pos_world, out));
        self.k += 1;
        self.govern();
        Ok(out)
    }

    fn observe(&mut self, s: &State) {
        if let Some((from, out)) = self.prev {
            let t = self.time_s();
            let r = self.reference();
            self.rec.record(t, &from, s, &r, &out);
        }
        self.last_pos = s.pos_world;
    }

    /// Records the final observed state and returns the metrics.
    pub fn finish(&mut self, obs: &[f32], contact: bool) -> Result<FlightMetrics> {
        let (raw, _, _) = parse_obs(obs, 0)?;
        let s = match self.est.as_mut() {
            Some(e) => e.update(&raw),
            None => raw,
        };
        self.observe(&s);
        self.prev = None;
        Ok(self.metrics(contact))
    }

    /// The metrics so far (`retunes` counts the replans after the first plan, `tuning_cpu_s`
    /// their CPU time).
    pub fn metrics(&self, contact: bool) -> FlightMetrics {
        let mut m = self.rec.metrics(
            &self.last_pos,
            &Vector3::from(self.target),
            contact,
            self.ctl_cfg.dt_s,
            DEFAULT_SUCCESS_RADIUS_M,
        );
        m.retunes = self.replans.len().saturating_sub(1);
        m.tuning_cpu_s = self.replans.iter().skip(1).map(|r| r.cpu_s).sum();
        m
    }

    pub fn log(&self) -> &FlightLog {
        &self.rec.log
    }

    pub fn max_tracking_error_m(&self) -> f64 {
        self.rec.log.metrics.max_tracking_error_m
    }
}

/// (state, target, lidar ranges) of an observation.
fn parse_obs(obs: &[f32], rays: usize) -> Result<(State, [f64; 3], &[f32])> {
    ObservationLayout::new(rays).read(obs)
}

/// The sensed pilot reads the state slices and its lidar rays.
impl BaselinePilot for ReactivePilot {
    fn act(&mut self, obs: &[f32]) -> Result<ControlOutput> {
        ReactivePilot::act(self, obs)
    }

    fn finish(&mut self, obs: &[f32], contact: bool) -> Result<FlightMetrics> {
        ReactivePilot::finish(self, obs, contact)
    }

    fn metrics(&self, contact: bool) -> FlightMetrics {
        ReactivePilot::metrics(self, contact)
    }

    fn log(&self) -> &FlightLog {
        ReactivePilot::log(self)
    }

    fn reference(&self) -> Reference {
        ReactivePilot::reference(self)
    }

    fn time_s(&self) -> f64 {
        ReactivePilot::time_s(self)
    }

    fn estimator(&self) -> Option<&Estimator> {
        ReactivePilot::estimator(self)
    }

    fn as_any(&self) -> &dyn Any {
        self
    }
}

/// The sensed baseline as a row of [`super::contract::BASELINES`]: the pilot of this module,
/// built from the env's first observation (state, target offset, lidar) and the mission (the
/// flight volume, the cruise altitude the target gives, the env's lidar), never the
/// buildings; told the env's observation noise and, with wind or drag, running the
/// disturbance observer. It is what `PlannerPidPolicy(algorithm, speed, knowledge="sensed")`
/// flies, built in one call.
pub const SENSED_KIND: BaselineKind = BaselineKind {
    name: "sensed",
    help: "the planner and the six-PID controller knowing only what the lidar has seen: it replans on every newly seen obstacle ahead and governs its speed to stop within seen free space",
    options: &[
        ALGORITHM,
        SPEED,
        SEED,
        ITERATIONS,
        POPULATION,
        CLEARANCE,
        BaselineOption {
            name: "lookahead",
            default: DefaultValue::Number(DEFAULT_LOOKAHEAD_M),
            help: "path ahead within which a conflict starts a replan, m",
        },
        RECORD,
    ],
    build: build_sensed,
};

/// The trajectory's speed-up ramp at cruise speed `speed`, m/s^2: `0.2 + 0.3 (speed - 1)` within
/// [0.2, 1.4], steeper above 1 m/s so that a restart from rest after a replan regains the
/// cruise speed in seconds.
pub fn sensed_ramp_mps2(speed: f64) -> f64 {
    (0.2 + 0.3 * (speed - 1.0)).clamp(0.2, 1.4)
}

fn build_sensed(env: &Env, o: &Options<'_>) -> Result<Box<dyn BaselinePilot>> {
    let cfg = env.config();
    let obs = env.observation();
    let (_, target, _) = ObservationLayout::new(cfg.lidar_rays).read(obs)?;
    let speed = super::pilot::checked_speed(o.number("speed")?)?;
    let rc = ReactiveConfig {
        algorithm: Algorithm::parse(&o.text("algorithm")?)?,
        plan: PlanOptions {
            seed: o.count("seed")?,
            iterations: o.count("iterations")? as usize,
            population: o.count("population")? as usize,
            clearance_m: o.number("clearance")?,
            reference: false,
            ..PlanOptions::default()
        },
        trajectory: TrajectoryConfig {
            cruise_speed_mps: speed,
            max_accel_mps2: sensed_ramp_mps2(speed),
            ..ReactiveConfig::default().trajectory
        },
        // the flight volume is mission knowledge (the egocentric observation's bounds slice
        // gives it to an agent); the buildings are not read
        bounds: env.scenario().bounds,
        cruise_altitude_m: target[2],
        lidar_rays: cfg.lidar_rays,
        lidar_range_m: cfg.lidar_range_m,
        lookahead_m: o.number("lookahead")?,
        ..ReactiveConfig::default()
    };
    let ctl = super::pilot::controller_for(env)?;
    let pilot = ReactivePilot::new(obs, Gains::hand_set(), ctl, rc, o.flag("record")?)?
        .with_estimator(EstimatorConfig::told(&env.realism()))?;
    Ok(Box::new(pilot))
}
