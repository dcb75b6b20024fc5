//! Realism options, each off by default so that the default env is the paper's model exactly:
//! wind with gusts acting through air drag, parameter randomisation per episode, first-order
//! rotor lag, and observation noise with lidar dropout. Every random draw comes from the
//! episode's own ChaCha8 stream, so an episode stays a pure function of its seed and actions.
//!
//! Any of the numbers may instead be a range drawn per episode ([`RealismDraws`], domain
//! randomisation, docs/robustness.md): the episode then runs on its own [`Realism`], drawn at
//! reset from a stream of its own ([`DRAW_STREAM`]), so that an env without ranges draws
//! nothing new and stays bit for bit what it was.

use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::arguments::{ARGUMENTS, Kind};
use super::observation::{ObservationLayout, STATE_LEN};
use super::value::{Value, num, py_float};
use crate::error::{Result, config_err};
use crate::model::{Disturbance, Params, State};

/// Default translational drag when wind is given without a drag coefficient, N s/m: a 0.65 kg
/// quadrotor then drifts with the wind with a time constant of M / k = 2.6 s.
pub const DEFAULT_DRAG_LINEAR: f64 = 0.25;

/// The realism options; every field's zero means off.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Realism {
    /// Steady wind, world frame, m/s.
    pub wind_mps: [f64; 3],
    /// Gust intensity: the standard deviation of an Ornstein-Uhlenbeck process added to the
    /// wind on x and y (half of it on z), m/s.
    pub gust_sigma_mps: f64,
    /// Gust correlation time, s (default 2 when gusts are on).
    pub gust_tau_s: f64,
    /// Translational drag coefficient, N s/m (force `-k (v - wind)`).
    pub drag_linear: f64,
    /// Rotational drag coefficient, N m s/rad (moment `-k * rate`).
    pub drag_angular: f64,
    /// Per-episode relative spread (uniform in `1 +- spread`) of mass, inertia, thrust and drag
    /// coefficients, and arm length.
    pub spread_mass: f64,
    pub spread_inertia: f64,
    pub spread_thrust: f64,
    pub spread_drag: f64,
    pub spread_arm: f64,
    /// First-order rotor lag time constant, s.
    pub motor_tau_s: f64,
    /// Gaussian observation noise, standard deviations: position (m), velocity (m/s), Euler
    /// angles (rad), rates (rad/s), lidar (fraction of the range).
    pub noise_position: f64,
    pub noise_velocity: f64,
    pub noise_attitude: f64,
    pub noise_rates: f64,
    pub noise_lidar: f64,
    /// Probability that a lidar ray returns nothing (reads 1.0).
    pub lidar_dropout: f64,
}

impl Realism {
    /// True when any option is on.
    pub fn active(&self) -> bool {
        *self != Realism::default()
    }

    /// Checks every value: finite, non-negative (the wind may point anywhere), spreads below 1,
    /// dropout a probability. Fills the gust time constant and the wind's drag defaults.
    pub fn validated(mut self) -> Result<Self> {
        // the ranges are the table's (src/env/arguments.rs)
        check_realism(&self)?;
        if self.gust_sigma_mps > 0.0 && self.gust_tau_s == 0.0 {
            self.gust_tau_s = 2.0;
        }
        let windy = self.wind_mps.iter().any(|w| *w != 0.0) || self.gust_sigma_mps > 0.0;
        if windy && self.drag_linear == 0.0 {
            self.drag_linear = DEFAULT_DRAG_LINEAR;
        }
        Ok(self)
    }
}

/// Xored into the reset seed to seed the stream the per-episode realism is drawn from: a stream
/// apart from the env's own and the realism state's, which then draw exactly what they draw
/// with fixed values ("REALISM1" in ASCII).
pub const DRAW_STREAM: u64 = 0x5245_414c_4953_4d31;

/// A realism number drawn per episode, uniformly in `[low, high]`: the field behind `key` of
/// the group `arg` ([`realism_field`]; `motor_tau` has the key `""`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Drawn {
    pub arg: String,
    pub key: String,
    pub low: f64,
    pub high: f64,
}

/// The realism numbers drawn per episode: the ranges, in the table's order (src/env/arguments.rs)
/// whatever order they were given in, and the wind's `speed` (a horizontal wind whose
/// direction is drawn too). The configuration's [`Realism`] holds each drawn field at its low
/// bound.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct RealismDraws {
    pub ranges: Vec<Drawn>,
    /// The wind's speed, m/s, `(low, high)` (a number `s` is `(s, s)`); its direction uniform
    /// in `[0, 2 pi)` from the x axis.
    pub wind_speed_mps: Option<(f64, f64)>,
}

impl RealismDraws {
    pub fn is_empty(&self) -> bool {
        self.ranges.is_empty() && self.wind_speed_mps.is_none()
    }

    /// One episode's options before the defaults are filled: `base` with every range drawn,
    /// `low + (high - low) * u` for `u` uniform in [0, 1) from `unit` (one `u` per range in
    /// order, then the wind's speed and direction), so that a range `(x, x)` gives `x` exactly.
    pub fn draw(&self, base: &Realism, mut unit: impl FnMut() -> f64) -> Realism {
        let mut r = *base;
        for d in &self.ranges {
            let u = unit();
            if let Some(f) = realism_field(&mut r, &d.arg, &d.key) {
                *f = d.low + (d.high - d.low) * u;
            }
        }
        if let Some((lo, hi)) = self.wind_speed_mps {
            let speed = lo + (hi - lo) * unit();
            let (sin, cos) = (std::f64::consts::TAU * unit()).sin_cos();
            r.wind_mps = [speed * cos, speed * sin, 0.0];
        }
        r
    }

    /// Whether `raw` is what [`RealismDraws::draw`] can give from `base`: each drawn field within
    /// its range, the wind of its speed range and horizontal, every other field `base`'s (a
    /// restored snapshot's check).
    pub fn admits(&self, base: &Realism, raw: &Realism) -> bool {
        let mut want = *base;
        let mut copy = *raw;
        for d in &self.ranges {
            let Some(v) = realism_field(&mut copy, &d.arg, &d.key).map(|v| *v) else {
                return false;
            };
            if !(d.low..=d.high).contains(&v) {
                return false;
            }
            if let Some(f) = realism_field(&mut want, &d.arg, &d.key) {
                *f = v;
            }
        }
        if let Some((lo, hi)) = self.wind_speed_mps {
            let w = raw.wind_mps;
            let speed = w[0].hypot(w[1]);
            if !(w[2] == 0.0 && speed >= lo * (1.0 - 1e-12) && speed <= hi * (1.0 + 1e-12)) {
                return false;
            }
            want.wind_mps = w;
        }
        want == *raw
    }
}

/// A standard normal draw (Box-Muller on the ChaCha8 stream; deterministic on every machine).
#[inline]
pub fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The per-episode state of the options: the drawn parameters, the gusts, the rotors' actual
/// commands, and the noise stream.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct RealismState {
    /// The options (shared by the clones of an env: per-env memory of the batch).
    pub cfg: std::sync::Arc<Realism>,
    rng: ChaCha8Rng,
    gust: Vector3<f64>,
    /// Rotor commands the rotors actually deliver under the lag, rad^2/s^2.
    pub rotor_actual: [f64; 4],
}

impl RealismState {
    /// The largest magnitude among the gusts and the delivered rotor commands (NaN if one is
    /// NaN): a restored snapshot's check.
    pub fn state_magnitude(&self) -> f64 {
        super::onboard::magnitude(self.gust.iter().chain(self.rotor_actual.iter()).copied())
    }

    pub fn new(cfg: Realism) -> Self {
        RealismState {
            cfg: std::sync::Arc::new(cfg),
            rng: ChaCha8Rng::seed_from_u64(0),
            gust: Vector3::zeros(),
            rotor_actual: [0.0; 4],
        }
    }

    /// Starts an episode from `seed`: draws the parameters of this episode's drone from the
    /// nominal ones, and the gusts' initial value from their stationary distribution.
    pub fn reset(&mut self, seed: u64, nominal: &Params) -> Params {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        let c = *self.cfg;
        let mut p = *nominal;
        let mut f = |spread: f64| {
            if spread > 0.0 {
                1.0 + spread * (2.0 * self.rng.random::<f64>() - 1.0)
            } else {
                1.0
            }
        };
        p.mass_kg *= f(c.spread_mass);
        let k = f(c.spread_inertia);
        p.ixx *= k;
        p.iyy *= k;
        p.izz *= k;
        p.thrust_coeff *= f(c.spread_thrust);
        p.drag_coeff *= f(c.spread_drag);
        p.arm_m *= f(c.spread_arm);
        self.gust = if c.gust_sigma_mps > 0.0 {
            let s = c.gust_sigma_mps;
            Vector3::new(
                s * gauss(&mut self.rng),
                s * gauss(&mut self.rng),
                0.5 * s * gauss(&mut self.rng),
            )
        } else {
            Vector3::zeros()
        };
        self.rotor_actual = [0.0; 4];
        p
    }

    /// The rotor commands delivered after one physics step of `dt_s` towards `cmd` (exact
    /// discretisation of `dTF/dt = (cmd - TF) / tau`); `cmd` itself without lag.
    #[inline]
    pub fn lag(&mut self, cmd: &[f64; 4], dt_s: f64) -> [f64; 4] {
        if self.cfg.motor_tau_s <= 0.0 {
            self.rotor_actual = *cmd;
            return *cmd;
        }
        let a = 1.0 - (-dt_s / self.cfg.motor_tau_s).exp();
        for i in 0..4 {
            self.rotor_actual[i] += (cmd[i] - self.rotor_actual[i]) * a;
        }
        self.rotor_actual
    }

    /// The disturbance for this physics step (advancing the gusts by `dt_s`), or `None` when
    /// neither wind nor drag is on.
    #[inline]
    pub fn disturbance(&mut self, dt_s: f64) -> Option<Disturbance> {
        let c = *self.cfg;
        if c.drag_linear == 0.0 && c.drag_angular == 0.0 {
            return None;
        }
        if c.gust_sigma_mps > 0.0 {
            let e = (-dt_s / c.gust_tau_s).exp();
            let q = c.gust_sigma_mps * (1.0 - e * e).sqrt();
            let n = Vector3::new(
                gauss(&mut self.rng),
                gauss(&mut self.rng),
                0.5 * gauss(&mut self.rng),
            );
            self.gust = self.gust * e + n * q;
        }
        Some(Disturbance {
            wind_world: Vector3::from(c.wind_mps) + self.gust,
            drag_linear: c.drag_linear,
            drag_angular: c.drag_angular,
        })
    }

    /// Whether the state the drone senses differs from the true one (noise on position,
    /// velocity, attitude or rates).
    pub fn senses_noise(&self) -> bool {
        let c = &*self.cfg;
        c.noise_position > 0.0
            || c.noise_velocity > 0.0
            || c.noise_attitude > 0.0
            || c.noise_rates > 0.0
    }

    /// The state as the drone's own sensors give it to its onboard loops at one physics step:
    /// the true state plus fresh Gaussian errors of the `obs_noise` deviations (position m,
    /// velocity m/s, attitude rad, rates rad/s), as an IMU sample carries its own noise. Drawn
    /// from the same stream as the observation's noise.
    pub fn sense(&mut self, s: &State) -> State {
        let c = *self.cfg;
        let mut out = *s;
        for (v, sigma) in [
            (&mut out.pos_world, c.noise_position),
            (&mut out.vel_world, c.noise_velocity),
            (&mut out.euler, c.noise_attitude),
            (&mut out.euler_rates, c.noise_rates),
        ] {
            if sigma > 0.0 {
                for k in 0..3 {
                    v[k] += sigma * gauss(&mut self.rng);
                }
            }
        }
        out
    }

    /// The current wind (steady plus gust), m/s.
    pub fn wind(&self) -> Vector3<f64> {
        Vector3::from(self.cfg.wind_mps) + self.gust
    }

    /// Adds the observation noise in place (`obs` as the env writes it: the slices of
    /// [`ObservationLayout`], the lidar ranges last).
    pub fn noise(&mut self, obs: &mut [f32]) {
        let c = *self.cfg;
        if c.noise_position > 0.0 {
            // one position error per axis; target minus position carries the same error
            for i in 0..3 {
                let e = (c.noise_position * gauss(&mut self.rng)) as f32;
                obs[ObservationLayout::POSITION.start + i] += e;
                obs[ObservationLayout::TARGET_OFFSET.start + i] -= e;
            }
        }
        for (g, sigma) in [
            (ObservationLayout::VELOCITY, c.noise_velocity),
            (ObservationLayout::ATTITUDE, c.noise_attitude),
            (ObservationLayout::RATES, c.noise_rates),
        ] {
            if sigma > 0.0 {
                for v in &mut obs[g] {
                    *v += (sigma * gauss(&mut self.rng)) as f32;
                }
            }
        }
        if c.noise_lidar > 0.0 || c.lidar_dropout > 0.0 {
            for v in &mut obs[STATE_LEN..] {
                if c.lidar_dropout > 0.0 && self.rng.random::<f64>() < c.lidar_dropout {
                    *v = 1.0;
                } else if c.noise_lidar > 0.0 {
                    *v = (*v + (c.noise_lidar * gauss(&mut self.rng)) as f32).clamp(0.0, 1.0);
                }
            }
        }
    }
}

/// The realism field behind `key` of the group argument `arg` (`motor_tau` has the key `""`).
pub fn realism_field<'a>(r: &'a mut Realism, arg: &str, key: &str) -> Option<&'a mut f64> {
    Some(match (arg, key) {
        ("wind", "gust") => &mut r.gust_sigma_mps,
        ("wind", "gust_tau") => &mut r.gust_tau_s,
        ("drag", "linear") => &mut r.drag_linear,
        ("drag", "angular") => &mut r.drag_angular,
        ("randomize", "mass") => &mut r.spread_mass,
        ("randomize", "inertia") => &mut r.spread_inertia,
        ("randomize", "thrust") => &mut r.spread_thrust,
        ("randomize", "drag") => &mut r.spread_drag,
        ("randomize", "arm") => &mut r.spread_arm,
        ("motor_tau", "") => &mut r.motor_tau_s,
        ("obs_noise", "position") => &mut r.noise_position,
        ("obs_noise", "velocity") => &mut r.noise_velocity,
        ("obs_noise", "attitude") => &mut r.noise_attitude,
        ("obs_noise", "rates") => &mut r.noise_rates,
        ("obs_noise", "lidar") => &mut r.noise_lidar,
        ("obs_noise", "lidar_dropout") => &mut r.lidar_dropout,
        _ => return None,
    })
}

/// Checks the realism options against the table: every key of every group in its range, and
/// `motor_tau`. The error names the argument and key, the value and the range.
pub(crate) fn check_realism(r: &Realism) -> Result<()> {
    for arg in ARGUMENTS {
        let mut copy = *r;
        match arg.kind {
            Kind::Options { keys, .. } => {
                for k in keys {
                    if k.vector {
                        for (i, w) in r.wind_mps.iter().enumerate() {
                            if !(w.is_finite() && (k.min..=k.max).contains(w)) {
                                return Err(config_err(format!(
                                    "{}[{:?}][{i}] = {} must be finite, within +-{} {}",
                                    arg.name,
                                    k.name,
                                    py_float(*w),
                                    num(k.max),
                                    k.unit
                                )));
                            }
                        }
                    } else if let Some(v) = realism_field(&mut copy, arg.name, k.name) {
                        let v = *v;
                        if !(v.is_finite() && (k.min..=k.max).contains(&v)) {
                            return Err(config_err(format!(
                                "{}[{:?}] = {} must be a finite number in [{}, {}]",
                                arg.name,
                                k.name,
                                py_float(v),
                                num(k.min),
                                num(k.max)
                            )));
                        }
                    }
                }
            }
            Kind::Drawn { .. } if arg.name == "motor_tau" => {
                let v = r.motor_tau_s;
                if !arg.kind.admits(v) {
                    return Err(arg.refuse(&Value::Float(v)));
                }
            }
            _ => {}
        }
    }
    Ok(())
}
