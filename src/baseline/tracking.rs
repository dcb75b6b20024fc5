//! The six-PID tracking controller (the paper's section 3.2, Fig. 4): x, y, z position loops
//! on a [`Reference`] (position, velocity and, fed forward, acceleration) from a
//! [`super::Trajectory`], the desired roll and pitch from the x and y loops (Eqs. 28-29, exact
//! form), collective thrust from the z loop with tilt compensation, then the onboard attitude
//! loops and mixer that the env's `attitude` and `velocity` actions also run
//! ([`crate::env::onboard`]). The units of the 18 gains are given there. A disturbance
//! acceleration (the estimator's, [`super::estimator`]) can be fed forward ([`Controller::step_with`]).

use nalgebra::Vector3;

use super::trajectory::Reference;
use crate::env::{
    AttitudeLoops, ControlOutput, ControllerConfig, Gains, POSITION_SCALE, Pid, attitude_from_accel,
};
use crate::error::Result;
use crate::model::State;

/// The full six-loop tracking controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Controller {
    pub config: ControllerConfig,
    pub gains: Gains,
    pos: [Pid; 3],
    att: AttitudeLoops,
}

impl Controller {
    pub fn new(gains: Gains, config: ControllerConfig) -> Result<Self> {
        gains.validate()?;
        config.validate()?;
        Ok(Controller {
            config,
            gains,
            pos: [Pid::default(); 3],
            att: AttitudeLoops::default(),
        })
    }

    /// Forgets all loop history.
    pub fn reset(&mut self) {
        self.pos = [Pid::default(); 3];
        self.att.reset();
    }

    /// Replaces the gains, keeping the loops' state (for online tuning).
    pub fn set_gains(&mut self, gains: Gains) {
        self.gains = gains;
    }

    /// One control step toward `r`: the rotor commands.
    #[inline]
    pub fn step(&mut self, s: &State, r: &Reference) -> ControlOutput {
        self.step_with(s, r, None)
    }

    /// One control step toward `r` with a disturbance acceleration `disturbance` (world, m/s^2,
    /// what acts on the drone besides thrust and gravity, e.g. the estimator's) fed forward:
    /// the position loops ask for that much less acceleration. `None` is [`Controller::step`].
    #[inline]
    pub fn step_with(
        &mut self,
        s: &State,
        r: &Reference,
        disturbance: Option<Vector3<f64>>,
    ) -> ControlOutput {
        let cfg = &self.config;
        let g = [&self.gains.x, &self.gains.y, &self.gains.z];
        // anti-windup per axis, as in VelocityController: z freezes only with the collective
        let freeze = [
            self.att.saturated(),
            self.att.saturated(),
            self.att.thrust_limited(),
        ];
        let mut a = if cfg.feedforward {
            r.acc_world
        } else {
            Vector3::zeros()
        };
        for k in 0..3 {
            let e = r.pos_world[k] - s.pos_world[k];
            let ed = r.vel_world[k] - s.vel_world[k];
            a[k] += self.pos[k].step(
                cfg.form,
                g[k],
                POSITION_SCALE,
                e,
                ed,
                cfg.dt_s,
                freeze[k],
                3.0,
            );
        }
        if let Some(d) = disturbance {
            a -= d;
        }
        let psi_d = cfg.yaw_ref_rad;
        let (phi_d, theta_d, thrust) = attitude_from_accel(cfg, s, a, s.euler.z);
        let cfg = self.config;
        self.att.step(
            &cfg,
            &self.gains,
            s,
            thrust,
            Vector3::new(phi_d, theta_d, psi_d),
            None,
        )
    }
}
