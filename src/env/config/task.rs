//! The task arguments (`start`, `target_distance`) and their check against a fixed scenario.

use crate::env::arguments::*;
use crate::env::task::{StartKind, Task};
use crate::env::value::Value;
use crate::error::{Result, config_err};
use crate::world::Scenario;

/// Checks a task against a fixed scenario: its target distance must lie on the scenario's
/// exact shortest path.
pub fn check_task_on(task: &Task, s: &Scenario) -> Result<()> {
    if task.target_distance_m.is_some() {
        let path =
            crate::world::scenario_shortest_path(s, crate::env::task::TASK_PATH_CLEARANCE_M)?;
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
