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
//!   built with the margin it has. On that leg a newly seen hit conflicts only within
//!   `ESCAPE_FLOOR_M` (otherwise the hits of the wall being left, growing at every scan, would
//!   restart the plan at every step).
//! - CPU time is the thread's (`CLOCK_THREAD_CPUTIME_ID` on Linux), so background load does
//!   not count; wall time is recorded too.
//! - Everything reads only the observation (state, target offset, lidar) and the mission's
//!   known flight volume and cruise altitude; nothing reads the scenario being flown.

use std::sync::Arc;
use std::time::Instant;

use nalgebra::Vector3;

use super::estimator::{Estimator, EstimatorConfig};
use super::flight::{FlightLog, FlightMetrics, FlightRecorder};
use super::plan::{Algorithm, PlanOptions, plan};
use super::tracking::Controller;
use super::trajectory::{Reference, Trajectory, TrajectoryConfig};
use crate::env::{
    ControlOutput, ControllerConfig, DEFAULT_SUCCESS_RADIUS_M, Gains, ObservationLayout,
};
use crate::error::{Error, Result};
use crate::model::State;
use crate::world::{Bounds, Rect, Scenario, SeenMap};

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
            lookahead_m: 8.0,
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

/// CPU time of the calling thread, s (Linux: `CLOCK_THREAD_CPUTIME_ID`; elsewhere wall time
/// since the first call). Background load does not inflate it the way wall time is.
pub fn thread_cpu_s() -> f64 {
    #[cfg(target_os = "linux")]
    {
        #[repr(C)]
        struct Timespec {
            tv_sec: i64,
            tv_nsec: i64,
        }
        unsafe extern "C" {
            fn clock_gettime(clk: i32, ts: *mut Timespec) -> i32;
        }
        let mut ts = Timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: clock_gettime writes one timespec (two 64-bit fields on 64-bit Linux).
        if unsafe { clock_gettime(3, &mut ts) } == 0 {
            return ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9;
        }
    }
    static T0: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
    T0.get_or_init(Instant::now).elapsed().as_secs_f64()
}

/// One (re)plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Replan {
    /// Flight time at which the plan was made, s.
    pub t_s: f64,
    /// CPU time of the plan (the thread's): merging the map, planning and building the
    /// trajectory, s.
    pub cpu_s: f64,
    /// Wall time of the same, s.
    pub wall_s: f64,
    /// Of which the metaheuristic (the planner's own timing), s.
    pub plan_s: f64,
    /// Clearance that succeeded, m (NaN if none did).
    pub clearance_m: f64,
    /// Seen rectangles handed to the planner.
    pub obstacles: usize,
    /// The plan's waypoints (empty if it failed).
    pub waypoints: Vec<[f64; 2]>,
    /// Whether a trajectory was built.
    pub ok: bool,
}

/// A C2 quintic in time from one (p, v, a) to another over `dur_s`, per axis.
#[derive(Debug, Clone, Copy)]
struct Quintic {
    t_start: f64,
    dur_s: f64,
    c: [[f64; 6]; 3],
}

impl Quintic {
    fn new(t_start: f64, dur_s: f64, a: &Reference, b: &Reference) -> Self {
        let t = dur_s;
        let mut c = [[0.0; 6]; 3];
        for k in 0..3 {
            let (p0, v0, a0) = (a.pos_world[k], a.vel_world[k], a.acc_world[k]);
            let (p1, v1, a1) = (b.pos_world[k], b.vel_world[k], b.acc_world[k]);
            let (t2, t3, t4, t5) = (t * t, t * t * t, t * t * t * t, t * t * t * t * t);
            let h = p1 - p0 - v0 * t - 0.5 * a0 * t2;
            let hv = v1 - v0 - a0 * t;
            let ha = a1 - a0;
            c[k] = [
                p0,
                v0,
                0.5 * a0,
                (10.0 * h - 4.0 * hv * t + 0.5 * ha * t2) / t3,
                (-15.0 * h + 7.0 * hv * t - ha * t2) / t4,
                (6.0 * h - 3.0 * hv * t + 0.5 * ha * t2) / t5,
            ];
        }
        Quintic { t_start, dur_s, c }
    }

    fn at(&self, t: f64) -> Reference {
        let u = (t - self.t_start).clamp(0.0, self.dur_s);
        let mut r = Reference::default();
        for k in 0..3 {
            let c = &self.c[k];
            r.pos_world[k] = c[0] + u * (c[1] + u * (c[2] + u * (c[3] + u * (c[4] + u * c[5]))));
            r.vel_world[k] =
                c[1] + u * (2.0 * c[2] + u * (3.0 * c[3] + u * (4.0 * c[4] + u * 5.0 * c[5])));
            r.acc_world[k] = 2.0 * c[2] + u * (6.0 * c[3] + u * (12.0 * c[4] + u * 20.0 * c[5]));
        }
        r
    }
}

/// The current trajectory: its local time 0 is segment time `t0`, entered through an optional
/// quintic transition. Segment time is the governor's clock `tau`.
#[derive(Debug, Clone)]
struct Segment {
    traj: Arc<Trajectory>,
    t0: f64,
    trans: Option<Quintic>,
}

impl Segment {
    fn base(&self, t: f64) -> Reference {
        match &self.trans {
            Some(q) if t < q.t_start + q.dur_s => q.at(t),
            _ => self.traj.sample(t - self.t0),
        }
    }

    /// The reference at segment time `tau` with the clock running at rate `w` (changing at
    /// `wdot`): the trajectory's position, `w` times its velocity, `w^2 a + wdot v`.
    fn warped(&self, tau: f64, w: f64, wdot: f64) -> Reference {
        let r = self.base(tau);
        Reference {
            pos_world: r.pos_world,
            vel_world: r.vel_world * w,
            acc_world: r.acc_world * (w * w) + r.vel_world * wdot,
        }
    }

    /// Segment time at which the trajectory ends at rest.
    fn end_s(&self) -> f64 {
        self.t0 + self.traj.duration_s()
    }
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
/// Time constant of the speed governor, s; the stopping distance it keeps includes the speed
/// times this lag.
pub const GOVERNOR_LAG_S: f64 = 0.1;
/// The governor stops the reference this far before a conflict, m.
pub const STOP_MARGIN_M: f64 = 1.0;
/// ... and this far before the first trajectory sample ahead that is not seen free: the drone's
/// ball (0.35 m) and the trajectory's margin (0.5 m), rounded up, m.
pub const FREE_AHEAD_M: f64 = 1.0;
/// Held at rest this long short of unseen space, the pilot treats it as an obstacle, s.
pub const STALL_S: f64 = 1.0;
/// A replan at rest that failed is tried again after this long, with the next seed, s.
pub const RETRY_S: f64 = 0.2;
/// How long the pilot sits on the ground for its filter when told of position noise, s.
pub const SETTLE_S: f64 = 1.0;
/// CPU budget of one replan, s (the 10 ms target).
pub const REPLAN_BUDGET_S: f64 = 0.010;
/// On an escape leg, a newly seen hit conflicts only closer than this, m (the ball's radius
/// plus 0.15).
const ESCAPE_FLOOR_M: f64 = crate::world::DRONE_RADIUS_M + 0.15;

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

    /// The stopping path of the current reference: the trajectory samples from the reference to
    /// where braking at `brake_accel` from its speed ends, as (x, y) points, m. Empty at rest.
    pub fn stopping_path(&self) -> Vec<[f64; 2]> {
        let v = self.reference().vel_world.norm();
        if self.samples.is_empty() || v < 1e-9 {
            return Vec::new();
        }
        let d = v * v / (2.0 * self.cfg.brake_accel_mps2);
        let i = self.i_now();
        let s0 = self.samples[i].s;
        self.samples[i..]
            .iter()
            .take_while(|x| x.s - s0 <= d)
            .map(|x| x.xy)
            .collect()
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

    /// Plans from the reference `from` at global time `t`; true if a new trajectory took over.
    /// At rest (or below the cruise altitude) the new trajectory starts at `from`; in flight
    /// (`flying`) a quintic transition joins `from` to the new trajectory at the end of its
    /// speed-up, and the plan fails if that transition is not clear of the seen obstacles.
    fn replan(&mut self, t: f64, from: Reference, flying: bool) -> bool {
        let c0 = Instant::now();
        self.plans += 1;
        let p = from.pos_world;
        let start = [p.x, p.y, p.z.min(self.cfg.cruise_altitude_m).max(0.0)];
        let cpu0 = thread_cpu_s();
        let mut rec = Replan {
            t_s: t,
            cpu_s: 0.0,
            wall_s: 0.0,
            plan_s: 0.0,
            clearance_m: f64::NAN,
            obstacles: 0,
            waypoints: Vec::new(),
            ok: false,
        };
        let sc = match self
            .map
            .scenario("sensed", start, self.target, self.cfg.cruise_altitude_m)
        {
            Ok(sc) => sc,
            Err(_) => {
                rec.wall_s = c0.elapsed().as_secs_f64();
                rec.cpu_s = thread_cpu_s() - cpu0;
                self.replans.push(rec);
                return false;
            }
        };
        rec.obstacles = sc.buildings.len();
        let tc = &self.cfg.trajectory;
        let required = crate::world::DRONE_RADIUS_M + tc.margin_m + tc.check_step_m / 2.0;
        let c_min = required + 0.1;
        let c_first = self.cfg.plan.clearance_m.max(c_min);
        // The start must lie outside the grown obstacles: clearances below its distance. The
        // planners grow a box by `c` on each side (square corners), so what counts is the
        // largest per-axis gap (the L-infinity distance), not the Euclidean one, near a corner.
        let d_start = sc
            .buildings
            .iter()
            .map(|b| b.footprint().distance([start[0], start[1]]))
            .fold(f64::INFINITY, f64::min);
        let d_box = sc
            .buildings
            .iter()
            .map(|b| box_gap(&b.footprint(), [start[0], start[1]]))
            .fold(f64::INFINITY, f64::min);
        let mut ladder: Vec<(Algorithm, f64)> = Vec::new();
        for (alg, c) in [
            (self.cfg.algorithm, c_first),
            (self.cfg.algorithm, 0.75 * c_first + 0.25 * c_min),
            (self.cfg.algorithm, 0.5 * (c_first + c_min)),
            (self.cfg.algorithm, c_min),
            (Algorithm::Visibility, 0.5 * (c_first + c_min)),
            (Algorithm::Visibility, c_min),
        ] {
            let c = c.min(d_box - 0.02);
            if c >= required && !ladder.contains(&(alg, c)) {
                ladder.push((alg, c));
            }
        }
        let seed = self.cfg.plan.seed.wrapping_add(self.plans - 1);
        // Closer than the clearance to a seen obstacle: first step straight out to the full
        // clearance (away from the nearest obstacle if that is clear, else the clear direction
        // closest to the target), and plan from there.
        let mut escape: Option<(Scenario, [f64; 2])> = None;
        if d_box < c_first {
            escape = escape_point(
                &sc,
                [start[0], start[1]],
                [self.target[0], self.target[1]],
                d_box,
                c_first,
            )
            .and_then(|e| {
                let mut se = sc.clone();
                se.start = [e[0], e[1], start[2]];
                se.validate().ok().map(|_| (se, e))
            });
        }
        if escape.is_some() {
            ladder.insert(0, (self.cfg.algorithm, c_first));
        }
        for (li, (alg, c)) in ladder.into_iter().enumerate() {
            // A replan keeps to its CPU budget: once half of it is spent, only the (fast) exact
            // planner is tried.
            if li > 0
                && alg != Algorithm::Visibility
                && thread_cpu_s() - cpu0 > 0.5 * REPLAN_BUDGET_S
            {
                continue;
            }
            let o = PlanOptions {
                clearance_m: c,
                seed,
                reference: false,
                ..self.cfg.plan
            };
            let (scp, pre) = match (&escape, li) {
                (Some((se, e)), 0) => (se, Some(*e)),
                _ => (&sc, None),
            };
            let Ok(mut r) = plan(scp, alg, &o) else {
                continue;
            };
            rec.plan_s += r.seconds;
            if !r.collision_free {
                continue;
            }
            if pre.is_some() {
                r.waypoints.insert(0, [start[0], start[1]]);
            }
            let mut tcfg = self.cfg.trajectory;
            if d_start < required + 0.01 {
                // Already closer than the margin (seen late): fly out with the margin it has.
                tcfg.margin_m =
                    (d_start - crate::world::DRONE_RADIUS_M - tcfg.check_step_m / 2.0 - 0.02)
                        .max(0.0);
            }
            let Ok(traj) = Trajectory::new(&sc, &r.waypoints, tcfg) else {
                continue;
            };
            let traj = Arc::new(traj);
            let trans = if flying {
                match self.transition(t, &from, &traj, &sc, required) {
                    Some(q) => Some(q),
                    None => continue,
                }
            } else {
                None
            };
            rec.clearance_m = c;
            self.exempt_s = match pre {
                Some(e) => (
                    (e[0] - start[0]).hypot(e[1] - start[1]) + 0.3,
                    ESCAPE_FLOOR_M,
                ),
                None => (0.0, 0.0),
            };
            rec.waypoints = r.waypoints;
            rec.ok = true;
            match trans {
                Some((q, t0)) => self.install(traj, t, t0, Some(q)),
                None => self.install(traj, t, t, None),
            }
            break;
        }
        rec.wall_s = c0.elapsed().as_secs_f64();
        rec.cpu_s = thread_cpu_s() - cpu0;
        self.replans.push(rec);
        self.replans.last().unwrap().ok
    }

    /// A quintic from `from` (at `t`) onto `traj` at the end of its speed-up; (transition, the
    /// global time of the trajectory's local 0), if clear of the seen obstacles by `required`
    /// and within 1.5 m/s^2.
    fn transition(
        &self,
        t: f64,
        from: &Reference,
        traj: &Trajectory,
        sc: &Scenario,
        required: f64,
    ) -> Option<(Quintic, f64)> {
        let v1 = traj.cruise_speed_mps();
        let ramp = 1.875 * v1 / traj.config().max_accel_mps2;
        let tau1 = traj.takeoff_duration_s()
            + ramp.min(0.5 * (traj.duration_s() - traj.takeoff_duration_s()));
        let to = traj.sample(tau1);
        let d = (to.pos_world - from.pos_world).norm();
        let v0 = from.vel_world.norm();
        let dur = (2.0 * d / (v0 + to.vel_world.norm()).max(0.1)).max(0.5);
        let q = Quintic::new(t, dur, from, &to);
        let n = (dur / 0.05).ceil() as usize;
        for i in 0..=n {
            let r = q.at(t + dur * i as f64 / n as f64);
            if r.acc_world.norm() > 1.5 {
                return None;
            }
            let p = [r.pos_world.x, r.pos_world.y, r.pos_world.z];
            if sc.buildings.iter().any(|b| b.distance3(p) < required) || !sc.bounds.contains(p) {
                return None;
            }
        }
        Some((q, t + dur - tau1))
    }

    fn install(&mut self, traj: Arc<Trajectory>, t_start: f64, t0: f64, trans: Option<Quintic>) {
        let step = self.cfg.check_step_m;
        self.seg = Segment { traj, t0, trans };
        // The new segment starts where the old reference was (position, velocity and
        // acceleration, or at rest): its clock starts at `t_start`, at its own speed.
        self.tau = t_start;
        self.w = 1.0;
        self.wdot = 0.0;
        self.hold = false;
        let end = self.seg.end_s().max(t_start);
        self.samples.clear();
        self.chunks.clear();
        let mut s = 0.0;
        let mut last = self.seg.base(t_start).pos_world;
        // Time step: the check step at the fastest of cruise and climb speed.
        let c = self.seg.traj.config();
        let vmax = c.cruise_speed_mps.max(c.climb_rate_mps);
        let dt = (step / vmax).max(1e-3);
        let n = ((end - t_start) / dt).ceil() as usize + 1;
        let a_turn = self.cfg.turn_accel_mps2;
        for i in 0..=n {
            let tg = (t_start + i as f64 * dt).min(end);
            let r = self.seg.base(tg);
            let p = r.pos_world;
            s += (p - last).norm();
            last = p;
            // curvature |v x a| / |v|^3 of the path; the turn allows sqrt(a_turn / kappa)
            let v = r.vel_world.norm();
            let v_turn = if v > 1e-6 {
                let kappa = r.vel_world.cross(&r.acc_world).norm() / (v * v * v);
                if kappa > 1e-9 {
                    (a_turn / kappa).sqrt()
                } else {
                    f64::INFINITY
                }
            } else {
                f64::INFINITY
            };
            self.samples.push(Sample {
                tau: tg,
                s,
                xy: [p.x, p.y],
                v_turn,
            });
        }
        for c in self.samples.chunks(CHUNK) {
            let mut r = Rect {
                x0: f64::INFINITY,
                y0: f64::INFINITY,
                x1: f64::NEG_INFINITY,
                y1: f64::NEG_INFINITY,
            };
            for x in c {
                r.x0 = r.x0.min(x.xy[0]);
                r.y0 = r.y0.min(x.xy[1]);
                r.x1 = r.x1.max(x.xy[0]);
                r.y1 = r.y1.max(x.xy[1]);
            }
            self.chunks.push(r);
        }
        self.conflict_s = None;
        self.replan_at = None;
        // The new trajectory clears everything seen so far (it was built on it): only what is
        // seen from now on can conflict.
    }

    /// Index of the sample at (or just after) the governor's clock.
    fn i_now(&self) -> usize {
        self.samples
            .partition_point(|x| x.tau < self.tau)
            .min(self.samples.len().saturating_sub(1))
    }

    /// Checks the changed cells (or all cells) against the rest of the current segment.
    fn check_conflicts(&mut self, all: bool) {
        if self.hold || self.samples.is_empty() {
            return;
        }
        let i_now = self.i_now();
        let trig = self.cfg.trigger_m;
        let boxes: Vec<Rect> = if all {
            self.map.cells().iter().map(|c| c.hits).collect()
        } else {
            self.map.changed().map(|c| c.hits).collect()
        };
        for b in boxes {
            let mut ci = i_now / CHUNK;
            while ci < self.chunks.len() {
                let cb = self.chunks[ci];
                if rect_gap(&cb, &b) < trig {
                    let lo = (ci * CHUNK).max(i_now);
                    let hi = ((ci + 1) * CHUNK).min(self.samples.len());
                    let (ex_s, ex_d) = self.exempt_s;
                    if let Some(x) = self.samples[lo..hi].iter().find(|x| {
                        let d = b.distance(x.xy);
                        d < trig && !(x.s < ex_s && d >= ex_d)
                    }) {
                        if self.conflict_s.is_none_or(|c| x.s < c) {
                            self.conflict_s = Some(x.s);
                        }
                        break;
                    }
                }
                ci += 1;
            }
        }
    }

    /// Distance the governor keeps for stopping from speed `v`: braking at `brake_accel` plus
    /// the governor's lag, m.
    fn stop_distance_m(&self, v: f64) -> f64 {
        v * v / (2.0 * self.cfg.brake_accel_mps2) + v * GOVERNOR_LAG_S
    }

    /// The largest speed the reference may have now (see the module's notes), m/s.
    fn speed_cap(&self) -> f64 {
        if self.samples.is_empty() {
            return 0.0;
        }
        let a = self.cfg.brake_accel_mps2;
        let l = GOVERNOR_LAG_S;
        // v^2 / 2a + v lag <= d + v_there^2 / 2a
        let allowed = |d: f64, v_there: f64| {
            let reach = d.max(0.0) + v_there * v_there / (2.0 * a);
            a * (-l + (l * l + 2.0 * reach / a).sqrt())
        };
        let vc = self
            .seg
            .traj
            .cruise_speed_mps()
            .max(self.seg.traj.config().climb_rate_mps);
        let horizon = self.stop_distance_m(vc) + FREE_AHEAD_M + 2.0;
        let i0 = self.i_now();
        let s0 = self.samples[i0].s;
        // where the reference must be able to stop: short of the first sample ahead that is not
        // seen free, and of a conflict
        let mut stop_at = self.conflict_s.map_or(f64::INFINITY, |c| c - STOP_MARGIN_M);
        let mut cap = f64::INFINITY;
        for (i, x) in self.samples.iter().enumerate().skip(i0) {
            let d = x.s - s0;
            if d > horizon || x.s >= stop_at {
                break;
            }
            if self.unseen_at(i).is_some() {
                stop_at = stop_at.min(x.s - FREE_AHEAD_M);
                break;
            }
            if x.v_turn.is_finite() {
                cap = cap.min(allowed(d, x.v_turn));
            }
        }
        if stop_at.is_finite() {
            // the turns' limits past the stop point do not matter
            cap = cap.min(allowed(stop_at - s0, 0.0));
        }
        cap
    }

    /// Plans again from `p` at rest on the ground (after the filter settled); if that fails,
    /// the current plan is kept, moved nowhere: the pilot then holds and retries as after a
    /// stop.
    fn start_from(&mut self, p: Vector3<f64>) {
        let t = self.time_s();
        let from = Reference {
            pos_world: Vector3::new(p.x, p.y, p.z.max(0.0)),
            ..Default::default()
        };
        if !self.replan(t, from, false) {
            self.hold = true;
            self.w = 0.0;
            self.replan_at = Some(t + RETRY_S);
        }
        self.last_ref = self.reference();
    }

    /// The first sample ahead (within the governor's horizon) that is not seen free.
    fn first_unseen(&self) -> Option<[f64; 2]> {
        let i0 = self.i_now();
        let s0 = self.samples.get(i0)?.s;
        let vc = self
            .seg
            .traj
            .cruise_speed_mps()
            .max(self.seg.traj.config().climb_rate_mps);
        let horizon = self.stop_distance_m(vc) + FREE_AHEAD_M + 2.0;
        (i0..self.samples.len())
            .take_while(|&i| self.samples[i].s - s0 <= horizon)
            .find_map(|i| self.unseen_at(i))
    }

    /// Sample `i`'s point, if it is not seen free. (Only the path itself is checked: a
    /// face the path runs along, hidden between two rays, is the planner's to avoid once a ray
    /// sees it; asking the cells beside the path to be free too stalled the pilot along walls
    /// it had seen, for fewer successes.)
    fn unseen_at(&self, i: usize) -> Option<[f64; 2]> {
        let x = self.samples[i].xy;
        (!self.map.is_free(x)).then_some(x)
    }

    /// Advances the governor by one control period after an action.
    fn govern(&mut self) {
        let dt = self.ctl_cfg.dt_s;
        let vb = self.seg.base(self.tau).vel_world.norm();
        let target = if self.hold {
            0.0
        } else if vb > 1e-6 {
            (self.speed_cap() / vb).min(1.0)
        } else {
            1.0
        };
        let vb = vb.max(0.1);
        let up = 0.5 * self.cfg.brake_accel_mps2 / vb;
        let down = self.cfg.brake_accel_mps2 / vb;
        let wdot = ((target - self.w) / GOVERNOR_LAG_S).clamp(-down, up);
        let mut w = (self.w + wdot * dt).clamp(0.0, 1.0);
        if target == 0.0 && w * vb < 1e-3 {
            w = 0.0; // at rest (the approach to a stop is exponential)
        }
        self.wdot = if self.hold && w == 0.0 {
            0.0
        } else {
            (w - self.w) / dt
        };
        self.w = w;
        self.tau += self.w * dt;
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

/// A point at clearance `c_first` + 0.1 from every obstacle of `sc`, reached from `p` (at
/// `d_start` from the nearest) by a straight step that never gets closer than `d_start` - 0.01:
/// away from the nearest obstacle if possible, else the direction closest to `target`.
fn escape_point(
    sc: &Scenario,
    p: [f64; 2],
    target: [f64; 2],
    d_start: f64,
    c_first: f64,
) -> Option<[f64; 2]> {
    let dist = |q: [f64; 2]| {
        sc.buildings
            .iter()
            .map(|b| box_gap(&b.footprint(), q))
            .fold(f64::INFINITY, f64::min)
    };
    let mut dirs: Vec<[f64; 2]> = Vec::with_capacity(17);
    if let Some(b) = sc.buildings.iter().min_by(|a, b| {
        a.footprint()
            .distance(p)
            .total_cmp(&b.footprint().distance(p))
    }) {
        let f = b.footprint();
        let q = [p[0].clamp(f.x0, f.x1), p[1].clamp(f.y0, f.y1)];
        let (dx, dy) = (p[0] - q[0], p[1] - q[1]);
        let n = dx.hypot(dy);
        if n > 1e-6 {
            dirs.push([dx / n, dy / n]);
        }
    }
    let (tx, ty) = (target[0] - p[0], target[1] - p[1]);
    let tn = tx.hypot(ty).max(1e-9);
    let mut ring: Vec<[f64; 2]> = (0..16)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 16.0;
            [a.cos(), a.sin()]
        })
        .collect();
    ring.sort_by(|a, b| (b[0] * tx + b[1] * ty).total_cmp(&(a[0] * tx + a[1] * ty)));
    let _ = tn;
    dirs.extend(ring);
    for d in dirs {
        for go in [
            c_first + 0.1 - d_start,
            c_first + 0.6 - d_start,
            c_first + 1.5 - d_start,
        ] {
            let e = [p[0] + d[0] * go, p[1] + d[1] * go];
            if dist(e) < c_first || !sc.bounds.contains([e[0], e[1], sc.cruise_altitude_m]) {
                continue;
            }
            let n = (go / 0.05).ceil() as usize;
            if (1..n).all(|i| {
                let u = go * i as f64 / n as f64;
                dist([p[0] + d[0] * u, p[1] + d[1] * u]) >= d_start - 0.01
            }) {
                return Some(e);
            }
        }
    }
    None
}

/// The L-infinity distance from `p` to the rectangle (0 inside): `p` is outside the rectangle
/// grown by `c` on each side exactly when this exceeds `c`.
fn box_gap(r: &Rect, p: [f64; 2]) -> f64 {
    let dx = (r.x0 - p[0]).max(p[0] - r.x1).max(0.0);
    let dy = (r.y0 - p[1]).max(p[1] - r.y1).max(0.0);
    dx.max(dy)
}

fn rect_gap(a: &Rect, b: &Rect) -> f64 {
    let dx = (a.x0 - b.x1).max(b.x0 - a.x1).max(0.0);
    let dy = (a.y0 - b.y1).max(b.y0 - a.y1).max(0.0);
    dx.hypot(dy)
}

/// (state, target, lidar ranges) of an observation.
fn parse_obs(obs: &[f32], rays: usize) -> Result<(State, [f64; 3], &[f32])> {
    ObservationLayout::new(rays).read(obs)
}
