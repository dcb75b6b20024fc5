//! `Scenario`: a thin wrapper over [`crate::world::Scenario`].

use std::sync::Arc;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyString, PyTuple};

use crate::error::Error;
use crate::world::scenario_shortest_path;
use crate::world::{Bounds, Building, CityParams, Scenario};

/// A map of box buildings with bounds, a start and a target (docs/scenarios.md).
///
/// Build one with ``Scenario(buildings=[(x0, y0, x1, y1, height), ...], start=(x, y, z),
/// target=(x, y, z), bounds=(x0, y0, z0, x1, y1, z1), cruise_altitude=5.0, name="custom")``,
/// ``Scenario.builtin("case1")``, ``Scenario.from_toml(text_or_path)`` or
/// ``Scenario.random(seed=0)``. All lengths are metres. Invalid values raise
/// ``ScenarioError`` (a ``ValueError``) naming the field and the value.
#[pyclass(name = "Scenario", module = "drone_buildings", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyScenario {
    pub(crate) inner: Arc<Scenario>,
}

/// A seed from Python: a non-negative int below 2^64.
pub(crate) fn seed_from(v: &Bound<'_, PyAny>, what: &str) -> PyResult<u64> {
    let s: i128 = v.extract().map_err(|_| {
        PyErr::from(Error::Config(format!("{what} must be an int in [0, 2**64), got {}", v.repr().map(|r| r.to_string()).unwrap_or_default())))
    })?;
    u64::try_from(s).map_err(|_| Error::Config(format!("{what} = {s} must be in [0, 2**64)")).into())
}

/// Reads a scenario file (see [`crate::world::read_toml_file`]).
fn read_file(path: &str) -> PyResult<String> {
    Ok(crate::world::read_toml_file(path)?)
}

#[pymethods]
impl PyScenario {
    #[new]
    #[pyo3(signature = (*, buildings, start, target, bounds, cruise_altitude = 5.0, name = None))]
    fn new(
        buildings: &Bound<'_, PyAny>,
        start: [f64; 3],
        target: [f64; 3],
        bounds: [f64; 6],
        cruise_altitude: f64,
        name: Option<String>,
    ) -> PyResult<Self> {
        let name = name.unwrap_or_else(|| "custom".to_string());
        // refuse a huge list before converting (and allocating for) any of it
        let n = buildings.len().map_err(|_| Error::Scenario("buildings must be a sequence of (x0, y0, x1, y1, height)".into()))?;
        if n > crate::world::scenario::MAX_BUILDINGS {
            return Err(Error::Scenario(format!(
                "{n} buildings: at most {} are allowed",
                crate::world::scenario::MAX_BUILDINGS
            ))
            .into());
        }
        let buildings: Vec<Vec<f64>> = buildings
            .extract()
            .map_err(|_| Error::Scenario("buildings must be a sequence of (x0, y0, x1, y1, height) numbers".into()))?;
        let mut bs = Vec::with_capacity(buildings.len());
        for (k, b) in buildings.iter().enumerate() {
            if b.len() != 5 {
                return Err(Error::Scenario(format!(
                    "buildings[{k}] has {} values; each building is (x0, y0, x1, y1, height)",
                    b.len()
                ))
                .into());
            }
            bs.push(Building::new(b[0], b[1], b[2], b[3], b[4]));
        }
        let bounds = Bounds { min: [bounds[0], bounds[1], bounds[2]], max: [bounds[3], bounds[4], bounds[5]] };
        let s = Scenario::new(name, bounds, start, target, cruise_altitude, bs)?;
        Ok(PyScenario { inner: Arc::new(s) })
    }

    /// A built-in scenario of the paper city: ``"case1"`` or ``"case2"``.
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<Self> {
        Ok(PyScenario { inner: Arc::new(Scenario::builtin(name)?) })
    }

    /// The names ``builtin`` accepts.
    #[staticmethod]
    fn builtin_names() -> Vec<&'static str> {
        crate::world::BUILTIN_NAMES.to_vec()
    }

    /// Parses TOML text, or reads a file when given a path (``str`` naming an existing file, or
    /// ``os.PathLike``).
    #[staticmethod]
    fn from_toml(py: Python<'_>, source: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text: String = if source.is_instance_of::<PyString>() {
            let s: String = source.extract()?;
            let looks_like_path = !s.contains('\n') && !s.contains('=');
            if looks_like_path {
                read_file(&s)?
            } else {
                s
            }
        } else {
            let path = py.import("os")?.getattr("fspath")?.call1((source,)).map_err(|_| {
                Error::Toml("from_toml takes TOML text (str) or a path (str or os.PathLike)".into())
            })?;
            let p: String = path.extract()?;
            read_file(&p)?
        };
        Ok(PyScenario { inner: Arc::new(Scenario::from_toml(&text)?) })
    }

    /// A seeded procedural city whose target is reachable (checked with the exact planner).
    #[staticmethod]
    #[pyo3(signature = (seed = None, *, size_x = 360.0, size_y = 200.0, density = 0.7, block_min = 20.0,
        block_max = 45.0, street_min = 8.0, street_max = 16.0, height_min = 15.0, height_max = 60.0,
        ceiling = 12.0, cruise_altitude = 5.0, setback = 3.0, walls = 0.0))]
    #[allow(clippy::too_many_arguments)]
    fn random(
        py: Python<'_>,
        seed: Option<&Bound<'_, PyAny>>,
        size_x: f64,
        size_y: f64,
        density: f64,
        block_min: f64,
        block_max: f64,
        street_min: f64,
        street_max: f64,
        height_min: f64,
        height_max: f64,
        ceiling: f64,
        cruise_altitude: f64,
        setback: f64,
        walls: f64,
    ) -> PyResult<Self> {
        let seed = match seed {
            Some(s) if !s.is_none() => seed_from(s, "seed")?,
            _ => 0,
        };
        let p = CityParams {
            size_x_m: size_x,
            size_y_m: size_y,
            block_min_m: block_min,
            block_max_m: block_max,
            street_min_m: street_min,
            street_max_m: street_max,
            density,
            height_min_m: height_min,
            height_max_m: height_max,
            ceiling_m: ceiling,
            cruise_altitude_m: cruise_altitude,
            setback_max_m: setback,
            walls,
        };
        let s = py.detach(|| Scenario::random(seed, &p))?;
        Ok(PyScenario { inner: Arc::new(s) })
    }

    /// The scenario as TOML text; ``Scenario.from_toml(s.to_toml()) == s``.
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// Buildings as an (N, 5) float64 array of (x0, y0, x1, y1, height), m.
    #[getter]
    fn buildings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> =
            self.inner.buildings.iter().flat_map(|b| [b.x0, b.y0, b.x1, b.y1, b.height_m]).collect();
        Ok(PyArray1::from_vec(py, flat).reshape([self.inner.buildings.len(), 5])?)
    }

    /// Start (x, y, z), m, as a float64 array.
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.start)
    }

    /// Target (x, y, z), m, as a float64 array.
    #[getter]
    fn target<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.target)
    }

    /// Bounds (x0, y0, z0, x1, y1, z1), m, as a float64 array.
    #[getter]
    fn bounds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let b = &self.inner.bounds;
        PyArray1::from_slice(py, &[b.min[0], b.min[1], b.min[2], b.max[0], b.max[1], b.max[2]])
    }

    #[getter]
    fn cruise_altitude(&self) -> f64 {
        self.inner.cruise_altitude_m
    }

    /// Straight-line distance from start to target in the plane of flight, m.
    #[getter]
    fn straight_line(&self) -> f64 {
        self.inner.straight_line_m()
    }

    /// Length of the exact shortest path under the clearance (visibility graph), m.
    #[pyo3(signature = (clearance = 2.0))]
    fn optimal_length(&self, clearance: f64) -> PyResult<f64> {
        Ok(scenario_shortest_path(&self.inner, clearance)?.length_m)
    }

    /// The exact shortest path under the clearance as an (M, 2) array from start to target.
    #[pyo3(signature = (clearance = 2.0))]
    fn optimal_path<'py>(&self, py: Python<'py>, clearance: f64) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let sp = scenario_shortest_path(&self.inner, clearance)?;
        let n = sp.waypoints.len();
        let flat: Vec<f64> = sp.waypoints.into_iter().flatten().collect();
        Ok(PyArray1::from_vec(py, flat).reshape([n, 2])?)
    }

    fn __len__(&self) -> usize {
        self.inner.buildings.len()
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "Scenario(name={:?}, buildings={}, start={:?}, target={:?}, bounds=({:?}, {:?}))",
            s.name, s.buildings.len(), s.start, s.target, s.bounds.min, s.bounds.max
        )
    }

    fn __hash__(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        self.inner.to_toml().hash(&mut h);
        h.finish()
    }

    /// Pickles through the TOML text, which round-trips every float exactly.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let ctor = py.get_type::<PyScenario>().getattr("from_toml")?;
        let args = PyTuple::new(py, [slf.get().inner.to_toml()])?;
        Ok((ctor, args))
    }

    fn __copy__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    fn __deepcopy__<'py>(slf: PyRef<'py, Self>, _memo: &Bound<'py, PyAny>) -> PyRef<'py, Self> {
        slf
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyScenario>()
}
