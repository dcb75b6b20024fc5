//! Equations of motion (the paper's Eqs. 1-8, corrected as docs/model.md says), classic
//! RK4, and the ground.
//!
//! ```text
//! x''     = (cphi stheta cpsi + sphi spsi) U1                       Eq. 1
//! y''     = (cphi stheta spsi - sphi cpsi) U1                       Eq. 2 (paper: cpsi, a typo)
//! z''     = (cphi ctheta) U1 - g                                    Eq. 3
//! phi''   = [(Iy - Iz) theta' psi' + Jr Omega_r theta' + tau_phi  ] / Ix   Eq. 4
//! theta'' = [(Iz - Ix) phi'  psi'  - Jr Omega_r phi'   + tau_theta] / Iy   Eq. 5
//! psi''   = [(Ix - Iy) phi'  theta'                    + tau_psi  ] / Iz   Eq. 6
//! Omega_r = -w1 + w2 - w3 + w4                                      Eq. 7 (negated)
//! U1      = b (TF1 + TF2 + TF3 + TF4) / M                           Eq. 8
//! ```
//! Eqs. 4-6 divide by the inertia once (the paper divides the moments a second time in
//! Eqs. 9-11); the moments come from [`super::mixer::moments`].

use nalgebra::Vector3;

use super::mixer::moments;
use super::params::Params;

/// The 12 states: position (world, z up, m), velocity (m/s), Euler angles roll, pitch, yaw
/// (rad) and their rates (rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct State {
    pub pos_world: Vector3<f64>,
    pub vel_world: Vector3<f64>,
    pub euler: Vector3<f64>,
    pub euler_rates: Vector3<f64>,
}

impl State {
    /// At rest at `pos_world`, level, yaw 0.
    pub fn at_rest(pos_world: Vector3<f64>) -> Self {
        State {
            pos_world,
            ..Default::default()
        }
    }

    #[inline]
    fn axpy(&self, k: f64, d: &State) -> State {
        State {
            pos_world: self.pos_world + d.pos_world * k,
            vel_world: self.vel_world + d.vel_world * k,
            euler: self.euler + d.euler * k,
            euler_rates: self.euler_rates + d.euler_rates * k,
        }
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.pos_world
            .iter()
            .chain(self.vel_world.iter())
            .chain(self.euler.iter())
            .chain(self.euler_rates.iter())
            .all(|v| v.is_finite())
    }
}

/// External forces beyond the paper's model (all off by default): linear air drag on the
/// velocity relative to the wind, and linear rotational drag. The paper's model says "with air
/// drag" yet has none; with this left at `None` the equations are exactly the paper's.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Disturbance {
    /// Wind velocity, world frame, m/s.
    pub wind_world: Vector3<f64>,
    /// Translational drag coefficient: force `-k (v - wind)`, N s/m.
    pub drag_linear: f64,
    /// Rotational drag coefficient: moment `-k * euler rate`, N m s/rad.
    pub drag_angular: f64,
}

/// Precomputed per-command terms, constant over one step (the rotor commands are held).
#[derive(Clone, Copy)]
struct Inputs {
    u1: f64,
    tau: [f64; 3],
    omega_r: f64,
    ext: Option<Disturbance>,
}

#[inline]
fn inputs(p: &Params, tf: &[f64; 4]) -> Inputs {
    let (thrust_n, tau) = moments(p, tf);
    let w = [tf[0].sqrt(), tf[1].sqrt(), tf[2].sqrt(), tf[3].sqrt()];
    Inputs {
        u1: thrust_n / p.mass_kg,
        tau,
        omega_r: -w[0] + w[1] - w[2] + w[3],
        ext: None,
    }
}

#[inline]
fn deriv(p: &Params, s: &State, u: &Inputs) -> State {
    let (sphi, cphi) = s.euler.x.sin_cos();
    let (sth, cth) = s.euler.y.sin_cos();
    let (spsi, cpsi) = s.euler.z.sin_cos();
    let (dphi, dth, dpsi) = (s.euler_rates.x, s.euler_rates.y, s.euler_rates.z);
    let acc = Vector3::new(
        (cphi * sth * cpsi + sphi * spsi) * u.u1,
        (cphi * sth * spsi - sphi * cpsi) * u.u1,
        cphi * cth * u.u1 - p.gravity,
    );
    let jr = p.rotor_inertia * u.omega_r;
    let mut ang = Vector3::new(
        ((p.iyy - p.izz) * dth * dpsi + jr * dth + u.tau[0]) / p.ixx,
        ((p.izz - p.ixx) * dphi * dpsi - jr * dphi + u.tau[1]) / p.iyy,
        ((p.ixx - p.iyy) * dphi * dth + u.tau[2]) / p.izz,
    );
    let mut acc = acc;
    if let Some(d) = &u.ext {
        acc -= (s.vel_world - d.wind_world) * (d.drag_linear / p.mass_kg);
        ang -= Vector3::new(dphi / p.ixx, dth / p.iyy, dpsi / p.izz) * d.drag_angular;
    }
    State {
        pos_world: s.vel_world,
        vel_world: acc,
        euler: s.euler_rates,
        euler_rates: ang,
    }
}

/// The time derivative of `s` under rotor commands `tf` (rad^2/s^2), free flight.
pub fn derivative(p: &Params, s: &State, tf: &[f64; 4]) -> State {
    deriv(p, s, &inputs(p, tf))
}

/// One classic RK4 step of length `dt_s` with the rotor commands held, free flight.
pub fn rk4_step(p: &Params, s: &State, tf: &[f64; 4], dt_s: f64) -> State {
    let u = inputs(p, tf);
    rk4(p, s, &u, dt_s)
}

#[inline]
fn rk4(p: &Params, s: &State, u: &Inputs, dt: f64) -> State {
    let k1 = deriv(p, s, u);
    let k2 = deriv(p, &s.axpy(dt / 2.0, &k1), u);
    let k3 = deriv(p, &s.axpy(dt / 2.0, &k2), u);
    let k4 = deriv(p, &s.axpy(dt, &k3), u);
    State {
        pos_world: s.pos_world
            + (k1.pos_world + (k2.pos_world + k3.pos_world) * 2.0 + k4.pos_world) * (dt / 6.0),
        vel_world: s.vel_world
            + (k1.vel_world + (k2.vel_world + k3.vel_world) * 2.0 + k4.vel_world) * (dt / 6.0),
        euler: s.euler + (k1.euler + (k2.euler + k3.euler) * 2.0 + k4.euler) * (dt / 6.0),
        euler_rates: s.euler_rates
            + (k1.euler_rates + (k2.euler_rates + k3.euler_rates) * 2.0 + k4.euler_rates)
                * (dt / 6.0),
    }
}

/// Mechanical rotor power, W: each rotor turns against its drag torque d w^2 at speed w, so
/// P = d (w1^3 + w2^3 + w3^3 + w4^3). About 34.6 W in hover with Table 1.
#[inline]
pub fn rotor_power_w(p: &Params, tf: &[f64; 4]) -> f64 {
    p.drag_coeff * tf.iter().map(|t| t * t.sqrt()).sum::<f64>()
}

/// Wraps an angle to [-pi, pi).
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let s = a + std::f64::consts::PI;
    // rem_euclid returns an s already in [0, 2 pi) unchanged: skip its fmod (the common case)
    let w = if (0.0..two_pi).contains(&s) {
        s
    } else {
        s.rem_euclid(two_pi)
    } - std::f64::consts::PI;
    if w.is_finite() { w } else { 0.0 }
}

/// A quadrotor with its parameters, state and the ground at z = 0.
///
/// The ground holds the drone: while it rests on the ground and the vertical component of
/// thrust does not exceed its weight, nothing moves. A step that ends below z = 0 is put back
/// on the ground at rest and level (roll and pitch 0, its yaw kept: the legs stand on the flat
/// ground, so the contact rights the drone), and [`Quadrotor::step`] reports the touch.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Quadrotor {
    pub params: Params,
    pub state: State,
    pub on_ground: bool,
}

impl Quadrotor {
    /// A drone at rest at `pos_world`; resting on the ground when its z is 0 (or below).
    pub fn new(params: Params, pos_world: Vector3<f64>) -> Self {
        let mut pos = pos_world;
        let on_ground = pos.z <= 0.0;
        if on_ground {
            pos.z = 0.0;
        }
        Quadrotor {
            params,
            state: State::at_rest(pos),
            on_ground,
        }
    }

    /// Clips rotor commands into `[0, TF_max]`. Returns the number of clipped rotors.
    #[inline]
    pub fn clip_rotors(&self, tf: &mut [f64; 4]) -> u32 {
        let max = self.params.tf_max();
        let mut n = 0;
        for t in tf.iter_mut() {
            let c = t.clamp(0.0, max);
            if c != *t {
                n += 1;
            }
            *t = c;
        }
        n
    }

    /// Advances one RK4 step of `dt_s` with the (already clipped) rotor commands `tf`.
    /// Returns true when the step touched the ground from the air.
    pub fn step(&mut self, tf: &[f64; 4], dt_s: f64) -> bool {
        self.step_disturbed(tf, dt_s, None)
    }

    /// [`Quadrotor::step`] with external forces (`None`: exactly the paper's model).
    pub fn step_disturbed(&mut self, tf: &[f64; 4], dt_s: f64, ext: Option<&Disturbance>) -> bool {
        let p = &self.params;
        let mut u = inputs(p, tf);
        u.ext = ext.copied();
        if self.on_ground {
            let lift = self.state.euler.x.cos() * self.state.euler.y.cos() * u.u1;
            if lift <= p.gravity {
                return false; // held by the ground
            }
            self.on_ground = false;
        }
        let next = rk4(p, &self.state, &u, dt_s);
        if next.pos_world.z < 0.0 {
            let mut pos = next.pos_world;
            pos.z = 0.0;
            let euler = Vector3::new(0.0, 0.0, next.euler.z);
            self.state = State {
                pos_world: pos,
                euler,
                ..Default::default()
            };
            self.on_ground = true;
            return true;
        }
        self.state = next;
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_range() {
        for a in [-10.0, -3.2, -1.0, 0.0, 1.0, 3.2, 10.0, 100.0] {
            let w = wrap_angle(a);
            assert!((-std::f64::consts::PI..std::f64::consts::PI).contains(&w));
            assert!(
                ((a - w) / std::f64::consts::TAU).fract().abs() < 1e-9
                    || (1.0 - ((a - w) / std::f64::consts::TAU).fract().abs()) < 1e-9
            );
        }
    }

    #[test]
    fn hover_power() {
        let p = Params::paper();
        let tf = [p.tf_hover(); 4];
        let w = rotor_power_w(&p, &tf);
        assert!((w - 4.0 * 7.5e-7 * p.tf_hover().powf(1.5)).abs() < 1e-9);
    }
}
