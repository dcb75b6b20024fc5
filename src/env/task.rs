//! Tasks that teach (docs/learning.md): where an episode starts (on the ground or in the air at
//! cruise altitude), where its target lies (the scenario's, or at a distance along the exact
//! shortest path, fixed or drawn from a range), how the reward measures progress (straight line
//! or along the exact shortest path), and the frame of velocity actions. Each is an env argument
//! of `src/env/arguments.rs`, off by default; `start` and `target_distance` can also change per
//! episode (`reset(options=...)`) or for every later episode ([`Env::set_task`](super::Env::set_task),
//! what a curriculum calls).

use crate::error::{Result, config_err};

/// Clearance of the path along which `target_distance` places the target, m: the planners'.
pub const TASK_PATH_CLEARANCE_M: f64 = 2.0;
/// Longest target distance, m.
pub const MAX_TARGET_DISTANCE_M: f64 = 1.0e6;
/// Progress (m) that resets the stall timer: the distance to the target must drop this far
/// below its best so far within `stall_s`.
pub const STALL_PROGRESS_M: f64 = 1.0;
/// Distance within which the clearance term counts, m (the planners' clearance).
pub const CLEARANCE_TERM_M: f64 = 2.0;

/// Where an episode starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum StartKind {
    /// At the scenario's start, on the ground (the paper's take-off).
    Ground,
    /// Above the scenario's start at cruise altitude, level and at rest.
    Air,
}

impl StartKind {
    pub const NAMES: [&'static str; 2] = ["ground", "air"];

    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "ground" => Ok(StartKind::Ground),
            "air" => Ok(StartKind::Air),
            _ => Err(config_err(format!(
                "start = {s:?}; allowed: \"ground\" or \"air\""
            ))),
        }
    }

    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
}

/// How the reward measures progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ProgressKind {
    /// Metres closer to the target in a straight line (the default).
    Euclidean,
    /// Metres closer along the exact shortest path among the buildings (in the plane, with the
    /// altitude difference: `sqrt(path^2 + dz^2)`), `world::Geodesic`.
    Path,
}

impl ProgressKind {
    pub const NAMES: [&'static str; 2] = ["euclidean", "path"];

    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "euclidean" => Ok(ProgressKind::Euclidean),
            "path" => Ok(ProgressKind::Path),
            _ => Err(config_err(format!(
                "progress = {s:?}; allowed: \"euclidean\" or \"path\""
            ))),
        }
    }

    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
}

/// The frame of `velocity` actions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum VelocityFrame {
    /// World x, y (the default).
    World,
    /// The drone's heading frame: `a_0` forward, `a_1` left (the frame of the lidar rays).
    Body,
    /// World x, y with the yaw rate held at 0 (`a_3` ignored): the heading stays at its start.
    YawHold,
}

impl VelocityFrame {
    pub const NAMES: [&'static str; 3] = ["world", "body", "yaw_hold"];

    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "world" => Ok(VelocityFrame::World),
            "body" => Ok(VelocityFrame::Body),
            "yaw_hold" => Ok(VelocityFrame::YawHold),
            _ => Err(config_err(format!(
                "velocity_frame = {s:?}; allowed: \"world\", \"body\" or \"yaw_hold\""
            ))),
        }
    }

    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
}

/// An episode's start and target choice.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Task {
    pub start: StartKind,
    /// The target at this distance along the exact shortest path (2 m clearance) from the
    /// start, drawn uniformly in `[low, high]` m; `None`: the scenario's target.
    pub target_distance_m: Option<(f64, f64)>,
}

impl Default for Task {
    fn default() -> Self {
        Task {
            start: StartKind::Ground,
            target_distance_m: None,
        }
    }
}

impl Task {
    /// Checks the distance range: `0 < low <= high <= 1e6` m, finite.
    pub fn validate(&self) -> Result<()> {
        if let Some((lo, hi)) = self.target_distance_m
            && !(lo.is_finite()
                && hi.is_finite()
                && lo > 0.0
                && lo <= hi
                && hi <= MAX_TARGET_DISTANCE_M)
        {
            return Err(config_err(format!(
                "target_distance = ({lo}, {hi}) must be a distance, or a range (low, high), with 0 < low <= high <= {MAX_TARGET_DISTANCE_M:e} m"
            )));
        }
        Ok(())
    }

    /// Checks the distance against a fixed scenario's shortest path (`length_m`): the lowest
    /// distance must lie on it.
    pub fn check_path(&self, length_m: f64, scenario: &str) -> Result<()> {
        if let Some((lo, _)) = self.target_distance_m
            && lo > length_m
        {
            return Err(config_err(format!(
                "target_distance {lo} m is beyond the shortest path of {scenario:?} ({length_m:.2} m at {TASK_PATH_CLEARANCE_M} m clearance); allowed: up to {length_m:.2} m"
            )));
        }
        Ok(())
    }
}
