//! The one error type of the core. No pyo3 here: `src/python/error.rs` maps it.

use thiserror::Error;

/// Everything that can go wrong in the core, each variant saying what was wrong and what
/// is allowed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// A scenario that cannot be flown: bad numbers, a start inside a building, ...
    #[error("invalid scenario: {0}")]
    Scenario(String),
    /// A scenario file or text that is not valid TOML or has unknown / missing keys.
    #[error("invalid scenario TOML: {0}")]
    Toml(String),
    /// A configuration value outside its allowed range.
    #[error("invalid configuration: {0}")]
    Config(String),
    /// An action of the wrong shape or with non-finite values.
    #[error("invalid action: {0}")]
    Action(String),
    /// A call made in a state that does not allow it (step before reset, ...).
    #[error("{0}")]
    State(String),
    /// A planner that could not produce a path (unreachable target, ...).
    #[error("planning failed: {0}")]
    Plan(String),
    /// Reading a file failed.
    #[error("I/O error: {0}")]
    Io(String),
}

/// The core's result type.
pub type Result<T> = std::result::Result<T, Error>;

/// Shorthand for a configuration error.
pub(crate) fn config_err(msg: impl Into<String>) -> Error {
    Error::Config(msg.into())
}
