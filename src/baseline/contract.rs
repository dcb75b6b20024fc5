//! The one contract of the baseline pilots: what the env's loop (and the one Python binding of
//! every pilot, `src/python/pilots.rs`) asks of a pilot, whatever it knows of the map.
//!
//! A pilot is made for one mission, then stepped once per env step: [`BaselinePilot::act`]
//! on each observation (the env's flat `state` observation, lidar ranges after it) answers
//! with rotor commands, [`BaselinePilot::finish`] on the last one closes the flight and gives
//! its metrics.
//!
//! Every baseline is a [`BaselineKind`]: its name, its options with their defaults, and how it
//! is built from the env it is about to fly ([`BaselineKind::build`]); the registry
//! (`super::registry::BASELINES`) lists them. The one binding (`Pilot.build(kind, env,
//! **options)`), the harness's `baseline:<kind>` policies and the command line read that
//! table, so a new baseline is its own file (the pilot, its `impl BaselinePilot` and its
//! `BaselineKind`), one row of the registry and its tests (docs/architecture.md, "A new
//! policy").

use std::any::Any;

use super::estimator::Estimator;
use super::flight::{FlightLog, FlightMetrics};
use super::trajectory::Reference;
use crate::env::{ControlOutput, DefaultValue, Env, Value};
use crate::error::{Error, Result, config_err};

/// A baseline pilot, stepped by the env's observations.
pub trait BaselinePilot: Any + Send + Sync + std::fmt::Debug {
    /// The rotor commands for observation `obs` at the pilot's current time; records the step
    /// that led to it. A malformed observation is an error that changes nothing.
    fn act(&mut self, obs: &[f32]) -> Result<ControlOutput>;

    /// Records the final observation (after the last action) and returns the flight's metrics.
    fn finish(&mut self, obs: &[f32], contact: bool) -> Result<FlightMetrics>;

    /// The metrics so far.
    fn metrics(&self, contact: bool) -> FlightMetrics;

    /// The per-step log (empty when not recording).
    fn log(&self) -> &FlightLog;

    /// The reference (position, velocity, acceleration) the next `act` tracks.
    fn reference(&self) -> Reference;

    /// Time of the next action, s.
    fn time_s(&self) -> f64;

    /// The state estimator between the observation and the loops, if any.
    fn estimator(&self) -> Option<&Estimator>;

    /// Largest tracking error after take-off so far, m.
    fn max_tracking_error_m(&self) -> f64 {
        self.log().metrics.max_tracking_error_m
    }

    /// The pilot as `Any`, for what only its own kind has.
    fn as_any(&self) -> &dyn Any;
}

/// One option of a baseline kind: its name, default (which also gives its type: an integer, a
/// number or a name) and help.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaselineOption {
    pub name: &'static str,
    pub default: DefaultValue,
    pub help: &'static str,
}

/// The options a planner-and-PID baseline shares: the planner, the cruise speed, the planner's
/// seed and budget, its clearance, and whether to keep the per-step log.
pub(crate) mod planner_options {
    use super::BaselineOption;
    use crate::baseline::plan::PlanOptions;
    use crate::env::DefaultValue;

    pub const ALGORITHM: BaselineOption = BaselineOption {
        name: "algorithm",
        default: DefaultValue::Str("hybrid"),
        help: "the planner (planning.ALGORITHMS)",
    };
    pub const SPEED: BaselineOption = BaselineOption {
        name: "speed",
        default: DefaultValue::Number(1.0),
        help: "cruise speed, m/s, in (0, 20]",
    };
    pub const SEED: BaselineOption = BaselineOption {
        name: "seed",
        default: DefaultValue::Int(0),
        help: "the planner's seed",
    };
    pub const ITERATIONS: BaselineOption = BaselineOption {
        name: "iterations",
        default: DefaultValue::Int(PlanOptions::DEFAULT.iterations as i64),
        help: "the planner's iterations",
    };
    pub const POPULATION: BaselineOption = BaselineOption {
        name: "population",
        default: DefaultValue::Int(PlanOptions::DEFAULT.population as i64),
        help: "the planner's population",
    };
    pub const CLEARANCE: BaselineOption = BaselineOption {
        name: "clearance",
        default: DefaultValue::Number(PlanOptions::DEFAULT.clearance_m),
        help: "the clearance each plan keeps from the buildings (a sensed pilot's first try), m",
    };
    pub const RECORD: BaselineOption = BaselineOption {
        name: "record",
        default: DefaultValue::Int(1),
        help: "keep the per-step log",
    };
}

/// A baseline that can be flown by name.
#[derive(Debug, Clone, Copy)]
pub struct BaselineKind {
    pub name: &'static str,
    /// What it is and what it knows, one sentence.
    pub help: &'static str,
    pub options: &'static [BaselineOption],
    /// The pilot for the episode `env` has just been reset to (its first observation, its
    /// scenario, configuration and episode realism). A kind that knows only what it senses
    /// reads the observation and the mission (flight volume, lidar), never the buildings.
    pub build: fn(&Env, &Options<'_>) -> Result<Box<dyn BaselinePilot>>,
}

/// The options given to a kind, by name; an option not given is its default.
#[derive(Debug, Clone, Copy)]
pub struct Options<'a> {
    kind: &'static BaselineKind,
    given: &'a [(String, Value)],
}

impl<'a> Options<'a> {
    /// The options of `kind`; a name it does not declare is refused with the ones it does.
    pub fn new(kind: &'static BaselineKind, given: &'a [(String, Value)]) -> Result<Self> {
        for (name, _) in given {
            if !kind.options.iter().any(|o| o.name == name) {
                let names: Vec<&str> = kind.options.iter().map(|o| o.name).collect();
                return Err(config_err(format!(
                    "unknown option {name:?} of baseline {:?}; allowed: {}",
                    kind.name,
                    names.join(", ")
                )));
            }
        }
        Ok(Options { kind, given })
    }

    fn declared(&self, name: &str) -> &'static BaselineOption {
        self.kind
            .options
            .iter()
            .find(|o| o.name == name)
            .unwrap_or_else(|| panic!("baseline {} declares no option {name}", self.kind.name))
    }

    fn given(&self, name: &str) -> Option<&'a Value> {
        self.given
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v)
    }

    fn refuse(&self, name: &str, v: &Value, what: &str) -> Error {
        config_err(format!(
            "option {name} = {v} of baseline {:?} must be {what}",
            self.kind.name
        ))
    }

    /// A finite number (an integer is one).
    pub fn number(&self, name: &str) -> Result<f64> {
        match (self.given(name), self.declared(name).default) {
            (Some(v), _) => match v.number() {
                Some(x) if x.is_finite() => Ok(x),
                _ => Err(self.refuse(name, v, "a finite number")),
            },
            (None, DefaultValue::Number(x)) => Ok(x),
            (None, DefaultValue::Int(i)) => Ok(i as f64),
            (None, d) => panic!("option {name} has the default {d:?}, not a number"),
        }
    }

    /// A non-negative integer.
    pub fn count(&self, name: &str) -> Result<u64> {
        match (self.given(name), self.declared(name).default) {
            (Some(v), _) => match v {
                Value::Int(i) => {
                    u64::try_from(*i).map_err(|_| self.refuse(name, v, "an integer from 0"))
                }
                _ => Err(self.refuse(name, v, "an integer from 0")),
            },
            (None, DefaultValue::Int(i)) => Ok(i as u64),
            (None, d) => panic!("option {name} has the default {d:?}, not an integer"),
        }
    }

    /// A name.
    pub fn text(&self, name: &str) -> Result<String> {
        match (self.given(name), self.declared(name).default) {
            (Some(Value::Str(s)), _) => Ok(s.clone()),
            (Some(v), _) => Err(self.refuse(name, v, "a string")),
            (None, DefaultValue::Str(s)) => Ok(s.to_string()),
            (None, d) => panic!("option {name} has the default {d:?}, not a name"),
        }
    }

    /// A flag (`True` / `False`); its default is `Int(0)` or `Int(1)`.
    pub fn flag(&self, name: &str) -> Result<bool> {
        match (self.given(name), self.declared(name).default) {
            (Some(Value::Bool(b)), _) => Ok(*b),
            (Some(v), _) => Err(self.refuse(name, v, "True or False")),
            (None, DefaultValue::Int(i)) => Ok(i != 0),
            (None, d) => panic!("option {name} has the default {d:?}, not a flag"),
        }
    }
}
