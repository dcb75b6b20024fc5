//! `SeenMap` and `SensedPilot`: thin wrappers over [`crate::world::SeenMap`] and
//! [`crate::baseline::ReactivePilot`] (the baseline that knows only what its lidar saw).

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use super::control::{gains_from, noise_from};
use super::pilots::{PyPilot, ReferenceArrays, reference_arrays, slice};
use super::scenario::PyScenario;
use crate::baseline::plan::{Algorithm, PlanOptions};
use crate::baseline::{
    DEFAULT_LOOKAHEAD_M, EstimatorConfig, ReactiveConfig, ReactivePilot, TrajectoryConfig,
    sensed_ramp_mps2,
};
use crate::env::{ControllerConfig, ObservationLayout};
use crate::model::Params;
use crate::world::{Bounds, Rect, SeenMap};

fn bounds_from(lo: [f64; 3], hi: [f64; 3]) -> Bounds {
    Bounds { min: lo, max: hi }
}

fn rects_array<'py>(py: Python<'py>, rects: &[Rect]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = rects
        .iter()
        .flat_map(|r| [r.x0, r.y0, r.x1, r.y1])
        .collect();
    PyArray1::from_vec(py, flat).reshape([rects.len(), 4])
}

fn points2<'py>(py: Python<'py>, v: &[[f64; 2]]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = v.iter().flatten().copied().collect();
    PyArray1::from_vec(py, flat).reshape([v.len(), 2])
}

/// The occupancy grid of what a horizontal lidar has seen over ``bounds``: each hit marks its
/// cell (side ``cell`` m, origin ``bounds_min - cell/2``) occupied and grows the cell's box of
/// hit points; ``rects()`` merges the occupied cells into rectangles. Deterministic.
#[pyclass(name = "SeenMap", module = "drone_buildings")]
pub struct PySeenMap {
    inner: SeenMap,
}

#[pymethods]
impl PySeenMap {
    #[new]
    #[pyo3(signature = (bounds_min, bounds_max, lidar_rays = 16, lidar_range = 30.0, cell = 1.0))]
    fn new(
        bounds_min: [f64; 3],
        bounds_max: [f64; 3],
        lidar_rays: usize,
        lidar_range: f64,
        cell: f64,
    ) -> PyResult<Self> {
        Ok(PySeenMap {
            inner: SeenMap::new(
                bounds_from(bounds_min, bounds_max),
                lidar_rays,
                lidar_range,
                cell,
            )?,
        })
    }

    /// Adds one scan (``ranges`` over the range, 1 = no hit) taken at ``pos`` with heading
    /// ``yaw``; returns the number of cells that are new or whose hit box grew.
    fn observe(
        &mut self,
        pos: [f64; 3],
        yaw: f64,
        ranges: PyReadonlyArray1<'_, f32>,
    ) -> PyResult<usize> {
        let r = slice(&ranges, "ranges")?;
        Ok(self.inner.observe(pos, yaw, r))
    }

    /// Adds the scan of a DroneBuildings observation (position, yaw, lidar from ``obs``).
    fn observe_obs(&mut self, obs: PyReadonlyArray1<'_, f32>) -> PyResult<usize> {
        let o = slice(&obs, "obs")?;
        let (s, _, _) = ObservationLayout::new(0).read(o)?;
        let ranges = &o[ObservationLayout::new(o.len() - crate::env::STATE_LEN).ranges()];
        Ok(self.inner.observe(s.pos_world.into(), s.euler.z, ranges))
    }

    /// The (ix, iy) cell holding point ``p``, or None outside the grid.
    fn cell_of(&self, p: [f64; 2]) -> Option<(usize, usize)> {
        self.inner.cell_of(p)
    }

    /// Whether the cell holding ``p`` (x, y, m) has been seen free: some scan's triangle held
    /// its centre (see the pilot's speed governor).
    fn is_free(&self, p: [f64; 2]) -> bool {
        self.inner.is_free(p)
    }

    /// Number of cells seen free so far.
    #[getter]
    fn free_count(&self) -> usize {
        self.inner.free_count()
    }

    /// Whether cell (ix, iy) is occupied.
    fn occupied(&self, ix: usize, iy: usize) -> bool {
        self.inner.occupied(ix, iy)
    }

    /// The occupied cells, (N, 2) int64 (ix, iy), in the order first seen.
    fn occupied_cells<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<i64>>> {
        let flat: Vec<i64> = self
            .inner
            .cells()
            .iter()
            .flat_map(|c| [c.ix as i64, c.iy as i64])
            .collect();
        PyArray1::from_vec(py, flat).reshape([self.inner.cells().len(), 2])
    }

    /// The hit points of one scan, (N, 2): what ``observe`` would mark.
    fn hit_points<'py>(
        &self,
        py: Python<'py>,
        pos: [f64; 3],
        yaw: f64,
        ranges: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let r = slice(&ranges, "ranges")?;
        let p: Vec<[f64; 2]> = self.inner.hit_points(pos, yaw, r).collect();
        points2(py, &p)
    }

    /// The seen obstacles: merged rectangles, (M, 4) ``x0, y0, x1, y1``, m.
    fn rects<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rects_array(py, &self.inner.rects())
    }

    /// A synthetic scenario of the seen rectangles (as buildings taller than the bounds).
    #[pyo3(signature = (start, target, cruise_altitude = 5.0, name = "sensed"))]
    fn scenario(
        &self,
        start: [f64; 3],
        target: [f64; 3],
        cruise_altitude: f64,
        name: &str,
    ) -> PyResult<PyScenario> {
        Ok(PyScenario {
            inner: std::sync::Arc::new(self.inner.scenario(
                name,
                start,
                target,
                cruise_altitude,
            )?),
        })
    }

    /// Cell side, m.
    #[getter]
    fn cell(&self) -> f64 {
        self.inner.cell_m()
    }

    /// (cells along x, cells along y).
    #[getter]
    fn shape(&self) -> (usize, usize) {
        self.inner.shape()
    }

    /// Lower-left corner of cell (0, 0), m.
    #[getter]
    fn origin(&self) -> [f64; 2] {
        self.inner.origin()
    }

    /// Hit points recorded so far.
    #[getter]
    fn hits(&self) -> u64 {
        self.inner.hits()
    }
}

/// The planner + six-PID baseline that knows only what its lidar has seen, flying from the
/// env's observations: built from the first observation (state, target offset, lidar), it
/// plans toward the target with unseen space free, and on every ``act(obs)`` adds the scan to
/// its ``SeenMap``, replans when the trajectory ahead meets a newly seen obstacle within
/// ``lookahead`` m, and governs its speed so that it can always stop, braking at
/// ``brake_accel``, inside space its lidar has seen free and before any conflict, with at most
/// ``turn_accel`` sideways in turns. ``obs_noise`` (a dict of ``position``, ``velocity``,
/// ``attitude``, ``rates`` deviations), ``disturbance_observer`` and ``drag`` put the same state
/// estimator as ``PidPilot``'s between the observation and the pilot (its map, governor and
/// loops). At ``speed`` above 1 m/s the trajectory's speed-up ramps
/// are steeper (``0.2 + 0.3 (speed - 1)`` m/s^2, at most 1.4: a restart from rest after a replan
/// regains the cruise speed in seconds). ``act`` returns the rotor action in [-1, 1]
/// (``action_type="rotor"``, 100 Hz). The flight volume (``bounds_min``, ``bounds_max``) and
/// ``cruise_altitude`` are the mission's, given up front.
#[pyclass(name = "SensedPilot", module = "drone_buildings", extends = PyPilot)]
pub struct PySensedPilot;

/// The sensed pilot inside a `SensedPilot`.
fn sensed<'a>(slf: &'a PyRef<'_, PySensedPilot>) -> &'a ReactivePilot {
    slf.as_super().get::<ReactivePilot>()
}

#[pymethods]
impl PySensedPilot {
    #[new]
    #[pyo3(signature = (obs, algorithm = "hybrid", *, speed = 1.0, gains = None, seed = 0, twr = 2.0,
        lidar_rays = 16, lidar_range = 30.0, bounds_min = [0.0, 0.0, 0.0], bounds_max = [360.0, 200.0, 12.0],
        cruise_altitude = 5.0, clearance = PlanOptions::DEFAULT.clearance_m, iterations = PlanOptions::DEFAULT.iterations,
        population = PlanOptions::DEFAULT.population, lookahead = DEFAULT_LOOKAHEAD_M,
        trigger = 0.85, brake_accel = 2.0, turn_accel = 2.0, cell = 1.0, margin = 0.5, flying = true, record = true,
        obs_noise = None, disturbance_observer = false, drag = 0.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        obs: PyReadonlyArray1<'_, f32>,
        algorithm: &str,
        speed: f64,
        gains: Option<&Bound<'_, PyAny>>,
        seed: u64,
        twr: f64,
        lidar_rays: usize,
        lidar_range: f64,
        bounds_min: [f64; 3],
        bounds_max: [f64; 3],
        cruise_altitude: f64,
        clearance: f64,
        iterations: usize,
        population: usize,
        lookahead: f64,
        trigger: f64,
        brake_accel: f64,
        turn_accel: f64,
        cell: f64,
        margin: f64,
        flying: bool,
        record: bool,
        obs_noise: Option<&Bound<'_, PyAny>>,
        disturbance_observer: bool,
        drag: f64,
    ) -> PyResult<PyClassInitializer<Self>> {
        let mut params = Params::paper();
        params.twr = twr;
        params.validate()?;
        let ctl = ControllerConfig {
            params,
            ..ControllerConfig::default()
        };
        let cfg = ReactiveConfig {
            algorithm: Algorithm::parse(algorithm)?,
            plan: PlanOptions {
                seed,
                iterations,
                population,
                clearance_m: clearance,
                reference: false,
                ..PlanOptions::default()
            },
            trajectory: TrajectoryConfig {
                cruise_speed_mps: speed,
                margin_m: margin,
                max_accel_mps2: sensed_ramp_mps2(speed),
                ..TrajectoryConfig::default()
            },
            bounds: bounds_from(bounds_min, bounds_max),
            cruise_altitude_m: cruise_altitude,
            lidar_rays,
            lidar_range_m: lidar_range,
            cell_m: cell,
            lookahead_m: lookahead,
            trigger_m: trigger,
            brake_accel_mps2: brake_accel,
            turn_accel_mps2: turn_accel,
            check_step_m: 0.25,
            flying_replan: flying,
        };
        let o = slice(&obs, "obs")?;
        let est = EstimatorConfig {
            noise: noise_from(obs_noise)?,
            disturbance: disturbance_observer,
            drag_linear: drag,
            ..EstimatorConfig::default()
        };
        let inner =
            ReactivePilot::new(o, gains_from(gains)?, ctl, cfg, record)?.with_estimator(est)?;
        Ok(
            PyClassInitializer::from(PyPilot::new(inner, params.tf_max()))
                .add_subclass(PySensedPilot),
        )
    }

    /// Every plan so far (the first included): a list of dicts ``t``, ``cpu_s`` (thread CPU time), ``wall_s``, ``plan_s``,
    /// ``clearance``, ``obstacles``, ``waypoints`` ((K, 2)), ``ok``.
    fn replans<'py>(slf: PyRef<'py, Self>, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for r in sensed(&slf).replans() {
            let d = PyDict::new(py);
            d.set_item("t", r.t_s)?;
            d.set_item("cpu_s", r.cpu_s)?;
            d.set_item("wall_s", r.wall_s)?;
            d.set_item("plan_s", r.plan_s)?;
            d.set_item("clearance", r.clearance_m)?;
            d.set_item("obstacles", r.obstacles)?;
            d.set_item("waypoints", points2(py, &r.waypoints)?)?;
            d.set_item("ok", r.ok)?;
            out.append(d)?;
        }
        Ok(out)
    }

    /// The reference (position, velocity, acceleration) the last ``act`` tracked.
    fn last_reference<'py>(slf: PyRef<'py, Self>, py: Python<'py>) -> ReferenceArrays<'py> {
        reference_arrays(py, &sensed(&slf).last_reference())
    }

    /// The stopping path of the current reference, (K, 2) x, y, m: the trajectory from the
    /// reference over its braking distance at ``brake_accel``; empty at rest.
    fn stopping_path<'py>(
        slf: PyRef<'py, Self>,
        py: Python<'py>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        points2(py, &sensed(&slf).stopping_path())
    }

    /// Whether the cell holding ``(x, y)`` has been seen free.
    fn seen_free(slf: PyRef<'_, Self>, x: f64, y: f64) -> bool {
        sensed(&slf).map().is_free([x, y])
    }

    /// Whether the pilot still sits on the ground, rotors idle, waiting for its filter (told of
    /// position noise, it waits a second and then plans from its estimate).
    #[getter]
    fn settling(slf: PyRef<'_, Self>) -> bool {
        sensed(&slf).settling()
    }

    /// The speed governor's clock rate (1: the trajectory's own speed, 0: at rest).
    #[getter]
    fn rate(slf: PyRef<'_, Self>) -> f64 {
        sensed(&slf).rate()
    }

    /// The seen obstacles so far, (M, 4) ``x0, y0, x1, y1``, m.
    fn seen_rects<'py>(
        slf: PyRef<'py, Self>,
        py: Python<'py>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rects_array(py, &sensed(&slf).map().rects())
    }

    /// The occupied cells so far, (N, 2) (ix, iy).
    fn seen_cells<'py>(
        slf: PyRef<'py, Self>,
        py: Python<'py>,
    ) -> PyResult<Bound<'py, PyArray2<i64>>> {
        let c = sensed(&slf).map().cells();
        let flat: Vec<i64> = c.iter().flat_map(|c| [c.ix as i64, c.iy as i64]).collect();
        PyArray1::from_vec(py, flat).reshape([c.len(), 2])
    }

    /// Waypoints of the current plan, (K, 2).
    #[getter]
    fn waypoints<'py>(
        slf: PyRef<'py, Self>,
        py: Python<'py>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        points2(py, sensed(&slf).trajectory().0.waypoints())
    }

    /// The target read from the first observation, m.
    #[getter]
    fn target(slf: PyRef<'_, Self>) -> [f64; 3] {
        sensed(&slf).target()
    }

    /// Whether the reference is braking toward a replan.
    #[getter]
    fn braking(slf: PyRef<'_, Self>) -> bool {
        sensed(&slf).braking()
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySeenMap>()?;
    m.add_class::<PySensedPilot>()?;
    Ok(())
}
