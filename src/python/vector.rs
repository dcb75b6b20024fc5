//! `CoreVecEnv`: the Rust batch behind `drone_buildings.vector` and `drone_buildings.sb3`.
//! Every batched call releases the GIL.

use numpy::{Element, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList, PyString, PyTuple};

use super::env::{arguments_from, source_of};
use super::scenario::{PyScenario, seed_from};
use crate::env::{
    Autoreset, EnvArguments, EnvConfig, MAX_POOL_ENTRIES, Row, ScenarioChoice, ScenarioSource,
    VecEnv,
};
use crate::error::Error;

/// N environments stepped in one call, in Rust, without the GIL.
#[pyclass(name = "CoreVecEnv", module = "drone_buildings._core")]
pub struct PyCoreVecEnv {
    inner: VecEnv,
    render_mode: Option<&'static str>,
    render_view: &'static str,
    /// The actions converted to float32 when they did not come as a C-contiguous float32 array.
    scratch: Vec<f32>,
}

impl PyCoreVecEnv {
    /// A batch built in Rust (no render mode; the top view).
    pub(crate) fn from_inner(inner: VecEnv) -> Self {
        PyCoreVecEnv {
            inner,
            render_mode: None,
            render_view: "top",
            scratch: Vec::new(),
        }
    }
}

/// A new (rows, cols) array holding a copy of `data` (numpy owns the memory).
fn array2<'py>(
    py: Python<'py>,
    data: &[f32],
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    assert_eq!(data.len(), rows * cols);
    // SAFETY: the array is new, C-contiguous and uninitialised, and `data` fills all of it
    // before it is handed out.
    unsafe {
        let a = PyArray2::<f32>::new(py, [rows, cols], false);
        std::ptr::copy_nonoverlapping(data.as_ptr(), a.data(), data.len());
        Ok(a)
    }
}

/// A new 1-D array of `f(row)` for each row, written straight into numpy's memory (no Vec and
/// no base object, unlike `PyArray1::from_iter`).
pub(crate) fn column<'py, T: Element + Copy>(
    py: Python<'py>,
    rows: &[Row],
    f: impl Fn(&Row) -> T,
) -> Bound<'py, PyArray1<T>> {
    // SAFETY: the array is new, contiguous and uninitialised; every element is written before
    // it is handed out.
    unsafe {
        let a = PyArray1::<T>::new(py, rows.len(), false);
        let p = a.data();
        for (i, r) in rows.iter().enumerate() {
            p.add(i).write(f(r));
        }
        a
    }
}

/// The items of a scenario-list entry that is a list or a tuple (a pool); `None` otherwise.
fn pool_items<'py>(v: &Bound<'py, PyAny>) -> PyResult<Option<Vec<Bound<'py, PyAny>>>> {
    if v.cast::<PyList>().is_ok() || v.cast::<PyTuple>().is_ok() {
        Ok(Some(v.try_iter()?.collect::<PyResult<Vec<_>>>()?))
    } else {
        Ok(None)
    }
}

/// What the spaces of an env are made from.
#[derive(PartialEq)]
struct Spaces {
    observation_bounds: (Vec<f32>, Vec<f32>),
    action_len: usize,
    /// The depth image's (height, width), if any.
    depth: Option<(usize, usize)>,
}

fn spaces_of(cfg: &EnvConfig) -> Spaces {
    Spaces {
        observation_bounds: cfg.observation_bounds(),
        action_len: cfg.action_type.action_len(),
        depth: cfg.depth_camera.map(|c| (c.height, c.width)),
    }
}

/// A thread count from Python: 0 (one per core) to 1024.
pub(crate) fn threads_from(t: i64) -> PyResult<usize> {
    if !(0..=1024).contains(&t) {
        return Err(Error::Config(format!(
            "num_threads = {t} must be between 0 (one per core) and 1024"
        ))
        .into());
    }
    Ok(t as usize)
}

type StepArrays<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
);

impl PyCoreVecEnv {
    /// Checks and steps the batch (GIL released); nothing is stepped on an error.
    fn step_batch<'py>(&mut self, py: Python<'py>, actions: &Bound<'py, PyAny>) -> PyResult<()> {
        let (n, a) = (self.inner.num_envs(), self.inner.action_len());
        let shape_err = |shape: &[usize]| -> PyErr {
            Error::Action(format!(
                "expected actions of shape ({n}, {a}), got shape {shape:?}; nothing was stepped"
            ))
            .into()
        };
        if let Ok(x) = actions.extract::<PyReadonlyArray2<'py, f32>>()
            && x.is_c_contiguous()
        {
            if x.shape() != [n, a] {
                return Err(shape_err(x.shape()));
            }
            let slice = x
                .as_slice()
                .map_err(|_| Error::Action("actions must be C-contiguous".into()))?;
            let inner = &mut self.inner;
            py.detach(|| inner.step(slice))?;
            return Ok(());
        }
        // anything else through float64, saturated into float32 as a single env's action is
        // (super::env::saturate_f32): no numpy cast, so no overflow warning
        let np = py.import(intern!(py, "numpy"))?;
        let conv = np
            .getattr(intern!(py, "asarray"))?
            .call1((actions, np.getattr(intern!(py, "float64"))?))
            .map_err(|e| {
                Error::Action(format!("cannot convert the actions to a float array: {e}"))
            })?;
        let shape: Vec<usize> = conv.getattr(intern!(py, "shape"))?.extract()?;
        if shape != [n, a] {
            return Err(shape_err(&shape));
        }
        let arr: PyReadonlyArray2<'py, f64> = conv.extract()?;
        self.scratch.clear();
        self.scratch
            .extend(arr.as_array().iter().map(|&x| super::env::saturate_f32(x)));
        let (inner, scratch) = (&mut self.inner, &self.scratch);
        py.detach(|| inner.step(scratch))?;
        Ok(())
    }

    /// `data` (the batch's images) as a new (N, 1, H, W) array.
    fn images<'py>(
        &self,
        py: Python<'py>,
        data: &[u8],
    ) -> PyResult<Option<Bound<'py, numpy::PyArray4<u8>>>> {
        let Some(c) = self.inner.envs()[0].config().depth_camera else {
            return Ok(None);
        };
        let n = self.inner.num_envs();
        assert_eq!(data.len(), n * c.height * c.width);
        // SAFETY: the array is new, C-contiguous and uninitialised, and `data` fills all of it
        // before it is handed out.
        unsafe {
            let a = numpy::PyArray4::<u8>::new(py, [n, 1, c.height, c.width], false);
            std::ptr::copy_nonoverlapping(data.as_ptr(), a.data(), data.len());
            Ok(Some(a))
        }
    }

    /// ``(obs, rewards, terminated, truncated)`` of the last step, new arrays.
    fn step_arrays<'py>(&self, py: Python<'py>) -> PyResult<StepArrays<'py>> {
        let rows = self.inner.rows();
        Ok((
            array2(
                py,
                self.inner.observations(),
                self.inner.num_envs(),
                self.inner.observation_len(),
            )?,
            column(py, rows, |r| r.reward),
            column(py, rows, |r| r.terminated),
            column(py, rows, |r| r.truncated),
        ))
    }
}

#[pymethods]
impl PyCoreVecEnv {
    /// ``num_envs`` envs from the keyword arguments of ``DroneBuildings-v0``
    /// (``env_arguments()``), with ``autoreset`` ``"next_step"`` or ``"same_step"`` and
    /// ``num_threads`` (0: one per core); an unknown or invalid argument raises ``ConfigError``.
    /// A ``scenario`` list puts env i on entry i % len; an entry that is itself a list (or
    /// tuple) of 1 to 4096 scenarios is a pool, from which that env draws one at each reset.
    #[new]
    #[pyo3(signature = (num_envs, *, autoreset = "next_step", num_threads = 0, **kwargs))]
    fn new(
        py: Python<'_>,
        num_envs: i64,
        autoreset: &str,
        num_threads: i64,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let mode = match autoreset {
            "next_step" => Autoreset::NextStep,
            "same_step" => Autoreset::SameStep,
            _ => {
                return Err(Error::Config(format!(
                    "autoreset = {autoreset:?}; allowed: \"next_step\", \"same_step\""
                ))
                .into());
            }
        };
        if !(1..=crate::env::batch::MAX_ENVS as i64).contains(&num_envs) {
            return Err(Error::Config(format!(
                "num_envs = {num_envs} must be between 1 and {}",
                crate::env::batch::MAX_ENVS
            ))
            .into());
        }
        let num_threads = threads_from(num_threads)?;
        // a list of scenarios: env i takes scenario i % len (each parsed with the same
        // arguments); an entry that is itself a list is a pool, drawn from at each reset
        let list = match kwargs
            .map(|d| d.get_item("scenario"))
            .transpose()?
            .flatten()
        {
            Some(v) if v.cast::<PyList>().is_ok() || v.cast::<PyTuple>().is_ok() => {
                Some(v.try_iter()?.collect::<PyResult<Vec<_>>>()?)
            }
            _ => None,
        };
        let (args, sources) = match list {
            None => {
                let args = arguments_from(py, kwargs, &["num_envs", "num_threads"])?;
                let source = source_of(&args.scenario);
                (args, vec![source])
            }
            Some(items) => {
                if items.is_empty() || items.len() > num_envs as usize {
                    return Err(Error::Config(format!(
                        "scenario: a list of 1 to num_envs = {num_envs} scenarios, got {}",
                        items.len()
                    ))
                    .into());
                }
                let kw = kwargs.expect("a scenario list came from the kwargs");
                let city = kw.get_item("city")?.filter(|c| !c.is_none());
                // an entry that is a list (or tuple) is a pool: its scenarios drawn per reset
                let mut entries: Vec<(bool, Vec<Bound<'_, PyAny>>)> =
                    Vec::with_capacity(items.len());
                for (i, item) in items.into_iter().enumerate() {
                    entries.push(match pool_items(&item)? {
                        Some(inner) => {
                            for (j, x) in inner.iter().enumerate() {
                                if pool_items(x)?.is_some() {
                                    return Err(Error::Config(format!(
                                        "scenario[{i}][{j}] is a list: a pool in a pool; \
                                         allowed in a pool: scenarios (names, \"random\", \
                                         .toml paths, Scenario objects)"
                                    ))
                                    .into());
                                }
                            }
                            if inner.is_empty() || inner.len() > MAX_POOL_ENTRIES {
                                return Err(Error::Config(format!(
                                    "scenario[{i}]: a pool of {} scenarios; allowed: 1 to \
                                     {MAX_POOL_ENTRIES}",
                                    inner.len()
                                ))
                                .into());
                            }
                            (true, inner)
                        }
                        None => (false, vec![item]),
                    });
                }
                let is_random =
                    |v: &Bound<'_, PyAny>| v.extract::<String>().is_ok_and(|s| s == "random");
                if city.is_some() && !entries.iter().flat_map(|e| &e.1).any(is_random) {
                    return Err(Error::Config("city needs a \"random\" entry in the scenario list; allowed otherwise: None".into()).into());
                }
                let mut first: Option<EnvArguments> = None;
                let mut sources = Vec::with_capacity(entries.len());
                // entries equal to an earlier one share its source (its worlds, built once)
                let mut made: Vec<(Vec<ScenarioChoice>, ScenarioSource)> = Vec::new();
                for (i, (pooled, entry)) in entries.into_iter().enumerate() {
                    let mut choices = Vec::with_capacity(entry.len());
                    for (j, item) in entry.into_iter().enumerate() {
                        // the city parameters are the random entries'
                        let d = kw.copy()?;
                        if city.is_some() && !is_random(&item) {
                            d.del_item("city")?;
                        }
                        d.set_item("scenario", item)?;
                        let a = arguments_from(py, Some(&d), &["num_envs", "num_threads"])?;
                        if let Some(f) = &first
                            && spaces_of(&f.config) != spaces_of(&a.config)
                        {
                            let at = if pooled {
                                format!("scenario[{i}][{j}]")
                            } else {
                                format!("scenario[{i}]")
                            };
                            return Err(Error::Config(format!(
                                "{at} gives other observation or action spaces than \
                                 scenario[0]; allowed: entries whose spaces match"
                            ))
                            .into());
                        }
                        choices.push(a.scenario.clone());
                        first.get_or_insert(a);
                    }
                    if let Some((_, s)) = made.iter().find(|(c, _)| *c == choices) {
                        sources.push(s.clone());
                        continue;
                    }
                    let source = match choices.as_slice() {
                        [one] if !pooled => source_of(one),
                        _ => ScenarioSource::pool(choices.iter().map(source_of).collect())?,
                    };
                    sources.push(source.clone());
                    made.push((choices, source));
                }
                (first.expect("at least one scenario"), sources)
            }
        };
        let inner = py.detach(|| {
            VecEnv::with_sources(args.config, sources, num_envs as usize, num_threads, mode)
        })?;
        Ok(PyCoreVecEnv {
            inner,
            render_mode: args.render_mode,
            render_view: args.render_view,
            scratch: Vec::new(),
        })
    }

    /// Resets every env (env i with seed + i); returns the (N, obs_len) observations.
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
        array2(
            py,
            self.inner.observations(),
            self.inner.num_envs(),
            self.inner.observation_len(),
        )
    }

    /// Steps every env with its row of the (N, action_len) actions; returns
    /// ``(obs, rewards, terminated, truncated)``. Per-env details: ``infos()``.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<StepArrays<'py>> {
        self.step_batch(py, actions)?;
        self.step_arrays(py)
    }

    /// ``step`` and ``vector_infos`` in one call: ``(obs, rewards, terminated, truncated, infos)``.
    #[allow(clippy::type_complexity)]
    fn step_vector<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        mask: &Bound<'py, PyAny>,
        no_collision: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyDict>,
    )> {
        self.step_batch(py, actions)?;
        let (obs, rewards, terminated, truncated) = self.step_arrays(py)?;
        Ok((
            obs,
            rewards,
            terminated,
            truncated,
            self.vector_infos(py, mask, no_collision)?,
        ))
    }

    /// The infos of the last step as ``gymnasium.vector`` has them (``DroneBuildingsVectorEnv``'s):
    /// ``distance``, ``is_success``, ``path_length``, ``energy``, ``time`` and ``collision`` (an
    /// object array of ``None`` / ``"building K"`` / ``"ground"`` / ``"out_of_bounds"``, or
    /// ``no_collision`` itself when nothing was hit), each with ``mask`` as its ``_key``.
    fn vector_infos<'py>(
        &self,
        py: Python<'py>,
        mask: &Bound<'py, PyAny>,
        no_collision: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let rows = self.inner.rows();
        let d = PyDict::new(py);
        d.set_item(intern!(py, "distance"), column(py, rows, |r| r.distance_m))?;
        d.set_item(intern!(py, "_distance"), mask)?;
        d.set_item(
            intern!(py, "is_success"),
            column(py, rows, |r| r.is_success),
        )?;
        d.set_item(intern!(py, "_is_success"), mask)?;
        d.set_item(
            intern!(py, "path_length"),
            column(py, rows, |r| r.path_length_m),
        )?;
        d.set_item(intern!(py, "_path_length"), mask)?;
        d.set_item(intern!(py, "energy"), column(py, rows, |r| r.energy_j))?;
        d.set_item(intern!(py, "_energy"), mask)?;
        d.set_item(intern!(py, "time"), column(py, rows, |r| r.time_s))?;
        d.set_item(intern!(py, "_time"), mask)?;
        if self.inner.envs()[0].config().stall_s.is_some() {
            d.set_item(intern!(py, "stalled"), column(py, rows, |r| r.stalled))?;
            d.set_item(intern!(py, "_stalled"), mask)?;
        }
        if rows.iter().any(|r| r.collision_kind != 0) {
            let none = py.None();
            let names: Vec<Py<PyAny>> = rows
                .iter()
                .map(|r| match r.collision() {
                    None => none.clone_ref(py),
                    Some(c) => PyString::new(py, &c.describe()).into_any().unbind(),
                })
                .collect();
            d.set_item(intern!(py, "collision"), PyArray1::from_vec(py, names))?;
        } else {
            d.set_item(intern!(py, "collision"), no_collision)?;
        }
        d.set_item(intern!(py, "_collision"), mask)?;
        Ok(d)
    }

    /// Per-env details of the last step as arrays: ``distance``, ``is_success``,
    /// ``collision_kind`` (0 none, 1 building, 2 ground, 3 out of bounds),
    /// ``collision_building``, ``path_length``, ``energy``, ``time``, ``was_reset``.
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
            intern!(py, "collision_building"),
            column(py, rows, |r| r.collision_building),
        )?;
        if self.inner.envs()[0].config().stall_s.is_some() {
            d.set_item(intern!(py, "stalled"), column(py, rows, |r| r.stalled))?;
        }
        Ok(d)
    }

    /// Whether the realism options are drawn per episode (some given as a range, or the wind's
    /// ``speed``).
    #[getter]
    fn draws_realism(&self) -> bool {
        self.inner.envs()[0].config().realism_draws.is_some()
    }

    /// The realism options in force in each env's current episode, a list of
    /// ``CoreEnv.realism``'s dicts (with ranges: each env's own draw at its last reset).
    fn realism<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.inner
            .envs()
            .iter()
            .map(|e| super::env::realism_dict(py, &e.realism()))
            .collect()
    }

    /// ``(1, height, width)`` of each env's depth image, or ``None`` without a camera.
    #[getter]
    fn depth_shape(&self) -> Option<(usize, usize, usize)> {
        self.inner.envs()[0]
            .config()
            .depth_camera
            .map(|c| (1, c.height, c.width))
    }

    /// The depth images of the last step or reset, a new ``(N, 1, height, width)`` uint8 array
    /// copied from the batch's buffer; ``None`` without a camera.
    fn depth_images<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Option<Bound<'py, numpy::PyArray4<u8>>>> {
        self.images(py, self.inner.depth_images())
    }

    /// Same-step mode: the depth images of the episodes that just ended (as
    /// ``final_observations``); ``None`` without a camera.
    fn final_depth_images<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Option<Bound<'py, numpy::PyArray4<u8>>>> {
        self.images(py, self.inner.final_depth_images())
    }

    /// The batch size from which the pool steps this batch (smaller batches step on the
    /// calling thread; docs/sensors.md).
    #[getter]
    fn parallel_from(&self) -> usize {
        self.inner.parallel_from()
    }

    /// Same-step mode: the (N, obs_len) last observations of the episodes that just ended.
    fn final_observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        array2(
            py,
            self.inner.final_observations(),
            self.inner.num_envs(),
            self.inner.observation_len(),
        )
    }

    /// Sets ``start`` and / or ``target_distance`` for every env's later episodes, autoresets
    /// included (a curriculum's knob); a bad value raises ``ConfigError`` and changes nothing.
    #[pyo3(signature = (**kwargs))]
    fn set_task(&mut self, py: Python<'_>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
        if let Some(t) = super::env::task_of(py, self.inner.task(), kwargs.map(|d| d.as_any()))? {
            self.inner.set_task(t)?;
        }
        Ok(())
    }

    /// The task of later episodes (env 0's; ``set_task`` sets every env's).
    fn task<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        super::env::task_dict(py, &self.inner.task())
    }

    /// One env's observation slices (see ``CoreEnv.observation_layout``).
    fn observation_layout<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        super::env::layout_dict(py, &self.inner.envs()[0].config().observation_layout())
    }

    /// ``(low, high)`` of one env's observation.
    fn observation_bounds<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f32>>) {
        let (lo, hi) = self.inner.envs()[0].config().observation_bounds();
        (PyArray1::from_vec(py, lo), PyArray1::from_vec(py, hi))
    }

    /// The scenario of env ``index``'s current episode.
    fn scenario(&self, index: usize) -> PyResult<PyScenario> {
        let e = self.inner.envs().get(index).ok_or_else(|| {
            PyErr::from(Error::Config(format!(
                "index {index} out of range for {} envs",
                self.inner.num_envs()
            )))
        })?;
        Ok(PyScenario {
            inner: e.scenario().clone(),
        })
    }

    /// The batch as bytes: every env mid-episode and the last step's outputs
    /// (``CoreVecEnv.from_snapshot`` gives it back). ``pickle`` and ``copy.deepcopy`` use it.
    fn snapshot<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let bytes = py.detach(|| self.inner.snapshot());
        PyBytes::new(py, &bytes)
    }

    /// A batch from ``snapshot()``'s bytes, with ``num_threads`` threads (``None``: as many as
    /// the snapshot's batch had; results do not depend on it). Bytes that are not such a
    /// snapshot raise ``ConfigError`` (a ``ValueError``).
    #[staticmethod]
    #[pyo3(signature = (data, num_threads = None))]
    fn from_snapshot(py: Python<'_>, data: &[u8], num_threads: Option<i64>) -> PyResult<Self> {
        let threads = num_threads.map(threads_from).transpose()?;
        Ok(PyCoreVecEnv {
            inner: py.detach(|| VecEnv::from_snapshot(data, threads))?,
            render_mode: None,
            render_view: crate::env::RENDER_VIEWS[0],
            scratch: Vec::new(),
        })
    }

    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let ctor = py
            .get_type::<PyCoreVecEnv>()
            .getattr(intern!(py, "from_snapshot"))?;
        let args = PyTuple::new(py, [slf.borrow().snapshot(py)])?;
        Ok((ctor, args))
    }

    fn __deepcopy__(&self, py: Python<'_>, _memo: &Bound<'_, PyAny>) -> PyResult<Self> {
        let bytes = py.detach(|| self.inner.snapshot());
        Ok(PyCoreVecEnv {
            inner: py.detach(|| VecEnv::from_snapshot(&bytes, Some(self.inner.num_threads())))?,
            render_mode: self.render_mode,
            render_view: self.render_view,
            scratch: Vec::new(),
        })
    }

    /// Number of envs in the batch.
    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.num_envs()
    }

    /// Number of threads in the pool that steps the batch (``num_threads=0`` gives one
    /// per core).
    #[getter]
    fn num_threads(&self) -> usize {
        self.inner.num_threads()
    }

    /// Length of one env's observation (the columns of ``reset``'s and ``step``'s
    /// observations).
    #[getter]
    fn observation_len(&self) -> usize {
        self.inner.observation_len()
    }

    /// Length of one env's action (the columns of ``step``'s actions).
    #[getter]
    fn action_len(&self) -> usize {
        self.inner.action_len()
    }

    /// Rate at which the agents act, Hz (the same for every env).
    #[getter]
    fn control_hz(&self) -> u32 {
        self.inner.envs()[0].config().control_hz
    }

    /// Range of the lidar, m (the observed ranges are divided by it).
    #[getter]
    fn lidar_range(&self) -> f64 {
        self.inner.envs()[0].config().lidar_range_m
    }

    /// The time limit in agent steps (see ``CoreEnv.max_episode_steps``).
    #[getter]
    fn max_episode_steps(&self) -> u64 {
        self.inner.envs()[0].time_limit_bound()
    }

    /// The ``render_mode`` argument (the Python wrappers draw env 0).
    #[getter]
    fn render_mode(&self) -> Option<&'static str> {
        self.render_mode
    }

    /// The ``render_view`` argument: ``"top"``, ``"chase"`` or ``"orbit"`` (checked here, drawn
    /// by the Python env).
    #[getter]
    fn render_view(&self) -> &'static str {
        self.render_view
    }

    /// Env ``index``'s 12 states, as ``CoreEnv.state``.
    fn state<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let e = self.inner.envs().get(index).ok_or_else(|| {
            PyErr::from(Error::Config(format!(
                "index {index} out of range for {} envs",
                self.inner.num_envs()
            )))
        })?;
        Ok(PyArray1::from_slice(py, &super::env::state_of(e)))
    }

    /// Bytes each env holds beyond the world its scenario shares.
    #[getter]
    fn bytes_per_env(&self) -> usize {
        self.inner.bytes_per_env()
    }

    /// Steps the batch through a (T, N, action_len) float32 array drawn beforehand, GIL
    /// released; returns seconds (the bench's raw batched rate).
    fn run_actions(
        &mut self,
        py: Python<'_>,
        actions: numpy::PyReadonlyArray3<'_, f32>,
    ) -> PyResult<f64> {
        let (n, a) = (self.inner.num_envs(), self.inner.action_len());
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
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCoreVecEnv>()
}
