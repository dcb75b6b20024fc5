//! The onboard loops: the inner stage of the paper's six-PID controller (section 3.2, Fig. 4),
//! which the env's `attitude` and `velocity` action types run at the physics rate and the
//! baseline's tracking controller ([`crate::baseline::Controller`]) builds on: roll, pitch, yaw
//! attitude loops (Eq. 25), the desired roll and pitch from a wanted acceleration (Eqs. 28-29),
//! collective thrust with tilt compensation, and the plus-frame mixer (docs/model.md), with
//! rotor limits, saturation counting and anti-windup.
//!
//! Two interfaces share the attitude loops:
//! - [`AttitudeController`]: collective thrust + roll, pitch set-points + yaw-rate set-point.
//! - [`VelocityController`]: vx, vy, vz + yaw-rate set-points.
//!
//! Both are `Clone`, allocation-free per call, deterministic, and have `reset()`.
//!
//! # Units of the 18 gains
//!
//! The paper prints gains without units (Table 6). Here:
//! - x, y, z loops output an acceleration command, m/s^2: `kp` in 1/s^2, `ki` in 1/s^3, `kd` in
//!   1/s, acting on the position error, its integral and the velocity error.
//! - roll, pitch, yaw loops output an angular acceleration `alpha = 200 kp e + 50 ki I + 20 kd
//!   e_dot` (rad/s^2, [`ATTITUDE_SCALE`]); the torque is `I alpha` minus the model's inertial and
//!   gyroscopic coupling terms. The scale puts a well-damped ~17 rad/s attitude loop in the
//!   middle of Table 6's roll box (kp 1.15-2, kd 1.11-2), which in plain SI units would hold
//!   only a ~1.4 rad/s loop, too slow to carry the position loops at all.
//!
//! # Desired attitude (Eqs. 28-29, exact form)
//!
//! With `A = (ax, ay, az + g)` the wanted specific-thrust vector, the corrected Eqs. 1-3 give
//! `sin(phi_d) = (ax sin psi - ay cos psi) / |A|` and `tan(theta_d) = (ax cos psi + ay sin psi) /
//! (az + g)`: Eqs. 28-29 are their small-angle form (with `U1 ~ |A|`). The collective thrust is
//! `F = M (az + g) / (cos phi cos theta)` at the measured angles (tilt compensation).

use nalgebra::Vector3;

use super::pid::{LoopGains, Pid, PidForm};
use crate::error::{Result, config_err};
use crate::model::{DT_S, Params, State, mix, wrap_angle};

/// Unit scales (kp, ki, kd) of the attitude loops: physical gain = gain * scale.
pub const ATTITUDE_SCALE: [f64; 3] = [200.0, 50.0, 20.0];
/// Unit scales (kp, ki, kd) of the position loops (plain SI).
pub const POSITION_SCALE: [f64; 3] = [1.0, 1.0, 1.0];

/// The 18 gains, one [`LoopGains`] (kp, ki, kd) per loop. Units: see the module docs.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Gains {
    pub x: LoopGains,
    pub y: LoopGains,
    pub z: LoopGains,
    pub roll: LoopGains,
    pub pitch: LoopGains,
    pub yaw: LoopGains,
}

impl Default for Gains {
    fn default() -> Self {
        Self::hand_set()
    }
}

impl Gains {
    /// Names in the order of [`Gains::to_array`].
    pub const NAMES: [&'static str; 18] = [
        "x_kp", "x_ki", "x_kd", "y_kp", "y_ki", "y_kd", "z_kp", "z_ki", "z_kd", "roll_kp",
        "roll_ki", "roll_kd", "pitch_kp", "pitch_ki", "pitch_kd", "yaw_kp", "yaw_ki", "yaw_kd",
    ];

    /// Hand-set defaults, inside Table 6: position loops at ~2 rad/s, z at ~2.4 rad/s,
    /// attitude at ~17 rad/s with damping ~0.85, yaw slower.
    pub const fn hand_set() -> Self {
        Gains {
            x: LoopGains::new(4.0, 1.0, 3.0),
            y: LoopGains::new(4.0, 1.0, 3.0),
            z: LoopGains::new(6.0, 1.5, 1.0),
            roll: LoopGains::new(1.5, 0.3, 1.5),
            pitch: LoopGains::new(1.5, 0.3, 1.5),
            yaw: LoopGains::new(0.135, 0.05, 0.2),
        }
    }

    /// The paper's Table 6 search box, (low, high) per gain, in [`Gains::NAMES`] order. The y
    /// row copies x and pitch copies roll (the table leaves them blank, "same as above"). The
    /// garbled yaw cells `[0.22 to` and `[0.23 to` (upper bounds, as the table writes
    /// "[high to low]") get the lower bound 0.01.
    pub const fn table6_bounds() -> [(f64, f64); 18] {
        [
            (0.1, 10.0),
            (0.01, 3.0),
            (0.15, 4.0),
            (0.1, 10.0),
            (0.01, 3.0),
            (0.15, 4.0),
            (4.5, 8.0),
            (1.5, 2.0),
            (0.33, 1.0),
            (1.15, 2.0),
            (0.226, 2.0),
            (1.11, 2.0),
            (1.15, 2.0),
            (0.226, 2.0),
            (1.11, 2.0),
            (0.123, 0.145),
            (0.01, 0.22),
            (0.01, 0.23),
        ]
    }

    pub fn to_array(&self) -> [f64; 18] {
        let l = [self.x, self.y, self.z, self.roll, self.pitch, self.yaw];
        std::array::from_fn(|i| {
            let g = l[i / 3];
            [g.kp, g.ki, g.kd][i % 3]
        })
    }

    pub fn from_array(a: &[f64; 18]) -> Self {
        let g = |k: usize| LoopGains::new(a[3 * k], a[3 * k + 1], a[3 * k + 2]);
        Gains {
            x: g(0),
            y: g(1),
            z: g(2),
            roll: g(3),
            pitch: g(4),
            yaw: g(5),
        }
    }

    /// `(name, value)` pairs.
    pub fn named(&self) -> [(&'static str, f64); 18] {
        let a = self.to_array();
        std::array::from_fn(|i| (Self::NAMES[i], a[i]))
    }

    /// Every gain finite and >= 0.
    pub fn validate(&self) -> Result<()> {
        for (n, v) in self.named() {
            if !(v.is_finite() && v >= 0.0) {
                return Err(config_err(format!(
                    "gain {n} must be finite and >= 0, got {v}"
                )));
            }
        }
        Ok(())
    }
}

/// Controller settings. Every field says its unit and default.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ControllerConfig {
    /// Model parameters (the drone being flown). Default `Params::paper()`.
    pub params: Params,
    /// The discrete PID law. Default [`PidForm::Positional`].
    pub form: PidForm,
    /// Feed the reference acceleration forward into the position loops. Default true.
    pub feedforward: bool,
    /// Largest commanded tilt, rad. Default 0.5.
    pub max_tilt_rad: f64,
    /// Yaw set-point of the tracking controller, rad. Default 0.
    pub yaw_ref_rad: f64,
    /// Control period, s. Default 0.01 (the physics step).
    pub dt_s: f64,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        ControllerConfig {
            params: Params::paper(),
            form: PidForm::Positional,
            feedforward: true,
            max_tilt_rad: 0.5,
            yaw_ref_rad: 0.0,
            dt_s: DT_S,
        }
    }
}

impl ControllerConfig {
    pub fn validate(&self) -> Result<()> {
        self.params.validate()?;
        if !(self.max_tilt_rad > 0.0 && self.max_tilt_rad < 1.4) {
            return Err(config_err(format!(
                "max_tilt_rad must be in (0, 1.4), got {}",
                self.max_tilt_rad
            )));
        }
        if !(self.dt_s > 0.0 && self.dt_s <= 0.1) {
            return Err(config_err(format!(
                "dt_s must be in (0, 0.1], got {}",
                self.dt_s
            )));
        }
        if !self.yaw_ref_rad.is_finite() {
            return Err(config_err("yaw_ref_rad must be finite"));
        }
        Ok(())
    }
}

/// What one control step produced.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlOutput {
    /// Rotor commands `TF_i = w_i^2`, rad^2/s^2, within `[0, TF_max]`.
    pub tf: [f64; 4],
    /// The unconstrained mix left `[0, TF_max]` and the moments were scaled back.
    pub saturated: bool,
    /// Desired roll, pitch, yaw, rad.
    pub euler_des: Vector3<f64>,
    /// Collective thrust commanded, N.
    pub thrust_n: f64,
}

/// Mixes with rotor limits: keeps the thrust (clamped to what four rotors can give) and scales
/// the yaw moment, then roll and pitch, back until every rotor is within `[0, TF_max]`.
#[inline]
pub fn mix_limited(p: &Params, thrust_n: f64, tau: [f64; 3]) -> ([f64; 4], bool) {
    let max = p.tf_max();
    let raw = mix(p, thrust_n, tau);
    if raw.iter().all(|&t| (0.0..=max).contains(&t)) {
        return (raw, false);
    }
    let f = (thrust_n / (4.0 * p.thrust_coeff)).clamp(0.0, max);
    let base = [f; 4];
    let scale_into = |base: &[f64; 4], m: &[f64; 4]| -> f64 {
        let mut k: f64 = 1.0;
        for i in 0..4 {
            if m[i] > 0.0 {
                k = k.min((max - base[i]) / m[i]);
            } else if m[i] < 0.0 {
                k = k.min(base[i] / -m[i]);
            }
        }
        k.clamp(0.0, 1.0)
    };
    let rp = mix(p, 0.0, [tau[0], tau[1], 0.0]);
    let k_rp = scale_into(&base, &rp);
    let with_rp: [f64; 4] = std::array::from_fn(|i| base[i] + k_rp * rp[i]);
    let yw = mix(p, 0.0, [0.0, 0.0, tau[2]]);
    let k_y = if k_rp < 1.0 {
        0.0
    } else {
        scale_into(&with_rp, &yw)
    };
    let mut tf: [f64; 4] = std::array::from_fn(|i| (with_rp[i] + k_y * yw[i]).clamp(0.0, max));
    for t in tf.iter_mut() {
        *t = t.clamp(0.0, max);
    }
    (tf, true)
}

/// The largest `|v|`, NaN-propagating (NaN if any value is NaN): the snapshots' bound check.
pub(crate) fn magnitude(values: impl Iterator<Item = f64>) -> f64 {
    values.fold(0.0, |m: f64, v| {
        if v.is_nan() || m.is_nan() {
            f64::NAN
        } else {
            m.max(v.abs())
        }
    })
}

/// The roll, pitch, yaw loops and the mixer: the inner stage every interface shares.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct AttitudeLoops {
    pid: [Pid; 3],
    prev_des: Option<Vector3<f64>>,
    last_tf: [f64; 4],
    saturated: bool,
    /// The last collective thrust asked for more than four rotors give (or less than none).
    thrust_limited: bool,
}

impl AttitudeLoops {
    pub fn reset(&mut self) {
        *self = AttitudeLoops::default();
    }

    /// Whether the last step saturated.
    pub fn saturated(&self) -> bool {
        self.saturated
    }

    /// The largest magnitude among the loops' state values (infinite or NaN if one is not
    /// finite): a restored snapshot's check.
    pub fn state_magnitude(&self) -> f64 {
        let pid = self
            .pid
            .iter()
            .flat_map(|p| [p.integral, p.prev_error, p.incremental_out]);
        let des = self.prev_des.iter().flat_map(|d| d.iter().copied());
        magnitude(pid.chain(des).chain(self.last_tf))
    }

    /// Whether the last step's collective thrust was out of the rotors' reach (the mixer keeps
    /// the collective and gives up moments first, so the moments can saturate while it is not).
    pub fn thrust_limited(&self) -> bool {
        self.thrust_limited
    }

    /// One step: desired angles `des` (rad), desired rates `rate_des` (rad/s; `None` =
    /// finite difference of `des` for roll and pitch, with `yaw_rate_des` for yaw), collective
    /// thrust `thrust_n`.
    #[inline]
    pub fn step(
        &mut self,
        cfg: &ControllerConfig,
        gains: &Gains,
        s: &State,
        thrust_n: f64,
        des: Vector3<f64>,
        rate_des: Option<Vector3<f64>>,
    ) -> ControlOutput {
        let p = &cfg.params;
        let dt = cfg.dt_s;
        let rate = rate_des.unwrap_or_else(|| match self.prev_des {
            Some(prev) => Vector3::new(
                (des.x - prev.x) / dt,
                (des.y - prev.y) / dt,
                wrap_angle(des.z - prev.z) / dt,
            ),
            None => Vector3::zeros(),
        });
        self.prev_des = Some(des);
        let e = Vector3::new(
            des.x - s.euler.x,
            des.y - s.euler.y,
            wrap_angle(des.z - s.euler.z),
        );
        let ed = rate - s.euler_rates;
        let g = [&gains.roll, &gains.pitch, &gains.yaw];
        let freeze = self.saturated;
        let mut alpha = [0.0; 3];
        for k in 0..3 {
            alpha[k] = self.pid[k].step(
                cfg.form,
                g[k],
                ATTITUDE_SCALE,
                e[k],
                ed[k],
                dt,
                freeze,
                50.0,
            );
        }
        // Cancel the model's coupling terms (docs/model.md, the rotational equations).
        let w = self.last_tf.map(|t| t.max(0.0).sqrt());
        let omega_r = -w[0] + w[1] - w[2] + w[3];
        let (dphi, dth, dpsi) = (s.euler_rates.x, s.euler_rates.y, s.euler_rates.z);
        let jr = p.rotor_inertia * omega_r;
        let tau = [
            p.ixx * alpha[0] - (p.iyy - p.izz) * dth * dpsi - jr * dth,
            p.iyy * alpha[1] - (p.izz - p.ixx) * dphi * dpsi + jr * dphi,
            p.izz * alpha[2] - (p.ixx - p.iyy) * dphi * dth,
        ];
        let (tf, sat) = mix_limited(p, thrust_n, tau);
        let per_rotor = thrust_n / (4.0 * p.thrust_coeff);
        self.thrust_limited = !(0.0..=p.tf_max()).contains(&per_rotor);
        self.saturated = sat;
        self.last_tf = tf;
        ControlOutput {
            tf,
            saturated: sat,
            euler_des: des,
            thrust_n,
        }
    }
}

/// Desired roll and pitch and the collective thrust from a wanted acceleration `a` (world,
/// m/s^2, gravity excluded) at yaw `psi` and the measured attitude: Eqs. 28-29 in exact form
/// plus tilt compensation. The horizontal part is limited to `max_tilt_rad`.
#[inline]
pub fn attitude_from_accel(
    cfg: &ControllerConfig,
    s: &State,
    a: Vector3<f64>,
    psi: f64,
) -> (f64, f64, f64) {
    let p = &cfg.params;
    let az = a.z.max(-0.8 * p.gravity) + p.gravity;
    let mut ax = a.x;
    let mut ay = a.y;
    let lim = az * cfg.max_tilt_rad.tan();
    let h = ax.hypot(ay);
    if h > lim {
        ax *= lim / h;
        ay *= lim / h;
    }
    let (sp, cp) = psi.sin_cos();
    let u = (ax * ax + ay * ay + az * az).sqrt();
    let phi_d = ((ax * sp - ay * cp) / u).clamp(-1.0, 1.0).asin();
    let theta_d = (ax * cp + ay * sp).atan2(az);
    let c = (s.euler.x.cos() * s.euler.y.cos()).max(0.3);
    (phi_d, theta_d, p.mass_kg * az / c)
}

/// Inner loops driven by collective thrust, roll and pitch set-points and a yaw-rate
/// set-point (the env's `action_type="attitude"`). The yaw set-point integrates the yaw rate
/// from the yaw at the first step after `reset()`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AttitudeController {
    pub config: ControllerConfig,
    pub gains: Gains,
    att: AttitudeLoops,
    yaw_sp: Option<f64>,
}

impl AttitudeController {
    pub fn new(gains: Gains, config: ControllerConfig) -> Result<Self> {
        gains.validate()?;
        config.validate()?;
        Ok(AttitudeController {
            config,
            gains,
            att: AttitudeLoops::default(),
            yaw_sp: None,
        })
    }

    /// The largest magnitude among the loops' state values (see [`AttitudeLoops::state_magnitude`]).
    pub fn state_magnitude(&self) -> f64 {
        magnitude([self.att.state_magnitude()].into_iter().chain(self.yaw_sp))
    }

    pub fn reset(&mut self) {
        self.att.reset();
        self.yaw_sp = None;
    }

    /// `thrust_n` collective thrust (N), `roll_rad`, `pitch_rad` set-points, `yaw_rate_rps`
    /// yaw-rate set-point (rad/s): the rotor commands. Derivative on the measured rates (no
    /// set-point kick when an action jumps).
    #[inline]
    pub fn step(
        &mut self,
        s: &State,
        thrust_n: f64,
        roll_rad: f64,
        pitch_rad: f64,
        yaw_rate_rps: f64,
    ) -> ControlOutput {
        let cfg = self.config;
        let ysp = self.yaw_sp.get_or_insert(s.euler.z);
        *ysp = wrap_angle(*ysp + yaw_rate_rps * cfg.dt_s);
        let des = Vector3::new(roll_rad, pitch_rad, *ysp);
        self.att.step(
            &cfg,
            &self.gains,
            s,
            thrust_n,
            des,
            Some(Vector3::new(0.0, 0.0, yaw_rate_rps)),
        )
    }
}

/// Velocity loops on top of the inner loops (the env's `action_type="velocity"`): per axis
/// `a = kd (v_sp - v) + kp clamp(integral of (v_sp - v), +-1 m)`, i.e. the position loop's
/// gains acting on velocity and on the integrated velocity error (clamped, so a blocked drone
/// does not wind up); then Eqs. 28-29 and the inner loops.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VelocityController {
    pub config: ControllerConfig,
    pub gains: Gains,
    att: AttitudeLoops,
    vel_int: [f64; 3],
    yaw_sp: Option<f64>,
}

impl VelocityController {
    pub fn new(gains: Gains, config: ControllerConfig) -> Result<Self> {
        gains.validate()?;
        config.validate()?;
        Ok(VelocityController {
            config,
            gains,
            att: AttitudeLoops::default(),
            vel_int: [0.0; 3],
            yaw_sp: None,
        })
    }

    /// The largest magnitude among the loops' state values (see [`AttitudeLoops::state_magnitude`]).
    pub fn state_magnitude(&self) -> f64 {
        magnitude(
            [self.att.state_magnitude()]
                .into_iter()
                .chain(self.vel_int)
                .chain(self.yaw_sp),
        )
    }

    pub fn reset(&mut self) {
        self.att.reset();
        self.vel_int = [0.0; 3];
        self.yaw_sp = None;
    }

    /// `vel_sp` (world, m/s) and `yaw_rate_rps` (rad/s) set-points: the rotor commands.
    #[inline]
    pub fn step(&mut self, s: &State, vel_sp: [f64; 3], yaw_rate_rps: f64) -> ControlOutput {
        let cfg = self.config;
        let g = [&self.gains.x, &self.gains.y, &self.gains.z];
        let mut a = Vector3::zeros();
        // anti-windup per axis: x and y stop integrating while the moments saturate (the tilt
        // that would act on them is not delivered), z only while the collective thrust is out
        // of reach (the mixer keeps the collective). Freezing z with the moments kept a drone
        // that is heavier than the nominal one on the ground for good: resting there it cannot
        // tilt, so the moments saturate from the first step.
        let frozen = [
            self.att.saturated(),
            self.att.saturated(),
            self.att.thrust_limited(),
        ];
        for k in 0..3 {
            let ev = vel_sp[k] - s.vel_world[k];
            if !frozen[k] {
                self.vel_int[k] = (self.vel_int[k] + ev * cfg.dt_s).clamp(-1.0, 1.0);
            }
            a[k] = g[k].kd * ev + g[k].kp * self.vel_int[k];
        }
        let ysp = self.yaw_sp.get_or_insert(s.euler.z);
        *ysp = wrap_angle(*ysp + yaw_rate_rps * cfg.dt_s);
        let (phi_d, theta_d, thrust) = attitude_from_accel(&cfg, s, a, s.euler.z);
        let des = Vector3::new(phi_d, theta_d, *ysp);
        self.att.step(
            &cfg,
            &self.gains,
            s,
            thrust,
            des,
            Some(Vector3::new(0.0, 0.0, yaw_rate_rps)),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Quadrotor;

    #[test]
    fn gains_round_trip_and_defaults_in_table6() {
        let g = Gains::hand_set();
        assert_eq!(Gains::from_array(&g.to_array()), g);
        for (i, (lo, hi)) in Gains::table6_bounds().iter().enumerate() {
            let v = g.to_array()[i];
            assert!(
                *lo <= v && v <= *hi,
                "{} = {v} outside [{lo}, {hi}]",
                Gains::NAMES[i]
            );
        }
    }

    #[test]
    fn mix_limited_respects_limits() {
        let p = Params::paper();
        let (tf, sat) = mix_limited(&p, 2.0 * p.mass_kg * p.gravity, [0.5, -0.3, 0.05]);
        assert!(sat);
        assert!(
            tf.iter().all(|&t| (0.0..=p.tf_max()).contains(&t)),
            "{tf:?}"
        );
        let (tf, sat) = mix_limited(&p, p.mass_kg * p.gravity, [0.0; 3]);
        assert!(!sat && (tf[0] - p.tf_hover()).abs() < 1e-9);
    }

    #[test]
    fn attitude_interface_holds_attitude_and_yaw_rate() {
        let p = Params::paper();
        let mut q = Quadrotor::new(p, Vector3::new(0.0, 0.0, 10.0));
        q.on_ground = false;
        let mut c =
            AttitudeController::new(Gains::hand_set(), ControllerConfig::default()).unwrap();
        for _ in 0..300 {
            let out = c.step(
                &q.state,
                p.mass_kg * p.gravity / (0.1f64.cos()),
                0.1,
                0.0,
                0.2,
            );
            q.step(&out.tf, DT_S);
        }
        assert!((q.state.euler.x - 0.1).abs() < 2e-3, "{}", q.state.euler.x);
        assert!(
            (q.state.euler_rates.z - 0.2).abs() < 0.02,
            "{}",
            q.state.euler_rates.z
        );
    }

    #[test]
    fn velocity_interface_reaches_velocity() {
        let p = Params::paper();
        let mut q = Quadrotor::new(p, Vector3::new(0.0, 0.0, 10.0));
        q.on_ground = false;
        let mut c =
            VelocityController::new(Gains::hand_set(), ControllerConfig::default()).unwrap();
        for _ in 0..500 {
            let out = c.step(&q.state, [1.0, -0.5, 0.2], 0.0);
            q.step(&out.tf, DT_S);
        }
        let v = q.state.vel_world;
        assert!((v - Vector3::new(1.0, -0.5, 0.2)).norm() < 0.02, "{v:?}");
    }
}
