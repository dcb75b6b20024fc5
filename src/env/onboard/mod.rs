//! The onboard loops behind the env's `attitude` and `velocity` action types, as a flight
//! controller runs them on the drone at the physics rate: one discrete PID loop ([`pid`],
//! Eq. 25), and the attitude loops, mixer with rotor limits and velocity loops built on it
//! ([`loops`]). The baseline's six-PID tracking controller (`crate::baseline::Controller`) is
//! the same inner stage under position loops.

pub(crate) mod loops;
pub(crate) mod pid;

pub(crate) use loops::magnitude;
pub use loops::{
    ATTITUDE_SCALE, AttitudeController, AttitudeLoops, ControlOutput, ControllerConfig, Gains,
    POSITION_SCALE, VelocityController, attitude_from_accel, mix_limited,
};
pub use pid::{LoopGains, Pid, PidForm};
