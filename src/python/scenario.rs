//! `Scenario`: a thin wrapper over [`crate::world::Scenario`].

use std::sync::Arc;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};

use crate::error::Error;
use crate::world::{Bounds, Building, CityParams, GeoJsonOptions, Scenario, SiteOptions};

/// A map of buildings (boxes and polygon prisms) with bounds, a start and a target
/// (docs/scenarios.md).
///
/// Build one with ``Scenario(buildings=[(x0, y0, x1, y1, height), {"footprint": [[x, y], ...],
/// "height": h, "base": 0.0}, ...], start=(x, y, z), target=(x, y, z), bounds=(x0, y0, z0, x1,
/// y1, z1), cruise_altitude=5.0, name="custom")``, ``Scenario.builtin("case1")``,
/// ``Scenario.from_toml(text_or_path)``, ``Scenario.random(seed=0)``,
/// ``Scenario.from_geojson(path_or_mapping)`` or ``Scenario.from_osm(path)``
/// (docs/real-cities.md). All lengths are metres. Invalid values raise
/// ``ScenarioError`` (a ``ValueError``) naming the field and the value.
#[pyclass(name = "Scenario", module = "drone_buildings", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyScenario {
    pub(crate) inner: Arc<Scenario>,
}

/// A seed from Python: a non-negative int below 2^64.
pub(crate) fn seed_from(v: &Bound<'_, PyAny>, what: &str) -> PyResult<u64> {
    let s: i128 = v.extract().map_err(|_| {
        PyErr::from(Error::Config(format!(
            "{what} must be an int in [0, 2**64), got {}",
            v.repr().map(|r| r.to_string()).unwrap_or_default()
        )))
    })?;
    u64::try_from(s)
        .map_err(|_| Error::Config(format!("{what} = {s} must be in [0, 2**64)")).into())
}

/// The GeoJSON text of a path (str naming an existing file, or os.PathLike), JSON text, or a
/// mapping (dumped with ``json.dumps``).
fn geojson_text(py: Python<'_>, source: &Bound<'_, PyAny>) -> PyResult<String> {
    let io = |p: &str, e: std::io::Error| {
        crate::error::io_err(p, &e, format!("cannot read GeoJSON file {p:?}: {e}"))
    };
    let read = |p: String| -> PyResult<String> {
        let len = std::fs::metadata(&p).map_err(|e| io(&p, e))?.len();
        if len > crate::world::MAX_GEOJSON_BYTES as u64 {
            return Err(Error::Scenario(format!(
                "{p:?} has {len} bytes; at most {} are allowed",
                crate::world::MAX_GEOJSON_BYTES
            ))
            .into());
        }
        Ok(std::fs::read_to_string(&p).map_err(|e| io(&p, e))?)
    };
    if source.is_instance_of::<PyString>() {
        let s: String = source.extract()?;
        return if s.trim_start().starts_with('{') {
            Ok(s)
        } else {
            read(s)
        };
    }
    if source.is_instance_of::<PyDict>() || source.hasattr("keys")? {
        return py
            .import("json")?
            .getattr("dumps")?
            .call1((source,))?
            .extract();
    }
    let path = py
        .import("os")?
        .getattr("fspath")?
        .call1((source,))
        .map_err(|_| {
            Error::Scenario(
                "from_geojson takes a path (str or os.PathLike), GeoJSON text or a mapping".into(),
            )
        })?;
    read(path.extract()?)
}

/// Reads a scenario file (see [`crate::world::read_toml_file`]).
fn read_file(path: &str) -> PyResult<String> {
    Ok(crate::world::read_toml_file(path)?)
}

impl PyScenario {
    /// The exact shortest path under `clearance`, on the obstacles kept for this scenario
    /// (`world::shared_obstacles`): a repeated query pays only its search.
    fn optimum(&self, clearance: f64) -> crate::error::Result<crate::world::ShortestPath> {
        let obs = crate::world::shared_obstacles(&self.inner, clearance)?;
        let s = &self.inner;
        crate::world::shortest_path(&obs, [s.start[0], s.start[1]], [s.target[0], s.target[1]])
    }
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
        let n = buildings.len().map_err(|_| {
            Error::Scenario("buildings must be a sequence of (x0, y0, x1, y1, height)".into())
        })?;
        if n > crate::world::scenario::MAX_BUILDINGS {
            return Err(Error::Scenario(format!(
                "{n} buildings: at most {} are allowed",
                crate::world::scenario::MAX_BUILDINGS
            ))
            .into());
        }
        let mut bs = Vec::with_capacity(n);
        for (k, b) in buildings.try_iter()?.enumerate() {
            let b = b?;
            if let Ok(d) = b.cast::<PyDict>() {
                let get = |key: &str| d.get_item(key).ok().flatten();
                for key in d.keys() {
                    let key: String = key.extract().unwrap_or_default();
                    if !["footprint", "height", "base"].contains(&key.as_str()) {
                        return Err(Error::Scenario(format!(
                            "buildings[{k}]: unknown key {key:?}; a polygon building is {{\"footprint\": [[x, y], ...], \"height\": h, \"base\": b (optional)}}"
                        ))
                        .into());
                    }
                }
                let fp: Vec<[f64; 2]> = get("footprint")
                    .and_then(|f| f.extract().ok())
                    .ok_or_else(|| {
                        Error::Scenario(format!(
                            "buildings[{k}][\"footprint\"] must be a sequence of [x, y] numbers"
                        ))
                    })?;
                if fp.len() > crate::world::MAX_FOOTPRINT_VERTICES + 1 {
                    return Err(Error::Scenario(format!(
                        "building[{k}].footprint has {} vertices; at most {} are allowed",
                        fp.len(),
                        crate::world::MAX_FOOTPRINT_VERTICES
                    ))
                    .into());
                }
                let h: f64 = get("height")
                    .and_then(|f| f.extract().ok())
                    .ok_or_else(|| {
                        Error::Scenario(format!("buildings[{k}][\"height\"] must be a number (m)"))
                    })?;
                let base: f64 = match get("base") {
                    None => 0.0,
                    Some(v) => v.extract().map_err(|_| {
                        Error::Scenario(format!("buildings[{k}][\"base\"] must be a number (m)"))
                    })?,
                };
                bs.push(Building::prism(&fp, base, h));
                continue;
            }
            let b: Vec<f64> = b.extract().map_err(|_| {
                Error::Scenario(format!(
                    "buildings[{k}] must be (x0, y0, x1, y1, height) numbers or {{\"footprint\": [[x, y], ...], \"height\": h}}"
                ))
            })?;
            if b.len() != 5 {
                return Err(Error::Scenario(format!(
                    "buildings[{k}] has {} values; each building is (x0, y0, x1, y1, height)",
                    b.len()
                ))
                .into());
            }
            bs.push(Building::new(b[0], b[1], b[2], b[3], b[4]));
        }
        let bounds = Bounds {
            min: [bounds[0], bounds[1], bounds[2]],
            max: [bounds[3], bounds[4], bounds[5]],
        };
        let s = Scenario::new(name, bounds, start, target, cruise_altitude, bs)?;
        Ok(PyScenario { inner: Arc::new(s) })
    }

    /// A built-in scenario of the paper city: ``"case1"`` or ``"case2"``.
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<Self> {
        Ok(PyScenario {
            inner: Arc::new(Scenario::builtin(name)?),
        })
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
            if looks_like_path { read_file(&s)? } else { s }
        } else {
            let path = py
                .import("os")?
                .getattr("fspath")?
                .call1((source,))
                .map_err(|_| {
                    Error::Toml(
                        "from_toml takes TOML text (str) or a path (str or os.PathLike)".into(),
                    )
                })?;
            let p: String = path.extract()?;
            read_file(&p)?
        };
        Ok(PyScenario {
            inner: Arc::new(Scenario::from_toml(&text)?),
        })
    }

    /// A seeded procedural city whose target is reachable (checked with the exact planner).
    #[staticmethod]
    #[pyo3(signature = (seed = None, *, size_x = 360.0, size_y = 200.0, density = 0.7, block_min = 20.0,
        block_max = 45.0, street_min = 8.0, street_max = 16.0, height_min = 15.0, height_max = 60.0,
        ceiling = 12.0, cruise_altitude = 5.0, setback = 3.0, walls = 0.0, turn = 0.0, shapes = 0.0))]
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
        turn: f64,
        shapes: f64,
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
            turn_deg: turn,
            shapes,
        };
        let s = py.detach(|| Scenario::random(seed, &p))?;
        Ok(PyScenario { inner: Arc::new(s) })
    }

    /// The whole scenario turned anticlockwise by ``degrees`` about the centre of its bounds;
    /// the bounds become the bounding box of the turned bounds rectangle. A multiple of 90 is
    /// exact (boxes stay boxes); other angles make boxes polygon prisms. The name gets
    /// ``@turn<degrees>`` (docs/scenarios.md).
    fn turned(&self, py: Python<'_>, degrees: f64) -> PyResult<Self> {
        let s = py.detach(|| self.inner.turned(degrees))?;
        Ok(PyScenario { inner: Arc::new(s) })
    }

    /// The flight the other way: start under (or at) the old target, target above the old
    /// start at the cruise altitude; the name gets ``@reversed``. Raises ``ScenarioError`` when
    /// the new start is inside a building or outside the bounds.
    fn reversed(&self) -> PyResult<Self> {
        Ok(PyScenario {
            inner: Arc::new(self.inner.reversed()?),
        })
    }

    /// The same map with another ``start`` and ``target`` (a fleet drone's mission, m),
    /// checked as a scenario's own: ``ScenarioError`` for a point outside the bounds or in a
    /// building. ``name``: the copy's name (default: the same), so that copies flown side by
    /// side in the harness are told apart.
    #[pyo3(signature = (start, target, *, name = None))]
    fn with_ends(&self, start: [f64; 3], target: [f64; 3], name: Option<String>) -> PyResult<Self> {
        let mut s = (*self.inner).clone();
        s.start = start;
        s.target = target;
        if let Some(n) = name {
            s.name = n;
        }
        s.validate()?;
        Ok(PyScenario { inner: Arc::new(s) })
    }

    /// The scenario as TOML text; ``Scenario.from_toml(s.to_toml()) == s``.
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// The scenario's name: the built-in's, the TOML's or the constructor's ``name``
    /// (``"custom"`` by default), ``random/<seed>`` for ``Scenario.random``; ``turned`` and
    /// ``reversed`` append ``@turn<degrees>`` / ``@reversed``.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// Buildings as an (N, 5) float64 array of (x0, y0, x1, y1, height), m: a box, or the
    /// bounding box of a polygon footprint (``footprints`` has the polygons).
    #[getter]
    fn buildings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = self
            .inner
            .buildings
            .iter()
            .flat_map(|b| [b.x0, b.y0, b.x1, b.y1, b.height_m])
            .collect();
        PyArray1::from_vec(py, flat).reshape([self.inner.buildings.len(), 5])
    }

    /// Each building's footprint as an (M, 2) float64 array of vertices, anticlockwise (a box's
    /// four corners from (x0, y0)).
    #[getter]
    fn footprints<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyArray2<f64>>>> {
        self.inner
            .buildings
            .iter()
            .map(|b| {
                let v = b.vertices();
                let n = v.len();
                PyArray1::from_vec(py, v.into_iter().flatten().collect()).reshape([n, 2])
            })
            .collect()
    }

    /// Each building's base (bottom) height, m, as an (N,) float64 array.
    #[getter]
    fn bases<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.buildings.iter().map(|b| b.base_m).collect())
    }

    /// Whether each building is a polygon prism (else a box), as an (N,) bool array.
    #[getter]
    fn is_polygon<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_vec(
            py,
            self.inner
                .buildings
                .iter()
                .map(|b| b.polygon.is_some())
                .collect(),
        )
    }

    /// A scenario from a GeoJSON FeatureCollection of Polygon / MultiPolygon buildings
    /// (docs/real-cities.md): ``source`` is a path, GeoJSON text or a mapping. Coordinates are
    /// longitude/latitude (``lonlat=True``), projected to metres east and north of ``origin``
    /// (lon, lat; default the buildings' centre), or metres (``lonlat=False``). Heights from
    /// ``height_property``, else ``building:levels`` x 3 m, else ``default_height``; courtyards
    /// are filled. Start and target (local metres) are given or picked on the ground clear of
    /// the buildings (``seed``).
    #[staticmethod]
    #[pyo3(signature = (source, *, lonlat = true, origin = None, height_property = "height",
        default_height = 10.0, skip_invalid = false, start = None, target = None, margin = 20.0, ceiling = 12.0,
        cruise_altitude = 5.0, seed = 0, name = "geojson"))]
    #[allow(clippy::too_many_arguments)]
    fn from_geojson(
        py: Python<'_>,
        source: &Bound<'_, PyAny>,
        lonlat: bool,
        origin: Option<[f64; 2]>,
        height_property: &str,
        default_height: f64,
        skip_invalid: bool,
        start: Option<[f64; 3]>,
        target: Option<[f64; 3]>,
        margin: f64,
        ceiling: f64,
        cruise_altitude: f64,
        seed: u64,
        name: &str,
    ) -> PyResult<Self> {
        let text = geojson_text(py, source)?;
        let opts = GeoJsonOptions {
            lonlat,
            origin,
            height_property: height_property.to_string(),
            default_height_m: default_height,
            skip_invalid,
        };
        let site = SiteOptions {
            name: name.to_string(),
            margin_m: margin,
            ceiling_m: ceiling,
            cruise_altitude_m: cruise_altitude,
            start,
            target,
            seed,
            ..Default::default()
        };
        let s = py.detach(|| -> crate::error::Result<Scenario> {
            let (b, _) = crate::world::buildings_from_geojson(&text, &opts)?;
            crate::world::site_scenario(b, &site)
        })?;
        Ok(PyScenario { inner: Arc::new(s) })
    }

    /// A scenario from an OpenStreetMap extract (``.osm.pbf`` or ``.osm``), needs the ``[osm]``
    /// extra (pyosmium): its building ways and multipolygon relations, optionally within
    /// ``bbox = (min_lon, min_lat, max_lon, max_lat)``, read as by ``from_geojson`` (keyword
    /// arguments as there).
    #[staticmethod]
    #[pyo3(signature = (path, bbox = None, **kwargs))]
    fn from_osm<'py>(
        py: Python<'py>,
        path: &Bound<'py, PyAny>,
        bbox: Option<&Bound<'py, PyAny>>,
        kwargs: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let maps = py.import("drone_buildings.maps")?;
        maps.getattr("from_osm")?.call((path, bbox), kwargs)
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
        PyArray1::from_slice(
            py,
            &[b.min[0], b.min[1], b.min[2], b.max[0], b.max[1], b.max[2]],
        )
    }

    /// Altitude of the planned flight, m: the planners plan in the plane at this height.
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
        Ok(self.optimum(clearance)?.length_m)
    }

    /// The exact shortest path under the clearance as an (M, 2) array from start to target.
    #[pyo3(signature = (clearance = 2.0))]
    fn optimal_path<'py>(
        &self,
        py: Python<'py>,
        clearance: f64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let sp = self.optimum(clearance)?;
        let n = sp.waypoints.len();
        let flat: Vec<f64> = sp.waypoints.into_iter().flatten().collect();
        PyArray1::from_vec(py, flat).reshape([n, 2])
    }

    /// Distance from each point of ``points`` ((N, 3) float, m) to the nearest building's
    /// surface, m (0 inside; infinite with no buildings): the clearance of a flown path, its
    /// drone's ball touching a building where this falls to 0.35 m.
    fn clearance<'py>(
        &self,
        py: Python<'py>,
        points: numpy::PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let a = points.as_array();
        if a.ncols() != 3 {
            return Err(Error::Config(format!(
                "points must have shape (N, 3), got {:?}",
                a.shape()
            ))
            .into());
        }
        let sc = &self.inner;
        let out: Vec<f64> = py.detach(|| {
            // the nearest building through a grid: the brute-force minimum, bit for bit
            let near = crate::world::NearIndex::new(sc);
            a.rows()
                .into_iter()
                .map(|r| near.min_distance3(sc, [r[0], r[1], r[2]]))
                .collect()
        });
        Ok(PyArray1::from_vec(py, out))
    }

    fn __len__(&self) -> usize {
        self.inner.buildings.len()
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "Scenario(name={:?}, buildings={}, start={:?}, target={:?}, bounds=({:?}, {:?}))",
            s.name,
            s.buildings.len(),
            s.start,
            s.target,
            s.bounds.min,
            s.bounds.max
        )
    }

    fn __hash__(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        self.inner.to_toml().hash(&mut h);
        h.finish()
    }

    /// Pickles through the TOML text, which round-trips every float exactly.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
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
