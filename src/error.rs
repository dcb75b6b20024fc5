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
    /// An env argument (or one of its keys) set to a value it does not allow: the argument's
    /// name, what it allows, and the message (Python: a `ConfigError` with `.argument` and
    /// `.allowed`).
    /// Boxed, as [`Error::Io`]: every `Result` of the core carries an `Error`, and the
    /// common variants are one `String`, so the rare structured ones keep it that small.
    #[error("invalid configuration: {}", .0.message)]
    Argument(Box<ArgumentError>),
    /// An action of the wrong shape or with non-finite values.
    #[error("invalid action: {0}")]
    Action(String),
    /// A call made in a state that does not allow it (step before reset, ...).
    #[error("{0}")]
    State(String),
    /// A planner that could not produce a path (unreachable target, ...).
    #[error("planning failed: {0}")]
    Plan(String),
    /// Reading a file failed: its path, the OS error number where there is one, and the
    /// message (Python: a `FileError`, an `OSError` with `.errno` and `.filename`).
    #[error("I/O error: {}", .0.message)]
    Io(Box<IoError>),
}

/// What [`Error::Argument`] carries.
#[derive(Debug, Clone, PartialEq)]
pub struct ArgumentError {
    /// The env argument at fault.
    pub argument: String,
    /// What it allows.
    pub allowed: String,
    /// The message: the argument, the value and what is allowed.
    pub message: String,
}

/// What [`Error::Io`] carries.
#[derive(Debug, Clone, PartialEq)]
pub struct IoError {
    /// The file.
    pub path: String,
    /// The OS's error number, where there is one.
    pub errno: Option<i32>,
    /// What could not be done, and the OS's reason.
    pub message: String,
}

impl Error {
    /// A configuration error raised while reading argument `argument` (which allows
    /// `allowed`) becomes an [`Error::Argument`] naming it; an error that already names one, or
    /// of another kind, is returned as it is.
    pub fn for_argument(self, argument: &str, allowed: impl FnOnce() -> String) -> Error {
        match self {
            Error::Config(message) => Error::Argument(Box::new(ArgumentError {
                argument: argument.to_string(),
                allowed: allowed(),
                message,
            })),
            e => e,
        }
    }
}

/// An I/O error on `path`, its message `what` (what could not be done) with the OS's reason.
pub(crate) fn io_err(path: &str, e: &std::io::Error, what: String) -> Error {
    Error::Io(Box::new(IoError {
        path: path.to_string(),
        errno: e.raw_os_error(),
        message: what,
    }))
}

/// The core's result type.
pub type Result<T> = std::result::Result<T, Error>;

/// Shorthand for a configuration error.
pub(crate) fn config_err(msg: impl Into<String>) -> Error {
    Error::Config(msg.into())
}

#[cfg(test)]
mod tests {
    #[test]
    fn errors_stay_one_string_wide() {
        // the hot paths return Result<_, Error>: the structured variants are boxed so that an
        // Error is no larger than a String and its tag
        assert!(std::mem::size_of::<super::Error>() <= 32);
    }
}
