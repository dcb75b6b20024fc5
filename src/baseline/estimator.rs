//! The baseline's state estimator: a Kalman filter between the env's observation and the six
//! PID loops, with an optional disturbance observer whose estimate the position loops feed
//! forward.
//!
//! # State, model, inputs
//!
//! Six decoupled axes, each a three-state filter `[q, q', b]`: x, y, z (position, velocity and a
//! disturbance acceleration, m/s^2) and roll, pitch, yaw (angle, rate and an angular-acceleration
//! bias, off unless asked for). Each axis measures `q` and `q'` (the observation's position and
//! velocity, or Euler angle and rate).
//!
//! - **Mean prediction** is the nominal model itself (docs/model.md, sections 3-6): the last
//!   rotor commands the pilot sent are the input, and one [`Quadrotor::step_disturbed`] of the
//!   estimate, ground included, gives the predicted state (thrust direction from the estimated
//!   attitude, the coupling and gyroscopic terms, a known linear drag if one is given, with zero
//!   wind). With a known drag `k` the disturbance estimate `b` is the wind's push
//!   `k wind / M` and enters that step as the wind `b M / k`; without, it is added as a
//!   constant acceleration over the step (`q += b dt^2/2`, `q' += b dt`). Neither moves a
//!   drone the model's ground holds.
//! - **Covariance** per axis from the linear triple integrator `q'' = u + b + w`, `b' = v`, with
//!   `w` white acceleration noise of deviation `accel_sigma` (the model's error: the attitude
//!   estimate's error tilts the thrust, rotor lag, unmodelled drag) and `v` white noise of
//!   intensity `disturbance_sigma` (a random walk of the disturbance). Measurement noise: the
//!   deviations the policy is told ([`SensorNoise`]), floored at [`MEAS_FLOOR`] so that a
//!   noiseless measurement still gives a proper filter (the estimate then follows the
//!   measurement to within the floor, and the disturbance is learnt from the acceleration
//!   residual).
//! - The observation wraps angles into `[-pi, pi)`: the angle innovation is wrapped.
//!
//! # Pass-through
//!
//! With no noise and no disturbance observer ([`EstimatorConfig::filters`] false) the
//! estimator returns the measurement itself, bit for bit, so that a noiseless flight is the
//! flight without an estimator.

use nalgebra::{Matrix2, Matrix2x3, Matrix3, Vector2, Vector3};

use crate::error::{Result, config_err};
use crate::model::{Disturbance, Params, Quadrotor, State, wrap_angle};

/// The smallest measurement deviation the filter assumes (m, m/s, rad, rad/s): the
/// observation's float32 rounding is below it.
pub const MEAS_FLOOR: f64 = 1.0e-4;

/// Deviations of the Gaussian observation noise (the env's `obs_noise`), per component.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct SensorNoise {
    /// Position, m.
    pub position: f64,
    /// Velocity, m/s.
    pub velocity: f64,
    /// Euler angles, rad.
    pub attitude: f64,
    /// Euler rates, rad/s.
    pub rates: f64,
}

impl SensorNoise {
    /// True when any deviation is positive.
    pub fn any(&self) -> bool {
        self.position > 0.0 || self.velocity > 0.0 || self.attitude > 0.0 || self.rates > 0.0
    }
}

/// How the estimator filters. Every field says its unit and default.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EstimatorConfig {
    /// The observation noise the policy is told. Default none.
    pub noise: SensorNoise,
    /// Estimate a disturbance acceleration per axis and feed it forward. Default false.
    pub disturbance: bool,
    /// Translational drag the prediction models, N s/m (force `-k v`, still air): the
    /// disturbance then carries only the wind's part `k wind / M`. Default 0.
    pub drag_linear: f64,
    /// Process noise: white acceleration deviation of the model's error, m/s^2. Default 0.5.
    pub accel_sigma: f64,
    /// Process noise: angular-acceleration deviation, rad/s^2. Default 5.
    pub ang_accel_sigma: f64,
    /// Random-walk intensity of the disturbance acceleration, m/s^2 per sqrt(s). Default 2.
    pub disturbance_sigma: f64,
}

impl Default for EstimatorConfig {
    fn default() -> Self {
        EstimatorConfig {
            noise: SensorNoise::default(),
            disturbance: false,
            drag_linear: 0.0,
            accel_sigma: 0.5,
            ang_accel_sigma: 5.0,
            disturbance_sigma: 2.0,
        }
    }
}

impl EstimatorConfig {
    /// What a baseline is told of an env with these realism options: its observation noise
    /// (the state's deviations; the lidar's are the lidar's), and the disturbance observer on
    /// when the env has wind, gusts or drag, its model then knowing the linear drag coefficient
    /// (not the wind). With neither, a pass-through: noiseless, windless flights are unchanged.
    pub fn told(r: &crate::env::Realism) -> Self {
        let windy =
            r.wind_mps.iter().any(|w| *w != 0.0) || r.gust_sigma_mps > 0.0 || r.drag_linear > 0.0;
        EstimatorConfig {
            noise: SensorNoise {
                position: r.noise_position,
                velocity: r.noise_velocity,
                attitude: r.noise_attitude,
                rates: r.noise_rates,
            },
            disturbance: windy,
            drag_linear: if windy { r.drag_linear } else { 0.0 },
            ..EstimatorConfig::default()
        }
    }

    /// Whether the estimator does anything (noise told, or the disturbance observer on);
    /// otherwise it is a pass-through.
    pub fn filters(&self) -> bool {
        self.noise.any() || self.disturbance
    }

    pub fn validate(&self) -> Result<()> {
        let n = &self.noise;
        for (name, v) in [
            ("obs_noise position", n.position),
            ("obs_noise velocity", n.velocity),
            ("obs_noise attitude", n.attitude),
            ("obs_noise rates", n.rates),
            ("drag_linear", self.drag_linear),
            ("accel_sigma", self.accel_sigma),
            ("ang_accel_sigma", self.ang_accel_sigma),
            ("disturbance_sigma", self.disturbance_sigma),
        ] {
            if !(v.is_finite() && (0.0..=1.0e3).contains(&v)) {
                return Err(config_err(format!(
                    "estimator {name} = {v} must be finite, in [0, 1000]"
                )));
            }
        }
        Ok(())
    }
}

/// One axis: `[q, q', b]`, its covariance and its noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisFilter {
    pub x: Vector3<f64>,
    pub p: Matrix3<f64>,
    /// Measurement covariance of `(q, q')`.
    r: Matrix2<f64>,
    /// White acceleration deviation, units/s^2.
    sigma_a: f64,
    /// Random-walk intensity of `b`; `None`: no bias state (it stays 0).
    sigma_b: Option<f64>,
}

impl AxisFilter {
    /// A filter with measurement deviations `sq`, `sqd` (floored at [`MEAS_FLOOR`]), process
    /// deviation `sigma_a` and bias intensity `sigma_b`.
    pub fn new(sq: f64, sqd: f64, sigma_a: f64, sigma_b: Option<f64>) -> Self {
        let (sq, sqd) = (sq.max(MEAS_FLOOR), sqd.max(MEAS_FLOOR));
        AxisFilter {
            x: Vector3::zeros(),
            p: Matrix3::zeros(),
            r: Matrix2::new(sq * sq, 0.0, 0.0, sqd * sqd),
            sigma_a,
            sigma_b,
        }
    }

    /// Starts at the measurement `(q, q')` with its own covariance; the bias at 0 with the
    /// variance it would gather in 1 s.
    pub fn start(&mut self, q: f64, qd: f64) {
        self.x = Vector3::new(q, qd, 0.0);
        self.p = Matrix3::zeros();
        self.p[(0, 0)] = self.r[(0, 0)];
        self.p[(1, 1)] = self.r[(1, 1)];
        if let Some(sb) = self.sigma_b {
            self.p[(2, 2)] = sb * sb;
        }
    }

    /// Predicts the mean by the axis's own linear model over `dt` with input `u` (the
    /// estimator predicts the mean with the full model instead; this is the filter alone).
    pub fn predict(&mut self, u: f64, dt: f64) {
        let a = u + self.x[2];
        self.x[0] += self.x[1] * dt + 0.5 * a * dt * dt;
        self.x[1] += a * dt;
        self.predict_cov(dt);
    }

    /// Propagates the covariance over `dt` (the mean is predicted by the caller).
    pub fn predict_cov(&mut self, dt: f64) {
        let b = if self.sigma_b.is_some() { 1.0 } else { 0.0 };
        let f = Matrix3::new(1.0, dt, b * 0.5 * dt * dt, 0.0, 1.0, b * dt, 0.0, 0.0, 1.0);
        let g = Vector3::new(0.5 * dt * dt, dt, 0.0);
        let mut q = g * g.transpose() * (self.sigma_a * self.sigma_a);
        if let Some(sb) = self.sigma_b {
            q[(2, 2)] += sb * sb * dt;
        }
        self.p = f * self.p * f.transpose() + q;
    }

    /// The correction by the innovation `nu` of `(q, q')`: updates the state and covariance.
    pub fn correct(&mut self, nu: Vector2<f64>, update_bias: bool) {
        let h = Matrix2x3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
        let s = h * self.p * h.transpose() + self.r;
        let Some(si) = s.try_inverse() else { return };
        let mut k = self.p * h.transpose() * si;
        if self.sigma_b.is_none() || !update_bias {
            k.row_mut(2).fill(0.0);
        }
        self.x += k * nu;
        // Joseph form: stays symmetric and positive with a gain that was cut
        let ikh = Matrix3::identity() - k * h;
        self.p = ikh * self.p * ikh.transpose() + k * self.r * k.transpose();
    }

    /// The steady-state covariance of this filter at step `dt` (the Riccati recursion run to
    /// convergence): what the tests compare the filter's error against.
    pub fn steady_state(&self, dt: f64) -> Matrix3<f64> {
        let mut f = *self;
        f.start(0.0, 0.0);
        for _ in 0..200_000 {
            let prev = f.p;
            f.predict_cov(dt);
            f.correct(Vector2::zeros(), true);
            if (f.p - prev).abs().max() < 1e-18 {
                break;
            }
        }
        f.p
    }
}

/// The estimator: the six axis filters and the model that predicts them.
#[derive(Debug, Clone)]
pub struct Estimator {
    cfg: EstimatorConfig,
    dt_s: f64,
    model: Quadrotor,
    drag: Option<Disturbance>,
    trans: [AxisFilter; 3],
    rot: [AxisFilter; 3],
    input: Option<[f64; 4]>,
    started: bool,
}

impl Estimator {
    /// An estimator for a drone of nominal parameters `params`, stepped every `dt_s`.
    pub fn new(cfg: EstimatorConfig, params: Params, dt_s: f64) -> Result<Self> {
        cfg.validate()?;
        let n = cfg.noise;
        let sb = cfg.disturbance.then_some(cfg.disturbance_sigma);
        let trans = [AxisFilter::new(n.position, n.velocity, cfg.accel_sigma, sb); 3];
        let rot = [AxisFilter::new(n.attitude, n.rates, cfg.ang_accel_sigma, None); 3];
        let drag = (cfg.drag_linear > 0.0).then_some(Disturbance {
            wind_world: Vector3::zeros(),
            drag_linear: cfg.drag_linear,
            drag_angular: 0.0,
        });
        Ok(Estimator {
            cfg,
            dt_s,
            model: Quadrotor::new(params, Vector3::zeros()),
            drag,
            trans,
            rot,
            input: None,
            started: false,
        })
    }

    pub fn config(&self) -> &EstimatorConfig {
        &self.cfg
    }

    /// The rotor commands sent after the last update: the input of the next prediction.
    pub fn set_input(&mut self, tf: &[f64; 4]) {
        self.input = Some(*tf);
    }

    fn state(&self) -> State {
        let t = |k: usize| Vector3::new(self.trans[0].x[k], self.trans[1].x[k], self.trans[2].x[k]);
        let r = |k: usize| Vector3::new(self.rot[0].x[k], self.rot[1].x[k], self.rot[2].x[k]);
        State {
            pos_world: t(0),
            vel_world: t(1),
            euler: r(0),
            euler_rates: r(1),
        }
    }

    /// The estimated state after the measurement `m` (the state as the observation gives it).
    pub fn update(&mut self, m: &State) -> State {
        if !self.cfg.filters() {
            return *m;
        }
        if !self.started {
            self.started = true;
            for k in 0..3 {
                self.trans[k].start(m.pos_world[k], m.vel_world[k]);
                self.rot[k].start(m.euler[k], m.euler_rates[k]);
            }
            // the model holds a drone that starts on the ground
            self.model = Quadrotor::new(self.model.params, m.pos_world);
            self.model.state = *m;
            return self.state();
        }
        // predict the mean with the model
        if let Some(tf) = self.input {
            self.model.state = self.state();
            let b = self.bias();
            // with a known drag the disturbance is the wind's push `k wind / M`, integrated
            // with the drag as the env does; without, a constant acceleration over the step
            let ext = self.drag.map(|d| Disturbance {
                wind_world: b * (self.model.params.mass_kg / d.drag_linear),
                ..d
            });
            self.model.step_disturbed(&tf, self.dt_s, ext.as_ref());
            let s = self.model.state;
            for k in 0..3 {
                let f = &mut self.trans[k];
                f.x[0] = s.pos_world[k];
                f.x[1] = s.vel_world[k];
                if !self.model.on_ground && ext.is_none() {
                    f.x[0] += 0.5 * b[k] * self.dt_s * self.dt_s;
                    f.x[1] += b[k] * self.dt_s;
                }
                let g = &mut self.rot[k];
                g.x[0] = s.euler[k];
                g.x[1] = s.euler_rates[k];
            }
        }
        let held = self.model.on_ground;
        for f in self.trans.iter_mut().chain(self.rot.iter_mut()) {
            f.predict_cov(self.dt_s);
        }
        // correct with the measurement; the disturbance learns nothing while the ground holds
        for k in 0..3 {
            let f = &mut self.trans[k];
            f.correct(
                Vector2::new(m.pos_world[k] - f.x[0], m.vel_world[k] - f.x[1]),
                !held,
            );
            let g = &mut self.rot[k];
            g.correct(
                Vector2::new(wrap_angle(m.euler[k] - g.x[0]), m.euler_rates[k] - g.x[1]),
                true,
            );
            g.x[0] = wrap_angle(g.x[0]);
        }
        if self.model.on_ground {
            // the ground holds the model until its thrust lifts it (docs/model.md, section 6)
            self.trans[2].x[0] = self.trans[2].x[0].max(0.0);
        }
        self.state()
    }

    /// The disturbance acceleration to feed forward, m/s^2: the estimated bias plus the modelled
    /// drag at the estimated velocity (zero without the disturbance observer).
    pub fn disturbance(&self) -> Option<Vector3<f64>> {
        if !self.cfg.disturbance {
            return None;
        }
        let b = Vector3::new(self.trans[0].x[2], self.trans[1].x[2], self.trans[2].x[2]);
        let v = Vector3::new(self.trans[0].x[1], self.trans[1].x[1], self.trans[2].x[1]);
        Some(b - v * (self.cfg.drag_linear / self.model.params.mass_kg))
    }

    /// The estimated disturbance state (the bias of x, y, z), m/s^2.
    pub fn bias(&self) -> Vector3<f64> {
        Vector3::new(self.trans[0].x[2], self.trans[1].x[2], self.trans[2].x[2])
    }

    /// The axis filters (x, y, z then roll, pitch, yaw).
    pub fn axes(&self) -> impl Iterator<Item = &AxisFilter> {
        self.trans.iter().chain(self.rot.iter())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baseline::{Controller, Reference};
    use crate::env::realism::gauss;
    use crate::env::{ControllerConfig, Gains};
    use crate::model::DT_S;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    const NOISE: SensorNoise = SensorNoise {
        position: 0.5,
        velocity: 0.2,
        attitude: 0.02,
        rates: 0.05,
    };

    fn noisy(s: &State, n: &SensorNoise, rng: &mut ChaCha8Rng) -> State {
        let mut m = *s;
        for k in 0..3 {
            m.pos_world[k] += n.position * gauss(rng);
            m.vel_world[k] += n.velocity * gauss(rng);
            m.euler[k] += n.attitude * gauss(rng);
            m.euler_rates[k] += n.rates * gauss(rng);
        }
        m
    }

    /// With no noise told and no observer the estimate is the measurement, bit for bit.
    #[test]
    fn zero_noise_is_a_pass_through() {
        let cfg = EstimatorConfig::default();
        assert!(!cfg.filters());
        let mut e = Estimator::new(cfg, Params::paper(), DT_S).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..100 {
            let s = noisy(
                &State::at_rest(Vector3::new(3.0, -2.0, 7.0)),
                &NOISE,
                &mut rng,
            );
            e.set_input(&[1.0e4 * (1.0 + gauss(&mut rng).abs()); 4]);
            let out = e.update(&s);
            assert_eq!(format!("{out:?}"), format!("{s:?}"));
        }
        assert!(e.disturbance().is_none());
    }

    /// One axis whose truth moves exactly as the filter assumes (white acceleration of the
    /// assumed deviation, Gaussian measurements of the assumed deviations): the estimate's
    /// error covariance matches the Kalman steady state.
    #[test]
    fn axis_error_matches_kalman_steady_state() {
        let (sq, sqd, sa) = (0.5, 0.2, 0.5);
        let f0 = AxisFilter::new(sq, sqd, sa, None);
        let p_ss = f0.steady_state(DT_S);
        let mut f = f0;
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (mut q, mut qd) = (0.0, 1.0); // constant velocity, plus the process noise
        f.start(q + sq * gauss(&mut rng), qd + sqd * gauss(&mut rng));
        let (mut s00, mut s11, mut n) = (0.0, 0.0, 0.0);
        for k in 0..1_000_000 {
            let w = sa * gauss(&mut rng);
            q += qd * DT_S + 0.5 * w * DT_S * DT_S;
            qd += w * DT_S;
            f.predict(0.0, DT_S);
            let nu = Vector2::new(
                q + sq * gauss(&mut rng) - f.x[0],
                qd + sqd * gauss(&mut rng) - f.x[1],
            );
            f.correct(nu, true);
            if k > 2_000 {
                s00 += (f.x[0] - q).powi(2);
                s11 += (f.x[1] - qd).powi(2);
                n += 1.0;
            }
        }
        let (v0, v1) = (s00 / n, s11 / n);
        assert!(
            (v0 / p_ss[(0, 0)] - 1.0).abs() < 0.1,
            "position error variance {v0} vs steady state {}",
            p_ss[(0, 0)]
        );
        assert!(
            (v1 / p_ss[(1, 1)] - 1.0).abs() < 0.1,
            "velocity error variance {v1} vs steady state {}",
            p_ss[(1, 1)]
        );
        // and the live covariance has converged to it
        assert!(
            (f.p - p_ss).abs().max() < 1e-9 * p_ss.abs().max().max(1.0) + 1e-12,
            "{:?} vs {:?}",
            f.p,
            p_ss
        );
        // far below what one measurement gives
        assert!(v0.sqrt() < 0.1 * sq && v1.sqrt() < 0.2 * sqd);
    }

    /// The whole estimator on a hovering drone under the observation noise of the robustness
    /// study: unbiased, and its errors no larger than the steady state of its axis filters
    /// (whose process noise the hovering truth does not have).
    #[test]
    fn hovering_drone_estimate_converges() {
        let p = Params::paper();
        let cfg = EstimatorConfig {
            noise: NOISE,
            ..EstimatorConfig::default()
        };
        let mut e = Estimator::new(cfg, p, DT_S).unwrap();
        let mut q = Quadrotor::new(p, Vector3::new(10.0, 20.0, 5.0));
        q.on_ground = false;
        let tf = [p.tf_hover(); 4];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let p_t = e.trans[0].steady_state(DT_S);
        let p_r = e.rot[0].steady_state(DT_S);
        let (mut sp, mut sv, mut sa, mut sr, mut mean, mut n) =
            (0.0, 0.0, 0.0, 0.0, Vector3::zeros(), 0.0);
        for k in 0..30_000 {
            let est = e.update(&noisy(&q.state, &NOISE, &mut rng));
            e.set_input(&tf);
            if k > 1_000 {
                let d = est.pos_world - q.state.pos_world;
                mean += d;
                sp += d.norm_squared() / 3.0;
                sv += (est.vel_world - q.state.vel_world).norm_squared() / 3.0;
                sa += (est.euler - q.state.euler).norm_squared() / 3.0;
                sr += (est.euler_rates - q.state.euler_rates).norm_squared() / 3.0;
                n += 1.0;
            }
            q.step(&tf, DT_S);
        }
        mean /= n;
        assert!(mean.norm() < 0.02, "position bias {mean:?}");
        assert!(
            sp / n <= 1.1 * p_t[(0, 0)],
            "position {} vs {}",
            sp / n,
            p_t[(0, 0)]
        );
        assert!(
            sv / n <= 1.1 * p_t[(1, 1)],
            "velocity {} vs {}",
            sv / n,
            p_t[(1, 1)]
        );
        assert!(
            sa / n <= 1.1 * p_r[(0, 0)],
            "attitude {} vs {}",
            sa / n,
            p_r[(0, 0)]
        );
        assert!(
            sr / n <= 1.1 * p_r[(1, 1)],
            "rates {} vs {}",
            sr / n,
            p_r[(1, 1)]
        );
        assert!(
            (sp / n).sqrt() < 0.1 * NOISE.position,
            "position error {} m",
            (sp / n).sqrt()
        );
    }

    /// A drone held at a point by the controller in a steady wind (a constant force): the
    /// disturbance estimate converges to the force per mass, and feeding it forward holds the
    /// point; with and without observation noise.
    #[test]
    fn disturbance_converges_to_a_constant_force() {
        let p = Params::paper();
        let wind = Vector3::new(4.0, -2.0, 0.5);
        let k = 0.25;
        let dist = Disturbance {
            wind_world: wind,
            drag_linear: k,
            drag_angular: 0.0,
        };
        for (noise, tol, hold) in [(SensorNoise::default(), 5e-3, 1e-3), (NOISE, 0.05, 0.25)] {
            for drag_known in [k, 0.0] {
                let cfg = EstimatorConfig {
                    noise,
                    disturbance: true,
                    drag_linear: drag_known,
                    ..EstimatorConfig::default()
                };
                let mut e = Estimator::new(cfg, p, DT_S).unwrap();
                let mut ctl =
                    Controller::new(Gains::hand_set(), ControllerConfig::default()).unwrap();
                let home = Vector3::new(0.0, 0.0, 5.0);
                let mut q = Quadrotor::new(p, home);
                q.on_ground = false;
                let r = Reference {
                    pos_world: home,
                    vel_world: Vector3::zeros(),
                    acc_world: Vector3::zeros(),
                };
                let mut rng = ChaCha8Rng::seed_from_u64(5);
                let (mut worst, mut sum, mut sum_b, mut n) =
                    (0.0f64, Vector3::zeros(), Vector3::zeros(), 0.0);
                for step in 0..6_000 {
                    let m = if noise.any() {
                        noisy(&q.state, &noise, &mut rng)
                    } else {
                        q.state
                    };
                    let est = e.update(&m);
                    let out = ctl.step_with(&est, &r, e.disturbance());
                    e.set_input(&out.tf);
                    q.step_disturbed(&out.tf, DT_S, Some(&dist));
                    if step >= 3_000 {
                        // the force per mass the drone feels now, besides thrust and gravity
                        let truth = (wind - q.state.vel_world) * (k / p.mass_kg);
                        sum += e.disturbance().unwrap() - truth;
                        sum_b += e.bias();
                        worst = worst.max((q.state.pos_world - home).norm());
                        n += 1.0;
                    }
                }
                let bias = sum / n;
                assert!(
                    bias.norm() < tol,
                    "noise {noise:?}, drag known {drag_known}: disturbance off by {bias:?}"
                );
                if drag_known > 0.0 {
                    let want = wind * (k / p.mass_kg);
                    let b = sum_b / n;
                    assert!((b - want).norm() < tol, "bias {b:?} vs {want:?}");
                }
                assert!(
                    worst < hold,
                    "noise {noise:?}: drifted {worst} m from the point held"
                );
            }
        }
    }
}
