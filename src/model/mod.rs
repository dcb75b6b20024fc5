//! Layer 1, the quadrotor model (uses nothing else of the crate but `error`): the paper's
//! Eqs. 1-11 with their typos corrected, as docs/model.md states them.
//!
//! - [`Params`]: Table 1 of the paper and the rotor limits.
//! - [`Quadrotor`] and [`derivative`]: the equations of motion (Eqs. 1-8, with Eqs. 9-11 replaced by the plus-frame
//!   moments), classic RK4 at the paper's sampling time, and the ground that holds the drone.
//! - [`mix`]: the inverse of the moment equations, from total thrust and moments to the four
//!   rotor commands.

pub(crate) mod dynamics;
pub(crate) mod mixer;
pub(crate) mod params;

pub use dynamics::{
    Disturbance, Quadrotor, State, derivative, rk4_step, rotor_power_w, wrap_angle,
};
pub use mixer::{mix, moments};
pub use params::{MAX_TWR, MIN_TWR, Params};

/// The paper's sampling time and our physics step, s.
pub const DT_S: f64 = 0.01;
