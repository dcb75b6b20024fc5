//! Environment configuration: plain data with units and defaults, validated when built.

use crate::error::{Result, config_err};
use crate::model::Params;

/// Largest roll / pitch set-point of `attitude` actions, rad (a = +-1).
pub const MAX_TILT_RAD: f64 = 0.5;
/// Largest yaw-rate set-point of `attitude` and `velocity` actions, rad/s (a = +-1).
pub const MAX_YAW_RATE_RPS: f64 = 1.0;
/// Largest velocity set-points of `velocity` actions, m/s (x, y, z; a = +-1).
pub const MAX_VELOCITY_MPS: [f64; 3] = [5.0, 5.0, 2.0];

/// How actions drive the drone. Every action is a `Box(-1, 1, (4,))`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ActionType {
    /// Four rotor commands: `TF_i = TF_max (a_i + 1) / 2` (zeros hover at TWR 2).
    Rotor,
    /// Collective thrust `TF_max * 4 b (a_0 + 1) / 2` N (zero: hover at TWR 2), roll and pitch
    /// set-points `a_1, a_2 * MAX_TILT_RAD`, yaw rate `a_3 * MAX_YAW_RATE_RPS`; flown by the
    /// baseline controller's attitude loops at 100 Hz.
    Attitude,
    /// Velocity set-points (world) `a_0..a_2 * MAX_VELOCITY_MPS` and yaw rate
    /// `a_3 * MAX_YAW_RATE_RPS`; flown by the controller's velocity and attitude loops.
    Velocity,
}

impl ActionType {
    /// Parses `"rotor"`, `"attitude"` or `"velocity"`; the error lists what is allowed.
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "rotor" => Ok(ActionType::Rotor),
            "attitude" => Ok(ActionType::Attitude),
            "velocity" => Ok(ActionType::Velocity),
            _ => Err(config_err(format!(
                "unknown action_type {s:?}; allowed: \"rotor\", \"attitude\", \"velocity\""
            ))),
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            ActionType::Rotor => "rotor",
            ActionType::Attitude => "attitude",
            ActionType::Velocity => "velocity",
        }
    }

    /// Length of an action vector.
    pub fn action_len(&self) -> usize {
        4
    }
}

/// Physics rate, Hz (the paper's 0.01 s sampling time).
pub const PHYSICS_HZ: u32 = 100;
/// Observation limits per group of three: position (m), target minus position (m), velocity
/// (m/s), Euler angles (rad, wrapped), Euler rates (rad/s). Finite so that checkers accept the
/// space; values are clipped into them (positions and distances never reach them: coordinates
/// are at most 1e6 m).
pub const OBS_LIMITS: [f32; 5] = [1.0e6, 2.0e6, 1.0e3, std::f32::consts::PI, 1.0e3];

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
            success_radius_m: 1.0,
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

    /// Length of the observation vector: 15 state values plus the lidar rays.
    pub fn observation_len(&self) -> usize {
        15 + self.lidar_rays
    }

    /// Bounds of the observation, one value each (see [`OBS_LIMITS`]); observations are clipped
    /// into them so that they always lie in the observation space.
    pub fn observation_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        let mut high = Vec::with_capacity(self.observation_len());
        for limit in OBS_LIMITS {
            high.extend([limit; 3]);
        }
        high.extend(std::iter::repeat_n(1.0, self.lidar_rays));
        let mut low: Vec<f32> = high.iter().map(|h| -h).collect();
        low[15..].fill(0.0);
        (low, high)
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
