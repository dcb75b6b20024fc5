//! `CoreFleet`: the Rust fleet behind `drone_buildings.fleet` (docs/fleets.md).

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList, PyTuple};

use super::env::{arguments_from, saturate_f32, source_of};
use super::scenario::seed_from;
use super::vector::{column, threads_from};
use crate::env::{
    Autoreset, DEFAULT_SEPARATION_M, FLEET_STATE_LEN, Fleet, FleetBatch, MAX_DRONES, Mission,
    Missions, StepOutcome,
};
use crate::error::Error;

/// The fleet's own keyword arguments, beside the env's.
const FLEET_ARGUMENTS: [&str; 5] = [
    "n_drones",
    "missions",
    "neighbours",
    "separation_weight",
    "separation_distance",
];
/// Neighbour slots in each observation unless `neighbours` says.
const DEFAULT_NEIGHBOURS: usize = 4;

fn config_err(msg: String) -> PyErr {
    Error::Config(msg).into()
}

/// A point of a mission: three finite numbers.
fn point(v: &Bound<'_, PyAny>, what: &str) -> PyResult<[f64; 3]> {
    let p: Vec<f64> = v.extract().map_err(|_| {
        PyErr::from(Error::Scenario(format!(
            "{what} must be three numbers (x, y, z in m), got {}",
            v.repr().map(|r| r.to_string()).unwrap_or_default()
        )))
    })?;
    match <[f64; 3]>::try_from(p.as_slice()) {
        Ok(a) if a.iter().all(|x| x.is_finite()) => Ok(a),
        _ => Err(Error::Scenario(format!(
            "{what} must be three finite numbers (x, y, z in m), got {p:?}"
        ))
        .into()),
    }
}

/// `missions`: a list of `{"start": [x, y, z], "target": [x, y, z]}` or of `(start, target)`
/// (a `.toml` path: its `[[mission]]` tables, read by the caller).
fn missions_from(v: &Bound<'_, PyAny>) -> PyResult<Vec<Mission>> {
    let list = v.cast::<PyList>().map_err(|_| {
        config_err(format!(
            "missions must be a list of {{\"start\": [x, y, z], \"target\": [x, y, z]}}, got {}",
            v.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    })?;
    let mut out = Vec::with_capacity(list.len());
    for (i, m) in list.iter().enumerate() {
        let (s, t) = if let Ok(d) = m.cast::<PyDict>() {
            let get = |k: &str| -> PyResult<Bound<'_, PyAny>> {
                d.get_item(k)?.ok_or_else(|| {
                    PyErr::from(Error::Scenario(format!(
                        "missions[{i}] has no {k:?}; each mission is {{\"start\": [x, y, z], \
                         \"target\": [x, y, z]}}"
                    )))
                })
            };
            if let Some(k) = d.keys().iter().find(|k| {
                k.extract::<String>()
                    .map_or(true, |s| s != "start" && s != "target")
            }) {
                return Err(Error::Scenario(format!(
                    "missions[{i}] has an unknown key {}; allowed: \"start\", \"target\"",
                    k.repr()?
                ))
                .into());
            }
            (get("start")?, get("target")?)
        } else {
            let pair: (Bound<'_, PyAny>, Bound<'_, PyAny>) = m.extract().map_err(|_| {
                PyErr::from(Error::Scenario(format!(
                    "missions[{i}] must be {{\"start\": [x, y, z], \"target\": [x, y, z]}} or a \
                     (start, target) pair"
                )))
            })?;
            pair
        };
        out.push(Mission {
            start: point(&s, &format!("missions[{i}].start"))?,
            target: point(&t, &format!("missions[{i}].target"))?,
        });
    }
    Ok(out)
}

/// The `[[mission]]` tables of a scenario file.
fn toml_file_missions(path: &str) -> PyResult<Vec<Mission>> {
    let text = crate::world::read_toml_file(path)?;
    Ok(crate::world::toml_missions(&text)?
        .into_iter()
        .map(|(start, target)| Mission { start, target })
        .collect())
}

/// The `"missions"` member of a GeoJSON file.
fn geojson_file_missions(path: &str) -> PyResult<Vec<Mission>> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        crate::error::io_err(path, &e, format!("cannot read GeoJSON file {path:?}: {e}"))
    })?;
    Ok(crate::world::geojson_missions(&text)?
        .into_iter()
        .map(|(start, target)| Mission { start, target })
        .collect())
}

/// `actions` of shape `(n, a)` through `numpy.asarray(..., float64)` and [`saturate_f32`]
/// into `out` (resized to `n * a`); a wrong shape or an unconvertible value is an
/// `ActionError` and leaves `out` as it was.
fn read_actions(
    py: Python<'_>,
    actions: &Bound<'_, PyAny>,
    n: usize,
    a: usize,
    out: &mut Vec<f32>,
) -> PyResult<()> {
    let np = py.import(intern!(py, "numpy"))?;
    let conv = np
        .getattr(intern!(py, "asarray"))?
        .call1((actions, np.getattr(intern!(py, "float64"))?))
        .map_err(|e| Error::Action(format!("cannot convert the actions to a float array: {e}")))?;
    let shape: Vec<usize> = conv.getattr(intern!(py, "shape"))?.extract()?;
    if shape != [n, a] {
        return Err(Error::Action(format!(
            "expected actions of shape ({n}, {a}), got shape {shape:?}; nothing was stepped"
        ))
        .into());
    }
    let arr: PyReadonlyArray2<'_, f64> = conv.extract()?;
    out.clear();
    out.extend(arr.as_array().iter().map(|&x| saturate_f32(x)));
    Ok(())
}

fn outcome_info<'py>(
    py: Python<'py>,
    f: &Fleet,
    i: usize,
    out: Option<&StepOutcome>,
) -> PyResult<Bound<'py, PyDict>> {
    let e = &f.envs()[i];
    let d = PyDict::new(py);
    d.set_item(intern!(py, "distance"), e.distance_m())?;
    d.set_item(intern!(py, "is_success"), out.is_some_and(|o| o.is_success))?;
    match out.and_then(|o| o.collision) {
        Some(c) => d.set_item(intern!(py, "collision"), c.describe())?,
        None => d.set_item(intern!(py, "collision"), py.None())?,
    }
    d.set_item(intern!(py, "path_length"), e.path_length_m())?;
    d.set_item(intern!(py, "energy"), e.energy_j())?;
    d.set_item(intern!(py, "time"), e.time_s())?;
    if e.config().stall_s.is_some() {
        d.set_item(intern!(py, "stalled"), out.is_some_and(|o| o.stalled))?;
    }
    let s = &e.drone().state;
    d.set_item(
        intern!(py, "true_position"),
        PyArray1::from_slice(py, s.pos_world.as_slice()),
    )?;
    d.set_item(
        intern!(py, "true_velocity"),
        PyArray1::from_slice(py, s.vel_world.as_slice()),
    )?;
    d.set_item(intern!(py, "min_separation"), f.min_separation_m())?;
    Ok(d)
}

/// What a fleet's keyword arguments say: the env's, the missions, the neighbour slots and the
/// separation term.
struct FleetArgs {
    env: crate::env::EnvArguments,
    missions: Missions,
    neighbours: usize,
    separation: (f64, f64),
}

fn fleet_args(py: Python<'_>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<FleetArgs> {
    let env_kwargs = PyDict::new(py);
    let (mut n, mut missions, mut neighbours) = (None, None, DEFAULT_NEIGHBOURS);
    let (mut sep_w, mut sep_d) = (0.0, DEFAULT_SEPARATION_M);
    let number = |v: &Bound<'_, PyAny>, what: &str| -> PyResult<f64> {
        v.extract::<f64>().map_err(|_| {
            config_err(format!(
                "{what} must be a number, got {}",
                v.repr().map(|r| r.to_string()).unwrap_or_default()
            ))
        })
    };
    if let Some(d) = kwargs {
        for (k, v) in d.iter() {
            let key: String = k.extract()?;
            match key.as_str() {
                "n_drones" if !v.is_none() => {
                    n = Some(v.extract::<i64>().map_err(|_| {
                        config_err(format!(
                            "n_drones must be an int in 1..={MAX_DRONES}, got {}",
                            v.repr().map(|r| r.to_string()).unwrap_or_default()
                        ))
                    })?);
                }
                "missions" if !v.is_none() => {
                    missions = Some(match v.extract::<String>() {
                        Ok(path) if path.ends_with(".toml") => toml_file_missions(&path)?,
                        Ok(path) if path.ends_with(".geojson") || path.ends_with(".json") => {
                            geojson_file_missions(&path)?
                        }
                        _ => missions_from(&v)?,
                    })
                }
                "neighbours" => {
                    neighbours = v
                        .extract::<usize>()
                        .ok()
                        .filter(|&k| k < MAX_DRONES)
                        .ok_or_else(|| {
                            config_err(format!(
                                "neighbours must be an int in 0..={}, got {}",
                                MAX_DRONES - 1,
                                v.repr().map(|r| r.to_string()).unwrap_or_default()
                            ))
                        })?;
                }
                "separation_weight" => sep_w = number(&v, "separation_weight")?,
                "separation_distance" => sep_d = number(&v, "separation_distance")?,
                "n_drones" | "missions" => {}
                _ => env_kwargs.set_item(k, v)?,
            }
        }
    }
    let args = arguments_from(py, Some(&env_kwargs), &FLEET_ARGUMENTS)?;
    let missions = match (n, missions) {
        (Some(_), Some(_)) => {
            return Err(config_err(
                "give n_drones or missions, not both (missions fix the number of drones)".into(),
            ));
        }
        (None, Some(m)) => Missions::Given(m),
        (Some(k), None) => {
            if !(1..=MAX_DRONES as i64).contains(&k) {
                return Err(config_err(format!(
                    "n_drones = {k}; allowed: 1 to {MAX_DRONES}"
                )));
            }
            Missions::Drawn(k as usize)
        }
        // a scenario file's own [[mission]] tables, else one drone
        (None, None) => match kwargs.and_then(|d| d.get_item("scenario").ok().flatten()) {
            Some(v) if v.extract::<String>().is_ok_and(|p| p.ends_with(".toml")) => {
                let m = toml_file_missions(&v.extract::<String>()?)?;
                if m.is_empty() {
                    Missions::Drawn(1)
                } else {
                    Missions::Given(m)
                }
            }
            _ => Missions::Drawn(1),
        },
    };
    Ok(FleetArgs {
        env: args,
        missions,
        neighbours,
        separation: (sep_w, sep_d),
    })
}

/// The Rust fleet: ``n_drones`` drones (or one per mission of ``missions``) in one world,
/// stepped in lock step. Use it through ``drone_buildings.fleet.parallel_env``.
#[pyclass(name = "CoreFleet", module = "drone_buildings._core")]
pub struct PyCoreFleet {
    fleet: Fleet,
    actions: Vec<f32>,
}

impl PyCoreFleet {
    /// The core fleet (for the fleet baseline's binding, `fleet_pilot.rs`).
    pub(crate) fn fleet_mut(&mut self) -> &mut Fleet {
        &mut self.fleet
    }
}

#[pymethods]
impl PyCoreFleet {
    /// A fleet from the env's keyword arguments (``env_arguments()``) and its own:
    /// ``n_drones`` (1 to 64: missions drawn from each reset seed, drone 0 on the scenario's
    /// own start and target), or ``missions`` (a fixed scenario's list of ``{"start",
    /// "target"}``), and ``neighbours`` (the nearest drones each observation describes,
    /// default 4), ``separation_weight`` and ``separation_distance`` (the reward's separation
    /// term, off by default; ``Fleet::set_separation``).
    #[new]
    #[pyo3(signature = (**kwargs))]
    fn new(py: Python<'_>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let FleetArgs {
            env: args,
            missions,
            neighbours,
            separation: (sep_w, sep_d),
        } = fleet_args(py, kwargs)?;
        let source = source_of(&args.scenario);
        let mut fleet = py.detach(|| Fleet::new(args.config, source, missions, neighbours))?;
        fleet.set_separation(sep_w, sep_d)?;
        let a = fleet.config().action_type.action_len();
        let actions = vec![0.0; fleet.n_drones() * a];
        Ok(PyCoreFleet { fleet, actions })
    }

    #[allow(clippy::type_complexity)]
    /// Starts an episode; returns ``(observations, infos)``: a float32 array of shape
    /// ``(n_drones, observation_len)`` and one info dict per drone.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyArray2<f32>>, Vec<Bound<'py, PyDict>>)> {
        let seed = match seed {
            Some(s) if !s.is_none() => Some(seed_from(s, "seed")?),
            _ => None,
        };
        let f = &mut self.fleet;
        py.detach(|| f.reset(seed))?;
        let infos = (0..self.fleet.n_drones())
            .map(|i| outcome_info(py, &self.fleet, i, None))
            .collect::<PyResult<Vec<_>>>()?;
        Ok((self.observations(py)?, infos))
    }

    /// One step of every live drone: ``actions`` of shape ``(n_drones, action_len)`` (the
    /// rows of ended drones are not read). Returns ``(observations, rewards, terminated,
    /// truncated, infos)``, one row / entry per drone (an ended drone's as at its end).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Vec<Bound<'py, PyDict>>,
    )> {
        let n = self.fleet.n_drones();
        let a = self.fleet.config().action_type.action_len();
        read_actions(py, actions, n, a, &mut self.actions)?;
        let (f, acts) = (&mut self.fleet, &self.actions);
        py.detach(|| f.step(acts))?;
        let out = self.fleet.outcomes();
        let rewards = PyArray1::from_iter(py, out.iter().map(|o| o.reward));
        let term = PyArray1::from_iter(py, out.iter().map(|o| o.terminated));
        let trunc = PyArray1::from_iter(py, out.iter().map(|o| o.truncated));
        let infos = (0..n)
            .map(|i| outcome_info(py, &self.fleet, i, Some(&out[i])))
            .collect::<PyResult<Vec<_>>>()?;
        Ok((self.observations(py)?, rewards, term, trunc, infos))
    }

    /// The fleet as bytes, mid-episode or not (``CoreFleet.from_snapshot`` gives it back, every
    /// drone included, and it then steps bit for bit as this one would). ``pickle`` uses it.
    fn snapshot<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let bytes = py.detach(|| self.fleet.snapshot());
        PyBytes::new(py, &bytes)
    }

    /// A fleet from ``snapshot()``'s bytes; bytes that are not such a snapshot raise
    /// ``ConfigError``.
    #[staticmethod]
    fn from_snapshot(py: Python<'_>, data: &[u8]) -> PyResult<Self> {
        let fleet = py.detach(|| Fleet::from_snapshot(data))?;
        let a = fleet.config().action_type.action_len();
        let actions = vec![0.0; fleet.n_drones() * a];
        Ok(PyCoreFleet { fleet, actions })
    }

    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let ctor = py
            .get_type::<PyCoreFleet>()
            .getattr(intern!(py, "from_snapshot"))?;
        let args = PyTuple::new(py, [slf.borrow().snapshot(py)])?;
        Ok((ctor, args))
    }

    /// The latest observations, shape ``(n_drones, observation_len)``.
    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let n = self.fleet.n_drones();
        let flat = PyArray1::from_slice(py, self.fleet.observations());
        flat.reshape([n, self.fleet.observation_len()])
    }

    /// ``(1, height, width)`` of each drone's depth image, or ``None`` without a camera.
    #[getter]
    fn depth_shape(&self) -> Option<(usize, usize, usize)> {
        self.fleet
            .config()
            .depth_camera
            .map(|c| (1, c.height, c.width))
    }

    /// Every drone's latest depth image, a new ``(n_drones, 1, height, width)`` uint8 array
    /// (255 * distance / lidar_range, rounded; the other drones seen as balls; an ended
    /// drone's image its last); ``None`` without a camera.
    fn depth_images<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Option<Bound<'py, numpy::PyArray4<u8>>>> {
        let Some(c) = self.fleet.config().depth_camera else {
            return Ok(None);
        };
        let n = self.fleet.n_drones();
        let mut v = Vec::with_capacity(n * c.pixels());
        for i in 0..n {
            v.extend_from_slice(self.fleet.depth_image(i));
        }
        Ok(Some(
            PyArray1::from_vec(py, v).reshape([n, 1, c.height, c.width])?,
        ))
    }

    /// The global state, shape ``(n_drones, 16)``: live (1 or 0), position, velocity, Euler
    /// angles, Euler rates and target, world frame, SI units.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.fleet.n_drones();
        let mut v = vec![0.0; n * FLEET_STATE_LEN];
        self.fleet.state(&mut v);
        PyArray1::from_vec(py, v).reshape([n, FLEET_STATE_LEN])
    }

    /// ``(low, high)`` of one drone's observation.
    fn observation_bounds<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f32>>) {
        let (lo, hi) = self.fleet.observation_bounds();
        (PyArray1::from_vec(py, lo), PyArray1::from_vec(py, hi))
    }

    /// Which drones are still flying.
    #[getter]
    fn live(&self) -> Vec<bool> {
        self.fleet.live().to_vec()
    }

    /// This episode's missions, ``[(start, target), ...]``.
    #[getter]
    fn missions(&self) -> Vec<([f64; 3], [f64; 3])> {
        self.fleet
            .missions()
            .iter()
            .map(|m| (m.start, m.target))
            .collect()
    }

    /// Number of drones.
    #[getter]
    fn n_drones(&self) -> usize {
        self.fleet.n_drones()
    }

    /// Neighbour slots in each observation.
    #[getter]
    fn neighbours(&self) -> usize {
        self.fleet.neighbours()
    }

    /// Length of one drone's observation: the single env's, then 7 values per neighbour slot.
    #[getter]
    fn observation_len(&self) -> usize {
        self.fleet.observation_len()
    }

    /// Length of the single env's part of an observation (the neighbour slots follow).
    #[getter]
    fn single_observation_len(&self) -> usize {
        self.fleet.single_len()
    }

    /// Length of one drone's action.
    #[getter]
    fn action_len(&self) -> usize {
        self.fleet.config().action_type.action_len()
    }

    /// The most agent steps of an episode (the longest mission's time limit).
    #[getter]
    fn max_steps(&self) -> u64 {
        self.fleet
            .envs()
            .iter()
            .map(|e| e.max_steps())
            .max()
            .unwrap_or(0)
    }

    /// The control rate, Hz.
    #[getter]
    fn control_hz(&self) -> u32 {
        self.fleet.config().control_hz
    }

    /// The reward's separation term, ``(weight, distance_m)``.
    #[getter]
    fn separation(&self) -> (f64, f64) {
        self.fleet.separation()
    }

    /// The smallest distance between two flying drones' centres this episode, m.
    #[getter]
    fn min_separation(&self) -> f64 {
        self.fleet.min_separation_m()
    }

    /// The map of the current episode (with drone 0's start and target).
    #[getter]
    fn scenario(&self) -> super::scenario::PyScenario {
        super::scenario::PyScenario {
            inner: self.fleet.scenario().clone(),
        }
    }
}

/// A batch of fleets in Rust, one slot per drone (slot ``e * n_drones + i`` is drone ``i`` of
/// fleet ``e``), stepped in one call without the GIL. Use it through
/// ``drone_buildings.fleet.FleetVecEnv`` (stable-baselines3) or ``FleetVectorEnv``
/// (Gymnasium).
#[pyclass(name = "CoreFleetVecEnv", module = "drone_buildings._core")]
pub struct PyCoreFleetVecEnv {
    inner: FleetBatch,
    scratch: Vec<f32>,
}

type BatchArrays<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
);

impl PyCoreFleetVecEnv {
    fn arrays<'py>(&self, py: Python<'py>) -> PyResult<BatchArrays<'py>> {
        let rows = self.inner.rows();
        let obs = PyArray1::from_slice(py, self.inner.observations())
            .reshape([self.inner.num_slots(), self.inner.observation_len()])?;
        Ok((
            obs,
            column(py, rows, |r| r.reward),
            column(py, rows, |r| r.terminated),
            column(py, rows, |r| r.truncated),
        ))
    }
}

#[pymethods]
impl PyCoreFleetVecEnv {
    /// ``num_envs`` fleets from ``CoreFleet``'s keyword arguments, with ``autoreset``
    /// ``"same_step"`` (stable-baselines3's) or ``"next_step"`` (Gymnasium's) and
    /// ``num_threads`` (0: one per core).
    #[new]
    #[pyo3(signature = (num_envs, *, autoreset = "same_step", num_threads = 0, **kwargs))]
    fn new(
        py: Python<'_>,
        num_envs: i64,
        autoreset: &str,
        num_threads: i64,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let mode = match autoreset {
            "same_step" => Autoreset::SameStep,
            "next_step" => Autoreset::NextStep,
            _ => {
                return Err(config_err(format!(
                    "autoreset = {autoreset:?}; allowed: \"same_step\", \"next_step\""
                )));
            }
        };
        let threads = threads_from(num_threads)?;
        let n = usize::try_from(num_envs)
            .map_err(|_| config_err(format!("num_envs = {num_envs} must be at least 1")))?;
        let a = fleet_args(py, kwargs)?;
        let source = source_of(&a.env.scenario);
        let inner = py.detach(|| {
            FleetBatch::new(
                a.env.config,
                source,
                a.missions,
                a.neighbours,
                a.separation,
                n,
                threads,
                mode,
            )
        })?;
        Ok(PyCoreFleetVecEnv {
            inner,
            scratch: Vec::new(),
        })
    }

    /// Resets every fleet (fleet ``e`` with ``seed + e``); returns the (slots, obs_len)
    /// observations.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let seed = match seed {
            Some(s) if !s.is_none() => Some(seed_from(s, "seed")?),
            _ => None,
        };
        let inner = &mut self.inner;
        py.detach(|| inner.reset(seed))?;
        Ok(self.arrays(py)?.0)
    }

    /// Steps every fleet with its slots' rows of the (slots, action_len) actions (an idle
    /// slot's row is not read); returns ``(obs, rewards, terminated, truncated)``.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<BatchArrays<'py>> {
        let (n, a) = (self.inner.num_slots(), self.inner.action_len());
        if let Ok(x) = actions.extract::<PyReadonlyArray2<'py, f32>>()
            && x.is_c_contiguous()
            && x.shape() == [n, a]
        {
            let slice = x
                .as_slice()
                .map_err(|_| Error::Action("actions must be C-contiguous".into()))?;
            let inner = &mut self.inner;
            py.detach(|| inner.step(slice))?;
            return self.arrays(py);
        }
        read_actions(py, actions, n, a, &mut self.scratch)?;
        let (inner, scratch) = (&mut self.inner, &self.scratch);
        py.detach(|| inner.step(scratch))?;
        self.arrays(py)
    }

    /// Per-slot details of the last step as arrays: ``distance``, ``is_success``,
    /// ``collision_kind`` (0 none, 1 building, 2 ground, 3 out of bounds, 4 a drone),
    /// ``collision_index`` (the building's or the drone's), ``path_length``, ``energy``,
    /// ``time``, ``was_reset`` and ``active`` (the slot flew this step).
    fn infos<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let rows = self.inner.rows();
        let d = PyDict::new(py);
        d.set_item(intern!(py, "distance"), column(py, rows, |r| r.distance_m))?;
        d.set_item(
            intern!(py, "path_length"),
            column(py, rows, |r| r.path_length_m),
        )?;
        d.set_item(intern!(py, "energy"), column(py, rows, |r| r.energy_j))?;
        d.set_item(intern!(py, "time"), column(py, rows, |r| r.time_s))?;
        d.set_item(
            intern!(py, "is_success"),
            column(py, rows, |r| r.is_success),
        )?;
        d.set_item(intern!(py, "was_reset"), column(py, rows, |r| r.was_reset))?;
        d.set_item(
            intern!(py, "collision_kind"),
            column(py, rows, |r| r.collision_kind),
        )?;
        d.set_item(
            intern!(py, "collision_index"),
            column(py, rows, |r| r.collision_building),
        )?;
        d.set_item(
            intern!(py, "active"),
            PyArray1::from_slice(py, self.inner.active()),
        )?;
        Ok(d)
    }

    /// SameStep: the last observations of the drones that ended in the last step, (slots,
    /// obs_len) (other rows stale).
    fn final_observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        PyArray1::from_slice(py, self.inner.final_observations())
            .reshape([self.inner.num_slots(), self.inner.observation_len()])
    }

    /// ``(low, high)`` of one slot's observation.
    fn observation_bounds<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f32>>) {
        let (lo, hi) = self.inner.fleets()[0].observation_bounds();
        (PyArray1::from_vec(py, lo), PyArray1::from_vec(py, hi))
    }

    /// Steps through a (T, slots, action_len) float32 array drawn beforehand, with the GIL
    /// released; returns the seconds it took (the bench's raw rate).
    fn run_actions(
        &mut self,
        py: Python<'_>,
        actions: numpy::PyReadonlyArray3<'_, f32>,
    ) -> PyResult<f64> {
        let (n, a) = (self.inner.num_slots(), self.inner.action_len());
        if actions.shape()[1..] != [n, a] {
            return Err(Error::Action(format!(
                "actions must have shape (T, {n}, {a}), got {:?}",
                actions.shape()
            ))
            .into());
        }
        let s = actions
            .as_slice()
            .map_err(|_| Error::Action("actions must be C-contiguous".into()))?;
        let inner = &mut self.inner;
        py.detach(|| -> crate::Result<f64> {
            let t0 = std::time::Instant::now();
            for chunk in s.chunks_exact(n * a) {
                inner.step(chunk)?;
            }
            Ok(t0.elapsed().as_secs_f64())
        })
        .map_err(PyErr::from)
    }

    /// The same drones alone, as a new ``CoreVecEnv`` of ``num_slots`` envs (env ``e * N + i``
    /// on drone ``i`` of fleet ``e``'s current mission, the map and world shared; this batch's
    /// configuration, threads and autoreset), reset with ``seed``: the bench's like-for-like
    /// comparison, stepped in turn with the fleet batch.
    #[pyo3(signature = (seed = 0))]
    fn solo_vec_env(&self, py: Python<'_>, seed: u64) -> PyResult<super::vector::PyCoreVecEnv> {
        let inner = &self.inner;
        let v = py
            .detach(|| -> crate::Result<crate::env::VecEnv> {
                let mut v = inner.solo_batch()?;
                v.reset(Some(seed))?;
                Ok(v)
            })
            .map_err(PyErr::from)?;
        Ok(super::vector::PyCoreVecEnv::from_inner(v))
    }

    /// Number of fleets.
    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.num_envs()
    }

    /// Drones per fleet.
    #[getter]
    fn n_drones(&self) -> usize {
        self.inner.drones()
    }

    /// Slots: fleets times drones.
    #[getter]
    fn num_slots(&self) -> usize {
        self.inner.num_slots()
    }

    /// Threads stepping the batch.
    #[getter]
    fn num_threads(&self) -> usize {
        self.inner.num_threads()
    }

    /// Length of one slot's observation.
    #[getter]
    fn observation_len(&self) -> usize {
        self.inner.observation_len()
    }

    /// Length of one slot's action.
    #[getter]
    fn action_len(&self) -> usize {
        self.inner.action_len()
    }

    /// The control rate, Hz.
    #[getter]
    fn control_hz(&self) -> u32 {
        self.inner.fleets()[0].config().control_hz
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCoreFleet>()?;
    m.add_class::<PyCoreFleetVecEnv>()?;
    m.add("MAX_DRONES", MAX_DRONES)?;
    Ok(())
}
