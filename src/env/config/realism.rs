//! The realism arguments (`wind`, `drag`, `randomize`, `motor_tau`, `obs_noise`) from their
//! values: numbers set on the configuration's [`Realism`], ranges drawn per episode gathered in
//! [`RealismDraws`], each checked against the table's range.

use crate::env::arguments::*;
use crate::env::realism::{Drawn, Realism, RealismDraws, realism_field};
use crate::env::value::{Value, num, py_float};
use crate::error::{Result, config_err};

/// The range a realism number allows and its unit: `key` of the group `arg`, or `motor_tau`
/// (the key `""`); `None` for anything else, the vector `wind["velocity"]` and the wind's
/// `speed` (which has no field) included.
pub(crate) fn drawn_bounds(arg: &str, key: &str) -> Option<(f64, f64, &'static str)> {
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
pub(crate) fn table_order(arg: &str, key: &str) -> usize {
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
pub(crate) fn range_of(
    what: &str,
    v: &Value,
    min: f64,
    max: f64,
    unit: &str,
) -> Result<(f64, f64)> {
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
pub(crate) fn set_drawn(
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

/// The error's text for a wind given both a `speed` and a `velocity`.
pub(crate) const SPEED_WITH_VELOCITY: &str = "wind: give speed (a horizontal wind, its direction drawn per episode) or velocity (a fixed wind), not both";

/// Sets a realism group `arg` (wind, drag, randomize, obs_noise) from its value; a number given
/// as a range goes into `draws`.
pub(crate) fn set_options(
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
