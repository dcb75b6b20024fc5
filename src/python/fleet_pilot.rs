//! `FleetPilot` and `fly_fleet_baseline`: the deconflicting fleet baseline
//! (`baseline::deconflict`, docs/fleet-baseline.md) for a `CoreFleet`.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::fleet::PyCoreFleet;
use super::scenario::seed_from;
use crate::baseline::{
    DEFAULT_DELAY_STEP_S, DEFAULT_FLEET_CLEARANCE_M, DeconflictConfig, FleetFlight, FleetPilot,
    FleetPlan, fly_fleet,
};
use crate::env::{ACTION_LEN, DEFAULT_SEPARATION_M};
use crate::error::Error;
use crate::model::DT_S;

// the signatures' literal defaults (pyo3 shows a constant's as `...`) are the core's
const _: () = assert!(
    DEFAULT_SEPARATION_M == 2.0 && DEFAULT_DELAY_STEP_S == 0.25 && DEFAULT_FLEET_CLEARANCE_M == 2.0
);

fn config(
    speed: f64,
    separation: f64,
    delay_step: f64,
    clearance: f64,
    deconflict: bool,
) -> PyResult<DeconflictConfig> {
    let c = DeconflictConfig {
        separation_m: separation,
        delay_step_s: delay_step,
        speed_mps: speed,
        clearance_m: clearance,
        deconflict,
    };
    c.validate()?;
    Ok(c)
}

/// The plan's own figures, shared by the pilot's getters and the flight's record.
fn plan_dict(plan: &FleetPlan, d: &Bound<'_, PyDict>) -> PyResult<()> {
    d.set_item("planned_min_separation", plan.min_separation_m())?;
    d.set_item("planned_makespan", plan.makespan_s())?;
    d.set_item(
        "planned_conflicts",
        plan.pairs_within(plan.config.separation_m),
    )?;
    Ok(())
}

/// The deconflicting fleet baseline: each drone's exact shortest path and flight path, then,
/// in priority order (drone 0 first), the smallest start delay on a grid that keeps its
/// reference ``separation`` metres from every drone before it at every physics step; flown
/// by one PID pilot a drone, waiting on the ground (zero rotors) until its delay is over.
#[pyclass(name = "FleetPilot", module = "drone_buildings._core")]
pub struct PyFleetPilot {
    inner: FleetPilot,
    n: usize,
    row: usize,
    actions: Vec<f32>,
}

#[pymethods]
impl PyFleetPilot {
    /// The pilot for the episode ``fleet`` (a ``CoreFleet`` with ``action_type="rotor"``,
    /// ``control_hz=100``, ``observation="state"``) has just been reset to, planned on its
    /// map and missions with the GIL released: ``speed`` (m/s, in (0, 20]), ``separation``
    /// (m, in (0, 100]), ``delay_step`` (the delays' grid, s: a whole number of 0.01 s steps
    /// up to 60), ``clearance`` (the exact planner's, m, 0 to 50) and ``deconflict`` (False:
    /// every delay zero, the drones flown at once as if each were alone). A bad value or a
    /// time limit shorter than a delayed flight raises ``ConfigError`` naming what is
    /// allowed; a mission the exact planner cannot serve, ``PlanningError``.
    #[staticmethod]
    #[pyo3(signature = (fleet, *, speed = 1.0, separation = 2.0, delay_step = 0.25, clearance = 2.0, deconflict = true))]
    fn build(
        py: Python<'_>,
        mut fleet: PyRefMut<'_, PyCoreFleet>,
        speed: f64,
        separation: f64,
        delay_step: f64,
        clearance: f64,
        deconflict: bool,
    ) -> PyResult<Self> {
        let cfg = config(speed, separation, delay_step, clearance, deconflict)?;
        let f = fleet.fleet_mut();
        let (n, row) = (f.n_drones(), f.observation_len());
        let inner = py.detach(|| FleetPilot::new(f, &cfg))?;
        Ok(PyFleetPilot {
            inner,
            n,
            row,
            actions: vec![-1.0; n * ACTION_LEN],
        })
    }

    /// The rotor actions, float32 ``(n_drones, 4)`` in [-1, 1], for the fleet's
    /// ``observations`` (``(n_drones, observation_len)``) with ``live`` the fleet's live
    /// flags (``CoreFleet.live``); the rows of ended drones are -1 and their observations
    /// are not read. Call once per fleet step. A malformed input raises ``ActionError``.
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        observations: PyReadonlyArray2<'py, f32>,
        live: Vec<bool>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let shape = observations.shape();
        if shape != [self.n, self.row] {
            return Err(Error::Action(format!(
                "expected observations of shape ({}, {}), got {shape:?}",
                self.n, self.row
            ))
            .into());
        }
        let obs = observations.as_slice().map_err(|_| {
            PyErr::from(Error::Action(
                "observations must be a contiguous float32 array".into(),
            ))
        })?;
        self.inner.act(obs, &live, &mut self.actions)?;
        PyArray1::from_slice(py, &self.actions).reshape([self.n, ACTION_LEN])
    }

    /// Each drone's start delay, s.
    #[getter]
    fn delays(&self) -> Vec<f64> {
        self.inner
            .plan()
            .drones
            .iter()
            .map(|d| d.delay_s())
            .collect()
    }

    /// Each drone's exact optimum under the clearance, m.
    #[getter]
    fn optimal_lengths(&self) -> Vec<f64> {
        self.inner
            .plan()
            .drones
            .iter()
            .map(|d| d.optimum_m)
            .collect()
    }

    /// Each drone's flight-path duration (take-off to target, without its delay), s.
    #[getter]
    fn durations(&self) -> Vec<f64> {
        self.inner
            .plan()
            .drones
            .iter()
            .map(|d| d.trajectory.duration_s())
            .collect()
    }

    /// The smallest distance between two drones' planned references (both in the world, not
    /// both resting on the ground), m, sampled at every physics step.
    #[getter]
    fn planned_min_separation(&self) -> f64 {
        self.inner.plan().min_separation_m()
    }

    /// When the last planned reference ends, s.
    #[getter]
    fn planned_makespan(&self) -> f64 {
        self.inner.plan().makespan_s()
    }

    /// The pairs ``(i, j)`` of drones whose planned references come closer than
    /// ``distance`` m (default: the separation planned for).
    #[pyo3(signature = (distance = None))]
    fn conflicts(&self, distance: Option<f64>) -> Vec<(usize, usize)> {
        let p = self.inner.plan();
        p.pairs_within(distance.unwrap_or(p.config.separation_m))
    }

    /// Every drone's planned reference position at episode time ``t`` s (the nearest physics
    /// step), float ``(n_drones, 3)``; NaN for a drone whose reference has ended.
    fn reference_positions<'py>(
        &self,
        py: Python<'py>,
        t: f64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        if !(t.is_finite() && t >= 0.0) {
            return Err(Error::Config(format!("t = {t}; allowed: a finite time from 0 s")).into());
        }
        let k = (t / DT_S).round() as u64;
        let mut v = Vec::with_capacity(self.n * 3);
        for d in &self.inner.plan().drones {
            match d.position(k) {
                Some((p, _)) => v.extend_from_slice(&[p.x, p.y, p.z]),
                None => v.extend_from_slice(&[f64::NAN; 3]),
            }
        }
        PyArray1::from_vec(py, v).reshape([self.n, 3])
    }
}

fn flight_dict<'py>(py: Python<'py>, f: &FleetFlight) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let drones = f
        .drones
        .iter()
        .map(|r| {
            let e = PyDict::new(py);
            e.set_item("success", r.success)?;
            e.set_item("collision", r.collision.map(|c| c.describe()))?;
            e.set_item("truncated", r.truncated)?;
            e.set_item("time", r.end_s)?;
            e.set_item("flown_length", r.flown_m)?;
            e.set_item("optimal_length", r.optimum_m)?;
            e.set_item("delay", r.delay_s)?;
            Ok(e)
        })
        .collect::<PyResult<Vec<_>>>()?;
    d.set_item("drones", drones)?;
    d.set_item("success", f.success())?;
    d.set_item("min_separation", f.min_separation_m)?;
    d.set_item("makespan", f.makespan_s)?;
    plan_dict(&f.plan, &d)?;
    Ok(d)
}

/// One episode of ``fleet`` from ``reset(seed)``, flown by the fleet baseline (the options
/// of ``FleetPilot.build``) in the core with the GIL released. Returns a dict: ``drones`` (one
/// dict a drone: ``success``, ``collision`` (None or ``"drone 2"``, ``"building 3"``, ...),
/// ``truncated``, ``time`` (its end, s), ``flown_length`` and ``optimal_length`` (m),
/// ``delay`` (s)), ``success`` (every drone reached), ``min_separation`` (the fleet's, m),
/// ``makespan`` (the last drone's end, s), ``planned_min_separation``, ``planned_makespan``
/// and ``planned_conflicts`` (pairs of references closer than the separation).
#[pyfunction]
#[pyo3(signature = (fleet, seed = None, *, speed = 1.0, separation = 2.0, delay_step = 0.25, clearance = 2.0, deconflict = true))]
#[allow(clippy::too_many_arguments)]
fn fly_fleet_baseline<'py>(
    py: Python<'py>,
    mut fleet: PyRefMut<'py, PyCoreFleet>,
    seed: Option<&Bound<'py, PyAny>>,
    speed: f64,
    separation: f64,
    delay_step: f64,
    clearance: f64,
    deconflict: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let cfg = config(speed, separation, delay_step, clearance, deconflict)?;
    let seed = match seed {
        Some(s) if !s.is_none() => Some(seed_from(s, "seed")?),
        _ => None,
    };
    let f = fleet.fleet_mut();
    let flight = py.detach(|| fly_fleet(f, seed, &cfg))?;
    flight_dict(py, &flight)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyFleetPilot>()?;
    m.add_function(wrap_pyfunction!(fly_fleet_baseline, m)?)?;
    Ok(())
}
