//! One discrete PID loop (the paper's Eq. 25) in two forms.
//!
//! - [`PidForm::Positional`] (the default): `u = kp e + ki I + kd e_dot`, with `e_dot` given by
//!   the caller from the measured rate (the model's state carries velocities and Euler rates,
//!   so the derivative needs no differencing and has no set-point kick), `I` the trapezoidal
//!   integral of `e`, and anti-windup by conditional integration (the integral is frozen while
//!   the rotors saturate and the error would grow it further) plus a clamp on `|ki I|`.
//! - [`PidForm::PaperIncremental`]: the paper's Eq. 25 read literally, the velocity (incremental)
//!   form `u(t+1) = u(t) + kp (e(t) + ki (e(t) + e(t-1)) + kd (e(t) - e(t-1)))`. Summed over
//!   time its `kp` term is an integral, its `kd` term a proportional one and nothing acts on
//!   the error's rate, so on the drone's double-integrator axes it gives no damping and tracks
//!   far worse (measured in `tests/control.rs`); it is kept for comparison.

/// Which discrete law a loop runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum PidForm {
    /// Positional PID with derivative on the measured rate and conditional-integration
    /// anti-windup (default: it tracks best).
    #[default]
    Positional,
    /// The paper's Eq. 25 as printed (incremental form).
    PaperIncremental,
}

/// Gains of one loop. Units depend on the loop: see [`super::Gains`].
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct LoopGains {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
}

impl LoopGains {
    pub const fn new(kp: f64, ki: f64, kd: f64) -> Self {
        LoopGains { kp, ki, kd }
    }
}

/// The state of one loop. `Copy`, no allocation.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Pid {
    /// Trapezoidal integral of the error.
    pub integral: f64,
    /// Previous error (for the trapezoid and the incremental form).
    pub prev_error: f64,
    /// Output of the incremental form.
    pub incremental_out: f64,
    started: bool,
}

impl Pid {
    /// Forgets all history.
    pub fn reset(&mut self) {
        *self = Pid::default();
    }

    /// One step. `e` the error, `e_dot` its rate, `dt_s` the step, `scale` = (sp, si, sd) the
    /// loop's fixed unit scales (physical gain = table gain * scale), `freeze` true while the
    /// actuators saturate (no integration that grows `|I|`), `i_limit` the clamp on `|ki I|`
    /// in output units.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        form: PidForm,
        g: &LoopGains,
        scale: [f64; 3],
        e: f64,
        e_dot: f64,
        dt_s: f64,
        freeze: bool,
        i_limit: f64,
    ) -> f64 {
        let (kp, ki, kd) = (g.kp * scale[0], g.ki * scale[1], g.kd * scale[2]);
        let prev = if self.started { self.prev_error } else { e };
        self.started = true;
        let out = match form {
            PidForm::Positional => {
                let inc = 0.5 * (e + prev) * dt_s;
                let grows = (self.integral + inc).abs() > self.integral.abs();
                if !(freeze && grows) {
                    self.integral += inc;
                }
                if ki > 0.0 {
                    let lim = i_limit / ki;
                    self.integral = self.integral.clamp(-lim, lim);
                }
                kp * e + ki * self.integral + kd * e_dot
            }
            PidForm::PaperIncremental => {
                // Literally, per sample, with the loop's unit scales.
                let delta = kp * (e + ki * (e + prev) + kd * (e - prev));
                if !freeze {
                    self.incremental_out += delta;
                }
                self.incremental_out
            }
        };
        self.prev_error = e;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit double integrator under PID settles a step (the integral zero makes ~20 % overshoot).
    #[test]
    fn positional_step_response_settles() {
        let g = LoopGains::new(4.0, 1.0, 3.0);
        let mut pid = Pid::default();
        let (mut x, mut v) = (0.0, 0.0);
        let dt = 0.01;
        let mut peak: f64 = 0.0;
        for _ in 0..3000 {
            let u = pid.step(
                PidForm::Positional,
                &g,
                [1.0; 3],
                1.0 - x,
                -v,
                dt,
                false,
                10.0,
            );
            v += u * dt;
            x += v * dt;
            peak = peak.max(x);
        }
        assert!((x - 1.0).abs() < 1e-3, "x = {x}");
        assert!(peak < 1.25, "peak {peak}"); // PID on a double integrator overshoots a step
    }

    #[test]
    fn anti_windup_freezes_growth() {
        let g = LoopGains::new(1.0, 1.0, 0.0);
        let mut pid = Pid::default();
        for _ in 0..100 {
            pid.step(
                PidForm::Positional,
                &g,
                [1.0; 3],
                1.0,
                0.0,
                0.01,
                true,
                10.0,
            );
        }
        assert_eq!(pid.integral, 0.0);
        pid.step(
            PidForm::Positional,
            &g,
            [1.0; 3],
            1.0,
            0.0,
            0.01,
            false,
            0.5,
        );
        assert!(pid.integral > 0.0 && pid.integral <= 0.5);
    }
}
