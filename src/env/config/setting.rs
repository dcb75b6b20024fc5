//! How a field of the configuration takes a value from, and gives one to, its row of the
//! argument table ([`Setting`]): the one conversion per field type that the lookup, the parse
//! and the defaults made by `with_env_arguments` (super) go through.

use crate::env::action::ActionType;
use crate::env::arguments::{Argument, DefaultValue, Kind};
use crate::env::observation::ObservationKind;
use crate::env::sensors::{DepthCamera, LidarRings, camera_from, rings_from};
use crate::env::task::{ProgressKind, StartKind, VelocityFrame};
use crate::env::value::Value;
use crate::error::Result;

use super::task::distance_range;

/// A field type that an env argument sets: read from a value its row allows (anything else is
/// refused with the row's message), and written back as the bindings would give it.
pub(crate) trait Setting: Sized {
    /// The field's value for `v`, or the row's refusal.
    fn from_value(arg: &Argument, v: &Value) -> Result<Self>;

    /// The value the field holds, as the bindings would give it.
    fn to_value(&self) -> Value;

    /// The row's default.
    fn from_default(arg: &Argument) -> Self {
        Self::from_value(arg, &default_value(arg.default)).unwrap_or_else(|e| {
            panic!("the default of {} is refused by its own row: {e}", arg.name)
        })
    }
}

/// A table default as a value.
pub(crate) fn default_value(d: DefaultValue) -> Value {
    match d {
        DefaultValue::None => Value::None,
        DefaultValue::Int(i) => Value::Int(i as i128),
        DefaultValue::Number(v) => Value::Float(v),
        DefaultValue::Str(s) => Value::Str(s.to_string()),
    }
}

/// An integer value, or the row's refusal.
fn int(arg: &Argument, v: &Value) -> Result<i128> {
    match v {
        Value::Int(i) => Ok(*i),
        _ => Err(arg.refuse(v)),
    }
}

/// One of a choice row's names, or the row's refusal.
pub(super) fn choice(arg: &Argument, v: &Value) -> Result<&'static str> {
    match (arg.kind, v) {
        (Kind::Choice(names), Value::Str(s)) => names
            .iter()
            .copied()
            .find(|n| n == s)
            .ok_or_else(|| arg.refuse(v)),
        _ => Err(arg.refuse(v)),
    }
}

// the field types hold every allowed value; a value they cannot hold is refused with the same
// message as one out of range (the ranges themselves are checked by EnvConfig::validate)

/// An integer field: an integer value it can hold.
macro_rules! integer_setting {
    ($($t:ty),*) => {$(
        impl Setting for $t {
            fn from_value(arg: &Argument, v: &Value) -> Result<Self> {
                <$t>::try_from(int(arg, v)?).map_err(|_| arg.refuse(v))
            }

            fn to_value(&self) -> Value {
                Value::Int(*self as i128)
            }
        }
    )*};
}

integer_setting!(usize, u32, u64);

impl Setting for f64 {
    fn from_value(arg: &Argument, v: &Value) -> Result<Self> {
        match v {
            Value::Int(i) => Ok(*i as f64),
            Value::Float(x) => Ok(*x),
            _ => Err(arg.refuse(v)),
        }
    }

    fn to_value(&self) -> Value {
        Value::Float(*self)
    }
}

/// An optional field: `None` is off (or the default the row's help states).
impl<T: Setting> Setting for Option<T> {
    fn from_value(arg: &Argument, v: &Value) -> Result<Self> {
        match v {
            Value::None => Ok(None),
            _ => T::from_value(arg, v).map(Some),
        }
    }

    fn to_value(&self) -> Value {
        self.as_ref().map_or(Value::None, T::to_value)
    }
}

/// The names of a choice row, each the name of one variant.
macro_rules! named_setting {
    ($($t:ty),*) => {$(
        impl Setting for $t {
            fn from_value(arg: &Argument, v: &Value) -> Result<Self> {
                <$t>::parse(choice(arg, v)?)
            }

            fn to_value(&self) -> Value {
                Value::Str(self.name().to_string())
            }
        }
    )*};
}

named_setting!(
    ActionType,
    ObservationKind,
    VelocityFrame,
    StartKind,
    ProgressKind
);

/// A distance, or a range `(low, high)` drawn per episode (`target_distance`).
impl Setting for (f64, f64) {
    fn from_value(arg: &Argument, v: &Value) -> Result<Self> {
        distance_range(arg, v)
    }

    fn to_value(&self) -> Value {
        let (lo, hi) = *self;
        if lo == hi {
            Value::Float(lo)
        } else {
            Value::Vector(vec![lo, hi])
        }
    }
}

impl Setting for LidarRings {
    fn from_value(_: &Argument, v: &Value) -> Result<Self> {
        rings_from(v)
    }

    fn to_value(&self) -> Value {
        Value::Dict(vec![
            (
                "elevations".into(),
                Value::Vector(self.elevations_deg.clone()),
            ),
            ("rays".into(), Value::Int(self.rays as i128)),
            ("frame".into(), Value::Str(self.frame.name().into())),
        ])
    }
}

impl Setting for DepthCamera {
    fn from_value(_: &Argument, v: &Value) -> Result<Self> {
        camera_from(v)
    }

    fn to_value(&self) -> Value {
        Value::Dict(vec![
            ("width".into(), Value::Int(self.width as i128)),
            ("height".into(), Value::Int(self.height as i128)),
            ("fov_deg".into(), Value::Float(self.fov_deg)),
            ("pitch_deg".into(), Value::Float(self.pitch_deg)),
            ("hz".into(), Value::Int(self.hz as i128)),
        ])
    }
}
