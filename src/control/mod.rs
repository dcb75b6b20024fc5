//! The flight-path equations and the six-PID controller (the paper's section 3.2 and the
//! flight results of section 4).
//!
//! - [`trajectory`]: the flight path from a plan, the paper's Eqs. 30-34: Region I vertical
//!   take-off `z = 0.5 t`, then a C2-smooth curve through the waypoints at the cruise
//!   altitude, timed at a cruise speed; its corridor is checked against the buildings and
//!   repaired; [`Trajectory::equations`] gives the per-region polynomials.
//! - [`pid`]: one discrete PID loop, Eq. 25, positional (default) and the paper's literal
//!   incremental form.
//! - [`controller`]: six loops (x, y, z, roll, pitch, yaw), desired roll and pitch from the
//!   x and y loops (Eqs. 28-29, exact form, with Eq. 2 corrected), collective thrust with tilt
//!   compensation, the plus-frame mixer with rotor limits; the attitude and velocity
//!   interfaces the env's `action_type`s use.
//! - [`tuning`]: chaotic PSO (Eqs. 26-27 on the CPSO of Eqs. 13-17) over the 18 gains in
//!   Table 6's box against tracking MSE, offline and online.
//! - [`pilot`]: the same controller and metrics, stepped by the env's observations (the
//!   baseline policy).
//! - [`flight`]: the closed-loop flight at 100 Hz with collision sweeps and the metrics of the
//!   paper's Figs. 8-13 and Table 7.

pub mod controller;
pub mod flight;
pub mod pid;
pub mod pilot;
pub mod reactive;
pub mod trajectory;
pub mod tuning;

pub use controller::{
    ATTITUDE_SCALE, AttitudeController, ControlOutput, Controller, ControllerConfig, Gains, POSITION_SCALE,
    VelocityController, attitude_from_accel, mix_limited,
};
pub use flight::{Contact, FlightLog, FlightMetrics, FlightRecorder, FlyOptions, fly};
pub use pid::{LoopGains, Pid, PidForm};
pub use pilot::Pilot;
pub use trajectory::{Reference, RegionEquation, Trajectory, TrajectoryConfig};
pub use tuning::{OnlineTuning, TuneOptions, TuneResult, tune_pid};
