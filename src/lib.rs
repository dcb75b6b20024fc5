//! drone_buildings: a quadrotor flying between buildings.
//!
//! The Rust core of the `DroneBuildings-v0` Gymnasium environment: the corrected quadrotor
//! model of the paper (`model`), the building world and scenarios (`world`), the environment
//! (`env`), the path planners (`plan`) and the PID controller (`control`). The Python
//! bindings live in `python`, behind the `python` feature.

pub mod error;
pub mod model;
pub mod world;
pub mod env;
pub mod plan;
pub mod control;

#[doc(hidden)]
pub mod fuzz_targets;

#[cfg(feature = "python")]
mod python;

pub use error::{Error, Result};
