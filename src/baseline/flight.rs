//! Closed-loop flight of a [`Trajectory`] with the six-PID [`Controller`] on the model at
//! 100 Hz (the paper's section 4: RK4 at 0.01 s), judged each step by the env's termination
//! rule ([`Termination`]: the drone's ball swept against the [`World`], the ground after
//! take-off, the bounds), and the flight metrics (Figs. 8-13 and Table 7 of the paper). The
//! flight runs the whole trajectory plus a settle period, so it asks the rule for success at
//! its end rather than stopping when the target is first within reach.
//!
//! Metrics, all over the recorded flight:
//! - tracking error: the 3-D distance `|p_ref - p|`; max and RMS after take-off (from the end
//!   of Region I).
//! - altitude overshoot: `max(z) - cruise altitude`, clamped at 0 (the paper's take-off overshoot).
//! - steady-state attitude error: the largest `|euler - euler_des|` component over the settle
//!   period after the trajectory ends.
//! - roll oscillation: the largest `|phi - phi_ref|` after take-off, where `phi_ref` is the roll
//!   the reference's own acceleration needs (Eq. 28 exact): the part of the roll that is not
//!   steering. `max_abs_roll_rad` reports the roll itself.
//! - saturated steps, the largest per-step change of a rotor command (rad^2/s^2, also as a
//!   fraction of `TF_hover`), energy (the model's rotor power `P = d sum TF_i^1.5`, i.e. drag
//!   torque times rotor speed, integrated), flown length, and whether the target was reached
//!   (within the success radius at the end, [`Termination::reached`]) without contact.

use std::time::Instant;

use nalgebra::Vector3;

use super::tracking::Controller;
use super::trajectory::{Reference, Trajectory};
use super::tuning::OnlineTuning;
use crate::env::{
    Collision, ControlOutput, ControllerConfig, DEFAULT_SUCCESS_RADIUS_M, Gains, Termination,
    airborne,
};
use crate::error::Result;
use crate::model::{DT_S, Quadrotor, State, rotor_power_w};
use crate::world::{DRONE_RADIUS_M, Nearby, Scenario, World};

/// How to fly. Every field says its unit and default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlyOptions {
    pub controller: ControllerConfig,
    /// Hover at the target after the trajectory ends, s. Default 3.0.
    pub settle_s: f64,
    /// Online gain tuning during the flight. Default None (fixed gains).
    pub online: Option<OnlineTuning>,
    /// Record per-step logs (false keeps only the metrics). Default true.
    pub record: bool,
    /// The target is reached within this distance at the end, m. Default 1 (the env's).
    pub success_radius_m: f64,
}

impl Default for FlyOptions {
    fn default() -> Self {
        FlyOptions {
            controller: ControllerConfig::default(),
            settle_s: 3.0,
            online: None,
            record: true,
            success_radius_m: DEFAULT_SUCCESS_RADIUS_M,
        }
    }
}

/// What ended a flight early.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Contact {
    /// The ball touched building `building` (scenario index) at time `t_s`.
    Building { building: usize, t_s: f64 },
    /// The drone touched the ground after take-off.
    Ground { t_s: f64 },
    /// The state became non-finite.
    Diverged { t_s: f64 },
    /// The drone left the scenario's bounds.
    OutOfBounds { t_s: f64 },
}

/// The numbers of one flight.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FlightMetrics {
    pub max_tracking_error_m: f64,
    pub rms_tracking_error_m: f64,
    pub altitude_overshoot_m: f64,
    pub steady_state_attitude_error_rad: f64,
    pub roll_oscillation_rad: f64,
    pub max_abs_roll_rad: f64,
    pub saturated_steps: usize,
    pub max_rotor_step_change: f64,
    pub max_rotor_step_change_frac_hover: f64,
    pub energy_j: f64,
    pub flown_length_m: f64,
    pub final_distance_m: f64,
    pub reached_target: bool,
    pub contact: bool,
    pub flight_time_s: f64,
    pub steps: usize,
    /// Wall-clock CPU time of the whole flight (control, physics, collision, tuning), s.
    pub cpu_s: f64,
    /// Of which online tuning, s.
    pub tuning_cpu_s: f64,
    /// Online re-tunings done.
    pub retunes: usize,
}

/// Per-step records (empty when `FlyOptions::record` is false).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FlightLog {
    pub t_s: Vec<f64>,
    pub pos_des: Vec<[f64; 3]>,
    pub pos: Vec<[f64; 3]>,
    pub vel_des: Vec<[f64; 3]>,
    pub vel: Vec<[f64; 3]>,
    pub euler_des: Vec<[f64; 3]>,
    pub euler: Vec<[f64; 3]>,
    /// Rotor commands `TF_i`, rad^2/s^2.
    pub tf: Vec<[f64; 4]>,
    pub speed_mps: Vec<f64>,
    pub saturated: Vec<bool>,
    /// `(time, gains)` at the start and after every online re-tune.
    pub gains: Vec<(f64, Gains)>,
    pub contact: Option<Contact>,
    pub metrics: FlightMetrics,
}

fn a3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Accumulates the metrics (and, optionally, the per-step log) of a flight step by step, for
/// [`fly`] and for a pilot that flies through the env.
#[derive(Debug, Clone)]
pub struct FlightRecorder {
    cfg: ControllerConfig,
    t_takeoff: f64,
    t_traj_end: f64,
    cruise_z: f64,
    record: bool,
    sq_sum: f64,
    n_after: usize,
    prev_tf: Option<[f64; 4]>,
    pub log: FlightLog,
}

impl FlightRecorder {
    /// A recorder for `trajectory` flown with controller settings `cfg`.
    pub fn new(
        trajectory: &Trajectory,
        cfg: ControllerConfig,
        record: bool,
        capacity: usize,
    ) -> Self {
        let mut log = FlightLog::default();
        // a first reservation only (a day of flight at most): the logs grow past it if need be
        let capacity = capacity.min(10_000_000);
        if record {
            for v in [
                &mut log.pos_des,
                &mut log.pos,
                &mut log.vel_des,
                &mut log.vel,
                &mut log.euler_des,
                &mut log.euler,
            ] {
                v.reserve(capacity);
            }
            log.t_s.reserve(capacity);
            log.tf.reserve(capacity);
            log.speed_mps.reserve(capacity);
            log.saturated.reserve(capacity);
        }
        FlightRecorder {
            cfg,
            t_takeoff: trajectory.takeoff_duration_s(),
            t_traj_end: trajectory.duration_s(),
            cruise_z: trajectory.cruise_altitude_m(),
            record,
            sq_sum: 0.0,
            n_after: 0,
            prev_tf: None,
            log,
        }
    }

    /// Records one step: the state `s` reached at time `tn` from position `from`, the reference
    /// `rn` at `tn`, and the controller's output that drove the step.
    pub fn record(
        &mut self,
        tn: f64,
        from: &Vector3<f64>,
        s: &State,
        rn: &Reference,
        out: &ControlOutput,
    ) {
        let m = &mut self.log.metrics;
        let err = (rn.pos_world - s.pos_world).norm();
        if tn >= self.t_takeoff {
            m.max_tracking_error_m = m.max_tracking_error_m.max(err);
            self.sq_sum += err * err;
            self.n_after += 1;
            let (phi_ref, _, _) =
                crate::env::onboard::attitude_from_accel(&self.cfg, s, rn.acc_world, s.euler.z);
            m.roll_oscillation_rad = m.roll_oscillation_rad.max((s.euler.x - phi_ref).abs());
            m.max_abs_roll_rad = m.max_abs_roll_rad.max(s.euler.x.abs());
        }
        m.altitude_overshoot_m = m.altitude_overshoot_m.max(s.pos_world.z - self.cruise_z);
        if tn > self.t_traj_end {
            let ea = (out.euler_des - s.euler).abs().max();
            m.steady_state_attitude_error_rad = m.steady_state_attitude_error_rad.max(ea);
        }
        if out.saturated {
            m.saturated_steps += 1;
        }
        if let Some(pt) = self.prev_tf {
            for i in 0..4 {
                m.max_rotor_step_change = m.max_rotor_step_change.max((out.tf[i] - pt[i]).abs());
            }
        }
        self.prev_tf = Some(out.tf);
        m.energy_j += rotor_power_w(&self.cfg.params, &out.tf) * DT_S;
        m.flown_length_m += (s.pos_world - from).norm();
        m.steps += 1;
        if self.record {
            let log = &mut self.log;
            log.t_s.push(tn);
            log.pos_des.push(a3(&rn.pos_world));
            log.pos.push(a3(&s.pos_world));
            log.vel_des.push(a3(&rn.vel_world));
            log.vel.push(a3(&s.vel_world));
            log.euler_des.push(a3(&out.euler_des));
            log.euler.push(a3(&s.euler));
            log.tf.push(out.tf);
            log.speed_mps.push(s.vel_world.norm());
            log.saturated.push(out.saturated);
        }
    }

    /// The metrics so far, finished for a drone at `pos` with target `target` (steps of `dt_s`),
    /// the target counting as reached within `success_radius_m`.
    pub fn metrics(
        &self,
        pos: &Vector3<f64>,
        target: &Vector3<f64>,
        contact: bool,
        dt_s: f64,
        success_radius_m: f64,
    ) -> FlightMetrics {
        let mut m = self.log.metrics;
        m.flight_time_s = m.steps as f64 * dt_s;
        m.rms_tracking_error_m = if self.n_after > 0 {
            (self.sq_sum / self.n_after as f64).sqrt()
        } else {
            0.0
        };
        m.altitude_overshoot_m = m.altitude_overshoot_m.max(0.0);
        m.max_rotor_step_change_frac_hover = m.max_rotor_step_change / self.cfg.params.tf_hover();
        m.final_distance_m = (pos - target).norm();
        m.contact = contact;
        m.reached_target = !contact && m.final_distance_m <= success_radius_m;
        m
    }
}

/// Flies `trajectory` in `scenario` with `gains`: steps the model at 100 Hz under the
/// controller until the trajectory's end plus `settle_s`, or until contact.
pub fn fly(
    scenario: &Scenario,
    trajectory: &Trajectory,
    gains: &Gains,
    opts: &FlyOptions,
) -> Result<FlightLog> {
    let cpu0 = Instant::now();
    let world = World::new(scenario, DRONE_RADIUS_M);
    let p = opts.controller.params;
    let mut ctl = Controller::new(*gains, opts.controller)?;
    let mut quad = Quadrotor::new(p, Vector3::from(scenario.start));
    let dt = DT_S;
    let t_end = trajectory.duration_s() + opts.settle_s.max(0.0);
    let n = (t_end / dt).round() as usize;
    let mut rec = FlightRecorder::new(trajectory, opts.controller, opts.record, n);
    rec.log.gains.push((0.0, *gains));
    let rule = Termination::new(&world, scenario, opts.success_radius_m);
    let mut nearby = Nearby::default();
    let mut took_off = airborne(quad.state.pos_world.z);
    let mut tuner = opts.online.map(|o| (o, 0.0f64));
    let mut contact = None;
    let (mut tuning_cpu_s, mut retunes) = (0.0, 0);
    for k in 0..n {
        let t = k as f64 * dt;
        // Online re-tuning over a receding horizon from the current state.
        if let Some((o, ref mut next_t)) = tuner
            && t >= *next_t
            && t < trajectory.duration_s()
        {
            let c0 = Instant::now();
            let g = super::tuning::retune(&ctl, &quad, trajectory, t, &o, k as u64);
            ctl.set_gains(g);
            tuning_cpu_s += c0.elapsed().as_secs_f64();
            retunes += 1;
            rec.log.gains.push((t, g));
            *next_t = t + o.period_s;
        }
        let r = trajectory.sample(t);
        let out = ctl.step(&quad.state, &r);
        let from = quad.state.pos_world;
        let touched = quad.step(&out.tf, dt);
        if airborne(quad.state.pos_world.z) {
            took_off = true;
        }
        let tn = t + dt;
        rec.record(tn, &from, &quad.state, &trajectory.sample(tn), &out);
        let s = &quad.state;
        // a non-finite state is the flight's own failure (the env's bounded commands cannot
        // make one); everything else is the env's rule
        if !s.is_finite() {
            contact = Some(Contact::Diverged { t_s: tn });
        } else {
            contact = rule
                .contact(from, s.pos_world, touched, took_off, &mut nearby)
                .map(|c| match c {
                    Collision::Building(building) => Contact::Building { building, t_s: tn },
                    Collision::Ground => Contact::Ground { t_s: tn },
                    Collision::OutOfBounds => Contact::OutOfBounds { t_s: tn },
                    // the single-drone rule never reports a drone; were it to, the flight
                    // has still failed
                    Collision::Drone(_) => Contact::Diverged { t_s: tn },
                });
        }
        if contact.is_some() {
            break;
        }
    }
    let mut m = rec.metrics(
        &quad.state.pos_world,
        &rule.target,
        contact.is_some(),
        dt,
        rule.success_radius_m,
    );
    m.tuning_cpu_s = tuning_cpu_s;
    m.retunes = retunes;
    m.cpu_s = cpu0.elapsed().as_secs_f64();
    let mut log = rec.log;
    log.contact = contact;
    log.metrics = m;
    Ok(log)
}
