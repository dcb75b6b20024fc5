//! Planners for Python: `plan_path`, `bench_plans` and the `PathCost` object. Thin: each
//! converts its arguments, calls `crate::plan` with the GIL released, and converts back.

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use super::scenario::PyScenario;
use crate::baseline::plan::{
    Algorithm, PathProblem, PlanOptions, PlanResult, Problem, bench, plan_shared,
};
use crate::error::Error;
use crate::world::Scenario;
use crate::world::{Obstacles, polyline_length};

/// A scenario from Python: a `Scenario` or a built-in name such as `"case1"`.
fn scenario_from(v: &Bound<'_, PyAny>) -> PyResult<std::sync::Arc<Scenario>> {
    if v.is_instance_of::<PyString>() {
        let name: String = v.extract()?;
        return Ok(std::sync::Arc::new(Scenario::builtin(&name)?));
    }
    match v.cast::<PyScenario>() {
        Ok(s) => Ok(s.get().inner.clone()),
        Err(_) => Err(Error::Config(format!(
            "scenario must be a Scenario or a built-in name (\"case1\", \"case2\"), got {}",
            v.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
        .into()),
    }
}

/// A non-negative integer budget from Python (a negative one is a ConfigError, not an
/// OverflowError).
fn count_from(v: i64, what: &str) -> PyResult<usize> {
    if v < 1 {
        return Err(
            Error::Config(format!("{what} must be a positive integer (>= 1), got {v}")).into(),
        );
    }
    Ok(v as usize)
}

#[allow(clippy::too_many_arguments)]
fn options(
    seed: u64,
    iterations: i64,
    population: i64,
    clearance: f64,
    waypoints: i64,
    spread: f64,
    penalty: f64,
    repair: bool,
    polish: bool,
    corridor: f64,
) -> PyResult<PlanOptions> {
    let o = PlanOptions {
        seed,
        iterations: count_from(iterations, "iterations")?,
        population: count_from(population, "population")?,
        clearance_m: clearance,
        waypoints: count_from(waypoints, "waypoints")?,
        spread,
        penalty_per_m: penalty,
        repair,
        polish,
        reference: true,
        corridor_m: corridor,
    };
    o.validate()?;
    Ok(o)
}

fn result_dict<'py>(py: Python<'py>, r: &PlanResult) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let flat: Vec<f64> = r.waypoints.iter().flatten().copied().collect();
    d.set_item("algorithm", r.algorithm.name())?;
    d.set_item(
        "waypoints",
        PyArray1::from_vec(py, flat).reshape([r.waypoints.len(), 2])?,
    )?;
    d.set_item("length", r.length_m)?;
    d.set_item("cost", r.cost)?;
    d.set_item("history", PyArray1::from_slice(py, &r.history))?;
    let he: Vec<i64> = r.history_evals.iter().map(|&e| e as i64).collect();
    d.set_item("history_evaluations", PyArray1::from_vec(py, he))?;
    d.set_item("evaluations", r.evaluations)?;
    d.set_item("polish_evaluations", r.polish_evaluations)?;
    d.set_item("evaluations_to_1pct", r.evaluations_to_within(0.01))?;
    d.set_item("raw_length", r.raw_length_m)?;
    d.set_item("raw_collision_free", r.raw_collision_free)?;
    d.set_item("collision_free", r.collision_free)?;
    d.set_item("seconds", r.seconds)?;
    d.set_item("optimal_length", r.optimal_length_m)?;
    d.set_item("gap", r.gap)?;
    Ok(d)
}

/// Plans a path in the plane of flight from the scenario's start to its target, keeping
/// ``clearance`` m from every building (``collision_free`` in the result says whether the
/// returned path does), with ``algorithm`` (one of ``PLANNER_NAMES``;
/// ``"visibility"`` is the exact shortest path); ``scenario`` is a ``Scenario`` or a built-in
/// name. The metaheuristics place ``waypoints`` guide waypoints (sideways up to ``spread``
/// times the start-target distance) over ``iterations`` iterations of ``population``
/// candidates, seeded by ``seed`` (``None``: 0), with ``penalty`` per metre inside a building
/// grown by the clearance, the repair decoder (``repair``) and the shortcut post-processing
/// (``polish``), then, when ``corridor`` > 0 (m), the corridor search (the shortest path that
/// bends only at corners within ``corridor`` m of the polished path; docs/scale.md); the GIL is
/// released. The map's obstacles are built once and shared by its later plans. Returns a dict: ``algorithm``, ``waypoints`` ((M, 2)
/// float64, m, start and target included), ``length`` (m), ``cost``, ``history`` (best cost
/// per iteration), ``history_evaluations``, ``evaluations``, ``polish_evaluations``,
/// ``evaluations_to_1pct``, ``raw_length`` (m, before polishing), ``raw_collision_free``,
/// ``collision_free``, ``seconds``, ``optimal_length`` (m, or ``None`` when unreachable) and
/// ``gap`` (``length / optimal_length - 1``). Bad arguments raise ``ConfigError``, an
/// unknown built-in name ``ScenarioError``, and a start or target inside a grown building or
/// outside the bounds (or, for ``"visibility"``, an unreachable target) ``PlanningError``.
#[pyfunction]
#[pyo3(signature = (scenario, algorithm = "hybrid", *, seed = None, iterations = PlanOptions::DEFAULT.iterations as i64,
    population = PlanOptions::DEFAULT.population as i64, clearance = PlanOptions::DEFAULT.clearance_m, waypoints = PlanOptions::DEFAULT.waypoints as i64,
    spread = PlanOptions::DEFAULT.spread, penalty = PlanOptions::DEFAULT.penalty_per_m, repair = PlanOptions::DEFAULT.repair, polish = PlanOptions::DEFAULT.polish,
    corridor = PlanOptions::DEFAULT.corridor_m))]
#[allow(clippy::too_many_arguments)]
fn plan_path<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    algorithm: &str,
    seed: Option<&Bound<'py, PyAny>>,
    iterations: i64,
    population: i64,
    clearance: f64,
    waypoints: i64,
    spread: f64,
    penalty: f64,
    repair: bool,
    polish: bool,
    corridor: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let alg = Algorithm::parse(algorithm)?;
    let seed = match seed {
        Some(s) => super::scenario::seed_from(s, "seed")?,
        None => 0,
    };
    let o = options(
        seed, iterations, population, clearance, waypoints, spread, penalty, repair, polish,
        corridor,
    )?;
    let sc = scenario_from(scenario)?;
    let r = py.detach(|| plan_shared(&sc, alg, &o))?;
    result_dict(py, &r)
}

/// Plans every scenario of ``scenarios`` (``Scenario``s or built-in names) with every seed of
/// ``seeds`` as ``plan_path`` does (same keyword arguments), one after the other with the GIL
/// released; each scenario's exact optimum is computed once. Returns a dict of numpy arrays
/// with one entry per run: ``scenario`` (its index), ``seed``, ``length`` and
/// ``optimal_length`` (m, NaN when unreachable), ``gap``, ``raw_gap``, ``collision_free``,
/// ``raw_collision_free``, ``evaluations``, ``evaluations_to_1pct``,
/// ``evaluations_to_1pct_of_optimum`` (-1: never) and ``seconds``. Raises as ``plan_path``.
#[pyfunction]
#[pyo3(signature = (scenarios, algorithm, seeds, *, iterations = PlanOptions::DEFAULT.iterations as i64,
    population = PlanOptions::DEFAULT.population as i64, clearance = PlanOptions::DEFAULT.clearance_m, waypoints = PlanOptions::DEFAULT.waypoints as i64,
    spread = PlanOptions::DEFAULT.spread, penalty = PlanOptions::DEFAULT.penalty_per_m, repair = PlanOptions::DEFAULT.repair, polish = PlanOptions::DEFAULT.polish,
    corridor = PlanOptions::DEFAULT.corridor_m))]
#[allow(clippy::too_many_arguments)]
fn bench_plans<'py>(
    py: Python<'py>,
    scenarios: Vec<Bound<'py, PyAny>>,
    algorithm: &str,
    seeds: Vec<u64>,
    iterations: i64,
    population: i64,
    clearance: f64,
    waypoints: i64,
    spread: f64,
    penalty: f64,
    repair: bool,
    polish: bool,
    corridor: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let alg = Algorithm::parse(algorithm)?;
    let o = options(
        0, iterations, population, clearance, waypoints, spread, penalty, repair, polish, corridor,
    )?;
    let scs: Vec<Scenario> = scenarios
        .iter()
        .map(|s| scenario_from(s).map(|a| (*a).clone()))
        .collect::<PyResult<_>>()?;
    let recs = py.detach(|| bench::run(&scs, alg, &seeds, &o))?;
    let d = PyDict::new(py);
    macro_rules! col {
        ($name:literal, $f:expr) => {
            d.set_item(
                $name,
                PyArray1::from_vec(py, recs.iter().map($f).collect::<Vec<_>>()),
            )?;
        };
    }
    col!("scenario", |r: &bench::Record| r.scenario as i64);
    col!("seed", |r: &bench::Record| r.seed);
    col!("length", |r: &bench::Record| r.length_m);
    col!("optimal_length", |r: &bench::Record| r.optimal_length_m);
    col!("gap", |r: &bench::Record| r.gap);
    col!("raw_gap", |r: &bench::Record| r.raw_gap);
    col!("collision_free", |r: &bench::Record| r.collision_free);
    col!("raw_collision_free", |r: &bench::Record| r
        .raw_collision_free);
    col!("evaluations", |r: &bench::Record| r.evaluations as i64);
    col!(
        "evaluations_to_1pct",
        |r: &bench::Record| r.evaluations_to_1pct as i64
    );
    col!("evaluations_to_1pct_of_optimum", |r: &bench::Record| r
        .evaluations_to_1pct_of_optimum
        .map_or(-1, |e| e as i64));
    col!("seconds", |r: &bench::Record| r.seconds);
    Ok(d)
}

/// The planners' cost function as a callable, for outside optimizers (mealpy):
/// ``PathCost(scenario, clearance=2.0, waypoints=3, spread=0.3, penalty=100.0, repair=True)``;
/// ``cost(x)`` for a flat array of ``2 * waypoints`` values in ``[lower, upper]``.
#[pyclass(name = "PathCost", module = "drone_buildings", frozen)]
pub struct PyPathCost {
    problem: PathProblem,
}

#[pymethods]
impl PyPathCost {
    #[new]
    #[pyo3(signature = (scenario, *, clearance = PlanOptions::DEFAULT.clearance_m, waypoints = PlanOptions::DEFAULT.waypoints as i64,
        spread = PlanOptions::DEFAULT.spread, penalty = PlanOptions::DEFAULT.penalty_per_m, repair = PlanOptions::DEFAULT.repair))]
    fn new(
        scenario: &Bound<'_, PyAny>,
        clearance: f64,
        waypoints: i64,
        spread: f64,
        penalty: f64,
        repair: bool,
    ) -> PyResult<Self> {
        let o = options(
            0, 1, 1, clearance, waypoints, spread, penalty, repair, true, 0.0,
        )?;
        let sc = scenario_from(scenario)?;
        let obs = Obstacles::new(&sc, o.clearance_m)?;
        let problem = PathProblem::new(
            obs,
            [sc.start[0], sc.start[1]],
            [sc.target[0], sc.target[1]],
            o.waypoints,
            o.spread,
            o.penalty_per_m,
            o.repair,
        )?;
        Ok(PyPathCost { problem })
    }

    /// Number of decision variables (2 per waypoint).
    #[getter]
    fn dim(&self) -> usize {
        self.problem.dim()
    }

    /// Lower bounds of ``x``, a (dim,) float64 array: per waypoint i of K, its fraction of
    /// the way from start to target (from i/K) and its sideways offset from the start-target
    /// line, m (from -w; w is ``spread`` times the start-target distance, at most the farthest
    /// corner of the flight area from that line, at least 1 m).
    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.problem.lower())
    }

    /// Upper bounds of ``x``, a (dim,) float64 array: per waypoint i of K, its fraction of
    /// the way from start to target (up to (i + 1)/K) and its sideways offset, m (up to w;
    /// see ``lower``).
    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.problem.upper())
    }

    fn __call__(&self, x: &Bound<'_, PyAny>) -> PyResult<f64> {
        let v = self.vector(x)?;
        Ok(self.problem.cost(&v))
    }

    /// The polyline (start to target, an (M, 2) array) that `x` decodes to.
    fn decode<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let v = self.vector(x)?;
        let pts = self.problem.decode(&v);
        let flat: Vec<f64> = pts.iter().flatten().copied().collect();
        PyArray1::from_vec(py, flat).reshape([pts.len(), 2])
    }

    /// What `plan` does with an optimizer's best point, for an outside optimizer's result:
    /// decode, the same post-processing (if `polish`), the exact collision check. Returns a
    /// dict with `waypoints`, `length`, `raw_length`, `collision_free`, `raw_collision_free`,
    /// `polish_evaluations`.
    #[pyo3(signature = (x, polish = true))]
    fn finish<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        polish: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let v = self.vector(x)?;
        let mut pts = self.problem.decode(&v);
        let raw_length = polyline_length(&pts);
        let raw_free = self.problem.obstacles.path_free(&pts);
        let evals = if polish {
            crate::baseline::plan::polish(&self.problem, &mut pts, &Default::default())
        } else {
            0
        };
        let d = PyDict::new(py);
        let flat: Vec<f64> = pts.iter().flatten().copied().collect();
        d.set_item(
            "waypoints",
            PyArray1::from_vec(py, flat).reshape([pts.len(), 2])?,
        )?;
        d.set_item("length", polyline_length(&pts))?;
        d.set_item("raw_length", raw_length)?;
        d.set_item("collision_free", self.problem.obstacles.path_free(&pts))?;
        d.set_item("raw_collision_free", raw_free)?;
        d.set_item("polish_evaluations", evals)?;
        Ok(d)
    }
}

impl PyPathCost {
    fn vector(&self, x: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        let v: Vec<f64> = match x.extract::<PyReadonlyArray1<'_, f64>>() {
            Ok(a) => a.as_slice()?.to_vec(),
            Err(_) => x.extract()?,
        };
        if v.len() != self.problem.dim() || v.iter().any(|t| !t.is_finite()) {
            return Err(Error::Config(format!(
                "x must be {} finite numbers (2 per waypoint), got {} values",
                self.problem.dim(),
                v.len()
            ))
            .into());
        }
        Ok(v)
    }
}

/// Adds `plan_path`, `bench_plans`, `PathCost`, `PLANNER_NAMES` and `PLAN_DEFAULTS` (the
/// planner's settings' defaults, by their Python names) to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(plan_path, m)?)?;
    m.add_function(wrap_pyfunction!(bench_plans, m)?)?;
    m.add_class::<PyPathCost>()?;
    m.add("PLANNER_NAMES", Algorithm::NAMES.to_vec())?;
    // the planner's settings as Python names them, from the one declaration
    let d = pyo3::types::PyDict::new(m.py());
    let o = PlanOptions::DEFAULT;
    d.set_item("seed", o.seed)?;
    d.set_item("iterations", o.iterations)?;
    d.set_item("population", o.population)?;
    d.set_item("clearance", o.clearance_m)?;
    d.set_item("waypoints", o.waypoints)?;
    d.set_item("spread", o.spread)?;
    d.set_item("penalty", o.penalty_per_m)?;
    d.set_item("repair", o.repair)?;
    d.set_item("polish", o.polish)?;
    d.set_item("corridor", o.corridor_m)?;
    m.add("PLAN_DEFAULTS", d)?;
    Ok(())
}
