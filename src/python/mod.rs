//! The Python bindings, `drone_buildings._core`: the only `#[pyclass]` / `#[pyfunction]` code.
//! Each wrapper converts its arguments, calls the core and converts the result back.

use pyo3::prelude::*;

mod control;
mod env;
mod error;
mod fleet;
mod fleet_pilot;
mod pilots;
mod plan;
mod reactive;
mod render;
mod scenario;
mod vector;

/// The compiled core of drone_buildings.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    error::register(m)?;
    scenario::register(m)?;
    env::register(m)?;
    vector::register(m)?;
    fleet::register(m)?;
    fleet_pilot::register(m)?;
    pilots::register(m)?;
    control::register(m)?;
    plan::register(m)?;
    reactive::register(m)?;
    render::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
