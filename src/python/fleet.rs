//! `CoreFleet`: the Rust fleet behind `drone_buildings.fleet` (docs/fleets.md).

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use super::env::{arguments_from, saturate_f32, source_of};
use super::scenario::seed_from;
use crate::env::{
    DEFAULT_SEPARATION_M, FLEET_STATE_LEN, Fleet, MAX_DRONES, Mission, Missions, StepOutcome,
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

/// `missions`: a list of `{"start": [x, y, z], "target": [x, y, z]}` or of `(start, target)`.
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
                    "missions" if !v.is_none() => missions = Some(missions_from(&v)?),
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
                    "give n_drones or missions, not both (missions fix the number of drones)"
                        .into(),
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
            (None, None) => Missions::Drawn(1),
        };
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
        let np = py.import(intern!(py, "numpy"))?;
        let arr = np
            .getattr(intern!(py, "asarray"))?
            .call1((actions, np.getattr(intern!(py, "float64"))?))
            .map_err(|e| {
                Error::Action(format!("cannot convert the actions to a float array: {e}"))
            })?;
        let shape: Vec<usize> = arr.getattr(intern!(py, "shape"))?.extract()?;
        if shape != [n, a] {
            return Err(Error::Action(format!(
                "expected actions of shape ({n}, {a}), got shape {shape:?}"
            ))
            .into());
        }
        let arr = arr.cast_into::<numpy::PyArray2<f64>>()?;
        let ro = arr.readonly();
        let src = ro.as_array();
        for i in 0..n {
            for j in 0..a {
                self.actions[i * a + j] = saturate_f32(src[[i, j]]);
            }
        }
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

    /// The latest observations, shape ``(n_drones, observation_len)``.
    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let n = self.fleet.n_drones();
        let flat = PyArray1::from_slice(py, self.fleet.observations());
        flat.reshape([n, self.fleet.observation_len()])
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

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCoreFleet>()?;
    m.add("MAX_DRONES", MAX_DRONES)?;
    Ok(())
}
