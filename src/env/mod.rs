//! The environment (DESIGN.md section 4): configuration ([`config`]) and the single
//! environment's reset / step ([`single`]) and the batched environment ([`batch`]).

pub mod batch;
pub mod config;
pub mod realism;
pub mod single;

pub use batch::{Autoreset, Row, VEC_SNAPSHOT_TAG, VecEnv};
pub use config::{ActionType, EnvConfig};
pub use realism::Realism;
pub use single::{Collision, Env, MAX_SNAPSHOT_BYTES, SNAPSHOT_TAG, ScenarioSource, StepOutcome};
