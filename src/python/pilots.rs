//! The one binding of every baseline pilot: `Pilot`, the base class of `PidPilot` and
//! `SensedPilot`, holds any [`BaselinePilot`] and gives Python the contract's methods (act,
//! finish, metrics, log, reference, and what the estimator shows). A subclass adds only its
//! constructor and what its kind alone has, reached through [`PyPilot::get`].

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::env::{PyCoreEnv, default_to_py, value_from};
use crate::baseline::Reference;
use crate::baseline::{BASELINES, BaselinePilot, FlightLog, FlightMetrics, build_baseline};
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

/// A float32 vector as a slice; `what` names it in the error.
pub(crate) fn slice<'a>(a: &'a PyReadonlyArray1<'_, f32>, what: &str) -> PyResult<&'a [f32]> {
    a.as_slice()
        .map_err(|_| Error::Action(format!("{what} must be a contiguous float32 vector")).into())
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

pub(crate) fn points<'py>(py: Python<'py>, v: &[[f64; 3]]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = v.iter().flatten().copied().collect();
    PyArray1::from_vec(py, flat).reshape([v.len(), 3])
}

pub(crate) fn metrics_dict<'py>(
    py: Python<'py>,
    m: &FlightMetrics,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("max_tracking_error", m.max_tracking_error_m)?;
    d.set_item("rms_tracking_error", m.rms_tracking_error_m)?;
    d.set_item("altitude_overshoot", m.altitude_overshoot_m)?;
    d.set_item(
        "steady_state_attitude_error",
        m.steady_state_attitude_error_rad,
    )?;
    d.set_item("roll_oscillation", m.roll_oscillation_rad)?;
    d.set_item("max_abs_roll", m.max_abs_roll_rad)?;
    d.set_item("saturated_steps", m.saturated_steps)?;
    d.set_item("max_rotor_step_change", m.max_rotor_step_change)?;
    d.set_item(
        "max_rotor_step_change_frac_hover",
        m.max_rotor_step_change_frac_hover,
    )?;
    d.set_item("energy", m.energy_j)?;
    d.set_item("flown_length", m.flown_length_m)?;
    d.set_item("final_distance", m.final_distance_m)?;
    d.set_item("reached_target", m.reached_target)?;
    d.set_item("contact", m.contact)?;
    d.set_item("flight_time", m.flight_time_s)?;
    d.set_item("steps", m.steps)?;
    d.set_item("cpu_s", m.cpu_s)?;
    d.set_item("tuning_cpu_s", m.tuning_cpu_s)?;
    d.set_item("retunes", m.retunes)?;
    Ok(d)
}

pub(crate) fn log_dict<'py>(py: Python<'py>, log: &FlightLog) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("t", PyArray1::from_slice(py, &log.t_s))?;
    d.set_item("pos_des", points(py, &log.pos_des)?)?;
    d.set_item("pos", points(py, &log.pos)?)?;
    d.set_item("vel_des", points(py, &log.vel_des)?)?;
    d.set_item("vel", points(py, &log.vel)?)?;
    d.set_item("euler_des", points(py, &log.euler_des)?)?;
    d.set_item("euler", points(py, &log.euler)?)?;
    let flat: Vec<f64> = log.tf.iter().flatten().copied().collect();
    d.set_item(
        "rotor",
        PyArray1::from_vec(py, flat).reshape([log.tf.len(), 4])?,
    )?;
    d.set_item("speed", PyArray1::from_slice(py, &log.speed_mps))?;
    d.set_item(
        "saturated",
        PyArray1::from_iter(py, log.saturated.iter().copied()),
    )?;
    Ok(d)
}

#[pymethods]
impl PyPilot {
    /// The baseline ``kind`` (a name of ``baseline_kinds()``) with its ``options``, for the
    /// episode ``env`` (a ``CoreEnv`` with ``action_type="rotor"``, ``control_hz=100``,
    /// ``observation="state"``) has just been reset to: built from its first observation, its
    /// scenario (only a kind that knows the map reads the buildings), configuration and episode
    /// realism, the GIL released (the full baseline plans here). An unknown kind or option, or
    /// a value an option does not take, raises ``ConfigError`` naming what is allowed; a plan
    /// that fails, ``PlanningError``.
    #[staticmethod]
    #[pyo3(signature = (kind, env, **options))]
    fn build(
        py: Python<'_>,
        kind: &str,
        env: PyRef<'_, PyCoreEnv>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let e = env.env();
        let cfg = e.config();
        if cfg.action_type != crate::env::ActionType::Rotor
            || cfg.control_hz != 100
            || cfg.observation != crate::env::ObservationKind::State
        {
            return Err(Error::Config(format!(
                "a baseline flies action_type=\"rotor\" at control_hz=100 with observation=\"state\"; the env has action_type={:?}, control_hz={}, observation={:?}",
                cfg.action_type.name(),
                cfg.control_hz,
                cfg.observation.name()
            ))
            .into());
        }
        let mut given = Vec::new();
        if let Some(d) = options {
            for (k, v) in d.iter() {
                given.push((k.extract::<String>()?, value_from(py, &v)?));
            }
        }
        let tf_max = cfg.params.tf_max();
        let pilot = py.detach(|| build_baseline(kind, e, &given))?;
        Ok(PyPilot {
            inner: pilot,
            tf_max,
        })
    }

    /// The rotor action (float32, (4,), in [-1, 1]) for this observation. A malformed
    /// observation raises ``ActionError`` and changes nothing.
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        obs: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let out = self.inner.act(slice(&obs, "obs")?)?;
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
        let m = self.inner.finish(slice(&obs, "obs")?, contact)?;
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

/// Every baseline ``Pilot.build`` makes, from the core's one table: a list of dicts ``name``,
/// ``help`` and ``options`` (a list of dicts ``name``, ``default``, ``help``; a flag's default
/// is 0 or 1).
#[pyfunction]
fn baseline_kinds(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
    BASELINES
        .iter()
        .map(|k| {
            let d = PyDict::new(py);
            d.set_item("name", k.name)?;
            d.set_item("help", k.help)?;
            let opts = k
                .options
                .iter()
                .map(|o| {
                    let e = PyDict::new(py);
                    e.set_item("name", o.name)?;
                    e.set_item("default", default_to_py(py, o.default)?)?;
                    e.set_item("help", o.help)?;
                    Ok(e)
                })
                .collect::<PyResult<Vec<_>>>()?;
            d.set_item("options", opts)?;
            Ok(d)
        })
        .collect()
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyPilot>()?;
    m.add_function(wrap_pyfunction!(baseline_kinds, m)?)?;
    Ok(())
}
