//! A value from Python (or any caller) before it is checked against its env argument, and how
//! the tables and errors print numbers. A leaf: the argument table, the configuration and the
//! sensors read it, it reads nothing of theirs.

use std::sync::Arc;

use crate::error::{Result, config_err};
use crate::world::Scenario;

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
pub(crate) fn py_float(v: f64) -> String {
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
    pub(crate) fn number(&self) -> Option<f64> {
        match self {
            Value::Int(i) => Some(*i as f64),
            Value::Float(v) => Some(*v),
            _ => None,
        }
    }
}

/// A number as the table prints it: `30`, `0.01`, `1e4`.
pub(crate) fn num(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1.0e4 || v.abs() < 1.0e-3) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// A number for `what`, or the error saying it must be one.
pub(crate) fn number_of(what: &str, v: &Value) -> Result<f64> {
    v.number()
        .ok_or_else(|| config_err(format!("{what} must be a number, got {v}")))
}
