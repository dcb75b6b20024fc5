//! The registry of the baselines: every [`BaselineKind`], by name. A new baseline adds its row
//! to [`BASELINES`] (its kind is declared in its own file, beside its pilot).

use super::contract::{BaselineKind, BaselinePilot, Options};
use crate::env::{Env, Value};
use crate::error::{Result, config_err};

/// Every baseline, in the order the help lists them. A new baseline adds its row here.
pub const BASELINES: &[BaselineKind] = &[super::pilot::PID_KIND, super::sensed::SENSED_KIND];

/// The row of [`BASELINES`] named `name`, or the error naming the allowed ones.
pub fn baseline_kind(name: &str) -> Result<&'static BaselineKind> {
    BASELINES.iter().find(|k| k.name == name).ok_or_else(|| {
        let names: Vec<&str> = BASELINES.iter().map(|k| k.name).collect();
        config_err(format!(
            "unknown baseline {name:?}; allowed: {}",
            names.join(", ")
        ))
    })
}

/// The baseline `name` with options `given`, for the episode `env` has just been reset to.
pub fn build_baseline(
    name: &str,
    env: &Env,
    given: &[(String, Value)],
) -> Result<Box<dyn BaselinePilot>> {
    let kind = baseline_kind(name)?;
    (kind.build)(env, &Options::new(kind, given)?)
}
