//! Environment configuration: plain data with units and defaults, validated when built.

use super::action::ActionType;
use super::observation::ObservationLayout;
use crate::error::{Result, config_err};
use crate::model::Params;

/// Physics rate, Hz (the paper's 0.01 s sampling time).
pub const PHYSICS_HZ: u32 = 100;
/// Largest success radius, effort weight, success reward and crash penalty.
pub const MAX_REWARD_TERM: f64 = 1.0e9;

/// Shortest lidar range, m (the drone's own size is 0.23 m).
pub const MIN_LIDAR_RANGE_M: f64 = 0.1;
/// Longest lidar range, m.
pub const MAX_LIDAR_RANGE_M: f64 = 1.0e4;

/// Largest number of lidar rays.
pub const MAX_LIDAR_RAYS: usize = 360;

/// Everything that shapes an environment besides its scenario.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnvConfig {
    /// How actions drive the drone (default `Rotor`).
    pub action_type: ActionType,
    /// Number of horizontal range-sensor rays, 0 to 360 (default 16).
    pub lidar_rays: usize,
    /// Range of the sensor, m (default 30); observed ranges are divided by it.
    pub lidar_range_m: f64,
    /// Rate at which the agent acts, Hz; must divide 100 (default 100).
    pub control_hz: u32,
    /// Quadrotor parameters (default: the paper's Table 1, TWR 2).
    pub params: Params,
    /// Episode time limit, s; `None` (default) means `1.5 * straight line / (1 m/s) +
    /// cruise altitude / (0.5 m/s) + 60 s`, long enough for the paper's baseline at 1 m/s.
    pub max_episode_s: Option<f64>,
    /// The target is reached within this distance, m (default 1).
    pub success_radius_m: f64,
    /// Weight of the control-effort cost per agent step (default 0.01).
    pub effort_weight: f64,
    /// Reward on reaching the target (default 100).
    pub success_reward: f64,
    /// Penalty on a crash, subtracted (default 100).
    pub crash_penalty: f64,
    /// Wind, drag, randomisation, rotor lag, observation noise (default: all off, the paper's
    /// model exactly).
    pub realism: super::realism::Realism,
}

impl Default for EnvConfig {
    fn default() -> Self {
        EnvConfig {
            action_type: ActionType::Rotor,
            lidar_rays: 16,
            lidar_range_m: 30.0,
            control_hz: 100,
            params: Params::paper(),
            max_episode_s: None,
            success_radius_m: super::termination::DEFAULT_SUCCESS_RADIUS_M,
            effort_weight: 0.01,
            success_reward: 100.0,
            crash_penalty: 100.0,
            realism: super::realism::Realism::default(),
        }
    }
}

impl EnvConfig {
    /// Checks every field; the error names the field, the value and what is allowed.
    pub fn validate(&self) -> Result<()> {
        if self.lidar_rays > MAX_LIDAR_RAYS {
            return Err(config_err(format!(
                "lidar_rays = {} must be between 0 and {MAX_LIDAR_RAYS}",
                self.lidar_rays
            )));
        }
        // a floor, not just > 0: ranges are divided by it in f32, and 1e-60 m rounds to 0 there
        // (the snapshot fuzzer found NaN ranges that way)
        if !(self.lidar_range_m.is_finite() && (MIN_LIDAR_RANGE_M..=MAX_LIDAR_RANGE_M).contains(&self.lidar_range_m)) {
            return Err(config_err(format!(
                "lidar_range = {:?} must be finite, between {MIN_LIDAR_RANGE_M} and {MAX_LIDAR_RANGE_M:e} m",
                self.lidar_range_m
            )));
        }
        if self.control_hz == 0 || PHYSICS_HZ % self.control_hz != 0 {
            return Err(config_err(format!(
                "control_hz = {} must divide the physics rate {PHYSICS_HZ} Hz (1, 2, 4, 5, 10, 20, 25, 50 or 100)",
                self.control_hz
            )));
        }
        self.params.validate()?;
        if let Some(t) = self.max_episode_s {
            if !(t.is_finite() && t > 0.0 && t <= 1.0e6) {
                return Err(config_err(format!("max_episode_s = {t} must be finite, > 0 and at most 1e6 s")));
            }
        }
        for (name, v) in [
            ("success_radius", self.success_radius_m),
            ("effort_weight", self.effort_weight),
            ("success_reward", self.success_reward),
            ("crash_penalty", self.crash_penalty),
        ] {
            // bounded so that their sum in one step's reward stays finite
            if !(v.is_finite() && (0.0..=MAX_REWARD_TERM).contains(&v)) {
                return Err(config_err(format!("{name} = {v:?} must be finite, >= 0 and at most {MAX_REWARD_TERM:e}")));
            }
        }
        self.realism.validated()?;
        if self.success_radius_m <= 0.0 {
            return Err(config_err("success_radius must be > 0 m".to_string()));
        }
        Ok(())
    }

    /// Physics steps per agent step.
    pub fn substeps(&self) -> u32 {
        PHYSICS_HZ / self.control_hz
    }

    /// The layout of the observation vector (its slices, length and bounds).
    pub fn observation_layout(&self) -> ObservationLayout {
        ObservationLayout::new(self.lidar_rays)
    }

    /// Length of the observation vector.
    pub fn observation_len(&self) -> usize {
        self.observation_layout().len()
    }

    /// Bounds of the observation ([`ObservationLayout::bounds`]).
    pub fn observation_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        self.observation_layout().bounds()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_rate_must_divide_physics() {
        let mut c = EnvConfig::default();
        for hz in [1, 2, 4, 5, 10, 20, 25, 50, 100] {
            c.control_hz = hz;
            assert!(c.validate().is_ok());
        }
        for hz in [0, 3, 30, 200] {
            c.control_hz = hz;
            assert!(c.validate().unwrap_err().to_string().contains("control_hz"));
        }
    }
}
