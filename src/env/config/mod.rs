//! Environment configuration: plain data with units and defaults, validated when built.
//!
//! Every keyword argument of the env is declared once, in [`ARGUMENTS`]: its name, default,
//! what it allows, unit and help. The bindings turn Python values into [`Value`]s and
//! [`EnvArguments::parse`] turns those into an [`EnvConfig`] through the table;
//! [`EnvConfig::validate`] checks every range against it. The Python package reads the table
//! (`_core.env_arguments()`) for its signatures, docstrings, README table and command-line
//! help (docs/architecture.md, "A new sensor").

use std::sync::Arc;

use crate::env::action::ActionType;
use crate::env::arguments::*;
use crate::env::observation::{ObservationKind, ObservationLayout};
use crate::env::realism::RealismDraws;
use crate::env::sensors::{DepthCamera, LidarRings};
use crate::env::task::{ProgressKind, Task, VelocityFrame};
use crate::env::value::Value;
use crate::error::{ArgumentError, Error, Result, config_err};
use crate::model::Params;
use crate::world::{BUILTIN_NAMES, CityParams, Scenario};

mod city;
mod realism;
mod setting;
mod task;

pub use city::city_params;
use realism::table_order;
pub(crate) use realism::{check_draws, set_drawn, set_options};
use setting::Setting;
pub use task::{TASK_KEYS, check_task_on, distance_range, task_from_options};

/// Everything that shapes an environment besides its scenario. Each field that an argument
/// sets takes its default, and its range, from the argument's row in `with_env_arguments`
/// (crate::env::arguments); the field order is the snapshot's serde layout.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnvConfig {
    /// How actions drive the drone.
    pub action_type: ActionType,
    /// Number of horizontal range-sensor rays.
    pub lidar_rays: usize,
    /// Range of the sensor, m; observed ranges are divided by it.
    pub lidar_range_m: f64,
    /// Rate at which the agent acts, Hz.
    pub control_hz: u32,
    /// Quadrotor parameters.
    pub params: Params,
    /// Episode time limit, s; `None` means `1.5 * straight line / (1 m/s) +
    /// cruise altitude / (0.5 m/s) + 60 s`, long enough for the paper's baseline at 1 m/s.
    pub max_episode_s: Option<f64>,
    /// The target is reached within this distance, m.
    pub success_radius_m: f64,
    /// Weight of the control-effort cost per agent step.
    pub effort_weight: f64,
    /// Reward on reaching the target.
    pub success_reward: f64,
    /// Penalty on a crash, subtracted.
    pub crash_penalty: f64,
    /// Wind, drag, randomisation, rotor lag, observation noise.
    pub realism: super::realism::Realism,
    /// The observation's layout.
    pub observation: ObservationKind,
    /// Side of the egocentric seen-map patch, cells.
    pub seen_patch: usize,
    /// Frame of velocity actions.
    pub velocity_frame: VelocityFrame,
    /// Start and target of every episode.
    pub task: Task,
    /// The reward's progress term.
    pub progress: ProgressKind,
    /// Reward subtracted per second.
    pub time_cost: f64,
    /// Weight of the clearance cost per agent step.
    pub clearance_weight: f64,
    /// Stall limit, s.
    pub stall_s: Option<f64>,
    /// Rings of range rays. Not in the serde form: snapshots carry the sensors
    /// in a section of their own, after the rest, only when there are any (single::snapshot).
    #[serde(skip)]
    pub lidar_rings: Option<LidarRings>,
    /// The depth camera; not in the serde form, as `lidar_rings`.
    #[serde(skip)]
    pub depth_camera: Option<DepthCamera>,
    /// The realism numbers drawn per episode;
    /// `realism` then holds each drawn field at its low bound. Not in the serde form: snapshots
    /// carry it in a section of its own, only when there is one (single::snapshot).
    #[serde(skip)]
    pub realism_draws: Option<RealismDraws>,
}

/// Makes, from the declarations of `with_env_arguments` (crate::env::arguments), the defaults
/// of [`EnvConfig`] and the lookup and parse of every argument a field holds: one arm per
/// argument, through the field type's [`Setting`].
macro_rules! config_fields {
    ($($name:ident $(in $field:ident)? $(within $part:ident . $pfield:ident)? { $($row:tt)* })*) => {
        impl Default for EnvConfig {
            /// Every argument at its table default; the parts no argument sets whole at theirs:
            /// the paper's drone, the realism off, the scenario's start and target.
            fn default() -> Self {
                #[allow(unused_mut)]
                let mut c = EnvConfig {
                    $($($field: Setting::from_default(row(stringify!($name))),)?)*
                    params: Params::paper(),
                    realism: super::realism::Realism::default(),
                    task: Task::default(),
                    realism_draws: None,
                };
                $($(c.$part.$pfield = Setting::from_default(row(stringify!($name)));)?)*
                c
            }
        }

        impl EnvConfig {
            /// The value of the field behind argument `name`, if a field holds it.
            fn held(&self, name: &str) -> Option<Value> {
                match name {
                    $($(stringify!($name) => Some(self.$field.to_value()),)?)*
                    $($(stringify!($name) => Some(self.$part.$pfield.to_value()),)?)*
                    _ => None,
                }
            }

            /// Sets the field behind `arg` from `v`; `Ok(false)` when no field holds it.
            fn set_held(&mut self, arg: &Argument, v: &Value) -> Result<bool> {
                match arg.name {
                    $($(stringify!($name) => self.$field = Setting::from_value(arg, v)?,)?)*
                    $($(stringify!($name) => self.$part.$pfield = Setting::from_value(arg, v)?,)?)*
                    _ => return Ok(false),
                }
                Ok(true)
            }
        }
    };
}

with_env_arguments!(config_fields);

/// The row of an argument that the table declares.
fn row(name: &str) -> &'static Argument {
    argument(name).expect("with_env_arguments declares it")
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
        match name {
            // the rotor lag lives in the realism options, drawn or not (set_drawn)
            "motor_tau" => Some(if self.realism.motor_tau_s == 0.0 {
                Value::None
            } else {
                Value::Float(self.realism.motor_tau_s)
            }),
            _ => self.held(name),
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

/// The default of key `key` of the options argument `arg`, where the key has one of its own:
/// the depth camera's (`DepthCamera::default`) and the procedural city's (`CityParams::default`).
/// The realism groups' keys have none: a group not given is off. Python reads these through
/// `_core.env_arguments()`, as it reads the arguments' defaults.
pub fn key_default(arg: &str, key: &str) -> Option<f64> {
    match arg {
        "depth_camera" => match DepthCamera::default().to_value() {
            Value::Dict(d) => d.into_iter().find(|(k, _)| k == key)?.1.number(),
            _ => None,
        },
        "city" => city::city_field(&mut CityParams::default(), key).map(|v| *v),
        _ => None,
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

impl EnvArguments {
    /// The arguments from `(name, value)` pairs through [`ARGUMENTS`] (unnamed ones take their
    /// defaults), validated. An unknown name is refused with the list of allowed ones (and
    /// `also_allowed`, the caller's own arguments, in that list).
    ///
    /// A configuration error while reading one argument names it ([`Error::Argument`]: its
    /// name and what it allows, for Python's `ConfigError.argument` and `.allowed`).
    pub fn parse(values: &[(String, Value)], also_allowed: &[&str]) -> Result<EnvArguments> {
        let mut current = None;
        Self::parse_naming(values, also_allowed, &mut current).map_err(|e| match current {
            Some(name) => e.for_argument(name, || {
                argument(name).map_or_else(String::new, |a| a.allowed())
            }),
            None => e,
        })
    }

    /// [`EnvArguments::parse`], keeping in `current` the argument being read when it fails.
    fn parse_naming<'a>(
        values: &'a [(String, Value)],
        also_allowed: &[&str],
        current: &mut Option<&'a str>,
    ) -> Result<EnvArguments> {
        let mut cfg = EnvConfig::default();
        let mut scenario = None;
        let mut render_mode = None;
        let mut render_view = RENDER_VIEWS[0];
        let mut steps = None;
        let mut city: Option<&Value> = None;
        let mut draws = RealismDraws::default();
        for (name, v) in values {
            *current = Some(name);
            let Some(arg) = argument(name) else {
                let mut allowed: Vec<&str> = ARGUMENTS.iter().map(|a| a.name).collect();
                allowed.extend_from_slice(also_allowed);
                let allowed = allowed.join(", ");
                return Err(Error::Argument(Box::new(ArgumentError {
                    argument: name.clone(),
                    message: format!("unknown argument {name:?}; allowed: {allowed}"),
                    allowed,
                })));
            };
            if matches!(v, Value::None) && arg.optional {
                continue;
            }
            if cfg.set_held(arg, v)? {
                continue;
            }
            // the arguments no field of the config holds
            match name.as_str() {
                "scenario" => scenario = Some(resolve_scenario(v)?),
                "max_episode_steps" => steps = Some(u64::from_value(arg, v)?),
                "motor_tau" => set_drawn(&mut cfg.realism, &mut draws, name, "", name, v)?,
                "render_mode" => render_mode = Some(setting::choice(arg, v)?),
                "render_view" => render_view = setting::choice(arg, v)?,
                "city" => city = Some(v),
                _ => match arg.kind {
                    Kind::Options { keys, scalar } => {
                        set_options(&mut cfg.realism, &mut draws, arg, keys, scalar, v)?
                    }
                    _ => unreachable!("argument {name} has no conversion"),
                },
            }
        }
        *current = None;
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
                ScenarioChoice::Random(p) => {
                    *p = city_params(v).map_err(|e| {
                        e.for_argument("city", || {
                            argument("city").map_or_else(String::new, |a| a.allowed())
                        })
                    })?
                }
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

#[cfg(test)]
mod tests {
    use super::realism::drawn_bounds;
    use super::*;
    use crate::env::realism::{Realism, realism_field};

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
