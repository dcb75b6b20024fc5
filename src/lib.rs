//! drone_buildings: a quadrotor flying between buildings.
//!
//! The Rust core of the `DroneBuildings-v0` Gymnasium environment, in layers, each using only
//! those before it (docs/architecture.md; `tests/test_architecture.py` checks the order):
//!
//! 1. [`model`]: the quadrotor (parameters, dynamics, RK4, mixer), the source paper's Eqs. 1-11
//!    corrected (docs/model.md).
//! 2. [`world`]: scenarios, procedural cities, geometry, the exact shortest path, the collision
//!    world and the range sensor.
//! 3. [`env`](mod@env): the environment: configuration, observation, action, onboard loops, the
//!    termination rule, single and batched envs, realism, snapshots.
//! 4. [`baseline`]: the paper's method as policies: planners, flight path, six-PID tracking,
//!    gain tuning, the full- and sensed-knowledge pilots.
//!
//! Beside them, [`render`] draws the 3-D views of a flight (a small software rasterizer,
//! docs/rendering.md).
//!
//! The Python bindings live in a private `python` module behind the `python` feature. The
//! [`prelude`] holds what most users of the crate need.

mod error;

pub mod baseline;
pub mod env;
pub mod model;
pub mod render;
pub mod world;

#[doc(hidden)]
pub mod fuzz_targets;

#[cfg(feature = "python")]
mod python;

pub use error::{ArgumentError, Error, IoError, Result};

/// The names most programs need: a scenario, an env (single or batched), its configuration,
/// and the planner.
pub mod prelude {
    pub use crate::baseline::plan::{Algorithm, PlanOptions, PlanResult, plan};
    pub use crate::env::{
        ActionType, Autoreset, Env, EnvConfig, Realism, ScenarioSource, StepOutcome, VecEnv,
    };
    pub use crate::model::{DT_S, Params, Quadrotor, State};
    pub use crate::world::{Bounds, Building, CityParams, Scenario, World};
    pub use crate::{Error, Result};
}
