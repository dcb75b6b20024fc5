//! Reactive flight (issue 10): the planner + six-PID baseline that knows only what its range
//! sensor has seen. It starts knowing no building, plans toward the target treating unseen space
//! as free, and replans with its metaheuristic whenever the current trajectory meets newly seen
//! obstacles within a look-ahead.
//!
//! - Map: a [`SeenMap`] filled from every observation's lidar ranges, position and yaw.
//! - Conflict: after each scan, the cells that are new (or whose hit box grew) are checked
//!   against the rest of the current trajectory, sampled every `check_step_m`; a sample closer
//!   than `trigger_m` to a seen hit box is a conflict. A conflict within `lookahead_m` of path
//!   ahead of the reference starts a replan.
//! - Replan, continuous in position, velocity and acceleration: the reference brakes along the
//!   current trajectory by a time warp `tau(t)` with `tau' = 1 - smoothstep5(u)` over
//!   `T_b = 1.875 v / brake_accel` (peak deceleration `brake_accel`), stopping at rest; then the
//!   planner runs on the synthetic scenario of the seen map ([`SeenMap::scenario`]) from the stop
//!   point to the target, and the new [`Trajectory`] (which starts at rest with zero
//!   acceleration) takes over. If the planner finds no collision-free path at `clearance_m`, it
//!   tries smaller clearances (down to the trajectory's own margin), then the exact planner, and
//!   otherwise holds the stop point and retries every second.
//! - Everything reads only the observation (state, target offset, lidar) and the mission's
//!   known flight volume and cruise altitude; nothing reads the scenario being flown.

use std::sync::Arc;
use std::time::Instant;

use nalgebra::Vector3;

use super::controller::{ControlOutput, Controller, ControllerConfig, Gains};
use super::flight::{FlightLog, FlightMetrics, FlightRecorder};
use super::trajectory::{Reference, Trajectory, TrajectoryConfig};
use crate::error::{Error, Result};
use crate::model::State;
use crate::plan::{Algorithm, PlanOptions, plan};
use crate::world::geometry::Rect;
use crate::world::seen::SeenMap;
use crate::world::{Bounds, Scenario};

/// Settings of the reactive pilot. Every field says its unit and default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReactiveConfig {
    /// The planner used for every (re)plan. Default hybrid (B-CPSO-FF).
    pub algorithm: Algorithm,
    /// Planner options; `clearance_m` is the first clearance tried (default: Table 5 budget,
    /// 2 m clearance, no exact reference).
    pub plan: PlanOptions,
    /// Trajectory settings (default: cruise 1 m/s, margin 0.75 m).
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
    /// A trajectory sample closer than this to a seen hit is a conflict, m (1.0).
    pub trigger_m: f64,
    /// Peak deceleration of the braking before a replan, m/s^2 (0.5).
    pub brake_accel_mps2: f64,
    /// Spacing of the conflict samples along the trajectory, m (0.25).
    pub check_step_m: f64,
}

impl Default for ReactiveConfig {
    fn default() -> Self {
        ReactiveConfig {
            algorithm: Algorithm::Hybrid,
            plan: PlanOptions { reference: false, ..PlanOptions::default() },
            trajectory: TrajectoryConfig { margin_m: 0.75, ..TrajectoryConfig::default() },
            bounds: Bounds { min: [0.0, 0.0, 0.0], max: [360.0, 200.0, 12.0] },
            cruise_altitude_m: 5.0,
            lidar_rays: 16,
            lidar_range_m: 30.0,
            cell_m: 1.0,
            lookahead_m: 8.0,
            trigger_m: 1.0,
            brake_accel_mps2: 0.5,
            check_step_m: 0.25,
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
            ("check_step_m", self.check_step_m),
            ("cruise_altitude_m", self.cruise_altitude_m),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 1.0e4) {
                return Err(Error::Config(format!("{name} must be in (0, 1e4], got {v}")));
            }
        }
        Ok(())
    }
}

/// One (re)plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Replan {
    /// Flight time at which the plan was made, s.
    pub t_s: f64,
    /// CPU time of the plan: merging the map, planning and building the trajectory, s.
    pub cpu_s: f64,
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

/// The current reference: a trajectory started at `t0`, possibly braking from `brake_t0`.
#[derive(Debug, Clone)]
struct Segment {
    traj: Arc<Trajectory>,
    t0: f64,
    /// (global time the braking starts, trajectory time then, braking duration).
    brake: Option<(f64, f64, f64)>,
}

impl Segment {
    fn sample(&self, t: f64) -> Reference {
        let local = t - self.t0;
        match self.brake {
            Some((tb, tau0, dur)) if t > tb => {
                let u = ((t - tb) / dur).clamp(0.0, 1.0);
                let (u2, u3) = (u * u, u * u * u);
                let s = u3 * (10.0 - 15.0 * u + 6.0 * u2);
                let ds = 30.0 * u2 * (1.0 - 2.0 * u + u2) / dur;
                let tau = tau0 + dur * (u - u3 * u * (2.5 - 3.0 * u + u2));
                let (td, tdd) = (1.0 - s, -ds);
                let r = self.traj.sample(tau);
                Reference {
                    pos_world: r.pos_world,
                    vel_world: r.vel_world * td,
                    acc_world: r.acc_world * (td * td) + r.vel_world * tdd,
                }
            }
            _ => self.traj.sample(local),
        }
    }

    /// Global time at which the segment is at rest for good.
    fn end_s(&self) -> f64 {
        match self.brake {
            Some((tb, _, dur)) => tb + dur,
            None => self.t0 + self.traj.duration_s(),
        }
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
    /// Conflict samples of the current segment: (global time, path length from its start, x, y).
    samples: Vec<(f64, f64, [f64; 2])>,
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
}

const CHUNK: usize = 32;

impl ReactivePilot {
    /// A pilot for the mission seen in the first observation: the state and target from
    /// `obs[0..15]`, the lidar from `obs[15..]`. Plans the first trajectory from what that scan
    /// shows.
    pub fn new(obs: &[f32], gains: Gains, ctl_cfg: ControllerConfig, cfg: ReactiveConfig, record: bool) -> Result<Self> {
        cfg.validate()?;
        let (s, target, ranges) = parse_obs(obs, cfg.lidar_rays)?;
        let map = SeenMap::new(cfg.bounds, cfg.lidar_rays, cfg.lidar_range_m, cfg.cell_m)?;
        let ctl = Controller::new(gains, ctl_cfg)?;
        let start = [s.pos_world.x, s.pos_world.y, s.pos_world.z.clamp(0.0, cfg.cruise_altitude_m)];
        // A placeholder until the first plan (replaced below).
        let sc = Scenario::new("sensed", cfg.bounds, start, target, cfg.cruise_altitude_m, Vec::new())?;
        let traj = Arc::new(Trajectory::new(&sc, &[[start[0], start[1]], [target[0], target[1]]], cfg.trajectory)?);
        let rec = FlightRecorder::new(&traj, ctl_cfg, record, 0);
        let mut p = ReactivePilot {
            cfg,
            ctl_cfg,
            map,
            target,
            ctl,
            rec,
            seg: Segment { traj, t0: 0.0, brake: None },
            samples: Vec::new(),
            chunks: Vec::new(),
            conflict_s: None,
            replan_at: None,
            replans: Vec::new(),
            k: 0,
            prev: None,
            last_pos: s.pos_world,
            plans: 0,
        };
        p.rec.log.gains.push((0.0, gains));
        p.map.observe(s.pos_world.into(), s.euler.z, ranges);
        if !p.replan(0.0, start) {
            return Err(Error::Plan("the first plan failed".into()));
        }
        p.rec = FlightRecorder::new(&p.seg.traj, ctl_cfg, record, ((p.seg.traj.duration_s() + 5.0) / ctl_cfg.dt_s) as usize);
        p.rec.log.gains.push((0.0, gains));
        Ok(p)
    }

    /// Time of the next action, s.
    pub fn time_s(&self) -> f64 {
        self.k as f64 * self.ctl_cfg.dt_s
    }

    /// The reference at global time `t` (of the current segment).
    pub fn reference(&self, t: f64) -> Reference {
        self.seg.sample(t)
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
        self.seg.brake.is_some()
    }

    /// The target from the first observation, m.
    pub fn target(&self) -> [f64; 3] {
        self.target
    }

    /// Plans from the rest point `from` at global time `t`; true if a new trajectory took over.
    fn replan(&mut self, t: f64, from: [f64; 3]) -> bool {
        let c0 = Instant::now();
        self.plans += 1;
        let start = [from[0], from[1], from[2].min(self.cfg.cruise_altitude_m).max(0.0)];
        let mut rec = Replan { t_s: t, cpu_s: 0.0, plan_s: 0.0, clearance_m: f64::NAN, obstacles: 0, waypoints: Vec::new(), ok: false };
        let sc = match self.map.scenario("sensed", start, self.target, self.cfg.cruise_altitude_m) {
            Ok(sc) => sc,
            Err(_) => {
                rec.cpu_s = c0.elapsed().as_secs_f64();
                self.replans.push(rec);
                return false;
            }
        };
        rec.obstacles = sc.buildings.len();
        let c_first = self.cfg.plan.clearance_m;
        let c_min = crate::world::DRONE_RADIUS_M + self.cfg.trajectory.margin_m + self.cfg.trajectory.check_step_m;
        let mut ladder: Vec<(Algorithm, f64)> = vec![(self.cfg.algorithm, c_first)];
        for c in [0.75 * c_first, 0.5 * c_first + 0.5 * c_min, c_min] {
            if c < c_first && c >= c_min {
                ladder.push((self.cfg.algorithm, c));
            }
        }
        ladder.push((Algorithm::Visibility, c_min.max(c_first.min(1.5 * c_min))));
        ladder.push((Algorithm::Visibility, c_min));
        let seed = self.cfg.plan.seed.wrapping_add(self.plans - 1);
        for (alg, c) in ladder {
            let o = PlanOptions { clearance_m: c, seed, reference: false, ..self.cfg.plan };
            let Ok(r) = plan(&sc, alg, &o) else { continue };
            rec.plan_s += r.seconds;
            if !r.collision_free {
                continue;
            }
            let Ok(traj) = Trajectory::new(&sc, &r.waypoints, self.cfg.trajectory) else { continue };
            rec.clearance_m = c;
            rec.waypoints = r.waypoints;
            rec.ok = true;
            self.install(Arc::new(traj), t);
            break;
        }
        rec.cpu_s = c0.elapsed().as_secs_f64();
        self.replans.push(rec);
        self.replans.last().unwrap().ok
    }

    fn install(&mut self, traj: Arc<Trajectory>, t0: f64) {
        let step = self.cfg.check_step_m;
        let dur = traj.duration_s();
        self.samples.clear();
        self.chunks.clear();
        let mut s = 0.0;
        let mut last = traj.sample(0.0).pos_world;
        // Time step: the check step at the fastest of cruise and climb speed.
        let vmax = traj.config().cruise_speed_mps.max(traj.config().climb_rate_mps);
        let dt = (step / vmax).max(1e-3);
        let n = (dur / dt).ceil() as usize + 1;
        for i in 0..=n {
            let tl = (i as f64 * dt).min(dur);
            let p = traj.sample(tl).pos_world;
            s += (p - last).norm();
            last = p;
            self.samples.push((t0 + tl, s, [p.x, p.y]));
        }
        for c in self.samples.chunks(CHUNK) {
            let mut r = Rect { x0: f64::INFINITY, y0: f64::INFINITY, x1: f64::NEG_INFINITY, y1: f64::NEG_INFINITY };
            for &(_, _, p) in c {
                r.x0 = r.x0.min(p[0]);
                r.y0 = r.y0.min(p[1]);
                r.x1 = r.x1.max(p[0]);
                r.y1 = r.y1.max(p[1]);
            }
            self.chunks.push(r);
        }
        self.seg = Segment { traj, t0, brake: None };
        self.conflict_s = None;
        self.replan_at = None;
        self.check_conflicts(t0, true);
    }

    /// Checks the changed cells (or all cells) against the rest of the current segment.
    fn check_conflicts(&mut self, t: f64, all: bool) {
        if self.seg.brake.is_some() || self.samples.is_empty() {
            return;
        }
        let i_now = self.samples.partition_point(|x| x.0 < t).min(self.samples.len() - 1);
        let trig = self.cfg.trigger_m;
        let boxes: Vec<Rect> =
            if all { self.map.cells().iter().map(|c| c.hits).collect() } else { self.map.changed().map(|c| c.hits).collect() };
        for b in boxes {
            let mut ci = i_now / CHUNK;
            while ci < self.chunks.len() {
                let cb = self.chunks[ci];
                if rect_gap(&cb, &b) < trig {
                    let lo = (ci * CHUNK).max(i_now);
                    let hi = ((ci + 1) * CHUNK).min(self.samples.len());
                    if let Some(&(_, s, _)) = self.samples[lo..hi].iter().find(|x| b.distance(x.2) < trig) {
                        if self.conflict_s.is_none_or(|c| s < c) {
                            self.conflict_s = Some(s);
                        }
                        break;
                    }
                }
                ci += 1;
            }
        }
    }

    /// Starts braking along the current segment at time `t`.
    fn brake(&mut self, t: f64) {
        let r = self.seg.sample(t);
        let v = r.vel_world.norm();
        let dur = (1.875 * v / self.cfg.brake_accel_mps2).max(self.ctl_cfg.dt_s);
        let tau0 = t - self.seg.t0;
        self.seg.brake = Some((t, tau0, dur));
        self.replan_at = Some(t + dur);
    }

    /// The rotor commands for the observation `obs` at the pilot's current time; records the
    /// step that led to it, adds the scan to the map and replans if needed.
    pub fn act(&mut self, obs: &[f32]) -> Result<ControlOutput> {
        let (s, _, ranges) = parse_obs(obs, self.cfg.lidar_rays)?;
        self.observe(&s);
        let t = self.time_s();
        if self.map.observe(s.pos_world.into(), s.euler.z, ranges) > 0 {
            self.check_conflicts(t, false);
        }
        if self.replan_at.is_none() {
            if let Some(cs) = self.conflict_s {
                let i_now = self.samples.partition_point(|x| x.0 < t).min(self.samples.len() - 1);
                let s_now = self.samples[i_now].1;
                let v = self.seg.sample(t).vel_world.norm().max(self.seg.traj.cruise_speed_mps());
                let brake_m = 0.9375 * v * v / self.cfg.brake_accel_mps2;
                if cs - s_now <= self.cfg.lookahead_m.max(2.0 * brake_m + 2.0) {
                    self.brake(t);
                }
            }
        }
        if let Some(tr) = self.replan_at {
            if t >= tr - 1e-9 {
                let from = self.seg.sample(t).pos_world;
                if !self.replan(t, from.into()) {
                    // Hold the stop point; retry in a second.
                    self.replan_at = Some(t + 1.0);
                }
            }
        }
        let out = self.ctl.step(&s, &self.seg.sample(t));
        self.prev = Some((s.pos_world, out));
        self.k += 1;
        Ok(out)
    }

    fn observe(&mut self, s: &State) {
        if let Some((from, out)) = self.prev {
            let t = self.time_s();
            let r = self.seg.sample(t);
            self.rec.record(t, &from, s, &r, &out);
        }
        self.last_pos = s.pos_world;
    }

    /// Records the final observed state and returns the metrics.
    pub fn finish(&mut self, obs: &[f32], contact: bool) -> Result<FlightMetrics> {
        let (s, _, _) = parse_obs(obs, 0)?;
        self.observe(&s);
        self.prev = None;
        Ok(self.metrics(contact))
    }

    /// The metrics so far (`retunes` counts the replans after the first plan, `tuning_cpu_s`
    /// their CPU time).
    pub fn metrics(&self, contact: bool) -> FlightMetrics {
        let mut m = self.rec.metrics(&self.last_pos, &Vector3::from(self.target), contact, self.ctl_cfg.dt_s);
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

    /// Global time at which the current reference comes to rest, s.
    pub fn segment_end_s(&self) -> f64 {
        self.seg.end_s()
    }
}

fn rect_gap(a: &Rect, b: &Rect) -> f64 {
    let dx = (a.x0 - b.x1).max(b.x0 - a.x1).max(0.0);
    let dy = (a.y0 - b.y1).max(b.y0 - a.y1).max(0.0);
    dx.hypot(dy)
}

/// (state, target, lidar ranges) of an observation.
fn parse_obs(obs: &[f32], rays: usize) -> Result<(State, [f64; 3], &[f32])> {
    if obs.len() < 15 + rays {
        return Err(Error::Action(format!(
            "obs has {} values; expected at least 15 + {rays} (the lidar rays)",
            obs.len()
        )));
    }
    let v = |i: usize| Vector3::new(obs[i] as f64, obs[i + 1] as f64, obs[i + 2] as f64);
    let s = State { pos_world: v(0), vel_world: v(6), euler: v(9), euler_rates: v(12) };
    let tg = v(0) + v(3);
    Ok((s, [tg.x, tg.y, tg.z], &obs[15..15 + rays]))
}
