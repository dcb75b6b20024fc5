//! `CoreEnv`: the Rust environment behind `drone_buildings.env.DroneBuildingsEnv`.

use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyTuple};

use super::scenario::{PyScenario, seed_from};
use crate::env::{ActionType, Env, EnvConfig, ObservationLayout, Realism, ScenarioSource, StepOutcome};
use crate::error::Error;
use crate::model::{DT_S, wrap_angle};
use crate::world::CityParams;

/// The Rust environment. Use it through ``gymnasium.make("DroneBuildings-v0")``.
#[pyclass(name = "CoreEnv", module = "drone_buildings._core")]
pub struct PyCoreEnv {
    env: Env,
}

/// Reads an action into a stack buffer: a contiguous float32 vector fast, anything else
/// through `numpy.asarray(action, dtype=float32)`. Errors name the shape or value.
fn read_action(py: Python<'_>, action: &Bound<'_, PyAny>, n: usize, buf: &mut [f32; 8]) -> PyResult<()> {
    if let Ok(a) = action.extract::<PyReadonlyArray1<'_, f32>>() {
        if let Ok(s) = a.as_slice() {
            if s.len() != n {
                return Err(Error::Action(format!("expected an action of shape ({n},), got shape ({},)", s.len())).into());
            }
            buf[..n].copy_from_slice(s);
            return Ok(());
        }
    }
    let np = py.import(intern!(py, "numpy"))?;
    let arr = np
        .getattr(intern!(py, "asarray"))?
        .call1((action, np.getattr(intern!(py, "float32"))?))
        .map_err(|e| Error::Action(format!("cannot convert the action to a float32 array: {e}")))?;
    let shape: Vec<usize> = arr.getattr(intern!(py, "shape"))?.extract()?;
    if shape != [n] {
        return Err(Error::Action(format!("expected an action of shape ({n},), got shape {shape:?}")).into());
    }
    let a: PyReadonlyArray1<'_, f32> = arr.extract()?;
    let v = a.as_array();
    for i in 0..n {
        buf[i] = v[i];
    }
    Ok(())
}

/// The env configuration from the keyword arguments `CoreEnv` and `CoreVecEnv` share; the
/// integer ranges are checked here, everything else by `EnvConfig::validate`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn env_config(
    action_type: &str,
    lidar_rays: i64,
    lidar_range: f64,
    control_hz: i64,
    max_episode_s: Option<f64>,
    twr: f64,
    success_radius: f64,
    effort_weight: f64,
    success_reward: f64,
    crash_penalty: f64,
    realism: Option<&Bound<'_, PyDict>>,
) -> PyResult<EnvConfig> {
    if !(0..=crate::env::config::MAX_LIDAR_RAYS as i64).contains(&lidar_rays) {
        return Err(Error::Config(format!("lidar_rays = {lidar_rays} must be between 0 and 360")).into());
    }
    if !(1..=100).contains(&control_hz) {
        return Err(Error::Config(format!(
            "control_hz = {control_hz} must divide the physics rate 100 Hz (1, 2, 4, 5, 10, 20, 25, 50 or 100)"
        ))
        .into());
    }
    let mut cfg = EnvConfig {
        action_type: ActionType::parse(action_type)?,
        lidar_rays: lidar_rays as usize,
        lidar_range_m: lidar_range,
        control_hz: control_hz as u32,
        max_episode_s,
        success_radius_m: success_radius,
        effort_weight,
        success_reward,
        crash_penalty,
        ..Default::default()
    };
    cfg.params.twr = twr;
    if let Some(d) = realism {
        cfg.realism = realism_from(d)?;
    }
    cfg.validate()?;
    Ok(cfg)
}

/// The core's realism options from the dict `drone_buildings.env.realism_options` makes.
fn realism_from(d: &Bound<'_, PyDict>) -> PyResult<Realism> {
    let mut r = Realism::default();
    for (k, v) in d.iter() {
        let key: String = k.extract()?;
        let num = || -> PyResult<f64> {
            v.extract::<f64>().map_err(|_| Error::Config(format!("realism option {key} must be a number")).into())
        };
        match key.as_str() {
            "wind" => {
                r.wind_mps = v.extract::<[f64; 3]>().map_err(|_| Error::Config("wind must be (wx, wy, wz) in m/s".into()))?
            }
            "gust" => r.gust_sigma_mps = num()?,
            "gust_tau" => r.gust_tau_s = num()?,
            "drag_linear" => r.drag_linear = num()?,
            "drag_angular" => r.drag_angular = num()?,
            "randomize_mass" => r.spread_mass = num()?,
            "randomize_inertia" => r.spread_inertia = num()?,
            "randomize_thrust" => r.spread_thrust = num()?,
            "randomize_drag" => r.spread_drag = num()?,
            "randomize_arm" => r.spread_arm = num()?,
            "motor_tau" => r.motor_tau_s = num()?,
            "noise_position" => r.noise_position = num()?,
            "noise_velocity" => r.noise_velocity = num()?,
            "noise_attitude" => r.noise_attitude = num()?,
            "noise_rates" => r.noise_rates = num()?,
            "noise_lidar" => r.noise_lidar = num()?,
            "lidar_dropout" => r.lidar_dropout = num()?,
            _ => return Err(Error::Config(format!("unknown realism option {key:?}")).into()),
        }
    }
    Ok(r)
}

/// A fixed scenario (its collision world built once, shared by every env made from it) or
/// procedural cities.
pub(crate) fn scenario_source(scenario: Option<PyRef<'_, PyScenario>>, random_city: bool) -> PyResult<ScenarioSource> {
    match (scenario, random_city) {
        (Some(s), false) => Ok(ScenarioSource::Fixed(
            s.inner.clone(),
            std::sync::Arc::new(crate::world::World::new(&s.inner, crate::world::DRONE_RADIUS_M)),
        )),
        (None, true) => Ok(ScenarioSource::Random(CityParams::default())),
        _ => Err(Error::Config("give either a Scenario or random_city=True".into()).into()),
    }
}

/// The observation layout as the dict Python reads (see `CoreEnv.observation_layout`).
pub(crate) fn layout_dict<'py>(py: Python<'py>, layout: &ObservationLayout) -> PyResult<Bound<'py, PyDict>> {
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

impl PyCoreEnv {
    fn info<'py>(&self, py: Python<'py>, out: Option<&StepOutcome>) -> PyResult<Bound<'py, PyDict>> {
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
        Ok(d)
    }
}

#[pymethods]
impl PyCoreEnv {
    #[new]
    #[pyo3(signature = (scenario = None, *, random_city = false, action_type = "rotor", lidar_rays = 16,
        lidar_range = 30.0, control_hz = 100, max_episode_s = None, twr = 2.0, success_radius = 1.0,
        effort_weight = 0.01, success_reward = 100.0, crash_penalty = 100.0, realism = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scenario: Option<PyRef<'_, PyScenario>>,
        random_city: bool,
        action_type: &str,
        lidar_rays: i64,
        lidar_range: f64,
        control_hz: i64,
        max_episode_s: Option<f64>,
        twr: f64,
        success_radius: f64,
        effort_weight: f64,
        success_reward: f64,
        crash_penalty: f64,
        realism: Option<Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let cfg = env_config(action_type, lidar_rays, lidar_range, control_hz, max_episode_s, twr, success_radius,
            effort_weight, success_reward, crash_penalty, realism.as_ref())?;
        let source = scenario_source(scenario, random_city)?;
        let env = py.detach(|| Env::new(cfg, source))?;
        Ok(PyCoreEnv { env })
    }

    /// Starts an episode; returns ``(observation, info)``.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<&Bound<'py, PyAny>>) -> PyResult<(Bound<'py, PyArray1<f32>>, Bound<'py, PyDict>)> {
        let seed = match seed {
            Some(s) if !s.is_none() => Some(seed_from(s, "seed")?),
            _ => None,
        };
        self.env.reset(seed)?;
        let obs = PyArray1::from_slice(py, self.env.observation());
        Ok((obs, self.info(py, None)?))
    }

    /// One step; returns ``(observation, reward, terminated, truncated, info)``.
    #[allow(clippy::type_complexity)]
    fn step<'py>(&mut self, py: Python<'py>, action: &Bound<'py, PyAny>) -> PyResult<(Bound<'py, PyArray1<f32>>, f64, bool, bool, Bound<'py, PyDict>)> {
        let n = self.env.config().action_type.action_len();
        let mut buf = [0f32; 8];
        read_action(py, action, n, &mut buf)?;
        let out = self.env.step(&buf[..n])?;
        let obs = PyArray1::from_slice(py, self.env.observation());
        Ok((obs, out.reward, out.terminated, out.truncated, self.info(py, Some(&out))?))
    }

    /// Steps through a (T, action_len) float32 array of actions drawn beforehand, resetting
    /// (seed, seed + 1, ...) whenever an episode ends, with the GIL released. Returns
    /// ``(steps, episodes, seconds)``: the raw Rust step rate for the bench.
    #[pyo3(signature = (actions, seed = 0))]
    fn run_actions(&mut self, py: Python<'_>, actions: PyReadonlyArray2<'_, f32>, seed: u64) -> PyResult<(u64, u64, f64)> {
        let n = self.env.config().action_type.action_len();
        if actions.shape()[1] != n {
            return Err(Error::Action(format!("actions must have shape (T, {n}), got {:?}", actions.shape())).into());
        }
        let a = actions.as_slice().map_err(|_| Error::Action("actions must be C-contiguous".into()))?;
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

    /// An exact copy: the same configuration and the same point of the same episode (the
    /// collision world is shared, not copied).
    fn clone(&self) -> Self {
        PyCoreEnv { env: self.env.clone() }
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
        Ok(PyCoreEnv { env: py.detach(|| Env::from_snapshot(data))? })
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let ctor = py.get_type::<PyCoreEnv>().getattr(intern!(py, "from_snapshot"))?;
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
        PyScenario { inner: self.env.scenario().clone() }
    }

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
    fn observation_bounds<'py>(&self, py: Python<'py>) -> (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f32>>) {
        let (lo, hi) = self.env.config().observation_bounds();
        (PyArray1::from_vec(py, lo), PyArray1::from_vec(py, hi))
    }

    #[getter]
    fn action_len(&self) -> usize {
        self.env.config().action_type.action_len()
    }

    #[getter]
    fn action_type(&self) -> &'static str {
        self.env.config().action_type.name()
    }

    #[getter]
    fn lidar_rays(&self) -> usize {
        self.env.config().lidar_rays
    }

    #[getter]
    fn lidar_range(&self) -> f64 {
        self.env.config().lidar_range_m
    }

    #[getter]
    fn control_hz(&self) -> u32 {
        self.env.config().control_hz
    }

    /// Agent step length, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.env.config().substeps() as f64 * DT_S
    }

    #[getter]
    fn max_steps(&self) -> u64 {
        self.env.max_steps()
    }

    #[getter]
    fn steps(&self) -> u64 {
        self.env.steps()
    }

    #[getter]
    fn needs_reset(&self) -> bool {
        self.env.needs_reset()
    }

    #[getter]
    fn tf_max(&self) -> f64 {
        self.env.config().params.tf_max()
    }

    #[getter]
    fn tf_hover(&self) -> f64 {
        self.env.config().params.tf_hover()
    }

    /// The 12 states (x, y, z, vx, vy, vz, roll, pitch, yaw wrapped to [-pi, pi), and the three
    /// Euler rates) as float64.
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let s = &self.env.drone().state;
        let mut v = [0.0; 12];
        for i in 0..3 {
            v[i] = s.pos_world[i];
            v[3 + i] = s.vel_world[i];
            v[6 + i] = wrap_angle(s.euler[i]);
            v[9 + i] = s.euler_rates[i];
        }
        PyArray1::from_slice(py, &v)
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
    m.add_class::<PyCoreEnv>()
}
