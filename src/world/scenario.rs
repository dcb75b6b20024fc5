//! Scenarios: a map of buildings (boxes and polygon prisms), bounds, a start and a target (docs/scenarios.md),
//! validated when built, read from and written to TOML, and the built-in paper city.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::geometry::Rect;
use crate::error::{Error, Result};

/// Radius of the drone's collision ball, m (arm plus propeller).
pub const DRONE_RADIUS_M: f64 = 0.35;
/// At most this many buildings in a scenario.
pub const MAX_BUILDINGS: usize = 100_000;
/// Largest scenario TOML text, bytes (100 000 boxes take about 6 MB, 100 000 real footprints
/// about 60 MB).
pub const MAX_TOML_BYTES: usize = 256 << 20;
/// No coordinate or size may exceed this magnitude, m.
pub const MAX_COORD_M: f64 = 1.0e6;
/// At most this many footprint vertices in a scenario, all polygons together (100 000 real
/// footprints hold about 1.4 million).
pub const MAX_TOTAL_VERTICES: usize = 4_000_000;
pub use super::polygon::MAX_FOOTPRINT_VERTICES;

/// A building: a vertical prism over its footprint from `base_m` to `height_m` (m). The
/// footprint is a box `[x0, x1] x [y0, y1]` (`polygon` is `None`) or a simple polygon of any
/// shape (convex or concave, any rotation; stored anticlockwise), whose bounding box
/// `x0 .. y1` then holds (docs/scenarios.md).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Building {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
    /// The top, m above the ground.
    pub height_m: f64,
    /// The bottom, m above the ground (0: standing on it).
    #[serde(default)]
    pub base_m: f64,
    /// The polygon footprint, anticlockwise, no closing vertex; `None` for a box.
    #[serde(default)]
    pub polygon: Option<Arc<[[f64; 2]]>>,
}

impl Building {
    /// A box standing on the ground.
    pub const fn new(x0: f64, y0: f64, x1: f64, y1: f64, height_m: f64) -> Self {
        Building {
            x0,
            y0,
            x1,
            y1,
            height_m,
            base_m: 0.0,
            polygon: None,
        }
    }

    /// A prism over the polygon `vertices` (either orientation; a closing vertex equal to the
    /// first is dropped) from `base_m` to `height_m`. [`Scenario::new`] checks and normalises
    /// the footprint; an invalid one is refused there, naming the building.
    pub fn prism(vertices: &[[f64; 2]], base_m: f64, height_m: f64) -> Self {
        let bb = super::polygon::bbox(vertices);
        Building {
            x0: bb.x0,
            y0: bb.y0,
            x1: bb.x1,
            y1: bb.y1,
            height_m,
            base_m,
            polygon: Some(vertices.into()),
        }
    }

    /// The footprint as a rectangle: the box, or a polygon's bounding box.
    #[inline]
    pub fn footprint(&self) -> Rect {
        Rect::new(self.x0, self.y0, self.x1, self.y1)
    }

    /// The footprint's vertices, anticlockwise (a box's four corners from (x0, y0)).
    pub fn vertices(&self) -> Vec<[f64; 2]> {
        match &self.polygon {
            Some(v) => v.to_vec(),
            None => self.footprint().corners().to_vec(),
        }
    }

    /// Distance from a point in the plane to the footprint (0 inside), m.
    pub fn distance2(&self, p: [f64; 2]) -> f64 {
        match &self.polygon {
            Some(v) => super::polygon::distance(v, p),
            None => self.footprint().distance(p),
        }
    }

    /// Distance from a point to the solid prism (0 inside).
    pub fn distance3(&self, p: [f64; 3]) -> f64 {
        let dxy = self.distance2([p[0], p[1]]);
        let dz = (p[2] - self.height_m).max(self.base_m - p[2]).max(0.0);
        dxy.hypot(dz)
    }
}

/// The flight volume, m: leaving it ends an episode.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Bounds {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

impl Bounds {
    /// Whether `p` lies in the closed box.
    #[inline]
    pub fn contains(&self, p: [f64; 3]) -> bool {
        (0..3).all(|i| p[i] >= self.min[i] && p[i] <= self.max[i])
    }
}

/// A map plus a start and a target.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Scenario {
    pub name: String,
    pub bounds: Bounds,
    /// Where the drone starts, m; z = 0 means resting on the ground.
    pub start: [f64; 3],
    /// Where it must go, m; reached within 1 m.
    pub target: [f64; 3],
    /// Altitude of the planned flight, m.
    pub cruise_altitude_m: f64,
    pub buildings: Vec<Building>,
}

/// The paper-city map (docs/scenarios.md): (x0, y0, x1, y1, height).
pub const PAPER_CITY: [(f64, f64, f64, f64, f64); 12] = [
    (50.0, 20.0, 90.0, 80.0, 40.0),
    (120.0, 55.0, 170.0, 118.0, 60.0),
    (185.0, 105.0, 228.0, 172.0, 35.0),
    (60.0, 126.0, 100.0, 165.0, 25.0),
    (262.0, 88.0, 300.0, 130.0, 45.0),
    (100.0, 0.0, 115.0, 40.0, 20.0),
    (238.0, 15.0, 280.0, 62.0, 30.0),
    (300.0, 142.0, 342.0, 190.0, 50.0),
    (135.0, 150.0, 175.0, 196.0, 20.0),
    (8.0, 62.0, 38.0, 108.0, 15.0),
    (195.0, 20.0, 225.0, 75.0, 28.0),
    (312.0, 18.0, 352.0, 58.0, 22.0),
];

/// Names accepted by [`Scenario::builtin`].
pub const BUILTIN_NAMES: [&str; 2] = ["case1", "case2"];

/// Reads a scenario file, refusing one larger than the TOML limit before reading it.
pub fn read_toml_file(path: &str) -> Result<String> {
    let io = |e: std::io::Error| {
        crate::error::io_err(
            path,
            &e,
            format!(
                "cannot read scenario file {path:?}: {e} (pass TOML text or a path to a .toml file)"
            ),
        )
    };
    let len = std::fs::metadata(path).map_err(io)?.len();
    if len > MAX_TOML_BYTES as u64 {
        return Err(Error::Toml(format!(
            "{path:?} has {len} bytes; a scenario file may have at most {MAX_TOML_BYTES}"
        )));
    }
    std::fs::read_to_string(path).map_err(io)
}

fn scen_err(msg: impl Into<String>) -> Error {
    Error::Scenario(msg.into())
}

/// The limits on how many buildings and footprint vertices a scenario holds, checked before
/// anything is built from them.
pub fn check_counts(buildings: &[Building]) -> Result<()> {
    if buildings.len() > MAX_BUILDINGS {
        return Err(scen_err(format!(
            "{} buildings: at most {MAX_BUILDINGS} are allowed",
            buildings.len()
        )));
    }
    let mut vertices = 0usize;
    for (k, b) in buildings.iter().enumerate() {
        if let Some(v) = &b.polygon {
            vertices += v.len();
            if vertices > MAX_TOTAL_VERTICES {
                return Err(scen_err(format!(
                    "the footprints have more than {MAX_TOTAL_VERTICES} vertices in all (at building[{k}])"
                )));
            }
        }
    }
    Ok(())
}

impl Scenario {
    /// Builds and validates a scenario.
    pub fn new(
        name: impl Into<String>,
        bounds: Bounds,
        start: [f64; 3],
        target: [f64; 3],
        cruise_altitude_m: f64,
        buildings: Vec<Building>,
    ) -> Result<Self> {
        let mut buildings = buildings;
        check_counts(&buildings)?;
        for (k, b) in buildings.iter_mut().enumerate() {
            if let Some(v) = &b.polygon {
                let v = super::polygon::normalize_footprint(v, MAX_COORD_M)
                    .map_err(|e| scen_err(format!("building[{k}].footprint {e}")))?;
                *b = Building::prism(&v, b.base_m, b.height_m);
            }
        }
        let s = Scenario {
            name: name.into(),
            bounds,
            start,
            target,
            cruise_altitude_m,
            buildings,
        };
        s.validate()?;
        Ok(s)
    }

    /// A built-in scenario: `case1` or `case2` of the paper city (also `paper-city/case1`).
    pub fn builtin(name: &str) -> Result<Self> {
        let case = name.strip_prefix("paper-city/").unwrap_or(name);
        let (start, target) = match case {
            "case1" => ([10.0, 15.0, 0.0], [250.0, 150.0, 5.0]),
            "case2" => ([25.0, 148.0, 0.0], [340.0, 100.0, 5.0]),
            _ => {
                return Err(scen_err(format!(
                    "unknown built-in scenario {name:?}; allowed: \"case1\", \"case2\" (or \"paper-city/case1\", \"paper-city/case2\")"
                )));
            }
        };
        let buildings = PAPER_CITY
            .iter()
            .map(|&(a, b, c, d, h)| Building::new(a, b, c, d, h))
            .collect();
        Scenario::new(
            format!("paper-city/{case}"),
            Bounds {
                min: [0.0, 0.0, 0.0],
                max: [360.0, 200.0, 12.0],
            },
            start,
            target,
            5.0,
            buildings,
        )
    }

    /// Checks every rule of a flyable scenario; the error names the field and the value.
    pub fn validate(&self) -> Result<()> {
        let finite3 = |field: &str, v: [f64; 3]| -> Result<()> {
            for (i, x) in v.iter().enumerate() {
                if !x.is_finite() || x.abs() > MAX_COORD_M {
                    return Err(scen_err(format!(
                        "{field}[{i}] = {x} must be finite with magnitude at most {MAX_COORD_M:e} m (got {v:?})"
                    )));
                }
            }
            Ok(())
        };
        finite3("bounds.min", self.bounds.min)?;
        finite3("bounds.max", self.bounds.max)?;
        finite3("start", self.start)?;
        finite3("target", self.target)?;
        for i in 0..3 {
            if self.bounds.max[i] <= self.bounds.min[i] {
                return Err(scen_err(format!(
                    "bounds: max[{i}] = {} must be greater than min[{i}] = {}",
                    self.bounds.max[i], self.bounds.min[i]
                )));
            }
        }
        if self.bounds.min[2] > 0.0 {
            return Err(scen_err(format!(
                "bounds.min[2] = {} must be at most 0 (the ground is at z = 0)",
                self.bounds.min[2]
            )));
        }
        if self.buildings.len() > MAX_BUILDINGS {
            return Err(scen_err(format!(
                "{} buildings: at most {MAX_BUILDINGS} are allowed",
                self.buildings.len()
            )));
        }
        let c = self.cruise_altitude_m;
        if !(c.is_finite() && c > 0.0 && c <= self.bounds.max[2] - DRONE_RADIUS_M) {
            return Err(scen_err(format!(
                "cruise_altitude = {c} must be in (0, {}] m (bounds.max[2] less the drone radius {DRONE_RADIUS_M} m)",
                self.bounds.max[2] - DRONE_RADIUS_M
            )));
        }
        for (k, b) in self.buildings.iter().enumerate() {
            let v = [b.x0, b.y0, b.x1, b.y1, b.height_m, b.base_m];
            if v.iter().any(|x| !x.is_finite() || x.abs() > MAX_COORD_M) {
                return Err(scen_err(format!(
                    "building[{k}] = {:?} (base {}): every value must be finite with magnitude at most {MAX_COORD_M:e} m",
                    &v[..5],
                    b.base_m
                )));
            }
            if !(b.x1 > b.x0 && b.y1 > b.y0) {
                return Err(scen_err(format!(
                    "building[{k}].footprint = [{}, {}, {}, {}]: needs x0 < x1 and y0 < y1 (a positive size)",
                    b.x0, b.y0, b.x1, b.y1
                )));
            }
            if b.height_m <= 0.0 {
                return Err(scen_err(format!(
                    "building[{k}].height = {} must be > 0 m",
                    b.height_m
                )));
            }
            if !(b.base_m >= 0.0 && b.base_m < b.height_m) {
                return Err(scen_err(format!(
                    "building[{k}].base = {} must be >= 0 m and below its height {} m",
                    b.base_m, b.height_m
                )));
            }
        }
        for (field, p) in [("start", self.start), ("target", self.target)] {
            if !self.bounds.contains(p) || p[2] < 0.0 {
                return Err(scen_err(format!(
                    "{field} = {p:?} is outside the bounds {:?} .. {:?}",
                    self.bounds.min, self.bounds.max
                )));
            }
            if let Some((k, b)) = self
                .buildings
                .iter()
                .enumerate()
                .find(|(_, b)| b.distance3(p) < DRONE_RADIUS_M)
            {
                let what = if b.polygon.is_some() {
                    "footprint bounding box"
                } else {
                    "footprint"
                };
                return Err(scen_err(format!(
                    "{field} = {p:?} is inside building[{k}] ({what} [{}, {}, {}, {}], height {}) or closer to it than the drone radius {DRONE_RADIUS_M} m",
                    b.x0, b.y0, b.x1, b.y1, b.height_m
                )));
            }
        }
        Ok(())
    }

    /// Footprints as rectangles.
    pub fn footprints(&self) -> impl Iterator<Item = Rect> + '_ {
        self.buildings.iter().map(|b| b.footprint())
    }

    /// Straight-line distance from start to target in the plane of flight, m (docs/scenarios.md's
    /// "straight line" column: 275.36 m for case1).
    pub fn straight_line_m(&self) -> f64 {
        (self.target[0] - self.start[0]).hypot(self.target[1] - self.start[1])
    }

    /// Parses a scenario from TOML text (docs/scenarios.md's format) and validates it.
    pub fn from_toml(text: &str) -> Result<Self> {
        if text.len() > MAX_TOML_BYTES {
            return Err(Error::Toml(format!(
                "the text has {} bytes; a scenario file may have at most {MAX_TOML_BYTES}",
                text.len()
            )));
        }
        let raw: RawScenario = toml::from_str(text).map_err(|e| Error::Toml(e.to_string()))?;
        let buildings = raw
            .building
            .iter()
            .map(|b| match &b.footprint {
                RawFootprint::Box(f) => Building {
                    base_m: b.base,
                    ..Building::new(f[0], f[1], f[2], f[3], b.height)
                },
                RawFootprint::Polygon(v) => Building::prism(v, b.base, b.height),
            })
            .collect();
        Scenario::new(
            raw.name,
            Bounds {
                min: raw.bounds.min,
                max: raw.bounds.max,
            },
            raw.start,
            raw.target,
            raw.cruise_altitude,
            buildings,
        )
    }

    /// Writes the scenario as TOML; `from_toml(to_toml())` gives it back exactly.
    pub fn to_toml(&self) -> String {
        let raw = RawScenario {
            name: self.name.clone(),
            bounds: RawBounds {
                min: self.bounds.min,
                max: self.bounds.max,
            },
            start: self.start,
            target: self.target,
            cruise_altitude: self.cruise_altitude_m,
            building: self
                .buildings
                .iter()
                .map(|b| RawBuilding {
                    footprint: match &b.polygon {
                        Some(v) => RawFootprint::Polygon(v.to_vec()),
                        None => RawFootprint::Box([b.x0, b.y0, b.x1, b.y1]),
                    },
                    height: b.height_m,
                    base: b.base_m,
                })
                .collect(),
            mission: Vec::new(),
        };
        toml::to_string(&raw).expect("a scenario always serialises")
    }
}

/// A turn of the plane anticlockwise by an angle about a centre (the math of
/// [`Scenario::turned`] and of the cities' `turn`). A multiple of 90 degrees is a quarter turn
/// with the exact (cos, sin) in {0, +-1}: each coordinate is then `centre +- (q - centre')`,
/// with no product, so boxes stay boxes and no rounding enters beyond the two subtractions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Turn {
    centre: [f64; 2],
    /// Quarter turns anticlockwise (0..4) when the angle is a multiple of 90 degrees.
    quarter: Option<u8>,
    cos: f64,
    sin: f64,
}

impl Turn {
    /// A turn by `degrees` (finite) about `centre`.
    pub(crate) fn new(degrees: f64, centre: [f64; 2]) -> Self {
        let q = degrees / 90.0;
        if q == q.trunc() {
            let k = q.rem_euclid(4.0) as u8;
            let (cos, sin) = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)][k as usize];
            Turn {
                centre,
                quarter: Some(k),
                cos,
                sin,
            }
        } else {
            let r = degrees.to_radians();
            Turn {
                centre,
                quarter: None,
                cos: r.cos(),
                sin: r.sin(),
            }
        }
    }

    /// The quarter turns (0..4) of a multiple of 90 degrees, `None` for any other angle.
    pub(crate) fn quarter(&self) -> Option<u8> {
        self.quarter
    }

    /// The point turned.
    pub(crate) fn point(&self, p: [f64; 2]) -> [f64; 2] {
        let [cx, cy] = self.centre;
        let (dx, dy) = (p[0] - cx, p[1] - cy);
        match self.quarter {
            Some(0) => p,
            Some(1) => [cx - dy, cy + dx],
            Some(2) => [cx - dx, cy - dy],
            Some(3) => [cx + dy, cy - dx],
            _ => [
                cx + (self.cos * dx - self.sin * dy),
                cy + (self.sin * dx + self.cos * dy),
            ],
        }
    }

    /// The building turned: a box stays a box under a quarter turn; otherwise its footprint
    /// becomes the polygon of its turned vertices (still anticlockwise, in the same order).
    pub(crate) fn building(&self, b: &Building) -> Building {
        match (&b.polygon, self.quarter) {
            (None, Some(_)) => {
                let (a, c) = (self.point([b.x0, b.y0]), self.point([b.x1, b.y1]));
                Building {
                    x0: a[0].min(c[0]),
                    y0: a[1].min(c[1]),
                    x1: a[0].max(c[0]),
                    y1: a[1].max(c[1]),
                    ..b.clone()
                }
            }
            _ => {
                let v: Vec<[f64; 2]> = b.vertices().into_iter().map(|p| self.point(p)).collect();
                Building::prism(&v, b.base_m, b.height_m)
            }
        }
    }

    /// The axis-aligned bounding box of the turned bounds rectangle (z unchanged).
    pub(crate) fn bounds(&self, b: &Bounds) -> Bounds {
        let corners = [
            [b.min[0], b.min[1]],
            [b.max[0], b.min[1]],
            [b.max[0], b.max[1]],
            [b.min[0], b.max[1]],
        ];
        let mut out = *b;
        for (i, c) in corners.into_iter().map(|c| self.point(c)).enumerate() {
            for k in 0..2 {
                out.min[k] = if i == 0 { c[k] } else { out.min[k].min(c[k]) };
                out.max[k] = if i == 0 { c[k] } else { out.max[k].max(c[k]) };
            }
        }
        out
    }

    /// The scenario turned, named `name` (validated again by [`Scenario::new`]).
    pub(crate) fn scenario(&self, s: &Scenario, name: String) -> Result<Scenario> {
        let p3 = |p: [f64; 3]| {
            let q = self.point([p[0], p[1]]);
            [q[0], q[1], p[2]]
        };
        let buildings = s.buildings.iter().map(|b| self.building(b)).collect();
        Scenario::new(
            name,
            self.bounds(&s.bounds),
            p3(s.start),
            p3(s.target),
            s.cruise_altitude_m,
            buildings,
        )
    }
}

/// The name of a scenario turned by `degrees`: a quarter turn folds into a trailing quarter
/// suffix (`x@turn90` turned by 90 is `x@turn180`, by 270 `x`); any other angle appends
/// `@turn<degrees>`.
fn turned_name(name: &str, quarter: Option<u8>, degrees: f64) -> String {
    let Some(k) = quarter else {
        return format!("{name}@turn{degrees}");
    };
    let (base, before) = match name.rsplit_once("@turn") {
        Some((b, "90")) => (b, 1),
        Some((b, "180")) => (b, 2),
        Some((b, "270")) => (b, 3),
        _ => (name, 0),
    };
    match (before + k) % 4 {
        0 => base.to_string(),
        k => format!("{base}@turn{}", 90 * u32::from(k)),
    }
}

impl Scenario {
    /// The centre of the bounds' x-y rectangle, m.
    pub fn centre(&self) -> [f64; 2] {
        [
            0.5 * (self.bounds.min[0] + self.bounds.max[0]),
            0.5 * (self.bounds.min[1] + self.bounds.max[1]),
        ]
    }

    /// The whole scenario (buildings, start, target) turned anticlockwise by `degrees` about
    /// [`Scenario::centre`]; the new bounds are the axis-aligned bounding box of the turned
    /// bounds rectangle (z unchanged). A multiple of 90 degrees (negative or beyond 360 too) is
    /// a quarter turn with exact (cos, sin): boxes stay boxes, polygons keep their vertex order.
    /// Any other angle turns boxes into polygon prisms. The name gets `@turn<degrees>`; quarter
    /// turns fold into one suffix of 90, 180 or 270 and a whole turn (0, 360, ...) returns the
    /// scenario unchanged, name included (docs/scenarios.md, "Turned and reversed scenarios").
    ///
    /// Four quarter turns give back the scenario bit for bit whenever every coordinate less the
    /// centre is exact in f64 (coordinates on a grid of 2^-k m, as the paper city's integers);
    /// otherwise the subtraction rounds (a turn is not one-to-one on all f64s) and the round
    /// trip is within a few ulps of the bounds' size.
    pub fn turned(&self, degrees: f64) -> Result<Scenario> {
        if !degrees.is_finite() {
            return Err(Error::Config(format!(
                "turned: degrees = {degrees} must be finite"
            )));
        }
        let turn = Turn::new(degrees, self.centre());
        if turn.quarter() == Some(0) {
            return Ok(self.clone());
        }
        turn.scenario(self, turned_name(&self.name, turn.quarter(), degrees))
    }

    /// The flight the other way: the new start is on the ground under the old target if the
    /// old start was on the ground (else at the old target), the new target at the old start's
    /// x-y at the cruise altitude. The name gets `@reversed` (or loses it), so that
    /// `s.reversed()?.reversed()? == s` for a ground start and a target at cruise altitude. A
    /// new start inside a building or outside the bounds is an [`Error::Scenario`].
    pub fn reversed(&self) -> Result<Scenario> {
        let [sx, sy, sz] = self.start;
        let [tx, ty, _] = self.target;
        let start = if sz == 0.0 {
            [tx, ty, 0.0]
        } else {
            self.target
        };
        let target = [sx, sy, self.cruise_altitude_m];
        let name = match self.name.strip_suffix("@reversed") {
            Some(base) => base.to_string(),
            None => format!("{}@reversed", self.name),
        };
        Scenario::new(
            name.clone(),
            self.bounds,
            start,
            target,
            self.cruise_altitude_m,
            self.buildings.clone(),
        )
        .map_err(|e| match e {
            Error::Scenario(m) => scen_err(format!("{name}: {m}")),
            e => e,
        })
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBounds {
    min: [f64; 3],
    max: [f64; 3],
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBuilding {
    footprint: RawFootprint,
    height: f64,
    #[serde(default, skip_serializing_if = "is_zero")]
    base: f64,
}

/// A box `[x0, y0, x1, y1]` or a polygon `[[x, y], ...]`.
#[derive(Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "a footprint: [x0, y0, x1, y1] (a box) or [[x, y], ...] (a polygon of at least 3 vertices)"
)]
enum RawFootprint {
    Box([f64; 4]),
    Polygon(Vec<[f64; 2]>),
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    #[serde(default = "default_name")]
    name: String,
    bounds: RawBounds,
    start: [f64; 3],
    target: [f64; 3],
    #[serde(default = "default_cruise")]
    cruise_altitude: f64,
    #[serde(default)]
    building: Vec<RawBuilding>,
    /// A fleet's missions (`[[mission]]` tables; docs/fleets.md): not part of the scenario
    /// itself, read by [`toml_missions`].
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    mission: Vec<RawMission>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMission {
    start: [f64; 3],
    target: [f64; 3],
}

/// The `[[mission]]` tables of a scenario file (docs/fleets.md): each `start` and `target`,
/// in order; empty when the file has none. The file must parse as a scenario.
pub fn toml_missions(text: &str) -> Result<Vec<([f64; 3], [f64; 3])>> {
    if text.len() > MAX_TOML_BYTES {
        return Err(Error::Toml(format!(
            "the text has {} bytes; a scenario file may have at most {MAX_TOML_BYTES}",
            text.len()
        )));
    }
    let raw: RawScenario = toml::from_str(text).map_err(|e| Error::Toml(e.to_string()))?;
    Ok(raw.mission.iter().map(|m| (m.start, m.target)).collect())
}

fn default_name() -> String {
    "custom".to_string()
}

fn default_cruise() -> f64 {
    5.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_cases() {
        let s = Scenario::builtin("case1").unwrap();
        assert_eq!(s.buildings.len(), 12);
        assert!(
            (s.straight_line_m() - 275.36).abs() < 0.005,
            "{}",
            s.straight_line_m()
        );
        let s2 = Scenario::builtin("paper-city/case2").unwrap();
        assert!(
            (s2.straight_line_m() - 318.64).abs() < 0.005,
            "{}",
            s2.straight_line_m()
        );
        assert!(
            Scenario::builtin("case3")
                .unwrap_err()
                .to_string()
                .contains("case1")
        );
    }
}
