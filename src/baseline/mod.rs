//! Layer 4, the paper's method as baseline policies (uses `model`, `world` and `env`; used by
//! the bindings): the planners, the flight-path equations, the six-PID tracking controller on
//! the env's onboard loops, chaotic-PSO gain tuning, the offline closed-loop flight, and the
//! full-knowledge and sensed-knowledge pilots that fly through the env as an agent does.
//!
//! - [`plan`]: path planning in the plane of flight (the paper's section 3.1): the
//!   metaheuristics cpso (Eqs. 13-17), firefly (Eqs. 18-20), bees (Eq. 21, Table 4) and their
//!   hybrid B-CPSO-FF (Eqs. 22-24), the path cost (Eq. 12 plus a penalty), repair and polish;
//!   the exact reference is `crate::world::shortest_path`.
//! - [`Trajectory`]: the flight path from a plan, the paper's Eqs. 30-34: Region I vertical
//!   take-off `z = 0.5 t`, then a C2-smooth curve through the waypoints at the cruise
//!   altitude, timed at a cruise speed; its corridor is checked against the buildings and
//!   repaired; [`Trajectory::equations`] gives the per-region polynomials.
//! - [`Controller`]: the six-PID tracking controller (x, y, z position loops on the env's
//!   onboard attitude loops, Eqs. 25, 28-29).
//! - [`tune_pid`]: chaotic PSO (Eqs. 26-27 on the CPSO of Eqs. 13-17) over the 18 gains in
//!   Table 6's box against tracking MSE, offline and online.
//! - [`fly`]: the offline closed-loop flight at 100 Hz with the env's termination rule and the
//!   metrics of the paper's Figs. 8-13 and Table 7.
//! - [`Pilot`]: the full-knowledge pilot, stepped by the env's observations.
//! - [`Estimator`]: the pilot's Kalman filter on the observation and its disturbance observer.
//! - [`ReactivePilot`]: the sensed-knowledge pilot, which knows only what its lidar has seen.
//! - [`BaselinePilot`]: the one contract both pilots implement (act on the observation,
//!   finish, metrics, log, reference), through which the env's loop and the bindings fly them;
//!   [`BASELINES`]: every baseline by name, with its options and how it is built from the env.
//! - [`FleetPilot`]: the deconflicting fleet baseline, prioritised planning in space and time
//!   (Erdmann and Lozano-Perez 1987; Silver 2005; Cap et al. 2015): every drone's exact path
//!   and a start delay keeping a separation from the drones before it ([`plan_fleet`]), flown
//!   by one PID pilot a drone through the fleet ([`fly_fleet`]).

pub mod plan;

pub(crate) mod contract;
pub(crate) mod deconflict;
pub(crate) mod estimator;
pub(crate) mod flight;
pub(crate) mod pilot;
pub(crate) mod quintic;
pub(crate) mod registry;
pub(crate) mod sensed;
pub(crate) mod tracking;
pub(crate) mod trajectory;
pub(crate) mod tuning;

pub use contract::{BaselineKind, BaselineOption, BaselinePilot, Options};
pub use deconflict::{
    DEFAULT_DELAY_STEP_S, DEFAULT_FLEET_CLEARANCE_M, DeconflictConfig, DronePlan, DroneRecord,
    FleetFlight, FleetPilot, FleetPlan, MAX_DELAY_STEP_S, MAX_FLEET_SEPARATION_M, TOUCH_DISTANCE_M,
    fly_fleet, plan_fleet, plan_pair_separation_m,
};
pub use estimator::{AxisFilter, Estimator, EstimatorConfig, MEAS_FLOOR, SensorNoise};
pub use flight::{Contact, FlightLog, FlightMetrics, FlightRecorder, FlyOptions, fly};
pub use pilot::Pilot;
pub use registry::{BASELINES, baseline_kind, build_baseline};
pub use sensed::{
    DEFAULT_LOOKAHEAD_M, FREE_AHEAD_M, GOVERNOR_LAG_S, REPLAN_BUDGET_S, RETRY_S, ReactiveConfig,
    ReactivePilot, Replan, SETTLE_S, STALL_S, STOP_MARGIN_M, sensed_ramp_mps2, thread_cpu_s,
};
pub use tracking::Controller;
pub use trajectory::{Reference, RegionEquation, Trajectory, TrajectoryConfig};
pub use tuning::{OnlineTuning, TuneOptions, TuneResult, tune_pid};
