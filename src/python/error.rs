//! The one mapping from the core's [`Error`] into Python exceptions:
//!
//! ```text
//! DroneBuildingsError(Exception)
//! ├── ScenarioError(DroneBuildingsError, ValueError)   bad scenario values or TOML
//! ├── ConfigError(DroneBuildingsError, ValueError)     a configuration value out of range
//! ├── ActionError(DroneBuildingsError, ValueError)     an action of the wrong shape, NaN, inf
//! ├── ResetNeeded(DroneBuildingsError, RuntimeError)   step before reset / after the end
//! └── PlanningError(DroneBuildingsError, RuntimeError) no path could be found
//! ```

use pyo3::exceptions::{PyException, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

use crate::error::Error;

struct Classes {
    root: Py<PyType>,
    scenario: Py<PyType>,
    config: Py<PyType>,
    action: Py<PyType>,
    reset: Py<PyType>,
    plan: Py<PyType>,
}

static CLASSES: PyOnceLock<Classes> = PyOnceLock::new();

fn make<'py>(
    py: Python<'py>,
    name: &str,
    bases: Bound<'py, PyTuple>,
    doc: &str,
) -> PyResult<Bound<'py, PyType>> {
    let dict = PyDict::new(py);
    dict.set_item("__module__", "drone_buildings")?;
    dict.set_item("__doc__", doc)?;
    let ty = py
        .import("builtins")?
        .getattr("type")?
        .call1((name, bases, dict))?;
    Ok(ty.cast_into::<PyType>()?)
}

fn classes(py: Python<'_>) -> PyResult<&Classes> {
    CLASSES.get_or_try_init(py, || {
        let root = make(
            py,
            "DroneBuildingsError",
            PyTuple::new(py, [py.get_type::<PyException>()])?,
            "Base of every error raised by drone_buildings.",
        )?;
        let value = py.get_type::<PyValueError>();
        let runtime = py.get_type::<PyRuntimeError>();
        let sub = |name: &str, base: &Bound<'_, PyType>, doc: &str| -> PyResult<Py<PyType>> {
            Ok(make(
                py,
                name,
                PyTuple::new(py, [root.clone(), base.clone()])?,
                doc,
            )?
            .unbind())
        };
        Ok(Classes {
            scenario: sub(
                "ScenarioError",
                &value,
                "A scenario with bad values, or malformed scenario TOML.",
            )?,
            config: sub(
                "ConfigError",
                &value,
                "A configuration value outside its allowed range.",
            )?,
            action: sub(
                "ActionError",
                &value,
                "An action of the wrong shape or with non-finite values.",
            )?,
            reset: sub(
                "ResetNeeded",
                &runtime,
                "step() before reset() or after the episode ended.",
            )?,
            plan: sub(
                "PlanningError",
                &runtime,
                "No collision-free path could be found.",
            )?,
            root: root.unbind(),
        })
    })
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let c = classes(py)?;
    for (name, ty) in [
        ("DroneBuildingsError", &c.root),
        ("ScenarioError", &c.scenario),
        ("ConfigError", &c.config),
        ("ActionError", &c.action),
        ("ResetNeeded", &c.reset),
        ("PlanningError", &c.plan),
    ] {
        m.add(name, ty.bind(py))?;
    }
    Ok(())
}

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        Python::attach(|py| match classes(py) {
            Ok(c) => {
                let ty = match &e {
                    Error::Scenario(_) | Error::Toml(_) => &c.scenario,
                    Error::Config(_) => &c.config,
                    Error::Action(_) => &c.action,
                    Error::State(_) => &c.reset,
                    Error::Plan(_) => &c.plan,
                    Error::Io(_) => &c.scenario,
                };
                PyErr::from_type(ty.bind(py).clone(), e.to_string())
            }
            Err(err) => err,
        })
    }
}
