//! The table of the env's keyword arguments, [`ARGUMENTS`]: each argument's name, what it
//! accepts, its default, unit and help, and the texts and errors made from them. The
//! configuration (`config`) parses through it; the realism options check their ranges against
//! it; Python reads it (`_core.env_arguments()`).

use crate::env::action::ActionType;
use crate::env::observation::ObservationKind;
use crate::env::sensors::rings_allowed;
use crate::env::task::{MAX_TARGET_DISTANCE_M, ProgressKind, StartKind, VelocityFrame};
use crate::env::termination::DEFAULT_SUCCESS_RADIUS_M;
use crate::env::value::{Value, num};
use crate::error::{Error, config_err};
use crate::model::{MAX_TWR, MIN_TWR};
use crate::world::{BUILTIN_NAMES, MAX_FOV_DEG, MAX_IMAGE_SIDE};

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

pub(crate) const fn key(
    name: &'static str,
    max: f64,
    unit: &'static str,
    help: &'static str,
) -> Key {
    Key {
        name,
        min: 0.0,
        max,
        vector: false,
        unit,
        help,
    }
}

pub(crate) const fn number(min: f64, max: f64) -> Kind {
    Kind::Number {
        min,
        max,
        above_min: false,
    }
}

/// Largest wind `speed`, m/s (the `speed` row of the wind's keys).
pub(crate) const WIND_SPEED_MAX: f64 = 100.0;

pub(crate) const WIND_KEYS: &[Key] = &[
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

pub(crate) const DRAG_KEYS: &[Key] = &[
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

pub(crate) const RANDOMIZE_KEYS: &[Key] = &[
    key("mass", 0.9, "", "relative spread of the mass"),
    key("inertia", 0.9, "", "of the moments of inertia"),
    key("thrust", 0.9, "", "of the thrust coefficient"),
    key("drag", 0.9, "", "of the rotor drag coefficient"),
    key("arm", 0.9, "", "of the arm length"),
];

pub(crate) const CITY_KEYS: &[Key] = &[
    key("size_x", 1.0e5, "m", "extent of the city along x"),
    key("size_y", 1.0e5, "m", "extent along y"),
    key("block_min", 1.0e5, "m", "smallest block side"),
    key("block_max", 1.0e5, "m", "largest block side"),
    key("street_min", 1.0e5, "m", "narrowest street, at least 6"),
    key("street_max", 1.0e5, "m", "widest street"),
    key(
        "density",
        1.0,
        "",
        "probability that a block holds a building",
    ),
    key("height_min", 1.0e5, "m", "lowest building"),
    key("height_max", 1.0e5, "m", "tallest building"),
    key("ceiling", 1.0e5, "m", "ceiling of the flight volume"),
    key(
        "cruise_altitude",
        1.0e5,
        "m",
        "cruise and target altitude, below the ceiling",
    ),
    key(
        "setback",
        1.0e5,
        "m",
        "largest setback of a building from each side of its block, below half of block_min",
    ),
    key(
        "walls",
        1.0,
        "",
        "probability that the east-west street beside a block is closed by a wall square to the target line",
    ),
    key(
        "turn",
        180.0,
        "deg",
        "the whole city turned about its centre by an angle drawn in [-turn, turn]; 180: any start-to-target bearing",
    ),
    key(
        "shapes",
        1.0,
        "",
        "probability that a block's building is a rotated rectangle, an L, T or U, a courtyard or a row of houses rather than a box",
    ),
];

pub(crate) const OBS_NOISE_KEYS: &[Key] = &[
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

pub(crate) const CAMERA_KEYS: &[Key] = &[
    Key {
        name: "width",
        min: 1.0,
        max: MAX_IMAGE_SIDE as f64,
        vector: false,
        unit: "pixels",
        help: "image width",
    },
    Key {
        name: "height",
        min: 1.0,
        max: MAX_IMAGE_SIDE as f64,
        vector: false,
        unit: "pixels",
        help: "image height",
    },
    Key {
        name: "fov_deg",
        min: 0.0,
        max: MAX_FOV_DEG,
        vector: false,
        unit: "deg",
        help: "horizontal field of view, in (0, 170); square pixels",
    },
    Key {
        name: "pitch_deg",
        min: -90.0,
        max: 90.0,
        vector: false,
        unit: "deg",
        help: "optical axis above the body's forward axis, negative looks down",
    },
    Key {
        name: "hz",
        min: 0.0,
        max: PHYSICS_HZ as f64,
        vector: false,
        unit: "Hz",
        help: "frame rate, dividing control_hz, the frame held between frames; 0: every agent step",
    },
];

/// Declares every keyword argument of the env once, in the order of its signature, and hands
/// the declarations to `$then`, a macro that makes something of them: [`ARGUMENTS`] here, the
/// configuration's lookup, parse and defaults in `config`. Each entry is the argument's name;
/// where a field of `EnvConfig` holds it, `in field` (a field of the config) or
/// `within part.field` (a field of one of its parts); then its row of the table (what it
/// accepts, whether `None` is allowed, its default, unit and help). An argument without a
/// field (the scenario, the realism groups, ...) is read by hand in `EnvArguments::parse`.
macro_rules! with_env_arguments {
    ($then:ident) => {
        $then! {
            scenario {
                kind: Kind::Scenario,
                optional: false,
                default: DefaultValue::Str("case1"),
                unit: "",
                help: "the map: a built-in case of the paper city, \"random\" (a new procedural city from each reset seed), a .toml file (docs/scenarios.md), a Scenario, or a list of them (each reset flies one entry, drawn from the reset seed; in make_vec env i flies entry i % len, and an entry that is itself a list of scenarios is a pool: that env draws one of them at each reset, from the reset seed)",
            }
            action_type in action_type {
                kind: Kind::Choice(&ActionType::NAMES),
                optional: false,
                default: DefaultValue::Str("rotor"),
                unit: "",
                help: "how actions drive the drone: rotor commands, attitude set-points or velocity set-points",
            }
            lidar_rays in lidar_rays {
                kind: Kind::Int {
                    min: 0,
                    max: MAX_LIDAR_RAYS as i64,
                },
                optional: false,
                default: DefaultValue::Int(16),
                unit: "",
                help: "number of horizontal range-sensor rays",
            }
            lidar_range in lidar_range_m {
                kind: number(MIN_LIDAR_RANGE_M, MAX_LIDAR_RANGE_M),
                optional: false,
                default: DefaultValue::Number(30.0),
                unit: "m",
                help: "range of the sensor; observed ranges are divided by it",
            }
            control_hz in control_hz {
                kind: Kind::Rate,
                optional: false,
                default: DefaultValue::Int(100),
                unit: "Hz",
                help: "rate at which the agent acts",
            }
            max_episode_s in max_episode_s {
                kind: Kind::Number {
                    min: 0.0,
                    max: MAX_EPISODE_S,
                    above_min: true,
                },
                optional: true,
                default: DefaultValue::None,
                unit: "s",
                help: "time limit; None: 1.5 * straight line / (1 m/s) + cruise altitude / (0.5 m/s) + 60 s",
            }
            max_episode_steps {
                kind: Kind::Int {
                    min: 1,
                    max: (MAX_EPISODE_S * PHYSICS_HZ as f64) as i64,
                },
                optional: true,
                default: DefaultValue::None,
                unit: "steps",
                help: "time limit in agent steps (at most 1e6 s at control_hz), instead of max_episode_s; gym.make hands it to gymnasium's TimeLimit",
            }
            twr within params.twr {
                kind: Kind::Number {
                    min: MIN_TWR,
                    max: MAX_TWR,
                    above_min: true,
                },
                optional: false,
                default: DefaultValue::Number(2.0),
                unit: "",
                help: "thrust-to-weight ratio: TF_max = twr * TF_hover",
            }
            success_radius in success_radius_m {
                kind: Kind::Number {
                    min: 0.0,
                    max: MAX_REWARD_TERM,
                    above_min: true,
                },
                optional: false,
                default: DefaultValue::Number(DEFAULT_SUCCESS_RADIUS_M),
                unit: "m",
                help: "the target is reached within this distance",
            }
            effort_weight in effort_weight {
                kind: number(0.0, MAX_REWARD_TERM),
                optional: false,
                default: DefaultValue::Number(0.01),
                unit: "",
                help: "weight of the control-effort cost per agent step",
            }
            success_reward in success_reward {
                kind: number(0.0, MAX_REWARD_TERM),
                optional: false,
                default: DefaultValue::Number(100.0),
                unit: "",
                help: "reward on reaching the target",
            }
            crash_penalty in crash_penalty {
                kind: number(0.0, MAX_REWARD_TERM),
                optional: false,
                default: DefaultValue::Number(100.0),
                unit: "",
                help: "penalty on a crash (building, ground after take-off, out of bounds)",
            }
            wind {
                kind: Kind::Options {
                    keys: WIND_KEYS,
                    scalar: Scalar::Vector("velocity"),
                },
                optional: true,
                default: DefaultValue::None,
                unit: "m/s",
                help: "steady wind (wx, wy[, wz]) or a dict of its keys, acting through air drag (0.25 N s/m without drag)",
            }
            drag {
                kind: Kind::Options {
                    keys: DRAG_KEYS,
                    scalar: Scalar::Sets(&["linear"]),
                },
                optional: true,
                default: DefaultValue::None,
                unit: "N s/m",
                help: "air drag: a translational coefficient, or a dict of its keys",
            }
            randomize {
                kind: Kind::Options {
                    keys: RANDOMIZE_KEYS,
                    scalar: Scalar::SetsAll,
                },
                optional: true,
                default: DefaultValue::None,
                unit: "",
                help: "per-episode relative spread (uniform in 1 +- spread) of every parameter, or a dict of its keys",
            }
            motor_tau {
                kind: Kind::Drawn {
                    min: 0.0,
                    max: 10.0,
                },
                optional: true,
                default: DefaultValue::None,
                unit: "s",
                help: "first-order rotor lag time constant",
            }
            obs_noise {
                kind: Kind::Options {
                    keys: OBS_NOISE_KEYS,
                    scalar: Scalar::Refused,
                },
                optional: true,
                default: DefaultValue::None,
                unit: "",
                help: "Gaussian observation noise, a dict of its keys",
            }
            observation in observation {
                kind: Kind::Choice(&ObservationKind::NAMES),
                optional: false,
                default: DefaultValue::Str("state"),
                unit: "",
                help: "the observation's layout: \"state\" (world position, offsets and velocities in m and m/s, what the baselines read) or \"egocentric\" (made for learning: no absolute x, y; target, velocity and ranges in the heading frame, scaled; docs/learning.md)",
            }
            seen_patch in seen_patch {
                kind: Kind::Int { min: 0, max: 31 },
                optional: false,
                default: DefaultValue::Int(0),
                unit: "cells",
                help: "with observation=\"egocentric\": side of a square patch of the seen map (what the lidar has seen, the sensed baseline's map) around the drone in its heading frame, 2 m cells, 1 = occupied; 0: none",
            }
            velocity_frame in velocity_frame {
                kind: Kind::Choice(&VelocityFrame::NAMES),
                optional: false,
                default: DefaultValue::Str("world"),
                unit: "",
                help: "frame of velocity actions: \"world\" (x, y), \"body\" (forward, left: the frame of the lidar rays) or \"yaw_hold\" (world x, y, the yaw rate held at 0)",
            }
            start within task.start {
                kind: Kind::Choice(&StartKind::NAMES),
                optional: false,
                default: DefaultValue::Str("ground"),
                unit: "",
                help: "where episodes start: on the ground at the scenario's start, or in the air above it at cruise altitude, level and at rest",
            }
            target_distance within task.target_distance_m {
                kind: Kind::Range {
                    min: 0.0,
                    max: MAX_TARGET_DISTANCE_M,
                },
                optional: true,
                default: DefaultValue::None,
                unit: "m",
                help: "the target at this distance along the exact shortest path (2 m clearance) from the start, or at one drawn uniformly from a range (low, high); a fixed scenario refuses a distance beyond its path, a city's path shorter than the draw keeps its own target; None: the scenario's target",
            }
            progress in progress {
                kind: Kind::Choice(&ProgressKind::NAMES),
                optional: false,
                default: DefaultValue::Str("euclidean"),
                unit: "",
                help: "the reward's progress term: metres closer to the target in a straight line, or along the exact shortest path among the buildings (\"path\")",
            }
            time_cost in time_cost {
                kind: number(0.0, MAX_REWARD_TERM),
                optional: false,
                default: DefaultValue::Number(0.0),
                unit: "1/s",
                help: "reward subtracted per second of flight",
            }
            clearance_weight in clearance_weight {
                kind: number(0.0, MAX_REWARD_TERM),
                optional: false,
                default: DefaultValue::Number(0.0),
                unit: "",
                help: "weight of the clearance cost per agent step: max(0, 1 - shortest lidar range / 2 m)",
            }
            stall_s in stall_s {
                kind: Kind::Number {
                    min: 0.0,
                    max: MAX_EPISODE_S,
                    above_min: true,
                },
                optional: true,
                default: DefaultValue::None,
                unit: "s",
                help: "end the episode (terminated, info stalled, minus crash_penalty) when the progress distance has not come 1 m below its best for this long; None: never",
            }
            city {
                kind: Kind::Options {
                    keys: CITY_KEYS,
                    scalar: Scalar::Refused,
                },
                optional: true,
                default: DefaultValue::None,
                unit: "",
                help: "with scenario=\"random\": the procedural cities' parameters, a dict of its keys (the others keep their defaults)",
            }
            lidar_rings in lidar_rings {
                kind: Kind::Rings,
                optional: true,
                default: DefaultValue::None,
                unit: "deg",
                help: "rings of range rays at these elevations (degrees above the horizontal; body-fixed with frame=\"body\"), each of rays rays at azimuth 2 pi k / rays from straight ahead, ground and buildings seen, ranges over lidar_range after the horizontal ones (docs/sensors.md); None: none",
            }
            depth_camera in depth_camera {
                kind: Kind::Options {
                    keys: CAMERA_KEYS,
                    scalar: Scalar::Refused,
                },
                optional: true,
                default: DefaultValue::None,
                unit: "",
                help: "a forward pinhole depth camera on the body: the observation becomes a dict of \"state\" (the vector) and \"depth\" (uint8, (1, height, width), 255 * distance along the pixel's ray / lidar_range, 255 for nothing within range, ground and buildings seen; docs/sensors.md), a dict of its keys; None: none",
            }
            render_mode {
                kind: Kind::Choice(&["human", "rgb_array"]),
                optional: true,
                default: DefaultValue::None,
                unit: "",
                help: "\"rgb_array\": a picture of the flight (as render_view says); \"human\": the same in a window",
            }
            render_view {
                kind: Kind::Choice(&RENDER_VIEWS),
                optional: false,
                default: DefaultValue::Str("top"),
                unit: "",
                help: "the picture of render_mode: \"top\" (top-down map), \"chase\" (3-D, behind and above the drone along its heading) or \"orbit\" (3-D, circling the scene); docs/rendering.md",
            }
        }
    };
}
pub(crate) use with_env_arguments;

/// Makes [`ARGUMENTS`] from the declarations of `with_env_arguments`.
macro_rules! argument_table {
    ($($name:ident $(in $field:ident)? $(within $part:ident . $pfield:ident)? { $($row:tt)* })*) => {
        /// Every keyword argument of the env, in the order of its signature.
        pub const ARGUMENTS: &[Argument] = &[$(Argument {
            name: stringify!($name),
            $($row)*
        }),*];
    };
}

with_env_arguments!(argument_table);

/// The realism arguments, whose numbers may each be a range `(low, high)` drawn per episode
/// (the vector `wind["velocity"]` excepted).
pub const DRAWN_ARGUMENTS: [&str; 5] = ["wind", "drag", "randomize", "motor_tau", "obs_noise"];

/// What a range of a realism number allows, for the texts and errors.
pub(crate) const RANGE_TEXT: &str = "a range (low, high) within it drawn uniformly per episode";

/// The views of `render_mode`'s picture (the `render_view` argument), the default first.
pub const RENDER_VIEWS: [&str; 3] = ["top", "chase", "orbit"];

/// The row of [`ARGUMENTS`] named `name`.
pub fn argument(name: &str) -> Option<&'static Argument> {
    ARGUMENTS.iter().find(|a| a.name == name)
}

/// The rates that divide [`PHYSICS_HZ`]: `1, 2, 4, 5, 10, 20, 25, 50 or 100`.
pub(crate) fn rate_list() -> String {
    let d: Vec<String> = (1..=PHYSICS_HZ)
        .filter(|d| PHYSICS_HZ.is_multiple_of(*d))
        .map(|d| d.to_string())
        .collect();
    let (last, rest) = d.split_last().expect("PHYSICS_HZ > 0");
    format!("{} or {last}", rest.join(", "))
}

impl Kind {
    /// Whether the finite-number kind admits `v`.
    pub(crate) fn admits(&self, v: f64) -> bool {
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
        .for_argument(self.name, || self.allowed())
    }
}
