//! The environment (DESIGN.md section 4): configuration ([`config`]) and the single
//! environment's reset / step ([`single`]).

pub mod config;
pub mod single;

pub use config::{ActionType, EnvConfig};
pub use single::{Collision, Env, ScenarioSource, StepOutcome};
