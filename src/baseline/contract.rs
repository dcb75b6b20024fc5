//! The one contract of the baseline pilots: what the env's loop (and the one Python binding of
//! every pilot, `src/python/pilots.rs`) asks of a pilot, whatever it knows of the map.
//!
//! A pilot is made for one mission, then stepped once per env step: [`BaselinePilot::act`]
//! on each observation (the env's flat `state` observation, lidar ranges after it) answers
//! with rotor commands, [`BaselinePilot::finish`] on the last one closes the flight and gives
//! its metrics. A new baseline implements this trait in its own file and is bound by the same
//! class; only its constructor and what it alone has (a sensed pilot's map, say) are its own.

use std::any::Any;

use super::estimator::Estimator;
use super::flight::{FlightLog, FlightMetrics};
use super::pilot::Pilot;
use super::sensed::ReactivePilot;
use super::trajectory::Reference;
use crate::env::{ControlOutput, ObservationLayout};
use crate::error::Result;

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

/// The full-knowledge pilot reads the state slices of the observation (its trajectory was
/// planned on the whole map; it reads no lidar).
impl BaselinePilot for Pilot {
    fn act(&mut self, obs: &[f32]) -> Result<ControlOutput> {
        let (s, _, _) = ObservationLayout::new(0).read(obs)?;
        Ok(Pilot::act(self, &s))
    }

    fn finish(&mut self, obs: &[f32], contact: bool) -> Result<FlightMetrics> {
        let (s, _, _) = ObservationLayout::new(0).read(obs)?;
        Ok(Pilot::finish(self, &s, contact))
    }

    fn metrics(&self, contact: bool) -> FlightMetrics {
        Pilot::metrics(self, contact)
    }

    fn log(&self) -> &FlightLog {
        Pilot::log(self)
    }

    fn reference(&self) -> Reference {
        self.trajectory().sample(self.time_s())
    }

    fn time_s(&self) -> f64 {
        Pilot::time_s(self)
    }

    fn estimator(&self) -> Option<&Estimator> {
        Pilot::estimator(self)
    }

    fn as_any(&self) -> &dyn Any {
        self
    }
}

/// The sensed pilot reads the state slices and its lidar rays.
impl BaselinePilot for ReactivePilot {
    fn act(&mut self, obs: &[f32]) -> Result<ControlOutput> {
        ReactivePilot::act(self, obs)
    }

    fn finish(&mut self, obs: &[f32], contact: bool) -> Result<FlightMetrics> {
        ReactivePilot::finish(self, obs, contact)
    }

    fn metrics(&self, contact: bool) -> FlightMetrics {
        ReactivePilot::metrics(self, contact)
    }

    fn log(&self) -> &FlightLog {
        ReactivePilot::log(self)
    }

    fn reference(&self) -> Reference {
        ReactivePilot::reference(self)
    }

    fn time_s(&self) -> f64 {
        ReactivePilot::time_s(self)
    }

    fn estimator(&self) -> Option<&Estimator> {
        ReactivePilot::estimator(self)
    }

    fn as_any(&self) -> &dyn Any {
        self
    }
}
