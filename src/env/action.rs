//! The action: one home for what an action means. Every action type is a `Box(-1, 1, (4,))`;
//! this module maps an action to rotor commands (directly for `rotor`, through set-points for
//! the onboard loops for `attitude` and `velocity`) and rotor commands back to a `rotor`
//! action (what the baseline pilots send). The env, the bindings and the pilots all call it.

use crate::error::{Error, Result, config_err};
use crate::model::Params;

/// Largest roll / pitch set-point of `attitude` actions, rad (a = +-1).
pub const MAX_TILT_RAD: f64 = 0.5;
/// Largest yaw-rate set-point of `attitude` and `velocity` actions, rad/s (a = +-1).
pub const MAX_YAW_RATE_RPS: f64 = 1.0;
/// Largest velocity set-points of `velocity` actions, m/s (x, y, z; a = +-1).
pub const MAX_VELOCITY_MPS: [f64; 3] = [5.0, 5.0, 2.0];
/// Length of every action vector.
pub const ACTION_LEN: usize = 4;

/// How actions drive the drone. Every action is a `Box(-1, 1, (4,))`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ActionType {
    /// Four rotor commands: `TF_i = TF_max (a_i + 1) / 2` (zeros hover at TWR 2).
    Rotor,
    /// Collective thrust `TF_max * 4 b (a_0 + 1) / 2` N (zero: hover at TWR 2), roll and pitch
    /// set-points `a_1, a_2 * MAX_TILT_RAD`, yaw rate `a_3 * MAX_YAW_RATE_RPS`; flown by the
    /// onboard attitude loops at 100 Hz.
    Attitude,
    /// Velocity set-points (world) `a_0..a_2 * MAX_VELOCITY_MPS` and yaw rate
    /// `a_3 * MAX_YAW_RATE_RPS`; flown by the onboard velocity and attitude loops.
    Velocity,
}

impl ActionType {
    /// Every action type, in the order of [`ActionType::NAMES`].
    pub const ALL: [ActionType; 3] = [
        ActionType::Rotor,
        ActionType::Attitude,
        ActionType::Velocity,
    ];
    /// The allowed names.
    pub const NAMES: [&'static str; 3] = ["rotor", "attitude", "velocity"];

    /// Parses `"rotor"`, `"attitude"` or `"velocity"`; the error lists what is allowed.
    pub fn parse(s: &str) -> Result<Self> {
        match Self::NAMES.iter().position(|n| *n == s) {
            Some(i) => Ok(Self::ALL[i]),
            None => Err(config_err(format!(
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
        ACTION_LEN
    }
}

/// Checks an action: its length and that it is finite.
pub fn check(action_type: ActionType, action: &[f32]) -> Result<()> {
    let n = action_type.action_len();
    if action.len() != n {
        return Err(Error::Action(format!(
            "expected {n} values for action_type {:?}, got {}",
            action_type.name(),
            action.len()
        )));
    }
    if let Some((i, v)) = action.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(Error::Action(format!(
            "action[{i}] = {v} is not finite; actions must be finite numbers in [-1, 1] (out-of-range values are clipped)"
        )));
    }
    Ok(())
}

/// The held action: each value clipped to [-1, 1].
#[inline]
pub fn clipped(action: &[f32]) -> [f64; ACTION_LEN] {
    std::array::from_fn(|i| (action[i] as f64).clamp(-1.0, 1.0))
}

/// `rotor` actions: `TF_i = TF_max (a_i + 1) / 2`, rad^2/s^2.
#[inline]
pub fn rotor_commands(a: &[f64; ACTION_LEN], tf_max: f64) -> [f64; 4] {
    a.map(|v| tf_max * (v + 1.0) / 2.0)
}

/// The inverse of [`rotor_commands`]: the `rotor` action that asks for `tf` (rounded to f32,
/// clipped to [-1, 1]).
#[inline]
pub fn rotor_action(tf: &[f64; 4], tf_max: f64) -> [f32; ACTION_LEN] {
    tf.map(|t| ((2.0 * t / tf_max - 1.0) as f32).clamp(-1.0, 1.0))
}

/// `attitude` actions: (collective thrust N, roll rad, pitch rad, yaw rate rad/s).
#[inline]
pub fn attitude_setpoints(a: &[f64; ACTION_LEN], p: &Params) -> (f64, f64, f64, f64) {
    let thrust_n = p.tf_max() * 4.0 * p.thrust_coeff * (a[0] + 1.0) / 2.0;
    (
        thrust_n,
        a[1] * MAX_TILT_RAD,
        a[2] * MAX_TILT_RAD,
        a[3] * MAX_YAW_RATE_RPS,
    )
}

/// `velocity` actions: (world velocity m/s, yaw rate rad/s).
#[inline]
pub fn velocity_setpoints(a: &[f64; ACTION_LEN]) -> ([f64; 3], f64) {
    let v = [
        a[0] * MAX_VELOCITY_MPS[0],
        a[1] * MAX_VELOCITY_MPS[1],
        a[2] * MAX_VELOCITY_MPS[2],
    ];
    (v, a[3] * MAX_YAW_RATE_RPS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotor_action_inverts_rotor_commands() {
        let p = Params::paper();
        let tf_max = p.tf_max();
        for a in [[-1.0, -0.5, 0.0, 1.0], [0.25, -0.75, 0.125, 0.5]] {
            let back = rotor_action(&rotor_commands(&a, tf_max), tf_max);
            for i in 0..4 {
                assert_eq!(back[i] as f64, a[i]);
            }
        }
        // hover is zeros at TWR 2
        assert_eq!(rotor_action(&[p.tf_hover(); 4], tf_max), [0.0; 4]);
    }

    #[test]
    fn names_parse_back() {
        for t in ActionType::ALL {
            assert_eq!(ActionType::parse(t.name()).unwrap(), t);
        }
        assert!(
            ActionType::parse("rotors")
                .unwrap_err()
                .to_string()
                .contains("allowed")
        );
    }
}
