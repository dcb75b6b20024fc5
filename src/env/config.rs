//! Environment configuration: plain data with units and defaults, validated when built.
//!
//! Every keyword argument of the env is declared once, in [`ARGUMENTS`]: its name, default,
//! what it allows, unit and help. The bindings turn Python values into [`Value`]s and
//! [`EnvArguments::parse`] turns those into an [`EnvConfig`] through the table;
//! [`EnvConfig::validate`] checks every range against it. The Python package reads the table
//! (`_core.env_arguments()`) for its signatures, docstrings, README table and command-line
//! help (docs/architecture.md, "A new sensor").

use std::sync::Arc;

use super::action::ActionType;
use super::observation::{ObservationKind, ObservationLayout};
use super::realism::{Drawn, Realism, RealismDraws};
use super::sensors::{DepthCamera, LidarRings, camera_from, rings_allowed, rings_from};
use super::task::{MAX_TARGET_DISTANCE_M, ProgressKind, StartKind, Task, VelocityFrame};
use crate::error::{Error, Result, config_err};
use crate::model::{MAX_TWR, MIN_TWR, Params};
use crate::world::{BUILTIN_NAMES, CityParams, MAX_FOV_DEG, MAX_IMAGE_SIDE, Scenario};

/// Physics rate, Hz (the paper's 0.01 s sampling time).
pub const PHYSICS_HZ: u32 = 100;
/// Largest success radius, effort weight, success reward and crash penalty.
pub const MAX_REWARD_TERM: f64 = 1.0e9;

/// Shortest lidar range, m (the drone's own size is 0.23 m).
pub const MIN_LIDAR_RANGE_M: f64 = 0.1;
/// Longest lidar range, m.
pub const MAX_LIDAR_RANGE_M: f64 = 1.0e4;

/// Largest number of lidar rays.
pub const MAX_LIDAR_RAYS: usize = 360;

/// Longest episode time limit, s.
pub const MAX_EPISODE_S: f64 = 1.0e6;

/// What an argument accepts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    /// A built-in scenario name, `"random"` (a new procedural city per reset), a path to a
    /// `.toml` file, or a `Scenario`.
    Scenario,
    /// One of these names.
    Choice(&'static [&'static str]),
    /// An integer in `[min, max]`.
    Int { min: i64, max: i64 },
    /// An integer rate that divides the physics rate [`PHYSICS_HZ`].
    Rate,
    /// A finite number in `[min, max]`, or `(min, max]` when `above_min`.
    Number { min: f64, max: f64, above_min: bool },
    /// A group of options: a dict of `keys`, or a scalar as `scalar` says.
    Options {
        keys: &'static [Key],
        scalar: Scalar,
    },
    /// A finite number in `(min, max]`, or a range `(low, high)` with `min < low <= high <= max`.
    Range { min: f64, max: f64 },
    /// A finite number in `[min, max]`, or a range `(low, high)` within it drawn per episode.
    Drawn { min: f64, max: f64 },
    /// Lidar rings: a sequence of elevations, or a dict of elevations, rays and frame
    /// (super::sensors).
    Rings,
}

/// What a scalar (not a dict) means for a [`Kind::Options`] argument.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scalar {
    /// Refused: only a dict.
    Refused,
    /// A number sets these keys.
    Sets(&'static [&'static str]),
    /// A number sets every key.
    SetsAll,
    /// A vector `(x, y)` or `(x, y, z)` sets this key.
    Vector(&'static str),
}

/// One key of a [`Kind::Options`] argument: a finite number in `[min, max]` (a vector of
/// three, each in it, when `vector`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Key {
    pub name: &'static str,
    pub min: f64,
    pub max: f64,
    pub vector: bool,
    pub unit: &'static str,
    pub help: &'static str,
}

/// A default value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DefaultValue {
    None,
    Int(i64),
    Number(f64),
    Str(&'static str),
}

/// One keyword argument of the env.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Argument {
    pub name: &'static str,
    pub kind: Kind,
    /// Whether `None` is allowed (it then means the default, or off).
    pub optional: bool,
    pub default: DefaultValue,
    pub unit: &'static str,
    pub help: &'static str,
}

const fn key(name: &'static str, max: f64, unit: &'static str, help: &'static str) -> Key {
    Key {
        name,
        min: 0.0,
        max,
        vector: false,
        unit,
        help,
    }
}

const WIND_KEYS: &[Key] = &[
    Key {
        name: "velocity",
        min: -100.0,
        max: 100.0,
        vector: true,
        unit: "m/s",
        help: "steady wind (wx, wy, wz), world frame",
    },
    key(
        "gust",
        50.0,
        "m/s",
        "gust intensity: standard deviation of an Ornstein-Uhlenbeck process on x and y (half on z)",
    ),
    key(
        "gust_tau",
        1.0e4,
        "s",
        "gust correlation time (2 s when gusts are on and this is 0)",
    ),
    key(
        "speed",
        WIND_SPEED_MAX,
        "m/s",
        "a horizontal steady wind of this speed, its direction drawn uniformly per episode; not with velocity",
    ),
];
const DRAG_KEYS: &[Key] = &[
    key(
        "linear",
        100.0,
        "N s/m",
        "translational drag, force -k (v - wind)",
    ),
    key(
        "angular",
        10.0,
        "N m s/rad",
        "rotational drag, moment -k * rate",
    ),
];
const RANDOMIZE_KEYS: &[Key] = &[
    key("mass", 0.9, "", "relative spread of the mass"),
    key("inertia", 0.9, "", "of the moments of inertia"),
    key("thrust", 0.9, "", "of the thrust coefficient"),
    key("drag", 0.9, "", "of the rotor drag coefficient"),
    key("arm", 0.9, "", "of the arm length"),
];
const CITY_KEYS: &[Key] = &[
    key("size_x", 1.0e5, "m", "extent of the city along x (360)"),
    key("size_y", 1.0e5, "m", "extent along y (200)"),
    key("block_min", 1.0e5, "m", "smallest block side (20)"),
    key("block_max", 1.0e5, "m", "largest block side (45)"),
    key("street_min", 1.0e5, "m", "narrowest street, at least 6 (8)"),
    key("street_max", 1.0e5, "m", "widest street (16)"),
    key(
        "density",
        1.0,
        "",
        "probability that a block holds a building (0.7)",
    ),
    key("height_min", 1.0e5, "m", "lowest building (15)"),
    key("height_max", 1.0e5, "m", "tallest building (60)"),
    key("ceiling", 1.0e5, "m", "ceiling of the flight volume (12)"),
    key(
        "cruise_altitude",
        1.0e5,
        "m",
        "cruise and target altitude, below the ceiling (5)",
    ),
    key(
        "setback",
        1.0e5,
        "m",
        "largest setback of a building from each side of its block, below half of block_min (3)",
    ),
    key(
        "walls",
        1.0,
        "",
        "probability that the east-west street beside a block is closed by a wall square to the target line (0)",
    ),
    key(
        "turn",
        180.0,
        "deg",
        "the whole city turned about its centre by an angle drawn in [-turn, turn]; 180: any start-to-target bearing (0)",
    ),
    key(
        "shapes",
        1.0,
        "",
        "probability that a block's building is a rotated rectangle, an L, T or U, a courtyard or a row of houses rather than a box (0)",
    ),
];
const OBS_NOISE_KEYS: &[Key] = &[
    key("position", 1.0e3, "m", "position noise, standard deviation"),
    key("velocity", 1.0e3, "m/s", "velocity noise"),
    key("attitude", 10.0, "rad", "Euler angle noise"),
    key("rates", 1.0e3, "rad/s", "Euler rate noise"),
    key(
        "lidar",
        10.0,
        "",
        "range noise, fraction of the lidar range",
    ),
    key(
        "lidar_dropout",
        1.0,
        "",
        "probability that a ray returns nothing (reads 1)",
    ),
];

const CAMERA_KEYS: &[Key] = &[
    Key {
        name: "width",
        min: 1.0,
        max: MAX_IMAGE_SIDE as f64,
        vector: false,
        unit: "pixels",
        help: "image width (64)",
    },
    Key {
        name: "height",
        min: 1.0,
        max: MAX_IMAGE_SIDE as f64,
        vector: false,
        unit: "pixels",
        help: "image height (48)",
    },
    Key {
        name: "fov_deg",
        min: 0.0,
        max: MAX_FOV_DEG,
        vector: false,
        unit: "deg",
        help: "horizontal field of view, in (0, 170) (90); square pixels",
    },
    Key {
        name: "pitch_deg",
        min: -90.0,
        max: 90.0,
        vector: false,
        unit: "deg",
        help: "optical axis above the body's forward axis, negative looks down (0)",
    },
    Key {
        name: "hz",
        min: 0.0,
        max: PHYSICS_HZ as f64,
        vector: false,
        unit: "Hz",
        help: "frame rate, dividing control_hz, the frame held between frames; 0: every agent step (0)",
    },
];

const fn number(min: f64, max: f64) -> Kind {
    Kind::Number {
        min,
        max,
        above_min: false,
    }
}

/// Every keyword argument of the env, in the order of its signature.
pub const ARGUMENTS: &[Argument] = &[
    Argument {
        name: "scenario",
        kind: Kind::Scenario,
        optional: false,
        default: DefaultValue::Str("case1"),
        unit: "",
        help: "the map: a built-in case of the paper city, \"random\" (a new procedural city from each reset seed), a .toml file (docs/scenarios.md), a Scenario, or a list of them (each reset flies one entry, drawn from the reset seed; in make_vec env i flies entry i % len)",
    },
    Argument {
        name: "action_type",
        kind: Kind::Choice(&ActionType::NAMES),
        optional: false,
        default: DefaultValue::Str("rotor"),
        unit: "",
        help: "how actions drive the drone: rotor commands, attitude set-points or velocity set-points",
    },
    Argument {
        name: "lidar_rays",
        kind: Kind::Int {
            min: 0,
            max: MAX_LIDAR_RAYS as i64,
        },
        optional: false,
        default: DefaultValue::Int(16),
        unit: "",
        help: "number of horizontal range-sensor rays",
    },
    Argument {
        name: "lidar_range",
        kind: number(MIN_LIDAR_RANGE_M, MAX_LIDAR_RANGE_M),
        optional: false,
        default: DefaultValue::Number(30.0),
        unit: "m",
        help: "range of the sensor; observed ranges are divided by it",
    },
    Argument {
        name: "control_hz",
        kind: Kind::Rate,
        optional: false,
        default: DefaultValue::Int(100),
        unit: "Hz",
        help: "rate at which the agent acts",
    },
    Argument {
        name: "max_episode_s",
        kind: Kind::Number {
            min: 0.0,
            max: MAX_EPISODE_S,
            above_min: true,
        },
        optional: true,
        default: DefaultValue::None,
        unit: "s",
        help: "time limit; None: 1.5 * straight line / (1 m/s) + cruise altitude / (0.5 m/s) + 60 s",
    },
    Argument {
        name: "max_episode_steps",
        kind: Kind::Int {
            min: 1,
            max: (MAX_EPISODE_S * PHYSICS_HZ as f64) as i64,
        },
        optional: true,
        default: DefaultValue::None,
        unit: "steps",
        help: "time limit in agent steps (at most 1e6 s at control_hz), instead of max_episode_s; gym.make hands it to gymnasium's TimeLimit",
    },
    Argument {
        name: "twr",
        kind: Kind::Number {
            min: MIN_TWR,
            max: MAX_TWR,
            above_min: true,
        },
        optional: false,
        default: DefaultValue::Number(2.0),
        unit: "",
        help: "thrust-to-weight ratio: TF_max = twr * TF_hover",
    },
    Argument {
        name: "success_radius",
        kind: Kind::Number {
            min: 0.0,
            max: MAX_REWARD_TERM,
            above_min: true,
        },
        optional: false,
        default: DefaultValue::Number(1.0),
        unit: "m",
        help: "the target is reached within this distance",
    },
    Argument {
        name: "effort_weight",
        kind: number(0.0, MAX_REWARD_TERM),
        optional: false,
        default: DefaultValue::Number(0.01),
        unit: "",
        help: "weight of the control-effort cost per agent step",
    },
    Argument {
        name: "success_reward",
        kind: number(0.0, MAX_REWARD_TERM),
        optional: false,
        default: DefaultValue::Number(100.0),
        unit: "",
        help: "reward on reaching the target",
    },
    Argument {
        name: "crash_penalty",
        kind: number(0.0, MAX_REWARD_TERM),
        optional: false,
        default: DefaultValue::Number(100.0),
        unit: "",
        help: "penalty on a crash (building, ground after take-off, out of bounds)",
    },
    Argument {
        name: "wind",
        kind: Kind::Options {
            keys: WIND_KEYS,
            scalar: Scalar::Vector("velocity"),
        },
        optional: true,
        default: DefaultValue::None,
        unit: "m/s",
        help: "steady wind (wx, wy[, wz]) or a dict of its keys, acting through air drag (0.25 N s/m without drag)",
    },
    Argument {
        name: "drag",
        kind: Kind::Options {
            keys: DRAG_KEYS,
            scalar: Scalar::Sets(&["linear"]),
        },
        optional: true,
        default: DefaultValue::None,
        unit: "N s/m",
        help: "air drag: a translational coefficient, or a dict of its keys",
    },
    Argument {
        name: "randomize",
        kind: Kind::Options {
            keys: RANDOMIZE_KEYS,
            scalar: Scalar::SetsAll,
        },
        optional: true,
        default: DefaultValue::None,
        unit: "",
        help: "per-episode relative spread (uniform in 1 +- spread) of every parameter, or a dict of its keys",
    },
    Argument {
        name: "motor_tau",
        kind: Kind::Drawn {
            min: 0.0,
            max: 10.0,
        },
        optional: true,
        default: DefaultValue::None,
        unit: "s",
        help: "first-order rotor lag time constant",
    },
    Argument {
        name: "obs_noise",
        kind: Kind::Options {
            keys: OBS_NOISE_KEYS,
            scalar: Scalar::Refused,
        },
        optional: true,
        default: DefaultValue::None,
        unit: "",
        help: "Gaussian observation noise, a dict of its keys",
    },
    Argument {
        name: "observation",
        kind: Kind::Choice(&ObservationKind::NAMES),
        optional: false,
        default: DefaultValue::Str("state"),
        unit: "",
        help: "the observation's layout: \"state\" (world position, offsets and velocities in m and m/s, what the baselines read) or \"egocentric\" (made for learning: no absolute x, y; target, velocity and ranges in the heading frame, scaled; docs/learning.md)",
    },
    Argument {
        name: "seen_patch",
        kind: Kind::Int { min: 0, max: 31 },
        optional: false,
        default: DefaultValue::Int(0),
        unit: "cells",
        help: "with observation=\"egocentric\": side of a square patch of the seen map (what the lidar has seen, the sensed baseline's map) around the drone in its heading frame, 2 m cells, 1 = occupied; 0: none",
    },
    Argument {
        name: "velocity_frame",
        kind: Kind::Choice(&VelocityFrame::NAMES),
        optional: false,
        default: DefaultValue::Str("world"),
        unit: "",
        help: "frame of velocity actions: \"world\" (x, y), \"body\" (forward, left: the frame of the lidar rays) or \"yaw_hold\" (world x, y, the yaw rate held at 0)",
    },
    Argument {
        name: "start",
        kind: Kind::Choice(&StartKind::NAMES),
        optional: false,
        default: DefaultValue::Str("ground"),
        unit: "",
        help: "where episodes start: on the ground at the scenario's start, or in the air above it at cruise altitude, level and at rest",
    },
    Argument {
        name: "target_distance",
        kind: Kind::Range {
            min: 0.0,
            max: MAX_TARGET_DISTANCE_M,
        },
        optional: true,
        default: DefaultValue::None,
        unit: "m",
        help: "the target at this distance along the exact shortest path (2 m clearance) from the start, or at one drawn uniformly from a range (low, high); a fixed scenario refuses a distance beyond its path, a city's path shorter than the draw keeps its own target; None: the scenario's target",
    },
    Argument {
        name: "progress",
        kind: Kind::Choice(&ProgressKind::NAMES),
        optional: false,
        default: DefaultValue::Str("euclidean"),
        unit: "",
        help: "the reward's progress term: metres closer to the target in a straight line, or along the exact shortest path among the buildings (\"path\")",
    },
    Argument {
        name: "time_cost",
        kind: number(0.0, MAX_REWARD_TERM),
        optional: false,
        default: DefaultValue::Number(0.0),
        unit: "1/s",
        help: "reward subtracted per second of flight",
    },
    Argument {
        name: "clearance_weight",
        kind: number(0.0, MAX_REWARD_TERM),
        optional: false,
        default: DefaultValue::Number(0.0),
        unit: "",
        help: "weight of the clearance cost per agent step: max(0, 1 - shortest lidar range / 2 m)",
    },
    Argument {
        name: "stall_s",
        kind: Kind::Number {
            min: 0.0,
            max: MAX_EPISODE_S,
            above_min: true,
        },
        optional: true,
        default: DefaultValue::None,
        unit: "s",
        help: "end the episode (terminated, info stalled, minus crash_penalty) when the progress distance has not come 1 m below its best for this long; None: never",
    },
    Argument {
        name: "city",
        kind: Kind::Options {
            keys: CITY_KEYS,
            scalar: Scalar::Refused,
        },
        optional: true,
        default: DefaultValue::None,
        unit: "",
        help: "with scenario=\"random\": the procedural cities' parameters, a dict of its keys (the others keep their defaults)",
    },
    Argument {
        name: "lidar_rings",
        kind: Kind::Rings,
        optional: true,
        default: DefaultValue::None,
        unit: "deg",
        help: "rings of range rays at these elevations (degrees above the horizontal; body-fixed with frame=\"body\"), each of rays rays at azimuth 2 pi k / rays from straight ahead, ground and buildings seen, ranges over lidar_range after the horizontal ones (docs/sensors.md); None: none",
    },
    Argument {
        name: "depth_camera",
        kind: Kind::Options {
            keys: CAMERA_KEYS,
            scalar: Scalar::Refused,
        },
        optional: true,
        default: DefaultValue::None,
        unit: "",
        help: "a forward pinhole depth camera on the body: the observation becomes a dict of \"state\" (the vector) and \"depth\" (uint8, (1, height, width), 255 * distance along the pixel's ray / lidar_range, 255 for nothing within range, ground and buildings seen; docs/sensors.md), a dict of its keys; None: none",
    },
    Argument {
        name: "render_mode",
        kind: Kind::Choice(&["human", "rgb_array"]),
        optional: true,
        default: DefaultValue::None,
        unit: "",
        help: "\"rgb_array\": a picture of the flight (as render_view says); \"human\": the same in a window",
    },
    Argument {
        name: "render_view",
        kind: Kind::Choice(&RENDER_VIEWS),
        optional: false,
        default: DefaultValue::Str("top"),
        unit: "",
        help: "the picture of render_mode: \"top\" (top-down map), \"chase\" (3-D, behind and above the drone along its heading) or \"orbit\" (3-D, circling the scene); docs/rendering.md",
    },
];

/// The realism arguments, whose numbers may each be a range `(low, high)` drawn per episode
/// (the vector `wind["velocity"]` excepted).
pub const DRAWN_ARGUMENTS: [&str; 5] = ["wind", "drag", "randomize", "motor_tau", "obs_noise"];

/// What a range of a realism number allows, for the texts and errors.
const RANGE_TEXT: &str = "a range (low, high) within it drawn uniformly per episode";

/// The views of `render_mode`'s picture (the `render_view` argument), the default first.
pub const RENDER_VIEWS: [&str; 3] = ["top", "chase", "orbit"];

/// The row of [`ARGUMENTS`] named `name`.
pub fn argument(name: &str) -> Option<&'static Argument> {
    ARGUMENTS.iter().find(|a| a.name == name)
}

/// A value from Python (or any caller), before it is checked against its argument.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    None,
    Bool(bool),
    Int(i128),
    Float(f64),
    Str(String),
    /// A sequence of numbers.
    Vector(Vec<f64>),
    Dict(Vec<(String, Value)>),
    Scenario(Arc<Scenario>),
    /// Anything else, as its Python `repr`.
    Other(String),
}

/// A float as Python prints it.
fn py_float(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{v:?}")
    }
}

impl std::fmt::Display for Value {
    /// Roughly Python's `repr`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::None => write!(f, "None"),
            Value::Bool(b) => write!(f, "{}", if *b { "True" } else { "False" }),
            Value::Int(i) => write!(f, "{i}"),
            Value::Float(v) => write!(f, "{}", py_float(*v)),
            Value::Str(s) => write!(f, "{s:?}"),
            Value::Vector(v) => write!(
                f,
                "({})",
                v.iter()
                    .map(|x| py_float(*x))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            Value::Dict(d) => {
                write!(f, "{{")?;
                for (i, (k, v)) in d.iter().enumerate() {
                    write!(f, "{}{k:?}: {v}", if i > 0 { ", " } else { "" })?;
                }
                write!(f, "}}")
            }
            Value::Scenario(s) => write!(f, "<Scenario {:?}>", s.name),
            Value::Other(r) => write!(f, "{r}"),
        }
    }
}

impl Value {
    /// A number (an int or a float; not a bool).
    fn number(&self) -> Option<f64> {
        match self {
            Value::Int(i) => Some(*i as f64),
            Value::Float(v) => Some(*v),
            _ => None,
        }
    }
}

/// A number as the table prints it: `30`, `0.01`, `1e4`.
fn num(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1.0e4 || v.abs() < 1.0e-3) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The rates that divide [`PHYSICS_HZ`]: `1, 2, 4, 5, 10, 20, 25, 50 or 100`.
fn rate_list() -> String {
    let d: Vec<String> = (1..=PHYSICS_HZ)
        .filter(|d| PHYSICS_HZ.is_multiple_of(*d))
        .map(|d| d.to_string())
        .collect();
    let (last, rest) = d.split_last().expect("PHYSICS_HZ > 0");
    format!("{} or {last}", rest.join(", "))
}

impl Kind {
    /// Whether the finite-number kind admits `v`.
    fn admits(&self, v: f64) -> bool {
        match *self {
            Kind::Number {
                min,
                max,
                above_min,
            } => v.is_finite() && v <= max && if above_min { v > min } else { v >= min },
            Kind::Drawn { min, max } => v.is_finite() && (min..=max).contains(&v),
            _ => false,
        }
    }
}

impl Argument {
    /// What the argument allows, as text: `0 to 360`, `"rotor", "attitude" or "velocity"`, ...
    pub fn allowed(&self) -> String {
        let or_none = if self.optional { ", or None" } else { "" };
        let text = match self.kind {
            Kind::Scenario => format!(
                "a built-in name ({}), \"random\", a path to a .toml file, or a Scenario",
                BUILTIN_NAMES.join(", ")
            ),
            Kind::Choice(names) => {
                let q: Vec<String> = names.iter().map(|n| format!("{n:?}")).collect();
                match q.split_last() {
                    Some((last, rest)) if !rest.is_empty() => {
                        format!("{} or {last}", rest.join(", "))
                    }
                    _ => q.join(""),
                }
            }
            Kind::Int { min, max } => format!("an integer from {min} to {}", num(max as f64)),
            Kind::Rate => format!("an integer that divides {PHYSICS_HZ}: {}", rate_list()),
            Kind::Number {
                min,
                max,
                above_min,
            } => {
                let unit = if self.unit.is_empty() {
                    String::new()
                } else {
                    format!(" {}", self.unit)
                };
                if above_min {
                    format!(
                        "a finite number above {} and at most {}{unit}",
                        num(min),
                        num(max)
                    )
                } else {
                    format!("a finite number from {} to {}{unit}", num(min), num(max))
                }
            }
            Kind::Drawn { min, max } => {
                let unit = if self.unit.is_empty() {
                    String::new()
                } else {
                    format!(" {}", self.unit)
                };
                format!(
                    "a finite number from {} to {}{unit}, or {RANGE_TEXT}",
                    num(min),
                    num(max)
                )
            }
            Kind::Rings => rings_allowed().trim_end_matches(", or None").to_string(),
            Kind::Range { min, max } => {
                format!(
                    "a distance above {} and at most {} {u}, or a range (low, high) within it",
                    num(min),
                    num(max),
                    u = self.unit
                )
            }
            Kind::Options { keys, scalar } => {
                let names: Vec<&str> = keys.iter().map(|k| k.name).collect();
                let mut dict = format!("a dict of {}", names.join(", "));
                if DRAWN_ARGUMENTS.contains(&self.name) {
                    dict += &format!(" (each number, or {RANGE_TEXT})");
                }
                match scalar {
                    Scalar::Refused => dict,
                    Scalar::Sets(k) => {
                        format!("a number or a range (sets {}), or {dict}", k.join(", "))
                    }
                    Scalar::SetsAll => format!("a number or a range (sets every key), or {dict}"),
                    Scalar::Vector(k) => {
                        format!("a vector (x, y) or (x, y, z) (sets {k}), or {dict}")
                    }
                }
            }
        };
        format!("{text}{or_none}")
    }

    /// The Python type annotation of the argument.
    pub fn python_type(&self) -> String {
        let t = match self.kind {
            Kind::Scenario => "str | Scenario".to_string(),
            Kind::Choice(names) => {
                format!(
                    "Literal[{}]",
                    names
                        .iter()
                        .map(|n| format!("{n:?}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            }
            Kind::Int { .. } | Kind::Rate => "int".to_string(),
            Kind::Number { .. } => "float".to_string(),
            Kind::Range { .. } | Kind::Drawn { .. } => "float | tuple[float, float]".to_string(),
            Kind::Rings => "Sequence[float] | dict[str, Any]".to_string(),
            Kind::Options { scalar, .. } if DRAWN_ARGUMENTS.contains(&self.name) => match scalar {
                Scalar::Refused => "dict[str, float | tuple[float, float]]".to_string(),
                Scalar::Vector(_) => "Sequence[float] | dict[str, Any]".to_string(),
                _ => "float | tuple[float, float] | dict[str, float | tuple[float, float]]"
                    .to_string(),
            },
            Kind::Options { scalar, .. } => match scalar {
                Scalar::Refused => "dict[str, float]".to_string(),
                Scalar::Vector(_) => "Sequence[float] | dict[str, Any]".to_string(),
                _ => "float | dict[str, float]".to_string(),
            },
        };
        if self.optional {
            format!("{t} | None")
        } else {
            t
        }
    }

    /// The error for a value the argument does not allow: the argument, the value and what is
    /// allowed.
    pub fn refuse(&self, v: &Value) -> Error {
        match self.kind {
            Kind::Rate => config_err(format!(
                "{} = {v} must divide the physics rate {PHYSICS_HZ} Hz ({})",
                self.name,
                rate_list()
            )),
            Kind::Int { .. } | Kind::Number { .. } | Kind::Range { .. } | Kind::Drawn { .. } => {
                config_err(format!("{} = {v} must be {}", self.name, self.allowed()))
            }
            _ => config_err(format!("{} = {v}; allowed: {}", self.name, self.allowed())),
        }
    }
}

/// Everything that shapes an environment besides its scenario.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnvConfig {
    /// How actions drive the drone (default `Rotor`).
    pub action_type: ActionType,
    /// Number of horizontal range-sensor rays, 0 to 360 (default 16).
    pub lidar_rays: usize,
    /// Range of the sensor, m (default 30); observed ranges are divided by it.
    pub lidar_range_m: f64,
    /// Rate at which the agent acts, Hz; must divide 100 (default 100).
    pub control_hz: u32,
    /// Quadrotor parameters (default: the paper's Table 1, TWR 2).
    pub params: Params,
    /// Episode time limit, s; `None` (default) means `1.5 * straight line / (1 m/s) +
    /// cruise altitude / (0.5 m/s) + 60 s`, long enough for the paper's baseline at 1 m/s.
    pub max_episode_s: Option<f64>,
    /// The target is reached within this distance, m (default 1).
    pub success_radius_m: f64,
    /// Weight of the control-effort cost per agent step (default 0.01).
    pub effort_weight: f64,
    /// Reward on reaching the target (default 100).
    pub success_reward: f64,
    /// Penalty on a crash, subtracted (default 100).
    pub crash_penalty: f64,
    /// Wind, drag, randomisation, rotor lag, observation noise (default: all off, the paper's
    /// model exactly).
    pub realism: super::realism::Realism,
    /// The observation's layout (default `State`).
    pub observation: ObservationKind,
    /// Side of the egocentric seen-map patch, cells (default 0: none).
    pub seen_patch: usize,
    /// Frame of velocity actions (default `World`).
    pub velocity_frame: VelocityFrame,
    /// Start and target of every episode (default: the scenario's).
    pub task: Task,
    /// The reward's progress term (default `Euclidean`).
    pub progress: ProgressKind,
    /// Reward subtracted per second (default 0).
    pub time_cost: f64,
    /// Weight of the clearance cost per agent step (default 0).
    pub clearance_weight: f64,
    /// Stall limit, s (default `None`: never).
    pub stall_s: Option<f64>,
    /// Rings of range rays (default `None`). Not in the serde form: snapshots carry the sensors
    /// in a section of their own, after the rest, only when there are any (single::snapshot).
    #[serde(skip)]
    pub lidar_rings: Option<LidarRings>,
    /// The depth camera (default `None`); not in the serde form, as `lidar_rings`.
    #[serde(skip)]
    pub depth_camera: Option<DepthCamera>,
    /// The realism numbers drawn per episode (default `None`: every one fixed, `realism`'s);
    /// `realism` then holds each drawn field at its low bound. Not in the serde form: snapshots
    /// carry it in a section of its own, only when there is one (single::snapshot).
    #[serde(skip)]
    pub realism_draws: Option<RealismDraws>,
}

impl Default for EnvConfig {
    fn default() -> Self {
        EnvConfig {
            action_type: ActionType::Rotor,
            lidar_rays: 16,
            lidar_range_m: 30.0,
            control_hz: 100,
            params: Params::paper(),
            max_episode_s: None,
            success_radius_m: super::termination::DEFAULT_SUCCESS_RADIUS_M,
            effort_weight: 0.01,
            success_reward: 100.0,
            crash_penalty: 100.0,
            realism: super::realism::Realism::default(),
            observation: ObservationKind::State,
            seen_patch: 0,
            velocity_frame: VelocityFrame::World,
            task: Task::default(),
            progress: ProgressKind::Euclidean,
            time_cost: 0.0,
            clearance_weight: 0.0,
            stall_s: None,
            lidar_rings: None,
            depth_camera: None,
            realism_draws: None,
        }
    }
}

impl EnvConfig {
    /// Checks every field against its row of [`ARGUMENTS`] (and the drone's parameters); the
    /// error names the argument, the value and what is allowed.
    pub fn validate(&self) -> Result<()> {
        for arg in ARGUMENTS {
            // a floor, not just > 0 for the lidar range: ranges are divided by it in f32, and
            // 1e-60 m rounds to 0 there (the snapshot fuzzer found NaN ranges that way); the
            // reward terms are bounded so that their sum in one step stays finite
            let bad = match (arg.kind, self.field(arg.name)) {
                (Kind::Int { min, max }, Some(Value::Int(v)))
                    if !(min as i128..=max as i128).contains(&v) =>
                {
                    Some(Value::Int(v))
                }
                (Kind::Rate, Some(Value::Int(v))) if v <= 0 || PHYSICS_HZ as i128 % v != 0 => {
                    Some(Value::Int(v))
                }
                (Kind::Number { .. } | Kind::Drawn { .. }, Some(Value::Float(v)))
                    if !arg.kind.admits(v) =>
                {
                    Some(Value::Float(v))
                }
                _ => None,
            };
            if let Some(v) = bad {
                return Err(arg.refuse(&v));
            }
        }
        self.params.validate()?;
        self.realism.validated()?;
        if let Some(d) = &self.realism_draws {
            check_draws(d, &self.realism)?;
        }
        self.task.validate()?;
        if self.velocity_frame != VelocityFrame::World && self.action_type != ActionType::Velocity {
            return Err(config_err(format!(
                "velocity_frame = {:?} needs action_type=\"velocity\" (got {:?}); allowed with other action types: \"world\"",
                self.velocity_frame.name(),
                self.action_type.name()
            )));
        }
        if let Some(r) = &self.lidar_rings {
            r.validate()?;
        }
        if let Some(c) = &self.depth_camera {
            c.validate(self.control_hz)?;
        }
        if self.seen_patch > 0
            && (self.observation != ObservationKind::Egocentric || self.lidar_rays == 0)
        {
            return Err(config_err(format!(
                "seen_patch = {} needs observation=\"egocentric\" and lidar_rays > 0 (got observation={:?}, lidar_rays={}); allowed otherwise: 0",
                self.seen_patch,
                self.observation.name(),
                self.lidar_rays
            )));
        }
        Ok(())
    }

    /// The value of the field behind argument `name` (`None` for arguments without one, such
    /// as `scenario`, and for the realism groups), as the bindings would give it.
    pub fn field(&self, name: &str) -> Option<Value> {
        let f = |v: f64| Some(Value::Float(v));
        match name {
            "action_type" => Some(Value::Str(self.action_type.name().to_string())),
            "lidar_rays" => Some(Value::Int(self.lidar_rays as i128)),
            "lidar_range" => f(self.lidar_range_m),
            "control_hz" => Some(Value::Int(self.control_hz as i128)),
            "max_episode_s" => Some(self.max_episode_s.map_or(Value::None, Value::Float)),
            "twr" => f(self.params.twr),
            "success_radius" => f(self.success_radius_m),
            "effort_weight" => f(self.effort_weight),
            "success_reward" => f(self.success_reward),
            "crash_penalty" => f(self.crash_penalty),
            "motor_tau" => Some(if self.realism.motor_tau_s == 0.0 {
                Value::None
            } else {
                Value::Float(self.realism.motor_tau_s)
            }),
            "observation" => Some(Value::Str(self.observation.name().to_string())),
            "seen_patch" => Some(Value::Int(self.seen_patch as i128)),
            "velocity_frame" => Some(Value::Str(self.velocity_frame.name().to_string())),
            "start" => Some(Value::Str(self.task.start.name().to_string())),
            "target_distance" => Some(match self.task.target_distance_m {
                None => Value::None,
                Some((lo, hi)) if lo == hi => Value::Float(lo),
                Some((lo, hi)) => Value::Vector(vec![lo, hi]),
            }),
            "progress" => Some(Value::Str(self.progress.name().to_string())),
            "time_cost" => f(self.time_cost),
            "clearance_weight" => f(self.clearance_weight),
            "stall_s" => Some(self.stall_s.map_or(Value::None, Value::Float)),
            "lidar_rings" => Some(match &self.lidar_rings {
                None => Value::None,
                Some(r) => Value::Dict(vec![
                    ("elevations".into(), Value::Vector(r.elevations_deg.clone())),
                    ("rays".into(), Value::Int(r.rays as i128)),
                    ("frame".into(), Value::Str(r.frame.name().into())),
                ]),
            }),
            "depth_camera" => Some(match &self.depth_camera {
                None => Value::None,
                Some(c) => Value::Dict(vec![
                    ("width".into(), Value::Int(c.width as i128)),
                    ("height".into(), Value::Int(c.height as i128)),
                    ("fov_deg".into(), Value::Float(c.fov_deg)),
                    ("pitch_deg".into(), Value::Float(c.pitch_deg)),
                    ("hz".into(), Value::Int(c.hz as i128)),
                ]),
            }),
            _ => None,
        }
    }

    /// Sets the time limit to exactly `steps` agent steps at the configured control rate (as
    /// [`time_limit_steps`](super::termination::time_limit_steps) counts them): the largest
    /// `max_episode_s` that gives `steps`.
    pub fn set_time_limit_steps(&mut self, steps: u64) -> Result<()> {
        let hz = self.control_hz as f64;
        let max = (MAX_EPISODE_S * hz) as u64;
        if !(1..=max).contains(&steps) {
            return Err(config_err(format!(
                "max_episode_steps = {steps} must be between 1 and {max} at control_hz = {} (max_episode_s at most {MAX_EPISODE_S:e} s)",
                self.control_hz
            )));
        }
        let mut s = steps as f64 / hz;
        while ((s * hz).ceil() as u64) > steps {
            s = f64::from_bits(s.to_bits() - 1);
        }
        self.max_episode_s = Some(s);
        Ok(())
    }

    /// Physics steps per agent step.
    pub fn substeps(&self) -> u32 {
        PHYSICS_HZ / self.control_hz
    }

    /// The layout of the observation vector (its slices, length and bounds).
    pub fn observation_layout(&self) -> ObservationLayout {
        ObservationLayout::of(self.observation, self.lidar_rays, self.seen_patch)
            .with_rings(self.lidar_rings.as_ref().map_or(0, |r| r.len()))
    }

    /// Length of the observation vector.
    pub fn observation_len(&self) -> usize {
        self.observation_layout().len()
    }

    /// Bounds of the observation ([`ObservationLayout::bounds`]).
    pub fn observation_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        self.observation_layout().bounds()
    }
}

/// Where the env's scenarios come from, as the `scenario` argument says.
#[derive(Debug, Clone, PartialEq)]
pub enum ScenarioChoice {
    Fixed(Arc<Scenario>),
    /// A new procedural city per reset, with these parameters.
    Random(CityParams),
}

/// Everything the env's keyword arguments say.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvArguments {
    pub config: EnvConfig,
    pub scenario: ScenarioChoice,
    pub render_mode: Option<&'static str>,
    /// One of [`RENDER_VIEWS`].
    pub render_view: &'static str,
}

/// The realism field behind `key` of the group argument `arg` (`motor_tau` has the key `""`).
pub fn realism_field<'a>(r: &'a mut Realism, arg: &str, key: &str) -> Option<&'a mut f64> {
    Some(match (arg, key) {
        ("wind", "gust") => &mut r.gust_sigma_mps,
        ("wind", "gust_tau") => &mut r.gust_tau_s,
        ("drag", "linear") => &mut r.drag_linear,
        ("drag", "angular") => &mut r.drag_angular,
        ("randomize", "mass") => &mut r.spread_mass,
        ("randomize", "inertia") => &mut r.spread_inertia,
        ("randomize", "thrust") => &mut r.spread_thrust,
        ("randomize", "drag") => &mut r.spread_drag,
        ("randomize", "arm") => &mut r.spread_arm,
        ("motor_tau", "") => &mut r.motor_tau_s,
        ("obs_noise", "position") => &mut r.noise_position,
        ("obs_noise", "velocity") => &mut r.noise_velocity,
        ("obs_noise", "attitude") => &mut r.noise_attitude,
        ("obs_noise", "rates") => &mut r.noise_rates,
        ("obs_noise", "lidar") => &mut r.noise_lidar,
        ("obs_noise", "lidar_dropout") => &mut r.lidar_dropout,
        _ => return None,
    })
}

/// Checks the realism options against the table: every key of every group in its range, and
/// `motor_tau`. The error names the argument and key, the value and the range.
pub(crate) fn check_realism(r: &Realism) -> Result<()> {
    for arg in ARGUMENTS {
        let mut copy = *r;
        match arg.kind {
            Kind::Options { keys, .. } => {
                for k in keys {
                    if k.vector {
                        for (i, w) in r.wind_mps.iter().enumerate() {
                            if !(w.is_finite() && (k.min..=k.max).contains(w)) {
                                return Err(config_err(format!(
                                    "{}[{:?}][{i}] = {} must be finite, within +-{} {}",
                                    arg.name,
                                    k.name,
                                    py_float(*w),
                                    num(k.max),
                                    k.unit
                                )));
                            }
                        }
                    } else if let Some(v) = realism_field(&mut copy, arg.name, k.name) {
                        let v = *v;
                        if !(v.is_finite() && (k.min..=k.max).contains(&v)) {
                            return Err(config_err(format!(
                                "{}[{:?}] = {} must be a finite number in [{}, {}]",
                                arg.name,
                                k.name,
                                py_float(v),
                                num(k.min),
                                num(k.max)
                            )));
                        }
                    }
                }
            }
            Kind::Drawn { .. } if arg.name == "motor_tau" => {
                let v = r.motor_tau_s;
                if !arg.kind.admits(v) {
                    return Err(arg.refuse(&Value::Float(v)));
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// The range a realism number allows and its unit: `key` of the group `arg`, or `motor_tau`
/// (the key `""`); `None` for anything else, the vector `wind["velocity"]` and the wind's
/// `speed` (which has no field) included.
fn drawn_bounds(arg: &str, key: &str) -> Option<(f64, f64, &'static str)> {
    let a = argument(arg).filter(|a| DRAWN_ARGUMENTS.contains(&a.name))?;
    match a.kind {
        Kind::Drawn { min, max } if key.is_empty() => Some((min, max, a.unit)),
        Kind::Options { keys, .. } => keys
            .iter()
            .find(|k| {
                k.name == key
                    && !k.vector
                    && realism_field(&mut Realism::default(), arg, key).is_some()
            })
            .map(|k| (k.min, k.max, k.unit)),
        _ => None,
    }
}

/// The position of `arg[key]` in the table (the order ranges are drawn in).
fn table_order(arg: &str, key: &str) -> usize {
    let mut i = 0;
    for a in ARGUMENTS {
        match a.kind {
            Kind::Options { keys, .. } => {
                for k in keys {
                    if a.name == arg && k.name == key {
                        return i;
                    }
                    i += 1;
                }
            }
            _ => {
                if a.name == arg {
                    return i;
                }
                i += 1;
            }
        }
    }
    i
}

/// A range `(low, high)` for `what`, within `[min, max]`; the error names `what`, the value
/// and what is allowed.
fn range_of(what: &str, v: &Value, min: f64, max: f64, unit: &str) -> Result<(f64, f64)> {
    match v {
        Value::Vector(x)
            if x.len() == 2
                && x.iter().all(|b| b.is_finite() && (min..=max).contains(b))
                && x[0] <= x[1] =>
        {
            Ok((x[0], x[1]))
        }
        _ => {
            let u = if unit.is_empty() {
                String::new()
            } else {
                format!(" {unit}")
            };
            Err(config_err(format!(
                "{what} = {v} must be a finite number from {} to {}{u}, or a range (low, high) with {} <= low <= high <= {}, drawn uniformly per episode",
                num(min),
                num(max),
                num(min),
                num(max)
            )))
        }
    }
}

/// Sets the realism number `arg[key]` (`what` in errors) from `v`: a number (checked with the
/// rest, `check_realism`), or a range `(low, high)` (checked here) drawn per episode, its field
/// at `low`.
fn set_drawn(
    r: &mut Realism,
    draws: &mut RealismDraws,
    arg: &str,
    key: &str,
    what: &str,
    v: &Value,
) -> Result<()> {
    let (min, max, unit) = drawn_bounds(arg, key).expect("a realism number of the table");
    let field = realism_field(r, arg, key).expect("every key of the table has a field");
    match v {
        Value::Int(_) | Value::Float(_) => *field = v.number().expect("a number"),
        _ => {
            let (low, high) = range_of(what, v, min, max, unit)?;
            *field = low;
            draws.ranges.retain(|d| !(d.arg == arg && d.key == key));
            draws.ranges.push(Drawn {
                arg: arg.to_string(),
                key: key.to_string(),
                low,
                high,
            });
        }
    }
    Ok(())
}

/// Checks the ranges drawn per episode against the table and the configuration's options
/// (each drawn field at its range's low bound; the wind's speed not with a fixed wind). The
/// error names the argument and key, the range and what is allowed.
pub(crate) fn check_draws(d: &RealismDraws, base: &Realism) -> Result<()> {
    for x in &d.ranges {
        let what = if x.key.is_empty() {
            x.arg.clone()
        } else {
            format!("{}[{:?}]", x.arg, x.key)
        };
        let Some((min, max, unit)) = drawn_bounds(&x.arg, &x.key) else {
            return Err(config_err(format!(
                "{what} cannot be drawn per episode; allowed: the numbers of {}",
                DRAWN_ARGUMENTS.join(", ")
            )));
        };
        range_of(&what, &Value::Vector(vec![x.low, x.high]), min, max, unit)?;
        if realism_field(&mut base.clone(), &x.arg, &x.key).map(|f| *f) != Some(x.low) {
            return Err(config_err(format!(
                "{what}: the configuration's value is not its range's low bound {}",
                py_float(x.low)
            )));
        }
    }
    if let Some((lo, hi)) = d.wind_speed_mps {
        range_of(
            "wind[\"speed\"]",
            &Value::Vector(vec![lo, hi]),
            0.0,
            WIND_SPEED_MAX,
            "m/s",
        )?;
        if base.wind_mps.iter().any(|w| *w != 0.0) {
            return Err(config_err(format!(
                "{SPEED_WITH_VELOCITY}; got velocity {:?}",
                base.wind_mps
            )));
        }
    }
    Ok(())
}

/// Largest wind `speed`, m/s (the `speed` row of the wind's keys).
const WIND_SPEED_MAX: f64 = 100.0;

/// The error's text for a wind given both a `speed` and a `velocity`.
const SPEED_WITH_VELOCITY: &str = "wind: give speed (a horizontal wind, its direction drawn per episode) or velocity (a fixed wind), not both";

/// A number for `what`, or the error saying it must be one.
fn number_of(what: &str, v: &Value) -> Result<f64> {
    v.number()
        .ok_or_else(|| config_err(format!("{what} must be a number, got {v}")))
}

/// Resolves a `scenario` argument: a built-in name, `"random"`, a path to a `.toml` file or a
/// scenario.
pub fn resolve_scenario(v: &Value) -> Result<ScenarioChoice> {
    match v {
        Value::Scenario(s) => Ok(ScenarioChoice::Fixed(s.clone())),
        Value::Str(s) if s == "random" => Ok(ScenarioChoice::Random(CityParams::default())),
        Value::Str(s) if s.ends_with(".toml") => Ok(ScenarioChoice::Fixed(Arc::new(
            Scenario::from_toml(&crate::world::read_toml_file(s)?)?,
        ))),
        Value::Str(s) => Ok(ScenarioChoice::Fixed(Arc::new(Scenario::builtin(s)?))),
        _ => Err(config_err(format!(
            "scenario must be a built-in name ({}), 'random', a path to a .toml file or a Scenario; got {v}",
            BUILTIN_NAMES.join(", ")
        ))),
    }
}

/// Sets a realism group `arg` (wind, drag, randomize, obs_noise) from its value; a number given
/// as a range goes into `draws`.
fn set_options(
    r: &mut Realism,
    draws: &mut RealismDraws,
    arg: &Argument,
    keys: &[Key],
    scalar: Scalar,
    v: &Value,
) -> Result<()> {
    let names = || keys.iter().map(|k| k.name).collect::<Vec<_>>().join(", ");
    let vector = |r: &mut Realism, what: String, v: &Value| -> Result<()> {
        match v {
            Value::Vector(x) if x.len() == 2 || x.len() == 3 => {
                r.wind_mps = [x[0], x[1], x.get(2).copied().unwrap_or(0.0)];
                Ok(())
            }
            _ => Err(config_err(format!(
                "{what} must be a vector (x, y) or (x, y, z) in {}, got {v}",
                arg.unit
            ))),
        }
    };
    match v {
        Value::None => Ok(()),
        Value::Dict(d) => {
            for (k, x) in d {
                let Some(key) = keys.iter().find(|key| key.name == k) else {
                    return Err(config_err(format!(
                        "unknown {} key {k:?}; allowed: {}",
                        arg.name,
                        names()
                    )));
                };
                let what = format!("{}[{k:?}]", arg.name);
                if key.vector {
                    vector(r, what, x)?;
                } else if arg.name == "wind" && k == "speed" {
                    let (lo, hi) = match x.number() {
                        Some(n) => range_of(&what, &Value::Vector(vec![n, n]), key.min, key.max, key.unit).map_err(|_| {
                            config_err(format!("{what} = {x} must be a finite number from 0 to {} m/s, or a range (low, high) within it", num(key.max)))
                        })?,
                        None => range_of(&what, x, key.min, key.max, key.unit)?,
                    };
                    draws.wind_speed_mps = Some((lo, hi));
                } else {
                    set_drawn(r, draws, arg.name, k, &what, x)?;
                }
            }
            if d.iter().any(|(k, _)| k == "speed") && d.iter().any(|(k, _)| k == "velocity") {
                return Err(config_err(format!(
                    "{} = {v}: {SPEED_WITH_VELOCITY}",
                    arg.name
                )));
            }
            Ok(())
        }
        _ => match scalar {
            Scalar::Vector(_) => vector(r, arg.name.to_string(), v),
            Scalar::Refused => Err(config_err(format!(
                "{} must be a dict of {}; got {v}",
                arg.name,
                names()
            ))),
            Scalar::Sets(ks) => {
                for k in ks {
                    set_drawn(r, draws, arg.name, k, arg.name, v)?;
                }
                Ok(())
            }
            Scalar::SetsAll => {
                for k in keys {
                    set_drawn(r, draws, arg.name, k.name, arg.name, v)?;
                }
                Ok(())
            }
        },
    }
}

impl EnvArguments {
    /// The arguments from `(name, value)` pairs through [`ARGUMENTS`] (unnamed ones take their
    /// defaults), validated. An unknown name is refused with the list of allowed ones (and
    /// `also_allowed`, the caller's own arguments, in that list).
    pub fn parse(values: &[(String, Value)], also_allowed: &[&str]) -> Result<EnvArguments> {
        let mut cfg = EnvConfig::default();
        let mut scenario = None;
        let mut render_mode = None;
        let mut render_view = RENDER_VIEWS[0];
        let mut steps = None;
        let mut city: Option<&Value> = None;
        let mut draws = RealismDraws::default();
        for (name, v) in values {
            let Some(arg) = argument(name) else {
                let mut allowed: Vec<&str> = ARGUMENTS.iter().map(|a| a.name).collect();
                allowed.extend_from_slice(also_allowed);
                return Err(config_err(format!(
                    "unknown argument {name:?}; allowed: {}",
                    allowed.join(", ")
                )));
            };
            if matches!(v, Value::None) && arg.optional {
                continue;
            }
            let int = || -> Result<i128> {
                match v {
                    Value::Int(i) => Ok(*i),
                    _ => Err(arg.refuse(v)),
                }
            };
            let float = || -> Result<f64> {
                match v {
                    Value::Int(i) => Ok(*i as f64),
                    Value::Float(x) => Ok(*x),
                    _ => Err(arg.refuse(v)),
                }
            };
            let choice = || -> Result<&'static str> {
                match (arg.kind, v) {
                    (Kind::Choice(names), Value::Str(s)) => names
                        .iter()
                        .copied()
                        .find(|n| n == s)
                        .ok_or_else(|| arg.refuse(v)),
                    _ => Err(arg.refuse(v)),
                }
            };
            // the field types hold every allowed value; a value they cannot hold is refused
            // with the same message as one out of range
            match name.as_str() {
                "scenario" => scenario = Some(resolve_scenario(v)?),
                "action_type" => {
                    cfg.action_type = match v {
                        Value::Str(s) => ActionType::parse(s)?,
                        _ => return Err(arg.refuse(v)),
                    }
                }
                "lidar_rays" => {
                    cfg.lidar_rays = usize::try_from(int()?).map_err(|_| arg.refuse(v))?
                }
                "lidar_range" => cfg.lidar_range_m = float()?,
                "control_hz" => {
                    cfg.control_hz = u32::try_from(int()?).map_err(|_| arg.refuse(v))?
                }
                "max_episode_s" => cfg.max_episode_s = Some(float()?),
                "max_episode_steps" => {
                    steps = Some(u64::try_from(int()?).map_err(|_| arg.refuse(v))?)
                }
                "twr" => cfg.params.twr = float()?,
                "success_radius" => cfg.success_radius_m = float()?,
                "effort_weight" => cfg.effort_weight = float()?,
                "success_reward" => cfg.success_reward = float()?,
                "crash_penalty" => cfg.crash_penalty = float()?,
                "motor_tau" => set_drawn(&mut cfg.realism, &mut draws, name, "", name, v)?,
                "render_mode" => render_mode = Some(choice()?),
                "render_view" => render_view = choice()?,
                "observation" => cfg.observation = ObservationKind::parse(choice()?)?,
                "seen_patch" => {
                    cfg.seen_patch = usize::try_from(int()?).map_err(|_| arg.refuse(v))?
                }
                "velocity_frame" => cfg.velocity_frame = VelocityFrame::parse(choice()?)?,
                "start" => cfg.task.start = StartKind::parse(choice()?)?,
                "target_distance" => cfg.task.target_distance_m = Some(distance_range(arg, v)?),
                "progress" => cfg.progress = ProgressKind::parse(choice()?)?,
                "time_cost" => cfg.time_cost = float()?,
                "clearance_weight" => cfg.clearance_weight = float()?,
                "stall_s" => cfg.stall_s = Some(float()?),
                "city" => city = Some(v),
                "lidar_rings" => cfg.lidar_rings = Some(rings_from(v)?),
                "depth_camera" => cfg.depth_camera = Some(camera_from(v)?),
                _ => match arg.kind {
                    Kind::Options { keys, scalar } => {
                        set_options(&mut cfg.realism, &mut draws, arg, keys, scalar, v)?
                    }
                    _ => unreachable!("argument {name} has no conversion"),
                },
            }
        }
        draws.ranges.sort_by_key(|d| table_order(&d.arg, &d.key));
        cfg.realism_draws = (!draws.is_empty()).then_some(draws);
        cfg.validate()?;
        if let Some(n) = steps {
            if cfg.max_episode_s.is_some() {
                return Err(config_err(
                    "give max_episode_s or max_episode_steps, not both".to_string(),
                ));
            }
            cfg.set_time_limit_steps(n)?;
        }
        let mut scenario = match scenario {
            Some(s) => s,
            None => match argument("scenario").map(|a| a.default) {
                Some(DefaultValue::Str(name)) => {
                    ScenarioChoice::Fixed(Arc::new(Scenario::builtin(name)?))
                }
                _ => unreachable!("the scenario's default is a built-in name"),
            },
        };
        if let Some(v) = city {
            match &mut scenario {
                ScenarioChoice::Random(p) => *p = city_params(v)?,
                ScenarioChoice::Fixed(s) => {
                    return Err(config_err(format!(
                        "city = {v} needs scenario=\"random\" (the scenario is {:?}); allowed otherwise: None",
                        s.name
                    )));
                }
            }
        }
        if let ScenarioChoice::Fixed(s) = &scenario {
            check_task_on(&cfg.task, s)?;
        }
        Ok(EnvArguments {
            config: cfg,
            scenario,
            render_mode,
            render_view,
        })
    }
}

/// Checks a task against a fixed scenario: its target distance must lie on the scenario's
/// exact shortest path.
pub fn check_task_on(task: &Task, s: &Scenario) -> Result<()> {
    if task.target_distance_m.is_some() {
        let path = crate::world::scenario_shortest_path(s, super::task::TASK_PATH_CLEARANCE_M)?;
        task.check_path(path.length_m, &s.name)?;
    }
    Ok(())
}

/// The keys a task takes (`reset(options=...)`, `set_task`).
pub const TASK_KEYS: [&str; 2] = ["start", "target_distance"];

/// `base` with the task keys of `opts` changed (`start`: "ground" or "air"; `target_distance`:
/// a distance, a range (low, high), or None for the scenario's target). An unknown key or a
/// bad value is refused, naming what is allowed.
pub fn task_from_options(base: Task, opts: &[(String, Value)]) -> Result<Task> {
    let mut t = base;
    for (k, v) in opts {
        let arg = argument(k)
            .filter(|_| TASK_KEYS.contains(&k.as_str()))
            .ok_or_else(|| {
                config_err(format!(
                    "unknown task option {k:?}; allowed: {}",
                    TASK_KEYS.join(", ")
                ))
            })?;
        match (k.as_str(), v) {
            ("target_distance", Value::None) => t.target_distance_m = None,
            ("target_distance", _) => t.target_distance_m = Some(distance_range(arg, v)?),
            ("start", Value::Str(s)) => t.start = StartKind::parse(s)?,
            _ => return Err(arg.refuse(v)),
        }
    }
    t.validate()?;
    Ok(t)
}

/// A `target_distance` value: a number `d` (the range `(d, d)`) or a pair `(low, high)`.
pub fn distance_range(arg: &Argument, v: &Value) -> Result<(f64, f64)> {
    let (lo, hi) = match v {
        Value::Int(_) | Value::Float(_) => {
            let d = v.number().expect("a number");
            (d, d)
        }
        Value::Vector(x) if x.len() == 2 => (x[0], x[1]),
        _ => return Err(arg.refuse(v)),
    };
    let t = Task {
        target_distance_m: Some((lo, hi)),
        ..Task::default()
    };
    t.validate().map_err(|_| arg.refuse(v))?;
    Ok((lo, hi))
}

/// Procedural-city parameters from a `city` dict (unnamed keys keep their defaults), checked.
pub fn city_params(v: &Value) -> Result<CityParams> {
    let mut p = CityParams::default();
    let names = || {
        CITY_KEYS
            .iter()
            .map(|k| k.name)
            .collect::<Vec<_>>()
            .join(", ")
    };
    let Value::Dict(d) = v else {
        return Err(config_err(format!(
            "city must be a dict of {}; got {v}",
            names()
        )));
    };
    for (k, x) in d {
        let what = format!("city[{k:?}]");
        let n = number_of(&what, x)?;
        let f = match k.as_str() {
            "size_x" => &mut p.size_x_m,
            "size_y" => &mut p.size_y_m,
            "block_min" => &mut p.block_min_m,
            "block_max" => &mut p.block_max_m,
            "street_min" => &mut p.street_min_m,
            "street_max" => &mut p.street_max_m,
            "density" => &mut p.density,
            "height_min" => &mut p.height_min_m,
            "height_max" => &mut p.height_max_m,
            "ceiling" => &mut p.ceiling_m,
            "cruise_altitude" => &mut p.cruise_altitude_m,
            "setback" => &mut p.setback_max_m,
            "walls" => &mut p.walls,
            "turn" => &mut p.turn_deg,
            "shapes" => &mut p.shapes,
            _ => {
                return Err(config_err(format!(
                    "unknown city key {k:?}; allowed: {}",
                    names()
                )));
            }
        };
        *f = n;
    }
    p.validate().map_err(|e| config_err(format!("city: {e}")))?;
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_defaults_are_the_default_config() {
        let cfg = EnvConfig::default();
        for arg in ARGUMENTS {
            let want = match arg.default {
                DefaultValue::None => Value::None,
                DefaultValue::Int(i) => Value::Int(i as i128),
                DefaultValue::Number(v) => Value::Float(v),
                DefaultValue::Str(s) => Value::Str(s.to_string()),
            };
            match cfg.field(arg.name) {
                Some(got) => assert_eq!(got, want, "{}", arg.name),
                // the realism groups: off by default
                None if matches!(arg.kind, Kind::Options { .. }) => {
                    assert_eq!(want, Value::None, "{}", arg.name)
                }
                None => assert!(
                    [
                        "scenario",
                        "max_episode_steps",
                        "render_mode",
                        "render_view",
                        "city"
                    ]
                    .contains(&arg.name),
                    "{}",
                    arg.name
                ),
            }
        }
        assert_eq!(cfg.realism, Realism::default());
        // parsing nothing, or every default, gives the default config
        assert_eq!(EnvArguments::parse(&[], &[]).unwrap().config, cfg);
        let all: Vec<(String, Value)> = ARGUMENTS
            .iter()
            .map(|a| {
                let v = match a.default {
                    DefaultValue::None => Value::None,
                    DefaultValue::Int(i) => Value::Int(i as i128),
                    DefaultValue::Number(v) => Value::Float(v),
                    DefaultValue::Str(s) => Value::Str(s.to_string()),
                };
                (a.name.to_string(), v)
            })
            .collect();
        let parsed = EnvArguments::parse(&all, &[]).unwrap();
        assert_eq!(parsed.config, cfg);
        assert_eq!(parsed.render_mode, None);
        assert_eq!(parsed.render_view, "top");
    }

    #[test]
    fn an_unknown_view_is_named() {
        let e = EnvArguments::parse(&[("render_view".into(), Value::Str("side".into()))], &[])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("render_view")
                && e.contains("\"side\"")
                && e.contains("\"top\", \"chase\" or \"orbit\""),
            "{e}"
        );
        let ok = EnvArguments::parse(&[("render_view".into(), Value::Str("orbit".into()))], &[])
            .unwrap();
        assert_eq!(ok.render_view, "orbit");
    }

    #[test]
    fn every_realism_key_has_a_field() {
        for arg in ARGUMENTS {
            if let Kind::Options { keys, .. } = arg.kind {
                if arg.name == "depth_camera" {
                    continue; // not a realism group: super::sensors::camera_from maps its keys
                }
                if arg.name == "city" {
                    // not a realism group: city_params maps its keys
                    for k in keys {
                        let v = Value::Dict(vec![(
                            k.name.to_string(),
                            Value::Float(if k.name == "walls" { 0.5 } else { 1.0 }),
                        )]);
                        let e = city_params(&v)
                            .err()
                            .map(|e| e.to_string())
                            .unwrap_or_default();
                        assert!(!e.contains("unknown city key"), "city.{}: {e}", k.name);
                    }
                    continue;
                }
                for k in keys {
                    // the wind's speed has no field: it is drawn into the wind's velocity
                    let speed = arg.name == "wind" && k.name == "speed";
                    assert!(
                        k.vector
                            || speed
                            || realism_field(&mut Realism::default(), arg.name, k.name).is_some(),
                        "{}.{}",
                        arg.name,
                        k.name
                    );
                    if !(k.vector || speed) {
                        assert_eq!(
                            drawn_bounds(arg.name, k.name),
                            Some((k.min, k.max, k.unit)),
                            "{}.{}",
                            arg.name,
                            k.name
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn time_limit_in_steps_is_exact() {
        let scenario = Scenario::builtin("case1").unwrap();
        for hz in [1, 2, 4, 5, 10, 20, 25, 50, 100] {
            for n in [
                1u64,
                2,
                3,
                7,
                99,
                100,
                101,
                333,
                1000,
                12345,
                99_999_999 / (100 / hz as u64),
            ] {
                let mut c = EnvConfig {
                    control_hz: hz,
                    ..Default::default()
                };
                c.set_time_limit_steps(n).unwrap();
                assert_eq!(
                    super::super::termination::time_limit_steps(&scenario, c.max_episode_s, hz),
                    n,
                    "{n} at {hz} Hz"
                );
            }
        }
    }

    #[test]
    fn unknown_arguments_are_named() {
        let e = EnvArguments::parse(&[("lidar_ray".into(), Value::Int(3))], &["num_threads"])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("\"lidar_ray\"") && e.contains("lidar_rays") && e.contains("num_threads"),
            "{e}"
        );
    }

    #[test]
    fn control_rate_must_divide_physics() {
        let mut c = EnvConfig::default();
        for hz in [1, 2, 4, 5, 10, 20, 25, 50, 100] {
            c.control_hz = hz;
            assert!(c.validate().is_ok());
        }
        for hz in [0, 3, 30, 200] {
            c.control_hz = hz;
            assert!(c.validate().unwrap_err().to_string().contains("control_hz"));
        }
    }
}
