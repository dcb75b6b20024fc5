//! The one binding of every baseline pilot: `Pilot`, the base class of `PidPilot` and
//! `SensedPilot`, holds any [`BaselinePilot`] and gives Python the contract's methods (act,
//! finish, metrics, log, reference, and what the estimator shows). A subclass adds only its
//! constructor and what its kind alone has, reached through [`PyPilot::get`].

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::control::{log_dict, metrics_dict};
use crate::baseline::BaselinePilot;
use crate::baseline::Reference;
use crate::env::action;
use crate::error::Error;

/// A baseline pilot stepped by the env's observations (the base of ``PidPilot`` and
/// ``SensedPilot``; not made directly). ``act`` returns the rotor action in [-1, 1]
/// (``action_type="rotor"``, 100 Hz) for the env's ``state`` observation (lidar ranges after
/// it, read by pilots that use them).
#[pyclass(name = "Pilot", module = "drone_buildings", subclass)]
pub struct PyPilot {
    inner: Box<dyn BaselinePilot>,
    /// The rotors' largest command, rad^2/s^2 (the action's scale).
    tf_max: f64,
}

impl PyPilot {
    /// The base of a subclass for `pilot`, whose rotors top out at `tf_max`.
    pub(crate) fn new(pilot: impl BaselinePilot, tf_max: f64) -> Self {
        PyPilot {
            inner: Box::new(pilot),
            tf_max,
        }
    }

    /// The pilot as its own kind (a subclass's constructor put it there, so the kind is known).
    pub(crate) fn get<T: BaselinePilot>(&self) -> &T {
        self.inner
            .as_any()
            .downcast_ref::<T>()
            .expect("a Pilot subclass holds the pilot its constructor made")
    }
}

fn slice<'a>(obs: &'a PyReadonlyArray1<'_, f32>) -> PyResult<&'a [f32]> {
    Ok(obs
        .as_slice()
        .map_err(|_| Error::Action("obs must be a contiguous float32 vector".into()))?)
}

/// A reference as Python sees it: position, velocity and acceleration, each (3,), m, m/s, m/s^2.
pub(crate) type ReferenceArrays<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

pub(crate) fn reference_arrays<'py>(py: Python<'py>, r: &Reference) -> ReferenceArrays<'py> {
    (
        PyArray1::from_slice(py, r.pos_world.as_slice()),
        PyArray1::from_slice(py, r.vel_world.as_slice()),
        PyArray1::from_slice(py, r.acc_world.as_slice()),
    )
}

#[pymethods]
impl PyPilot {
    /// The rotor action (float32, (4,), in [-1, 1]) for this observation. A malformed
    /// observation raises ``ActionError`` and changes nothing.
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        obs: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let out = self.inner.act(slice(&obs)?)?;
        let a = action::rotor_action(&out.tf, self.tf_max);
        Ok(PyArray1::from_slice(py, &a))
    }

    /// Records the final observation and returns the flight's metrics (a dict; a sensed
    /// pilot's ``retunes`` counts its replans after the first plan, ``tuning_cpu_s`` their CPU
    /// time).
    fn finish<'py>(
        &mut self,
        py: Python<'py>,
        obs: PyReadonlyArray1<'py, f32>,
        contact: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let m = self.inner.finish(slice(&obs)?, contact)?;
        metrics_dict(py, &m)
    }

    /// Metrics so far (a dict).
    #[pyo3(signature = (contact = false))]
    fn metrics<'py>(&self, py: Python<'py>, contact: bool) -> PyResult<Bound<'py, PyDict>> {
        metrics_dict(py, &self.inner.metrics(contact))
    }

    /// The per-step log: ``t``, ``pos_des``, ``pos``, ``vel_des``, ``vel``, ``euler_des``,
    /// ``euler``, ``rotor`` (TF, rad^2/s^2), ``speed``, ``saturated``.
    fn log<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        log_dict(py, self.inner.log())
    }

    /// The reference (position, velocity, acceleration; (3,) each, m, m/s, m/s^2) the next
    /// ``act`` tracks (a sensed pilot's: unless it replans).
    fn reference<'py>(&self, py: Python<'py>) -> ReferenceArrays<'py> {
        reference_arrays(py, &self.inner.reference())
    }

    /// Largest tracking error after take-off so far, m.
    #[getter]
    fn tracking_error(&self) -> f64 {
        self.inner.max_tracking_error_m()
    }

    /// Time of the next action, s.
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time_s()
    }

    /// Whether an estimator sits between the observation and the loops.
    #[getter]
    fn filtered(&self) -> bool {
        self.inner.estimator().is_some()
    }

    /// The disturbance acceleration being fed forward (world, m/s^2, (3,)), or None without
    /// the disturbance observer.
    fn disturbance<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        let d = self.inner.estimator()?.disturbance()?;
        Some(PyArray1::from_slice(py, &[d.x, d.y, d.z]))
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyPilot>()?;
    Ok(())
}
