//! The one termination rule: what ends an episode (success, a contact, leaving the bounds) and
//! when it is cut short (the time limit). The env asks it after every physics step; the
//! baseline's offline flight (`crate::baseline::fly`) asks the same [`Termination`] for
//! contacts every step and for success at its end, so both judge a flight alike.

use nalgebra::Vector3;

use crate::world::{Bounds, Nearby, Scenario, World};

/// Height above the ground after which the drone counts as airborne: touching the ground
/// after that ends the episode, m.
pub const TAKEOFF_HEIGHT_M: f64 = 0.2;

/// The default success radius, m.
pub const DEFAULT_SUCCESS_RADIUS_M: f64 = 1.0;

/// What ended an episode badly.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Collision {
    /// Contact with the building of this index.
    Building(usize),
    /// Touched the ground after take-off.
    Ground,
    /// Left the bounds.
    OutOfBounds,
    /// Contact with the drone of this index in a fleet ([`crate::env::Fleet`]; the
    /// single-drone rule never gives it).
    Drone(usize),
}

impl Collision {
    /// The name given in `info["collision"]`: `"building 3"`, `"ground"`, `"out_of_bounds"`, `"drone 2"`.
    pub fn describe(&self) -> String {
        match self {
            Collision::Building(k) => format!("building {k}"),
            Collision::Ground => "ground".to_string(),
            Collision::OutOfBounds => "out_of_bounds".to_string(),
            Collision::Drone(k) => format!("drone {k}"),
        }
    }
}

/// How a physics step ended the episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    /// The target was reached.
    Success,
    /// A contact or leaving the bounds.
    Collision(Collision),
}

/// Whether a drone at height `z_m` is airborne (above [`TAKEOFF_HEIGHT_M`]).
#[inline]
pub fn airborne(z_m: f64) -> bool {
    z_m > TAKEOFF_HEIGHT_M
}

/// The rule for one scenario: its world, bounds, target and the success radius.
#[derive(Debug, Clone, Copy)]
pub struct Termination<'a> {
    pub world: &'a World,
    pub bounds: &'a Bounds,
    pub target: Vector3<f64>,
    pub success_radius_m: f64,
}

impl<'a> Termination<'a> {
    pub fn new(world: &'a World, scenario: &'a Scenario, success_radius_m: f64) -> Self {
        Termination {
            world,
            bounds: &scenario.bounds,
            target: Vector3::from(scenario.target),
            success_radius_m,
        }
    }

    /// A contact during the physics step from `before` to `after`, checked in this order: a
    /// building met by the swept ball, the ground after take-off (`took_off`), leaving the
    /// bounds.
    #[inline]
    pub fn contact(
        &self,
        before: Vector3<f64>,
        after: Vector3<f64>,
        touched_ground: bool,
        took_off: bool,
        nearby: &mut Nearby,
    ) -> Option<Collision> {
        if let Some(hit) = self
            .world
            .sweep_ball_near(before.into(), after.into(), nearby)
        {
            return Some(Collision::Building(hit.building));
        }
        if touched_ground && took_off {
            return Some(Collision::Ground);
        }
        if !self.bounds.contains(after.into()) {
            return Some(Collision::OutOfBounds);
        }
        None
    }

    /// Whether a drone at `pos` has reached the target.
    #[inline]
    pub fn reached(&self, pos: Vector3<f64>) -> bool {
        (pos - self.target).norm() <= self.success_radius_m
    }

    /// What ends the episode after the physics step from `before` to `after`: a contact first,
    /// then success.
    #[inline]
    pub fn check(
        &self,
        before: Vector3<f64>,
        after: Vector3<f64>,
        touched_ground: bool,
        took_off: bool,
        nearby: &mut Nearby,
    ) -> Option<Ending> {
        if let Some(c) = self.contact(before, after, touched_ground, took_off, nearby) {
            return Some(Ending::Collision(c));
        }
        self.reached(after).then_some(Ending::Success)
    }
}

/// The time limit in agent steps: `max_episode_s`, or by default `1.5 * straight line /
/// (1 m/s) + cruise altitude / (0.5 m/s) + 60 s`, long enough for the baseline at 1 m/s.
pub fn time_limit_steps(scenario: &Scenario, max_episode_s: Option<f64>, control_hz: u32) -> u64 {
    time_limit_steps_for(
        scenario.straight_line_m(),
        scenario.cruise_altitude_m,
        max_episode_s,
        control_hz,
    )
}

/// [`time_limit_steps`] for a straight line and a cruise altitude, m.
pub fn time_limit_steps_for(
    straight_line_m: f64,
    cruise_altitude_m: f64,
    max_episode_s: Option<f64>,
    control_hz: u32,
) -> u64 {
    let secs =
        max_episode_s.unwrap_or_else(|| 1.5 * straight_line_m + cruise_altitude_m / 0.5 + 60.0);
    ((secs * control_hz as f64).ceil() as u64).max(1)
}

/// Truncation: the episode time limit.
#[inline]
pub fn truncated(steps: u64, max_steps: u64) -> bool {
    steps >= max_steps
}
