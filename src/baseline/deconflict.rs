//! The deconflicting fleet baseline (docs/fleet-baseline.md): prioritised planning in space
//! and time (Erdmann and Lozano-Perez 1987; Silver 2005; Cap et al. 2015), flown by the PID
//! pilot of every drone through the fleet env.
//!
//! - **Paths.** Each drone plans alone, as the single-drone baseline with the exact planner
//!   does: the exact shortest path under the clearance (`crate::world::scenario_shortest_path`,
//!   the visibility graph), then the flight path of [`Trajectory`] (the take-off column, the
//!   smoothed path at the cruise altitude, timed at the cruise speed).
//! - **Times.** In priority order (drone 0 first), each drone gets the smallest start delay on
//!   a grid ([`DeconflictConfig::delay_step_s`], 0.25 s) such that its reference, sampled at
//!   every physics step ([`DT_S`]), keeps at least [`DeconflictConfig::separation_m`] (2 m)
//!   from the reference of every drone placed before it, at every step at which both are in
//!   the world. A drone is in the world from the start of the episode, resting on the ground
//!   at its start until its delay is over, then on its reference until the reference's end
//!   (it has reached its target by then: the env's success radius takes it out of the world
//!   earlier, so counting it to the end is on the safe side). Two drones both still resting
//!   on the ground are not compared: they do not move (their starts are kept apart by the
//!   missions' own rule).
//! - **Why waiting is enough.** Once every drone placed before it has ended, nothing is left
//!   to meet, so a delay past the last of their ends always works; the one way to fail is a
//!   drone of higher priority passing within the separation of a start while its drone still
//!   waits there (a separation larger than the height of the cruise above the ground), which
//!   is an [`Error::Plan`] naming both drones. No detour is tried (a different cruise altitude
//!   could not end at the target: the flight path ends at the cruise altitude).
//! - **Flight.** [`FleetPilot`] flies every drone with its own [`Pilot`] (the hand-set gains,
//!   the env's thrust-to-weight ratio, the estimator told the drone's realism) on its own row
//!   of the fleet's observation (each row starts with the single env's `state` observation):
//!   zero rotor commands while the drone waits on the ground, then its pilot from its own time
//!   0. [`fly_fleet`] flies one whole episode and records it.
//!
//! With [`DeconflictConfig::deconflict`] false every delay is zero: the same drones with the
//! same plans flown at once, each as if alone, which shows the conflicts the delays remove.
//! Everything is deterministic: the same missions give the same plan and the same seed the
//! same flight, bit for bit.

use std::sync::Arc;

use nalgebra::Vector3;

use super::contract::BaselinePilot;
use super::estimator::EstimatorConfig;
use super::pilot::{Pilot, checked_speed, controller_for};
use super::trajectory::{Trajectory, TrajectoryConfig};
use crate::env::{
    ACTION_LEN, ActionType, Collision, DEFAULT_SEPARATION_M, Fleet, Gains, Mission,
    ObservationKind, action,
};
use crate::error::{Error, Result, config_err};
use crate::model::DT_S;
use crate::world::{DRONE_RADIUS_M, Scenario, scenario_shortest_path};

/// The start delays' grid unless told, s.
pub const DEFAULT_DELAY_STEP_S: f64 = 0.25;
/// The exact planner's clearance unless told, m (the single-drone baseline's).
pub const DEFAULT_FLEET_CLEARANCE_M: f64 = 2.0;
/// Largest separation asked for, m.
pub const MAX_FLEET_SEPARATION_M: f64 = 100.0;
/// Largest grid step of the delays, s.
pub const MAX_DELAY_STEP_S: f64 = 60.0;
/// The touching distance of two drones, m (twice [`DRONE_RADIUS_M`]).
pub const TOUCH_DISTANCE_M: f64 = 2.0 * DRONE_RADIUS_M;

/// How the fleet baseline plans. Every field says its unit, default and range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeconflictConfig {
    /// Least distance between the centres of two drones' references while both are in the
    /// world, m. Default 2.0 ([`DEFAULT_SEPARATION_M`]); in (0, 100].
    pub separation_m: f64,
    /// The grid of the start delays, s. Default 0.25; a whole number of physics steps (0.01 s)
    /// in [0.01, 60].
    pub delay_step_s: f64,
    /// Cruise speed of every drone's flight path, m/s. Default 1.0; in (0, 20].
    pub speed_mps: f64,
    /// The exact planner's clearance from the footprints, m. Default 2.0; in [0, 50].
    pub clearance_m: f64,
    /// Whether to delay the drones (default true); false flies every plan at once, undelayed.
    pub deconflict: bool,
}

impl Default for DeconflictConfig {
    fn default() -> Self {
        DeconflictConfig {
            separation_m: DEFAULT_SEPARATION_M,
            delay_step_s: DEFAULT_DELAY_STEP_S,
            speed_mps: 1.0,
            clearance_m: DEFAULT_FLEET_CLEARANCE_M,
            deconflict: true,
        }
    }
}

impl DeconflictConfig {
    /// Checks every field; the error names the field and what it allows.
    pub fn validate(&self) -> Result<()> {
        let s = self.separation_m;
        if !(s.is_finite() && s > 0.0 && s <= MAX_FLEET_SEPARATION_M) {
            return Err(config_err(format!(
                "separation = {s}; allowed: more than 0 and at most {MAX_FLEET_SEPARATION_M} m"
            )));
        }
        let g = self.delay_step_s;
        let whole = (g / DT_S).round();
        if !(g.is_finite() && (DT_S..=MAX_DELAY_STEP_S).contains(&g))
            || (whole * DT_S - g).abs() > 1e-9
        {
            return Err(config_err(format!(
                "delay_step = {g}; allowed: a whole number of physics steps ({DT_S} s) from \
                 {DT_S} to {MAX_DELAY_STEP_S} s"
            )));
        }
        checked_speed(self.speed_mps).map_err(|_| {
            config_err(format!(
                "speed = {}; allowed: more than 0 and at most 20 m/s",
                self.speed_mps
            ))
        })?;
        let c = self.clearance_m;
        if !(c.is_finite() && (0.0..=50.0).contains(&c)) {
            return Err(config_err(format!("clearance = {c}; allowed: 0 to 50 m")));
        }
        Ok(())
    }

    /// The delay grid in physics steps.
    fn delay_step_steps(&self) -> u64 {
        (self.delay_step_s / DT_S).round() as u64
    }
}

/// One drone's part of a [`FleetPlan`].
#[derive(Clone)]
pub struct DronePlan {
    /// Its flight path, from its own time 0 (the take-off).
    pub trajectory: Arc<Trajectory>,
    /// Its start delay, physics steps (it rests on the ground at its start until then).
    pub delay_steps: u64,
    /// The exact optimum of its mission under the clearance, m (the plane-of-flight length).
    pub optimum_m: f64,
    /// Its reference position at each physics step of its own time, 0 ..= the end.
    samples: Vec<Vector3<f64>>,
}

impl std::fmt::Debug for DronePlan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // the reference table (one point a physics step) is left out
        f.debug_struct("DronePlan")
            .field("waypoints", &self.trajectory.waypoints())
            .field("duration_s", &self.trajectory.duration_s())
            .field("delay_steps", &self.delay_steps)
            .field("optimum_m", &self.optimum_m)
            .finish_non_exhaustive()
    }
}

impl DronePlan {
    /// Its start delay, s.
    pub fn delay_s(&self) -> f64 {
        self.delay_steps as f64 * DT_S
    }

    /// The physics step (of the episode) at which its reference ends at the target.
    pub fn end_step(&self) -> u64 {
        self.delay_steps + self.samples.len() as u64 - 1
    }

    /// Where its reference puts it at physics step `k` of the episode, and whether it is
    /// still resting at its start then; `None` once its reference has ended (it has left).
    pub fn position(&self, k: u64) -> Option<(Vector3<f64>, bool)> {
        if k <= self.delay_steps {
            Some((self.samples[0], true))
        } else {
            self.samples
                .get((k - self.delay_steps) as usize)
                .map(|p| (*p, false))
        }
    }
}

/// Every drone's flight path and start delay.
#[derive(Debug, Clone)]
pub struct FleetPlan {
    pub drones: Vec<DronePlan>,
    pub config: DeconflictConfig,
}

/// The smallest distance between two plans' references over every physics step at which both
/// are in the world and not both resting, m (infinite when they never are).
pub fn plan_pair_separation_m(a: &DronePlan, b: &DronePlan) -> f64 {
    let end = a.end_step().min(b.end_step());
    let mut best = f64::INFINITY;
    for k in 0..=end {
        if let (Some((pa, ra)), Some((pb, rb))) = (a.position(k), b.position(k))
            && !(ra && rb)
        {
            best = best.min((pa - pb).norm());
        }
    }
    best
}

impl FleetPlan {
    /// The time at which the last reference ends, s.
    pub fn makespan_s(&self) -> f64 {
        self.drones.iter().map(|d| d.end_step()).max().unwrap_or(0) as f64 * DT_S
    }

    /// The smallest distance between two drones' references ([`plan_pair_separation_m`]), m.
    pub fn min_separation_m(&self) -> f64 {
        let mut best = f64::INFINITY;
        for (i, a) in self.drones.iter().enumerate() {
            for b in &self.drones[i + 1..] {
                best = best.min(plan_pair_separation_m(a, b));
            }
        }
        best
    }

    /// The pairs of drones whose references come closer than `distance_m`.
    pub fn pairs_within(&self, distance_m: f64) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        for (i, a) in self.drones.iter().enumerate() {
            for (j, b) in self.drones.iter().enumerate().skip(i + 1) {
                if plan_pair_separation_m(a, b) < distance_m {
                    out.push((i, j));
                }
            }
        }
        out
    }
}

/// The mission of drone `i` as a scenario of its own on `map`.
fn mission_scenario(map: &Scenario, m: &Mission) -> Scenario {
    let mut s = map.clone();
    s.start = m.start;
    s.target = m.target;
    s
}

/// The plan of one drone alone: the exact shortest path and its flight path.
fn plan_alone(map: &Scenario, i: usize, m: &Mission, cfg: &DeconflictConfig) -> Result<DronePlan> {
    let s = mission_scenario(map, m);
    let tag = |e: Error| match e {
        Error::Plan(msg) => Error::Plan(format!("drone {i}: {msg}")),
        Error::Config(msg) => Error::Config(format!("drone {i}: {msg}")),
        other => other,
    };
    let sp = scenario_shortest_path(&s, cfg.clearance_m).map_err(tag)?;
    let traj = Trajectory::new(
        &s,
        &sp.waypoints,
        TrajectoryConfig::with_speed(cfg.speed_mps),
    )
    .map_err(tag)?;
    let n = (traj.duration_s() / DT_S).ceil() as usize;
    let samples = (0..=n)
        .map(|k| traj.sample(k as f64 * DT_S).pos_world)
        .collect();
    Ok(DronePlan {
        trajectory: Arc::new(traj),
        delay_steps: 0,
        optimum_m: sp.length_m,
        samples,
    })
}

/// The smallest delay on the grid that keeps `d`'s reference `sep` from every drone of
/// `placed` (see the module docs), or the error saying why none does.
fn smallest_delay(
    i: usize,
    d: &DronePlan,
    placed: &[DronePlan],
    sep: f64,
    grid: u64,
) -> Result<u64> {
    let sep2 = sep * sep;
    let start = d.samples[0];
    // the first step at which a placed drone, not resting, comes within the separation of the
    // start: the drone may not still be waiting there then
    let mut rest_limit: Option<(u64, usize)> = None;
    let horizon = placed.iter().map(|p| p.end_step()).max().unwrap_or(0);
    for (j, p) in placed.iter().enumerate() {
        for k in p.delay_steps + 1..=p.end_step() {
            if rest_limit.is_some_and(|(r, _)| k >= r) {
                break;
            }
            if let Some((q, false)) = p.position(k)
                && (q - start).norm_squared() < sep2
            {
                rest_limit = Some((k, j));
                break;
            }
        }
    }
    let last = (horizon / grid + 1) * grid;
    let n = d.samples.len() as u64;
    let mut delay = 0;
    while delay <= last {
        if rest_limit.is_some_and(|(r, _)| delay >= r) {
            break;
        }
        let clear = (1..n).all(|tau| {
            let k = delay + tau;
            let pi = d.samples[tau as usize];
            placed.iter().all(|p| match p.position(k) {
                Some((q, _)) => (q - pi).norm_squared() >= sep2,
                None => true,
            })
        });
        if clear {
            return Ok(delay);
        }
        delay += grid;
    }
    let (r, j) = rest_limit.expect("a delay past every placed drone's end is clear");
    Err(Error::Plan(format!(
        "drone {i}: no start delay keeps {sep} m from the drones before it: drone {j} passes \
         within {sep} m of its start {:?} at {:.2} s, while it would still wait there; allowed: \
         a separation below the cruise altitude, or missions whose starts are off the others' \
         paths",
        [start.x, start.y, start.z],
        r as f64 * DT_S
    )))
}

/// The fleet's plan on `map` for `missions` (drone 0 first in priority): every drone's exact
/// shortest path and flight path, then, with `cfg.deconflict`, its start delay (the module
/// docs). A mission the exact planner cannot serve is an [`Error::Plan`] naming the drone.
pub fn plan_fleet(
    map: &Scenario,
    missions: &[Mission],
    cfg: &DeconflictConfig,
) -> Result<FleetPlan> {
    cfg.validate()?;
    if missions.is_empty() {
        return Err(config_err("a fleet plan needs at least one mission"));
    }
    let grid = cfg.delay_step_steps();
    let mut drones: Vec<DronePlan> = Vec::with_capacity(missions.len());
    for (i, m) in missions.iter().enumerate() {
        let mut d = plan_alone(map, i, m, cfg)?;
        if cfg.deconflict {
            d.delay_steps = smallest_delay(i, &d, &drones, cfg.separation_m, grid)?;
        }
        drones.push(d);
    }
    Ok(FleetPlan {
        drones,
        config: *cfg,
    })
}

/// The fleet baseline's pilot: one [`Pilot`] per drone on its delayed flight path.
#[derive(Debug, Clone)]
pub struct FleetPilot {
    plan: Arc<FleetPlan>,
    pilots: Vec<Pilot>,
    tf_max: Vec<f64>,
    row_len: usize,
    /// Agent (= physics) steps acted so far.
    steps: u64,
}

impl FleetPilot {
    /// The pilot for the episode `fleet` has just been reset to, planned with `cfg`. The fleet
    /// must fly `action_type="rotor"` at `control_hz=100` with `observation="state"`, and each
    /// drone's time limit must outlast its delayed flight path (else a [`Error::Config`] naming
    /// `max_episode_s`).
    pub fn new(fleet: &Fleet, cfg: &DeconflictConfig) -> Result<Self> {
        check_fleet(fleet)?;
        let plan = plan_fleet(fleet.scenario(), fleet.missions(), cfg)?;
        Self::with_plan(fleet, Arc::new(plan))
    }

    /// The pilot flying `plan` (made for `fleet`'s missions of this episode).
    pub fn with_plan(fleet: &Fleet, plan: Arc<FleetPlan>) -> Result<Self> {
        check_fleet(fleet)?;
        if plan.drones.len() != fleet.n_drones() {
            return Err(config_err(format!(
                "a plan of {} drones for a fleet of {}",
                plan.drones.len(),
                fleet.n_drones()
            )));
        }
        let mut pilots = Vec::with_capacity(plan.drones.len());
        let mut tf_max = Vec::with_capacity(plan.drones.len());
        for (i, (d, e)) in plan.drones.iter().zip(fleet.envs()).enumerate() {
            let end = d.end_step();
            if end >= e.max_steps() {
                return Err(config_err(format!(
                    "drone {i}'s flight path ends at {:.2} s (a delay of {:.2} s), after its time \
                     limit of {:.2} s; allowed: max_episode_s above {:.0}",
                    end as f64 * DT_S,
                    d.delay_s(),
                    e.max_steps() as f64 * DT_S,
                    plan.makespan_s().ceil() + 1.0
                )));
            }
            let p = Pilot::new(
                d.trajectory.clone(),
                Gains::hand_set(),
                controller_for(e)?,
                None,
                false,
            )?
            .with_estimator(EstimatorConfig::told(&e.realism()))?;
            pilots.push(p);
            tf_max.push(e.config().params.tf_max());
        }
        Ok(FleetPilot {
            plan,
            pilots,
            tf_max,
            row_len: fleet.observation_len(),
            steps: 0,
        })
    }

    /// The plan it flies.
    pub fn plan(&self) -> &Arc<FleetPlan> {
        &self.plan
    }

    /// Agent steps acted so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The rotor actions (in [-1, 1], [`ACTION_LEN`] a drone) for the fleet's `observations`
    /// (one row a drone) into `actions`; the rows of drones not `live` are left at -1 and
    /// their observations are not read. A waiting drone gets zero rotor commands (-1).
    pub fn act(&mut self, observations: &[f32], live: &[bool], actions: &mut [f32]) -> Result<()> {
        let n = self.pilots.len();
        if observations.len() != n * self.row_len
            || live.len() != n
            || actions.len() != n * ACTION_LEN
        {
            return Err(Error::Action(format!(
                "expected {n} observations of {} values, {n} live flags and room for {n} actions \
                 of {ACTION_LEN}; got {}, {} and {}",
                self.row_len,
                observations.len(),
                live.len(),
                actions.len()
            )));
        }
        for i in 0..n {
            let a = &mut actions[i * ACTION_LEN..(i + 1) * ACTION_LEN];
            a.fill(-1.0);
            if !live[i] || self.steps < self.plan.drones[i].delay_steps {
                continue;
            }
            let row = &observations[i * self.row_len..(i + 1) * self.row_len];
            let out = BaselinePilot::act(&mut self.pilots[i], row)?;
            a.copy_from_slice(&action::rotor_action(&out.tf, self.tf_max[i]));
        }
        self.steps += 1;
        Ok(())
    }
}

fn check_fleet(fleet: &Fleet) -> Result<()> {
    let c = fleet.config();
    if c.action_type != ActionType::Rotor
        || c.control_hz != 100
        || c.observation != ObservationKind::State
    {
        return Err(config_err(format!(
            "the fleet baseline flies action_type=\"rotor\" at control_hz=100 with \
             observation=\"state\"; the fleet has action_type={:?}, control_hz={}, observation={:?}",
            c.action_type.name(),
            c.control_hz,
            c.observation.name()
        )));
    }
    if fleet.needs_reset() {
        return Err(Error::State(
            "the fleet baseline is made for an episode: reset the fleet first".into(),
        ));
    }
    Ok(())
}

/// How one drone's flight ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DroneRecord {
    pub success: bool,
    /// What it touched, if anything.
    pub collision: Option<Collision>,
    /// Ended by the time limit.
    pub truncated: bool,
    /// Episode time at its end, s.
    pub end_s: f64,
    /// Flown path length, m.
    pub flown_m: f64,
    /// The exact optimum of its mission, m.
    pub optimum_m: f64,
    /// Its start delay, s.
    pub delay_s: f64,
}

/// One flown episode of the fleet baseline.
#[derive(Debug, Clone)]
pub struct FleetFlight {
    pub drones: Vec<DroneRecord>,
    /// The smallest distance between two flying drones' centres ([`Fleet::min_separation_m`]), m.
    pub min_separation_m: f64,
    /// The time at which the last drone ended, s.
    pub makespan_s: f64,
    /// The plan it flew.
    pub plan: Arc<FleetPlan>,
}

impl FleetFlight {
    /// Whether every drone reached its target.
    pub fn success(&self) -> bool {
        self.drones.iter().all(|d| d.success)
    }
}

/// One episode of `fleet` from `reset(seed)`, flown by the fleet baseline planned with `cfg`.
pub fn fly_fleet(
    fleet: &mut Fleet,
    seed: Option<u64>,
    cfg: &DeconflictConfig,
) -> Result<FleetFlight> {
    cfg.validate()?;
    fleet.reset(seed)?;
    let mut pilot = FleetPilot::new(fleet, cfg)?;
    let n = fleet.n_drones();
    let mut actions = vec![-1.0f32; n * ACTION_LEN];
    let mut ended: Vec<Option<DroneRecord>> = vec![None; n];
    let mut live = fleet.live().to_vec();
    while !fleet.needs_reset() {
        pilot.act(fleet.observations(), &live, &mut actions)?;
        fleet.step(&actions)?;
        for i in 0..n {
            if live[i] && !fleet.live()[i] {
                let o = fleet.outcomes()[i];
                let e = &fleet.envs()[i];
                let d = &pilot.plan.drones[i];
                ended[i] = Some(DroneRecord {
                    success: o.is_success,
                    collision: o.collision,
                    truncated: o.truncated,
                    end_s: e.time_s(),
                    flown_m: e.path_length_m(),
                    optimum_m: d.optimum_m,
                    delay_s: d.delay_s(),
                });
            }
        }
        live.copy_from_slice(fleet.live());
    }
    let drones: Vec<DroneRecord> = ended
        .into_iter()
        .map(|r| r.expect("every drone has ended when the fleet needs a reset"))
        .collect();
    let makespan_s = drones.iter().map(|d| d.end_s).fold(0.0, f64::max);
    Ok(FleetFlight {
        drones,
        min_separation_m: fleet.min_separation_m(),
        makespan_s,
        plan: pilot.plan.clone(),
    })
}
