//! `CoreEnv`: the Rust environment behind `drone_buildings.env.DroneBuildingsEnv`.

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use super::scenario::{PyScenario, seed_from};
use crate::env::{
    ARGUMENTS, DefaultValue, Env, EnvArguments, Kind, ObservationLayout, Realism, ScenarioChoice,
    ScenarioSource, StepOutcome, TASK_KEYS, Task, Value, key_default, task_from_options,
};
use crate::error::Error;
use crate::model::{DT_S, wrap_angle};

/// The Rust environment. Use it through ``gymnasium.make("DroneBuildings-v0")``.
#[pyclass(name = "CoreEnv", module = "drone_buildings._core")]
pub struct PyCoreEnv {
    env: Env,
    render_mode: Option<&'static str>,
    render_view: &'static str,
}

/// A float64 action value as float32: a finite value beyond float32's range saturates at its
/// largest finite value (the core then clips it into [-1, 1], as it clips any other), so that
/// only NaN and infinities stay non-finite; no numpy cast, so no overflow warning.
#[inline]
pub(crate) fn saturate_f32(x: f64) -> f32 {
    if x.is_finite() {
        x.clamp(-(f32::MAX as f64), f32::MAX as f64) as f32
    } else {
        x as f32
    }
}

/// Reads an action into a stack buffer: a contiguous float32 vector fast, anything else
/// through `numpy.asarray(action, dtype=float64)` and [`saturate_f32`]. Errors name the shape
/// or value.
fn read_action(
    py: Python<'_>,
    action: &Bound<'_, PyAny>,
    n: usize,
    buf: &mut [f32; 8],
) -> PyResult<()> {
    if let Ok(a) = action.extract::<PyReadonlyArray1<'_, f32>>()
        && let Ok(s) = a.as_slice()
    {
        if s.len() != n {
            return Err(Error::Action(format!(
                "expected an action of shape ({n},), got shape ({},)",
                s.len()
            ))
            .into());
        }
        buf[..n].copy_from_slice(s);
        return Ok(());
    }
    let np = py.import(intern!(py, "numpy"))?;
    let arr = np
        .getattr(intern!(py, "asarray"))?
        .call1((action, np.getattr(intern!(py, "float64"))?))
        .map_err(|e| Error::Action(format!("cannot convert the action to a float array: {e}")))?;
    let shape: Vec<usize> = arr.getattr(intern!(py, "shape"))?.extract()?;
    if shape != [n] {
        return Err(Error::Action(format!(
            "expected an action of shape ({n},), got shape {shape:?}"
        ))
        .into());
    }
    let a: PyReadonlyArray1<'_, f64> = arr.extract()?;
    let v = a.as_array();
    for i in 0..n {
        buf[i] = saturate_f32(v[i]);
    }
    Ok(())
}

/// A Python value as the configuration table's [`Value`]: no argument is known here, each is
/// converted by its row of `ARGUMENTS` (src/env/arguments.rs).
pub(crate) fn value_from(py: Python<'_>, v: &Bound<'_, PyAny>) -> PyResult<Value> {
    let repr = || {
        v.repr()
            .map(|r| r.to_string())
            .unwrap_or_else(|_| "<unprintable>".into())
    };
    if v.is_none() {
        return Ok(Value::None);
    }
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if let Ok(s) = v.cast::<PyScenario>() {
        return Ok(Value::Scenario(s.borrow().inner.clone()));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(Value::Str(s.to_str()?.to_string()));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut out = Vec::with_capacity(d.len());
        for (k, x) in d.iter() {
            let key = match k.cast::<PyString>() {
                Ok(s) => s.to_str()?.to_string(),
                Err(_) => k.repr()?.to_string(),
            };
            out.push((key, value_from(py, &x)?));
        }
        return Ok(Value::Dict(out));
    }
    let np = py.import(intern!(py, "numpy"))?;
    let is_array = v.is_instance(&np.getattr(intern!(py, "ndarray"))?)?;
    if v.cast::<PyList>().is_ok() || v.cast::<PyTuple>().is_ok() || is_array {
        if is_array && v.getattr(intern!(py, "ndim"))?.extract::<usize>()? == 0 {
            return value_from(py, &v.call_method0(intern!(py, "item"))?);
        }
        let flat = np
            .getattr(intern!(py, "asarray"))?
            .call1((v, np.getattr(intern!(py, "float64"))?))
            .and_then(|a| a.call_method1(intern!(py, "reshape"), (-1,)))
            .and_then(|a| a.call_method0(intern!(py, "tolist")))
            .and_then(|a| a.extract::<Vec<f64>>());
        return Ok(flat
            .map(Value::Vector)
            .unwrap_or_else(|_| Value::Other(repr())));
    }
    if v.cast::<PyInt>().is_ok()
        || (v.hasattr(intern!(py, "__index__"))? && v.cast::<PyFloat>().is_err())
    {
        if let Ok(i) = v.extract::<i128>() {
            return Ok(Value::Int(i));
        }
        return Ok(v
            .extract::<f64>()
            .map(Value::Float)
            .unwrap_or_else(|_| Value::Other(repr())));
    }
    Ok(v.extract::<f64>()
        .map(Value::Float)
        .unwrap_or_else(|_| Value::Other(repr())))
}

/// The env arguments from Python keyword arguments, through the table; `also_allowed` are the
/// caller's own keyword arguments (named in the error for an unknown one).
pub(crate) fn arguments_from(
    py: Python<'_>,
    kwargs: Option<&Bound<'_, PyDict>>,
    also_allowed: &[&str],
) -> PyResult<EnvArguments> {
    let mut values = Vec::new();
    if let Some(d) = kwargs {
        for (k, v) in d.iter() {
            values.push((k.extract::<String>()?, value_from(py, &v)?));
        }
    }
    Ok(EnvArguments::parse(&values, also_allowed)?)
}

/// The core's scenario source: a fixed scenario (its collision world built once, shared by
/// every env made from it) or procedural cities.
pub(crate) fn source_of(choice: &ScenarioChoice) -> ScenarioSource {
    match choice {
        ScenarioChoice::Fixed(s) => ScenarioSource::Fixed(
            s.clone(),
            std::sync::Arc::new(crate::world::World::new(s, crate::world::DRONE_RADIUS_M)),
        ),
        ScenarioChoice::Random(p) => ScenarioSource::Random(*p),
    }
}

/// Python's value of a table default.
pub(crate) fn default_to_py<'py>(py: Python<'py>, d: DefaultValue) -> PyResult<Bound<'py, PyAny>> {
    Ok(match d {
        DefaultValue::None => py.None().into_bound(py),
        DefaultValue::Int(i) => i.into_pyobject(py)?.into_any(),
        DefaultValue::Number(v) => v.into_pyobject(py)?.into_any(),
        DefaultValue::Str(s) => PyString::new(py, s).into_any(),
    })
}

/// Every keyword argument of the env, in signature order, from the one table
/// (``with_env_arguments`` in src/env/arguments.rs): ``name``, ``type`` (the annotation), ``default``, ``allowed`` (text),
/// ``unit``, ``help``, ``choices`` (the names of a choice, else ``None``) and ``keys`` (a
/// group's keys: ``name``, ``min``, ``max``, ``unit``, ``help``, ``default`` (the camera's and
/// the city's; ``None`` for a realism key, off unless given); else ``None``).
#[pyfunction]
fn env_arguments(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
    ARGUMENTS
        .iter()
        .map(|a| {
            let d = PyDict::new(py);
            d.set_item("name", a.name)?;
            d.set_item("type", a.python_type())?;
            d.set_item("default", default_to_py(py, a.default)?)?;
            d.set_item("allowed", a.allowed())?;
            d.set_item("unit", a.unit)?;
            d.set_item("help", a.help)?;
            match a.kind {
                Kind::Choice(names) => d.set_item("choices", names.to_vec())?,
                _ => d.set_item("choices", py.None())?,
            }
            match a.kind {
                Kind::Options { keys, .. } => {
                    let ks = keys
                        .iter()
                        .map(|k| {
                            let e = PyDict::new(py);
                            e.set_item("name", k.name)?;
                            e.set_item("min", k.min)?;
                            e.set_item("max", k.max)?;
                            e.set_item("unit", k.unit)?;
                            e.set_item("help", k.help)?;
                            e.set_item("default", key_default(a.name, k.name))?;
                            Ok(e)
                        })
                        .collect::<PyResult<Vec<_>>>()?;
                    d.set_item("keys", ks)?
                }
                _ => d.set_item("keys", py.None())?,
            }
            Ok(d)
        })
        .collect()
}

/// A ``Scenario`` from a built-in name, a path to a ``.toml`` file or a ``Scenario``; ``None``
/// for ``"random"`` (a new procedural city per reset). Anything else raises ``ConfigError``
/// (or ``ScenarioError`` for an unknown name or a bad file).
#[pyfunction]
fn resolve_scenario(py: Python<'_>, scenario: &Bound<'_, PyAny>) -> PyResult<Option<PyScenario>> {
    Ok(
        match crate::env::config::resolve_scenario(&value_from(py, scenario)?)? {
            ScenarioChoice::Fixed(s) => Some(PyScenario { inner: s }),
            ScenarioChoice::Random(_) => None,
        },
    )
}

/// The observation layout as the dict Python reads (see `CoreEnv.observation_layout`).
pub(crate) fn layout_dict<'py>(
    py: Python<'py>,
    layout: &ObservationLayout,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for s in layout.slices() {
        let e = PyDict::new(py);
        e.set_item("start", s.range.start)?;
        e.set_item("stop", s.range.end)?;
        e.set_item("unit", s.unit)?;
        e.set_item("low", s.low)?;
        e.set_item("high", s.high)?;
        e.set_item("doc", s.doc)?;
        d.set_item(s.name, e)?;
    }
    Ok(d)
}

/// A task from `base` and a dict of task options (`None`: no change). Anything but a dict, an
/// unknown key or a bad value raises ``ConfigError`` naming what is allowed.
pub(crate) fn task_of(
    py: Python<'_>,
    base: Task,
    options: Option<&Bound<'_, PyAny>>,
) -> PyResult<Option<Task>> {
    let Some(o) = options.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let Ok(d) = o.cast::<PyDict>() else {
        return Err(Error::Config(format!(
            "reset options must be a dict of {} (or None), got {}",
            TASK_KEYS.join(", "),
            o.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
        .into());
    };
    let mut values = Vec::with_capacity(d.len());
    for (k, v) in d.iter() {
        let key = match k.cast::<PyString>() {
            Ok(s) => s.to_str()?.to_string(),
            Err(_) => k.repr()?.to_string(),
        };
        values.push((key, value_from(py, &v)?));
    }
    Ok(Some(task_from_options(base, &values)?))
}

/// A task as the dict Python reads.
pub(crate) fn task_dict<'py>(py: Python<'py>, t: &Task) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("start", t.start.name())?;
    match t.target_distance_m {
        None => d.set_item("target_distance", py.None())?,
        Some(r) => d.set_item("target_distance", r)?,
    }
    Ok(d)
}

/// An env's 12 states as ``CoreEnv.state`` gives them.
pub(crate) fn state_of(env: &Env) -> [f64; 12] {
    let s = &env.drone().state;
    let mut v = [0.0; 12];
    for i in 0..3 {
        v[i] = s.pos_world[i];
        v[3 + i] = s.vel_world[i];
        v[6 + i] = wrap_angle(s.euler[i]);
        v[9 + i] = s.euler_rates[i];
    }
    v
}

/// Realism options as the dict Python reads (``CoreEnv.realism``, ``info["realism"]``).
pub(crate) fn realism_dict<'py>(py: Python<'py>, r: &Realism) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("wind", r.wind_mps.to_vec())?;
    d.set_item("gust", r.gust_sigma_mps)?;
    d.set_item("gust_tau", r.gust_tau_s)?;
    d.set_item("drag_linear", r.drag_linear)?;
    d.set_item("drag_angular", r.drag_angular)?;
    d.set_item("motor_tau", r.motor_tau_s)?;
    let n = PyDict::new(py);
    for (k, v) in [
        ("position", r.noise_position),
        ("velocity", r.noise_velocity),
        ("attitude", r.noise_attitude),
        ("rates", r.noise_rates),
        ("lidar", r.noise_lidar),
        ("lidar_dropout", r.lidar_dropout),
    ] {
        n.set_item(k, v)?;
    }
    d.set_item("obs_noise", n)?;
    let z = PyDict::new(py);
    for (k, v) in [
        ("mass", r.spread_mass),
        ("inertia", r.spread_inertia),
        ("thrust", r.spread_thrust),
        ("drag", r.spread_drag),
        ("arm", r.spread_arm),
    ] {
        z.set_item(k, v)?;
    }
    d.set_item("randomize", z)?;
    Ok(d)
}

impl PyCoreEnv {
    /// The Rust env (for the pilots' binding, which builds a baseline from it).
    pub(crate) fn env(&self) -> &Env {
        &self.env
    }

    fn info<'py>(
        &self,
        py: Python<'py>,
        out: Option<&StepOutcome>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item(intern!(py, "distance"), self.env.distance_m())?;
        d.set_item(intern!(py, "is_success"), out.is_some_and(|o| o.is_success))?;
        match out.and_then(|o| o.collision) {
            Some(c) => d.set_item(intern!(py, "collision"), c.describe())?,
            None => d.set_item(intern!(py, "collision"), py.None())?,
        }
        d.set_item(intern!(py, "path_length"), self.env.path_length_m())?;
        d.set_item(intern!(py, "energy"), self.env.energy_j())?;
        d.set_item(intern!(py, "time"), self.env.time_s())?;
        if self.env.config().stall_s.is_some() {
            d.set_item(intern!(py, "stalled"), out.is_some_and(|o| o.stalled))?;
        }
        // Ground truth, for evaluation only (docs/evaluation.md): the policy sees the
        // observation, with its noise; metrics are computed on these.
        let s = &self.env.drone().state;
        d.set_item(
            intern!(py, "true_position"),
            PyArray1::from_slice(py, s.pos_world.as_slice()),
        )?;
        d.set_item(
            intern!(py, "true_velocity"),
            PyArray1::from_slice(py, s.vel_world.as_slice()),
        )?;
        Ok(d)
    }
}

#[pymethods]
impl PyCoreEnv {
    /// An env from the keyword arguments of ``DroneBuildings-v0`` (``env_arguments()``); an
    /// unknown or invalid one raises ``ConfigError`` naming it, its value and what is allowed.
    #[new]
    #[pyo3(signature = (**kwargs))]
    fn new(py: Python<'_>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let args = arguments_from(py, kwargs, &[])?;
        let source = source_of(&args.scenario);
        let env = py.detach(|| Env::new(args.config, source))?;
        Ok(PyCoreEnv {
            env,
            render_mode: args.render_mode,
            render_view: args.render_view,
        })
    }

    /// Starts an episode; returns ``(observation, info)``. ``options``: this episode's
    /// ``start`` and ``target_distance`` (as the env arguments take them), or ``None``.
    #[pyo3(signature = (seed = None, options = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
        options: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, Bound<'py, PyDict>)> {
        let seed = match seed {
            Some(s) if !s.is_none() => Some(seed_from(s, "seed")?),
            _ => None,
        };
        let task = task_of(py, self.env.task(), options)?;
        self.env.reset_with(seed, task)?;
        let obs = PyArray1::from_slice(py, self.env.observation());
        let info = self.info(py, None)?;
        if self.env.config().realism_draws.is_some() {
            // this episode's draw (domain randomisation, docs/robustness.md)
            info.set_item(
                intern!(py, "realism"),
                realism_dict(py, &self.env.realism())?,
            )?;
        }
        Ok((obs, info))
    }

    /// One step; returns ``(observation, reward, terminated, truncated, info)``.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f32>>,
        f64,
        bool,
        bool,
        Bound<'py, PyDict>,
    )> {
        let n = self.env.config().action_type.action_len();
        let mut buf = [0f32; 8];
        read_action(py, action, n, &mut buf)?;
        let out = self.env.step(&buf[..n])?;
        let obs = PyArray1::from_slice(py, self.env.observation());
        Ok((
            obs,
            out.reward,
            out.terminated,
            out.truncated,
            self.info(py, Some(&out))?,
        ))
    }

    /// Steps through a (T, action_len) float32 array of actions drawn beforehand, resetting
    /// (seed, seed + 1, ...) whenever an episode ends, with the GIL released. Returns
    /// ``(steps, episodes, seconds)``: the raw Rust step rate for the bench.
    #[pyo3(signature = (actions, seed = 0))]
    fn run_actions(
        &mut self,
        py: Python<'_>,
        actions: PyReadonlyArray2<'_, f32>,
        seed: u64,
    ) -> PyResult<(u64, u64, f64)> {
        let n = self.env.config().action_type.action_len();
        if actions.shape()[1] != n {
            return Err(Error::Action(format!(
                "actions must have shape (T, {n}), got {:?}",
                actions.shape()
            ))
            .into());
        }
        let a = actions
            .as_slice()
            .map_err(|_| Error::Action("actions must be C-contiguous".into()))?;
        if let Some(v) = a.iter().find(|v| !v.is_finite()) {
            return Err(Error::Action(format!("actions contain a non-finite value {v}")).into());
        }
        let env = &mut self.env;
        py.detach(|| -> crate::Result<(u64, u64, f64)> {
            let t0 = std::time::Instant::now();
            let mut episodes = 0u64;
            env.reset(Some(seed))?;
            for row in a.chunks_exact(n) {
                let o = env.step(row)?;
                if o.terminated || o.truncated {
                    episodes += 1;
                    env.reset(Some(seed + episodes))?;
                }
            }
            Ok(((a.len() / n) as u64, episodes, t0.elapsed().as_secs_f64()))
        })
        .map_err(PyErr::from)
    }

    /// Sets ``start`` and / or ``target_distance`` for every later episode (a curriculum's
    /// knob); a bad value raises ``ConfigError`` and changes nothing.
    #[pyo3(signature = (**kwargs))]
    fn set_task(&mut self, py: Python<'_>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
        if let Some(t) = task_of(py, self.env.task(), kwargs.map(|d| d.as_any()))? {
            self.env.set_task(t)?;
        }
        Ok(())
    }

    /// The distance the reward's progress term measures now, m: straight to the target, or with
    /// ``progress="path"`` along the exact shortest path (``sqrt(path^2 + dz^2)``).
    fn progress_distance(&mut self) -> f64 {
        self.env.progress_distance_m()
    }

    /// The task of later episodes: ``{"start": ..., "target_distance": None | (low, high)}``.
    fn task<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        task_dict(py, &self.env.task())
    }

    /// An exact copy: the same configuration and the same point of the same episode (the
    /// collision world is shared, not copied).
    fn clone(&self) -> Self {
        PyCoreEnv {
            env: self.env.clone(),
            render_mode: self.render_mode,
            render_view: self.render_view,
        }
    }

    /// The env as bytes, mid-episode or not (``CoreEnv.from_snapshot`` gives it back, and it
    /// then steps bit for bit as this one would). ``pickle`` uses it.
    fn snapshot<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let bytes = py.detach(|| self.env.snapshot());
        PyBytes::new(py, &bytes)
    }

    /// An env from ``snapshot()``'s bytes; bytes that are not such a snapshot raise
    /// ``ConfigError`` (a ``ValueError``).
    #[staticmethod]
    fn from_snapshot(py: Python<'_>, data: &[u8]) -> PyResult<Self> {
        Ok(PyCoreEnv {
            env: py.detach(|| Env::from_snapshot(data))?,
            render_mode: None,
            render_view: crate::env::RENDER_VIEWS[0],
        })
    }

    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let ctor = py
            .get_type::<PyCoreEnv>()
            .getattr(intern!(py, "from_snapshot"))?;
        let args = PyTuple::new(py, [slf.borrow().snapshot(py)])?;
        Ok((ctor, args))
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }

    /// The scenario of the current episode.
    #[getter]
    fn scenario(&self) -> PyScenario {
        PyScenario {
            inner: self.env.scenario().clone(),
        }
    }

    /// Length of the observation vector (the end of ``observation_layout()``'s last slice).
    #[getter]
    fn observation_len(&self) -> usize {
        self.env.config().observation_len()
    }

    /// The observation's named slices: ``{name: {"start", "stop", "unit", "low", "high", "doc"}}``
    /// in order (``position``, ``target_offset``, ``velocity``, ``attitude``, ``rates``,
    /// ``ranges``); ``obs[l["position"]["start"]:l["position"]["stop"]]`` is the position.
    fn observation_layout<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        layout_dict(py, &self.env.config().observation_layout())
    }

    /// ``(low, high)`` float32 arrays of the observation space.
    fn observation_bounds<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f32>>) {
        let (lo, hi) = self.env.config().observation_bounds();
        (PyArray1::from_vec(py, lo), PyArray1::from_vec(py, hi))
    }

    /// ``(1, height, width)`` of the depth camera's image, or ``None`` without a camera.
    #[getter]
    fn depth_shape(&self) -> Option<(usize, usize, usize)> {
        self.env
            .config()
            .depth_camera
            .map(|c| (1, c.height, c.width))
    }

    /// The depth camera's latest image, a new ``(1, height, width)`` uint8 array (255 *
    /// distance / lidar_range, rounded; docs/sensors.md); ``None`` without a camera.
    fn depth<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, numpy::PyArray3<u8>>>> {
        let Some(c) = self.env.config().depth_camera else {
            return Ok(None);
        };
        let a = PyArray1::from_slice(py, self.env.depth_image());
        Ok(Some(a.reshape([1, c.height, c.width])?))
    }

    /// The depth camera's latest frame as exact distances along the pixels' rays, m, a new
    /// ``(height, width)`` float32 array; ``None`` without a camera.
    fn depth_metres<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Option<Bound<'py, numpy::PyArray2<f32>>>> {
        let Some(c) = self.env.config().depth_camera else {
            return Ok(None);
        };
        let a = PyArray1::from_slice(py, self.env.depth_metres());
        Ok(Some(a.reshape([c.height, c.width])?))
    }

    /// Length of an action vector (4 for every ``action_type``).
    #[getter]
    fn action_len(&self) -> usize {
        self.env.config().action_type.action_len()
    }

    /// The ``action_type`` argument: ``"rotor"``, ``"attitude"`` or ``"velocity"``
    /// (see ``env_arguments()``).
    #[getter]
    fn action_type(&self) -> &'static str {
        self.env.config().action_type.name()
    }

    /// Number of horizontal lidar rays (the ``lidar_rays`` argument).
    #[getter]
    fn lidar_rays(&self) -> usize {
        self.env.config().lidar_rays
    }

    /// Range of the lidar, m (the observed ranges are divided by it).
    #[getter]
    fn lidar_range(&self) -> f64 {
        self.env.config().lidar_range_m
    }

    /// Rate at which the agent acts, Hz (the ``control_hz`` argument; ``dt`` is its inverse).
    #[getter]
    fn control_hz(&self) -> u32 {
        self.env.config().control_hz
    }

    /// Agent step length, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.env.config().substeps() as f64 * DT_S
    }

    /// Agent steps after which the current episode is truncated: ``max_episode_s`` (or
    /// ``max_episode_steps``; by default 1.5 s per metre of the scenario's straight line plus
    /// 2 s per metre of cruise altitude plus 60 s) at ``control_hz``.
    #[getter]
    fn max_steps(&self) -> u64 {
        self.env.max_steps()
    }

    /// The time limit in agent steps at the control rate, for ``env.spec.max_episode_steps``:
    /// ``max_steps`` for a fixed scenario; for random cities the largest any city can have
    /// (each episode still ends at its own ``max_steps``).
    #[getter]
    fn max_episode_steps(&self) -> u64 {
        self.env.time_limit_bound()
    }

    /// The ``render_mode`` argument (checked here, drawn by the Python env).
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

    /// Agent steps taken since the last ``reset``.
    #[getter]
    fn steps(&self) -> u64 {
        self.env.steps()
    }

    /// Whether the episode has ended (or never started): ``step`` then raises
    /// ``ResetNeeded`` until ``reset`` is called.
    #[getter]
    fn needs_reset(&self) -> bool {
        self.env.needs_reset()
    }

    /// Largest rotor command, rad^2/s^2: ``twr`` times ``tf_hover`` (the nominal drone's; the
    /// rotor commands are clipped to [0, ``tf_max``] whatever ``randomize`` draws).
    #[getter]
    fn tf_max(&self) -> f64 {
        self.env.config().params.tf_max()
    }

    /// Rotor command that holds the nominal drone in hover, M g / 4b, rad^2/s^2.
    #[getter]
    fn tf_hover(&self) -> f64 {
        self.env.config().params.tf_hover()
    }

    /// The 12 states (x, y, z, vx, vy, vz, roll, pitch, yaw wrapped to [-pi, pi), and the three
    /// Euler rates) as float64.
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &state_of(&self.env))
    }

    /// The realism options in force this episode (validated: the gust time and the wind's
    /// default drag filled in; with ranges, the values drawn at the last reset), a dict:
    /// ``wind`` (3,), ``gust``, ``gust_tau``, ``drag_linear``, ``drag_angular``, ``motor_tau``,
    /// ``obs_noise`` (a dict of ``position``, ``velocity``, ``attitude``, ``rates``, ``lidar``,
    /// ``lidar_dropout``), ``randomize`` (a dict of ``mass``, ``inertia``, ``thrust``, ``drag``,
    /// ``arm``).
    #[getter]
    fn realism<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        realism_dict(py, &self.env.realism())
    }

    /// Whether the realism options are drawn per episode (some given as a range, or the wind's
    /// ``speed``): ``reset``'s info then carries ``realism``, this episode's values.
    #[getter]
    fn draws_realism(&self) -> bool {
        self.env.config().realism_draws.is_some()
    }

    /// Rotor commands held during the last step, rad^2/s^2.
    fn rotor_commands<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.env.rotor_commands())
    }

    /// Physics steps whose rotor commands were clipped since reset.
    #[getter]
    fn saturated_steps(&self) -> u64 {
        self.env.saturated_steps()
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCoreEnv>()?;
    m.add_function(wrap_pyfunction!(env_arguments, m)?)?;
    m.add_function(wrap_pyfunction!(resolve_scenario, m)?)
}
