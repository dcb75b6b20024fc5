//! Layer 3, the environment (uses `model` and `world`; used by `baseline` and the bindings):
//! the configuration, declared once ([`EnvConfig`]); the observation's layout and the
//! action's mapping, each in one place; the onboard loops that `attitude` and `velocity`
//! actions run; the one termination rule; the single env's reset / step and the batch; the fleet of drones in one world; the
//! realism options; snapshots for pickle. See docs/architecture.md.

pub mod action;
pub(crate) mod arguments;
pub(crate) mod batch;
pub(crate) mod config;
pub mod fleet;
pub(crate) mod fleet_batch;
pub mod observation;
pub(crate) mod onboard;
pub(crate) mod realism;
pub(crate) mod sensors;
pub(crate) mod single;
pub mod task;
pub(crate) mod termination;
pub(crate) mod value;

pub use action::{ACTION_LEN, ActionType, MAX_TILT_RAD, MAX_VELOCITY_MPS, MAX_YAW_RATE_RPS};
pub use arguments::{
    ARGUMENTS, Argument, DefaultValue, Key, Kind, MAX_EPISODE_S, MAX_LIDAR_RANGE_M, MAX_LIDAR_RAYS,
    MAX_REWARD_TERM, MIN_LIDAR_RANGE_M, PHYSICS_HZ, RENDER_VIEWS, Scalar,
};
pub use batch::{Autoreset, MAX_ENVS, Row, VEC_SNAPSHOT_TAG, VecEnv};
pub use config::{
    EnvArguments, EnvConfig, ScenarioChoice, TASK_KEYS, check_task_on, distance_range, key_default,
    task_from_options,
};
pub use fleet::{
    DEFAULT_SEPARATION_M, FLEET_STATE_LEN, Fleet, MAX_DRONES, MAX_SEPARATION_WEIGHT,
    MIN_MISSION_SEPARATION_M, MISSION_CLEARANCE_M, Mission, Missions, NEIGHBOUR_LEN,
    check_missions, draw_missions, swept_min_distance,
};
pub use fleet_batch::FleetBatch;
pub use observation::{
    EGO_STATE_LEN, ObservationKind, ObservationLayout, STATE_LEN, Slice, SliceInfo,
};
pub use onboard::{
    ATTITUDE_SCALE, AttitudeController, AttitudeLoops, ControlOutput, ControllerConfig, Gains,
    LoopGains, POSITION_SCALE, Pid, PidForm, VelocityController, attitude_from_accel, mix_limited,
};
pub use realism::{DEFAULT_DRAG_LINEAR, Realism, RealismState};
pub use sensors::{
    DEFAULT_RING_RAYS, DepthCamera, LidarRings, MAX_RING_RAYS, MAX_RINGS, RingFrame,
};
pub use single::{
    Env, MAX_POOL_ENTRIES, MAX_SNAPSHOT_BYTES, SNAPSHOT_TAG, ScenarioPool, ScenarioSource,
    StepOutcome,
};
pub use task::{ProgressKind, StartKind, Task, VelocityFrame};
pub use termination::{
    Collision, DEFAULT_SUCCESS_RADIUS_M, Ending, TAKEOFF_HEIGHT_M, Termination, airborne,
    time_limit_steps, time_limit_steps_for, truncated,
};
pub use value::Value;
