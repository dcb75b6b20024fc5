//! The one mapping from the core's [`Error`] into Python exceptions:
//!
//! ```text
//! DroneBuildingsError(Exception)
//! ├── ScenarioError(DroneBuildingsError, ValueError)   bad scenario values or TOML
//! │   └── FileError(ScenarioError, OSError)            a file that cannot be read (.errno,
//! │                                                    .filename, .strerror)
//! ├── ConfigError(DroneBuildingsError, ValueError)     a configuration value out of range
//! │                                                    (.argument, .allowed: None when the
//! │                                                    error is not about one argument)
//! ├── ActionError(DroneBuildingsError, ValueError)     an action of the wrong shape, NaN, inf
//! ├── ResetNeeded(DroneBuildingsError, RuntimeError)   step before reset / after the end
//! └── PlanningError(DroneBuildingsError, RuntimeError) no path could be found
//! ```

use pyo3::exceptions::{PyException, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

use crate::error::Error;

struct Classes {
    root: Py<PyType>,
    scenario: Py<PyType>,
    file: Py<PyType>,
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
    none_attrs: &[&str],
) -> PyResult<Bound<'py, PyType>> {
    let dict = PyDict::new(py);
    dict.set_item("__module__", "drone_buildings")?;
    dict.set_item("__doc__", doc)?;
    // class-level defaults, so that an instance raised from Python without them reads None
    for a in none_attrs {
        dict.set_item(*a, py.None())?;
    }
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
            &[],
        )?;
        let value = py.get_type::<PyValueError>();
        let runtime = py.get_type::<PyRuntimeError>();
        let sub = |name: &str, base: &Bound<'_, PyType>, doc: &str| -> PyResult<Py<PyType>> {
            Ok(make(
                py,
                name,
                PyTuple::new(py, [root.clone(), base.clone()])?,
                doc,
                &[],
            )?
            .unbind())
        };
        let scenario = sub(
            "ScenarioError",
            &value,
            "A scenario with bad values, or malformed scenario TOML.",
        )?;
        let file = make(
            py,
            "FileError",
            PyTuple::new(py, [scenario.bind(py).clone(), py.get_type::<PyOSError>()])?,
            "A file that cannot be read: an OSError (.errno, .filename, .strerror), and a \
             ScenarioError as the files read are scenarios and maps.",
            &[],
        )?
        .unbind();
        Ok(Classes {
            scenario,
            file,
            config: make(
                py,
                "ConfigError",
                PyTuple::new(py, [root.clone(), value.clone()])?,
                "A configuration value outside its allowed range. .argument names the env \
                 argument at fault and .allowed says what it allows, when the error is about one \
                 argument (else both are None).",
                &["argument", "allowed"],
            )?
            .unbind(),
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
        ("FileError", &c.file),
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
                    Error::Config(_) | Error::Argument(_) => &c.config,
                    Error::Action(_) => &c.action,
                    Error::State(_) => &c.reset,
                    Error::Plan(_) => &c.plan,
                    Error::Io(_) => &c.file,
                };
                let ty = ty.bind(py).clone();
                match with_fields(&ty, &e) {
                    Ok(err) => err,
                    Err(err) => err,
                }
            }
            Err(err) => err,
        })
    }
}

/// The exception of class `ty` for `e`, with the structured fields its variant carries.
fn with_fields(ty: &Bound<'_, PyType>, e: &Error) -> PyResult<PyErr> {
    let msg = e.to_string();
    match e {
        Error::Argument(a) => {
            let v = ty.call1((msg,))?;
            v.setattr("argument", &a.argument)?;
            v.setattr("allowed", &a.allowed)?;
            Ok(PyErr::from_value(v))
        }
        Error::Io(io) => {
            let v = ty.call1((msg.clone(),))?;
            v.setattr("errno", io.errno)?;
            v.setattr("filename", &io.path)?;
            v.setattr("strerror", msg)?;
            Ok(PyErr::from_value(v))
        }
        _ => Ok(PyErr::from_type(ty.clone(), msg)),
    }
}
