//! `Trajectory`, `PidPilot`, `tune_pid`, `simulate_flight`: thin wrappers over
//! [`crate::baseline`].

use std::sync::Arc;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use super::pilots::{PyPilot, log_dict, metrics_dict, points};
use super::scenario::{PyScenario, seed_from};
use crate::baseline::{
    EstimatorConfig, FlyOptions, OnlineTuning, Pilot, SensorNoise, Trajectory, TrajectoryConfig,
    TuneOptions, fly, tune_pid,
};
use crate::env::{ControllerConfig, Gains};
use crate::error::Error;
use crate::model::Params;

/// A flyable reference from a plan: the paper's Region I vertical take-off, then a C2-smooth
/// curve through the waypoints at the cruise altitude, timed at ``speed`` with smooth
/// speed-up and slow-down; its corridor is checked against the buildings (ball 0.35 m plus
/// ``margin``) and repaired where a corner cuts too close.
#[pyclass(name = "Trajectory", module = "drone_buildings", frozen)]
pub struct PyTrajectory {
    pub(crate) inner: Arc<Trajectory>,
    scenario: PyScenario,
}

fn waypoints_from(w: &Bound<'_, PyAny>) -> PyResult<Vec<[f64; 2]>> {
    let rows: Vec<Vec<f64>> = w
        .extract()
        .map_err(|_| Error::Config("waypoints must be an (M, 2) array of x, y in m".into()))?;
    rows.iter()
        .map(|r| {
            if r.len() == 2 || r.len() == 3 {
                Ok([r[0], r[1]])
            } else {
                Err(
                    Error::Config(format!("each waypoint is (x, y); got {} values", r.len()))
                        .into(),
                )
            }
        })
        .collect()
}

#[pymethods]
impl PyTrajectory {
    #[new]
    #[pyo3(signature = (scenario, waypoints, *, speed = 1.0, climb_rate = 0.5, max_accel = 0.2, margin = 0.5,
        corner_length = 8.0, takeoff_blend = 1.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scenario: PyRef<'_, PyScenario>,
        waypoints: &Bound<'_, PyAny>,
        speed: f64,
        climb_rate: f64,
        max_accel: f64,
        margin: f64,
        corner_length: f64,
        takeoff_blend: f64,
    ) -> PyResult<Self> {
        let wp = waypoints_from(waypoints)?;
        let cfg = TrajectoryConfig {
            cruise_speed_mps: speed,
            climb_rate_mps: climb_rate,
            max_accel_mps2: max_accel,
            margin_m: margin,
            corner_length_m: corner_length,
            takeoff_blend_s: takeoff_blend,
            ..TrajectoryConfig::default()
        };
        let s = scenario.inner.clone();
        let t = py.detach(|| Trajectory::new(&s, &wp, cfg))?;
        Ok(PyTrajectory {
            inner: Arc::new(t),
            scenario: scenario.clone(),
        })
    }

    /// Total duration, take-off included, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration_s()
    }

    /// Duration of the vertical take-off (the paper's Region I), s.
    #[getter]
    fn takeoff_duration(&self) -> f64 {
        self.inner.takeoff_duration_s()
    }

    /// Length of the curve at cruise altitude, m.
    #[getter]
    fn length(&self) -> f64 {
        self.inner.curve_length_m()
    }

    /// The cruise speed actually used, m/s: the ``speed`` asked, or less when the curve
    /// is too short to reach it.
    #[getter]
    fn speed(&self) -> f64 {
        self.inner.cruise_speed_mps()
    }

    /// Smallest distance from the corridor's centre line to a building, m.
    #[getter]
    fn min_clearance(&self) -> f64 {
        self.inner.min_clearance_m()
    }

    /// The scenario the trajectory was built for.
    #[getter]
    fn scenario(&self) -> PyScenario {
        self.scenario.clone()
    }

    /// The waypoints the curve passes, (M, 2).
    #[getter]
    fn waypoints<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let w = self.inner.waypoints();
        let flat: Vec<f64> = w.iter().flatten().copied().collect();
        PyArray1::from_vec(py, flat).reshape([w.len(), 2])
    }

    /// Position, velocity and acceleration references at time ``t`` (s), each (3,).
    #[allow(clippy::type_complexity)]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        t: f64,
    ) -> (
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
    ) {
        let r = self.inner.sample(t);
        (
            PyArray1::from_slice(py, r.pos_world.as_slice()),
            PyArray1::from_slice(py, r.vel_world.as_slice()),
            PyArray1::from_slice(py, r.acc_world.as_slice()),
        )
    }

    /// Positions every ``dt`` s, (N, 3).
    #[pyo3(signature = (dt = 0.1))]
    fn points<'py>(&self, py: Python<'py>, dt: f64) -> PyResult<Bound<'py, PyArray2<f64>>> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::Config(format!("dt = {dt} must be > 0 s")).into());
        }
        let n = (self.inner.duration_s() / dt).ceil() as usize + 1;
        let v: Vec<[f64; 3]> = (0..n)
            .map(|k| {
                let p = self
                    .inner
                    .sample((k as f64 * dt).min(self.inner.duration_s()))
                    .pos_world;
                [p.x, p.y, p.z]
            })
            .collect();
        points(py, &v)
    }

    /// The per-region polynomial flight-path equations, in the form of the paper's Eqs. 30-34:
    /// a list of dicts with ``name``, ``t_start``, ``t_end``, ``independent``, ``coeffs``
    /// (ascending powers), ``z``, ``max_fit_error`` and ``text``.
    fn equations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for e in self.inner.equations() {
            let d = PyDict::new(py);
            d.set_item("name", &e.name)?;
            d.set_item("t_start", e.t_start_s)?;
            d.set_item("t_end", e.t_end_s)?;
            d.set_item("independent", e.independent.to_string())?;
            d.set_item("coeffs", e.coeffs.clone())?;
            d.set_item("z", e.z_m)?;
            d.set_item("max_fit_error", e.max_fit_error_m)?;
            d.set_item("text", &e.text)?;
            out.append(d)?;
        }
        Ok(out)
    }
}

pub(crate) fn gains_from(g: Option<&Bound<'_, PyAny>>) -> PyResult<Gains> {
    let Some(g) = g.filter(|g| !g.is_none()) else {
        return Ok(Gains::hand_set());
    };
    let d: std::collections::HashMap<String, f64> = g.extract().map_err(|_| {
        Error::Config("gains must be a mapping of the 18 gain names to numbers".into())
    })?;
    let mut a = Gains::hand_set().to_array();
    for (k, v) in &d {
        let i = Gains::NAMES.iter().position(|n| n == k).ok_or_else(|| {
            Error::Config(format!(
                "unknown gain {k:?}; allowed: {}",
                Gains::NAMES.join(", ")
            ))
        })?;
        a[i] = *v;
    }
    let gains = Gains::from_array(&a);
    gains.validate()?;
    Ok(gains)
}

fn gains_dict<'py>(py: Python<'py>, g: &Gains) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in g.named() {
        d.set_item(k, v)?;
    }
    Ok(d)
}

fn controller_config(twr: f64) -> PyResult<ControllerConfig> {
    let mut params = Params::paper();
    params.twr = twr;
    params.validate()?;
    Ok(ControllerConfig {
        params,
        ..ControllerConfig::default()
    })
}

fn online_from(online: bool, period: f64, horizon: f64, seed: u64) -> Option<OnlineTuning> {
    online.then_some(OnlineTuning {
        period_s: period,
        horizon_s: horizon,
        seed,
        ..OnlineTuning::default()
    })
}

/// The six-PID controller flying a ``Trajectory`` from the env's observations: ``act(obs)``
/// returns the rotor action in [-1, 1] for ``action_type="rotor"`` at 100 Hz.
///
/// ``obs_noise`` (a dict of the deviations ``position`` m, ``velocity`` m/s, ``attitude`` rad,
/// ``rates`` rad/s) puts a Kalman filter tuned to them between the observation and the loops;
/// ``disturbance_observer=True`` adds a disturbance acceleration per axis to it and feeds the
/// estimate forward into the position loops, with ``drag`` (N s/m) the linear drag its model
/// knows. With neither, the observation goes to the loops untouched.
#[pyclass(name = "PidPilot", module = "drone_buildings", extends = PyPilot)]
pub struct PyPidPilot;

#[pymethods]
impl PyPidPilot {
    #[new]
    #[pyo3(signature = (trajectory, gains = None, *, online = false, online_period = 5.0, online_horizon = 2.0,
        seed = 0, twr = 2.0, record = true, obs_noise = None, disturbance_observer = false, drag = 0.0,
        accel_sigma = None, disturbance_sigma = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        trajectory: PyRef<'_, PyTrajectory>,
        gains: Option<&Bound<'_, PyAny>>,
        online: bool,
        online_period: f64,
        online_horizon: f64,
        seed: u64,
        twr: f64,
        record: bool,
        obs_noise: Option<&Bound<'_, PyAny>>,
        disturbance_observer: bool,
        drag: f64,
        accel_sigma: Option<f64>,
        disturbance_sigma: Option<f64>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let cfg = controller_config(twr)?;
        let mut est = EstimatorConfig {
            noise: noise_from(obs_noise)?,
            disturbance: disturbance_observer,
            drag_linear: drag,
            ..EstimatorConfig::default()
        };
        if let Some(a) = accel_sigma {
            est.accel_sigma = a;
        }
        if let Some(d) = disturbance_sigma {
            est.disturbance_sigma = d;
        }
        let pilot = Pilot::new(
            trajectory.inner.clone(),
            gains_from(gains)?,
            cfg,
            online_from(online, online_period, online_horizon, seed),
            record,
        )?
        .with_estimator(est)?;
        Ok(
            PyClassInitializer::from(PyPilot::new(pilot, cfg.params.tf_max()))
                .add_subclass(PyPidPilot),
        )
    }
}

/// The observation noise a pilot is told: None, or a dict of ``position``, ``velocity``,
/// ``attitude``, ``rates`` deviations (other keys of the env's ``obs_noise``, ``lidar`` and
/// ``lidar_dropout``, are accepted and ignored: the pilot reads no lidar).
pub(crate) fn noise_from(d: Option<&Bound<'_, PyAny>>) -> PyResult<SensorNoise> {
    let Some(d) = d.filter(|d| !d.is_none()) else {
        return Ok(SensorNoise::default());
    };
    let m: std::collections::HashMap<String, f64> = d.extract().map_err(|_| {
        Error::Config(
            "obs_noise must be a dict of position, velocity, attitude, rates deviations".into(),
        )
    })?;
    let mut n = SensorNoise::default();
    for (k, v) in m {
        match k.as_str() {
            "position" => n.position = v,
            "velocity" => n.velocity = v,
            "attitude" => n.attitude = v,
            "rates" => n.rates = v,
            "lidar" | "lidar_dropout" => {}
            _ => {
                return Err(Error::Config(format!(
                    "unknown obs_noise key {k:?}; allowed: position, velocity, attitude, rates"
                ))
                .into());
            }
        }
    }
    Ok(n)
}

/// Chaotic PSO over the 18 gains within the paper's Table 6 box, fitness the tracking MSE of a
/// closed-loop simulation of ``trajectory``. Returns a dict: ``gains`` (the 18 named gains),
/// ``cost``, ``hand_set_cost``, ``history``, ``evaluations``.
#[pyfunction]
#[pyo3(name = "tune_pid", signature = (scenario, trajectory, *, seed = None, iterations = 10, population = 12,
    window = None, twr = 2.0))]
#[allow(clippy::too_many_arguments)]
fn py_tune_pid<'py>(
    py: Python<'py>,
    scenario: PyRef<'py, PyScenario>,
    trajectory: PyRef<'py, PyTrajectory>,
    seed: Option<&Bound<'py, PyAny>>,
    iterations: i64,
    population: i64,
    window: Option<(f64, f64)>,
    twr: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let seed = match seed {
        Some(s) if !s.is_none() => seed_from(s, "seed")?,
        _ => 0,
    };
    if iterations < 1 || population < 1 || iterations > 10_000 || population > 10_000 {
        return Err(Error::Config(format!(
            "iterations = {iterations} and population = {population} must be between 1 and 10000"
        ))
        .into());
    }
    let opts = TuneOptions {
        controller: controller_config(twr)?,
        window_s: window,
    };
    let traj = trajectory.inner.clone();
    let s = scenario.inner.clone();
    let r = py.detach(|| {
        tune_pid(
            &s,
            &traj,
            seed,
            iterations as usize,
            population as usize,
            &opts,
        )
    })?;
    let d = PyDict::new(py);
    d.set_item("gains", gains_dict(py, &r.gains)?)?;
    d.set_item("cost", r.cost)?;
    d.set_item("hand_set_cost", r.hand_set_cost)?;
    d.set_item("history", r.history)?;
    d.set_item("evaluations", r.evaluations)?;
    Ok(d)
}

/// The hand-set default gains, a dict of the 18 names.
#[pyfunction]
fn hand_set_gains(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    gains_dict(py, &Gains::hand_set())
}

/// ``(lower, upper)`` of each of the 18 gains (the paper's Table 6 box), a dict.
#[pyfunction]
fn gain_bounds(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    for (k, b) in Gains::NAMES.iter().zip(Gains::table6_bounds()) {
        d.set_item(*k, b)?;
    }
    Ok(d)
}

/// Flies ``trajectory`` in Rust alone (model, controller and collision sweeps at 100 Hz, no
/// env); returns ``(metrics, log)`` dicts. For tuning studies; the baseline flies through the env.
#[pyfunction]
#[pyo3(signature = (scenario, trajectory, gains = None, *, online = false, settle = 3.0, seed = 0, twr = 2.0))]
#[allow(clippy::too_many_arguments)]
fn simulate_flight<'py>(
    py: Python<'py>,
    scenario: PyRef<'py, PyScenario>,
    trajectory: PyRef<'py, PyTrajectory>,
    gains: Option<&Bound<'py, PyAny>>,
    online: bool,
    settle: f64,
    seed: u64,
    twr: f64,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let opts = FlyOptions {
        controller: controller_config(twr)?,
        settle_s: settle,
        online: online_from(online, 5.0, 2.0, seed),
        record: true,
        ..FlyOptions::default()
    };
    let g = gains_from(gains)?;
    let traj = trajectory.inner.clone();
    let s = scenario.inner.clone();
    let log = py.detach(|| fly(&s, &traj, &g, &opts))?;
    Ok((metrics_dict(py, &log.metrics)?, log_dict(py, &log)?))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTrajectory>()?;
    m.add_class::<PyPidPilot>()?;
    m.add_function(wrap_pyfunction!(py_tune_pid, m)?)?;
    m.add_function(wrap_pyfunction!(hand_set_gains, m)?)?;
    m.add_function(wrap_pyfunction!(gain_bounds, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_flight, m)?)?;
    Ok(())
}
