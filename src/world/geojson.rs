//! Maps from outside (docs/real-cities.md): a GeoJSON FeatureCollection of Polygon and
//! MultiPolygon buildings, in longitude/latitude or in metres, read into prism buildings in a
//! local metric frame, and a scenario around them with a start and a target on the ground.
//!
//! Projection: longitude/latitude go to metres east and north of the origin by the local
//! equirectangular projection on a sphere of radius 6,371,008.8 m, `x = R cos(lat0) dlon`,
//! `y = R dlat` (radians); over a map 2 km across at 60 degrees north its scale error is below
//! 0.1% (`tan(lat0) dlat`). Interior rings (courtyards) are filled: only the outer ring is kept.
//! Height: the `height` property (a number or a string starting with one, "12 m"), else
//! `building:levels` x 3 m, else the stated default; the base from `min_height`, else
//! `building:min_level` x 3 m, else 0. A raised part with no height of its own whose base lies
//! at or above the default is one storey (3 m) tall.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::Value;

use super::scenario::{Bounds, Building, DRONE_RADIUS_M, MAX_BUILDINGS, MAX_COORD_M, Scenario};
use super::shortest_path::{
    LOAD_CHECK_CLEARANCE_M, Obstacles, offer_obstacles, reachable, withdraw_offer,
};
use crate::error::{Error, Result};
use std::sync::Arc;

/// Largest GeoJSON text, bytes.
pub const MAX_GEOJSON_BYTES: usize = 256 << 20;
/// Mean Earth radius, m.
pub const EARTH_RADIUS_M: f64 = 6_371_008.8;
/// Height of one storey, m (`building:levels`).
pub const LEVEL_HEIGHT_M: f64 = 3.0;

/// How to read a GeoJSON map (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct GeoJsonOptions {
    /// Coordinates are longitude/latitude (degrees) when true, metres when false.
    pub lonlat: bool,
    /// The origin of the metric frame: (lon, lat) in degrees for lon/lat input (default: the
    /// centre of the buildings' bounding box), an offset in metres subtracted otherwise (default
    /// none).
    pub origin: Option<[f64; 2]>,
    /// The property read as the height, m.
    pub height_property: String,
    /// Height of a building with neither height nor levels, m.
    pub default_height_m: f64,
    /// Skip (true) or refuse (false) a feature whose footprint is invalid.
    pub skip_invalid: bool,
}

impl Default for GeoJsonOptions {
    fn default() -> Self {
        GeoJsonOptions {
            lonlat: true,
            origin: None,
            height_property: "height".into(),
            default_height_m: 10.0,
            skip_invalid: false,
        }
    }
}

/// What a read found, beside the buildings.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ImportInfo {
    /// The origin used ((lon, lat) degrees, or the metre offset).
    pub origin: [f64; 2],
    pub features: usize,
    /// Interior rings filled.
    pub courtyards: usize,
    /// Buildings whose height came from the height property, from levels, from the default.
    pub from_height: usize,
    pub from_levels: usize,
    pub from_default: usize,
    /// Features skipped (not polygons, or invalid with `skip_invalid`), with the reason.
    pub skipped: Vec<String>,
}

fn err(msg: impl Into<String>) -> Error {
    Error::Scenario(msg.into())
}

/// A number from a property: a JSON number, or a string starting with one ("12", "12.5 m").
fn number(v: Option<&Value>) -> Option<f64> {
    match v? {
        Value::Number(n) => n.as_f64(),
        Value::String(s) => {
            let t: String = s
                .trim()
                .chars()
                .take_while(|c| c.is_ascii_digit() || *c == '.' || *c == '-')
                .collect();
            t.parse::<f64>().ok()
        }
        _ => None,
    }
    .filter(|x| x.is_finite())
}

fn ring(v: &Value, what: &str) -> Result<Vec<[f64; 2]>> {
    let pts = v.as_array().ok_or_else(|| {
        err(format!(
            "{what}: a ring must be an array of [x, y] positions"
        ))
    })?;
    if pts.len() > super::polygon::MAX_FOOTPRINT_VERTICES + 1 {
        return Err(err(format!(
            "{what}: {} positions; at most {} are allowed",
            pts.len(),
            super::polygon::MAX_FOOTPRINT_VERTICES
        )));
    }
    pts.iter()
        .enumerate()
        .map(|(i, p)| {
            let a = p.as_array().filter(|a| a.len() >= 2);
            let x = a.and_then(|a| a[0].as_f64());
            let y = a.and_then(|a| a[1].as_f64());
            match (x, y) {
                (Some(x), Some(y)) if x.is_finite() && y.is_finite() => Ok([x, y]),
                _ => Err(err(format!("{what}: position {i} must be [x, y] numbers"))),
            }
        })
        .collect()
}

/// Reads the buildings of a GeoJSON FeatureCollection (see the module docs).
pub fn buildings_from_geojson(
    text: &str,
    opts: &GeoJsonOptions,
) -> Result<(Vec<Building>, ImportInfo)> {
    if text.len() > MAX_GEOJSON_BYTES {
        return Err(err(format!(
            "the GeoJSON text has {} bytes; at most {MAX_GEOJSON_BYTES} are allowed",
            text.len()
        )));
    }
    if !(opts.default_height_m.is_finite()
        && opts.default_height_m > 0.0
        && opts.default_height_m <= MAX_COORD_M)
    {
        return Err(Error::Config(format!(
            "default_height = {} must be a finite number > 0 m",
            opts.default_height_m
        )));
    }
    let doc: Value =
        serde_json::from_str(text).map_err(|e| err(format!("not valid GeoJSON (JSON): {e}")))?;
    let features = match doc.get("type").and_then(Value::as_str) {
        Some("FeatureCollection") => doc
            .get("features")
            .and_then(Value::as_array)
            .ok_or_else(|| err("a FeatureCollection needs a \"features\" array"))?
            .clone(),
        Some("Feature") => vec![doc.clone()],
        other => {
            return Err(err(format!(
                "GeoJSON type {other:?}: a FeatureCollection (or one Feature) of Polygon / MultiPolygon buildings is expected"
            )));
        }
    };
    let mut info = ImportInfo {
        features: features.len(),
        ..Default::default()
    };
    // (rings in input coordinates, height, base, feature index)
    let mut raw: Vec<(Vec<[f64; 2]>, f64, f64, usize)> = Vec::new();
    for (fi, f) in features.iter().enumerate() {
        let what = format!("feature[{fi}]");
        let Some(g) = f.get("geometry").filter(|g| !g.is_null()) else {
            info.skipped.push(format!("{what}: no geometry"));
            continue;
        };
        let props = f.get("properties");
        let prop = |k: &str| props.and_then(|p| p.get(k));
        let (height, src) = if let Some(h) = number(prop(&opts.height_property)) {
            (h, 0)
        } else if let Some(l) = number(prop("building:levels")) {
            (l * LEVEL_HEIGHT_M, 1)
        } else {
            (opts.default_height_m, 2)
        };
        let base = number(prop("min_height"))
            .or_else(|| number(prop("building:min_level")).map(|l| l * LEVEL_HEIGHT_M))
            .unwrap_or(0.0);
        // a raised part (an overhang, a bridge) with no height of its own: one storey
        let height = if src == 2 && base >= height {
            base + LEVEL_HEIGHT_M
        } else {
            height
        };
        let coords = g.get("coordinates");
        let polys: Vec<&Value> = match (g.get("type").and_then(Value::as_str), coords) {
            (Some("Polygon"), Some(c)) => vec![c],
            (Some("MultiPolygon"), Some(Value::Array(ps))) => ps.iter().collect(),
            (t, _) => {
                info.skipped.push(format!(
                    "{what}: geometry {t:?} is not a Polygon or MultiPolygon"
                ));
                continue;
            }
        };
        for (pi, p) in polys.into_iter().enumerate() {
            let rings = p
                .as_array()
                .ok_or_else(|| err(format!("{what}: polygon {pi} must be an array of rings")))?;
            let Some(outer) = rings.first() else {
                info.skipped
                    .push(format!("{what}: polygon {pi} has no ring"));
                continue;
            };
            info.courtyards += rings.len() - 1;
            raw.push((ring(outer, &what)?, height, base, fi));
            match src {
                0 => info.from_height += 1,
                1 => info.from_levels += 1,
                _ => info.from_default += 1,
            }
            if raw.len() > MAX_BUILDINGS {
                return Err(err(format!(
                    "more than {MAX_BUILDINGS} buildings: at most {MAX_BUILDINGS} are allowed"
                )));
            }
        }
    }
    if opts.lonlat {
        for (r, _, _, fi) in &raw {
            if let Some(p) = r.iter().find(|p| p[0].abs() > 180.0 || p[1].abs() > 90.0) {
                return Err(err(format!(
                    "feature[{fi}]: position {p:?} is not a longitude/latitude (pass lonlat=False for metres)"
                )));
            }
        }
    }
    // the metric frame
    let origin = match opts.origin {
        Some(o) => o,
        None if opts.lonlat => {
            let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for (r, ..) in &raw {
                for p in r {
                    for i in 0..2 {
                        lo[i] = lo[i].min(p[i]);
                        hi[i] = hi[i].max(p[i]);
                    }
                }
            }
            if raw.is_empty() {
                [0.0, 0.0]
            } else {
                [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0]
            }
        }
        None => [0.0, 0.0],
    };
    if !(origin[0].is_finite() && origin[1].is_finite())
        || (opts.lonlat && (origin[0].abs() > 180.0 || origin[1].abs() >= 89.0))
    {
        return Err(Error::Config(format!(
            "origin = {origin:?} must be finite (a longitude in [-180, 180] and a latitude within 89 degrees of the equator for lon/lat maps)"
        )));
    }
    info.origin = origin;
    let (kx, ky) = if opts.lonlat {
        let k = EARTH_RADIUS_M * std::f64::consts::PI / 180.0;
        (k * origin[1].to_radians().cos(), k)
    } else {
        (1.0, 1.0)
    };
    let mut buildings = Vec::with_capacity(raw.len());
    for (r, h, base, fi) in raw {
        let v: Vec<[f64; 2]> = r
            .iter()
            .map(|p| [(p[0] - origin[0]) * kx, (p[1] - origin[1]) * ky])
            .collect();
        let check = super::polygon::normalize_footprint(&v, MAX_COORD_M)
            .map_err(|e| format!("feature[{fi}].footprint {e}"));
        let check = check.and_then(|v| {
            if !(h.is_finite() && h > 0.0 && h <= MAX_COORD_M) {
                Err(format!("feature[{fi}]: height {h} must be > 0 m"))
            } else if !(base >= 0.0 && base < h) {
                Err(format!(
                    "feature[{fi}]: base {base} must be >= 0 m and below its height {h} m"
                ))
            } else {
                Ok(v)
            }
        });
        match check {
            Ok(v) => buildings.push(Building::prism(&v, base, h)),
            Err(e) if opts.skip_invalid => info.skipped.push(e),
            Err(e) => return Err(err(e)),
        }
    }
    Ok((buildings, info))
}

/// Where to fly among imported buildings.
#[derive(Debug, Clone, PartialEq)]
pub struct SiteOptions {
    pub name: String,
    /// Free ground around the buildings' bounding box, m.
    pub margin_m: f64,
    /// The flight ceiling, m (the bounds' top).
    pub ceiling_m: f64,
    pub cruise_altitude_m: f64,
    /// Start and target (m, local frame); picked when `None`.
    pub start: Option<[f64; 3]>,
    pub target: Option<[f64; 3]>,
    /// Seed of the pick.
    pub seed: u64,
    /// A picked start or target lies at least this far from every footprint, m.
    pub pick_clearance_m: f64,
}

impl Default for SiteOptions {
    fn default() -> Self {
        SiteOptions {
            name: "imported".into(),
            margin_m: 20.0,
            ceiling_m: 12.0,
            cruise_altitude_m: 5.0,
            start: None,
            target: None,
            seed: 0,
            pick_clearance_m: 3.0,
        }
    }
}

/// A fleet's missions kept in a GeoJSON file (docs/fleets.md): the top-level member
/// `"missions": [{"start": [x, y, z], "target": [x, y, z]}, ...]` (a foreign member, which
/// RFC 7946 allows beside `features`), in the scenario's local metres, in order. Every entry
/// is checked: an object with exactly those two keys, each three finite numbers.
pub fn geojson_missions(text: &str) -> Result<Vec<([f64; 3], [f64; 3])>> {
    if text.len() > MAX_GEOJSON_BYTES {
        return Err(err(format!(
            "the GeoJSON text has {} bytes; at most {MAX_GEOJSON_BYTES} are allowed",
            text.len()
        )));
    }
    let doc: Value =
        serde_json::from_str(text).map_err(|e| err(format!("not valid GeoJSON (JSON): {e}")))?;
    let Some(list) = doc.get("missions") else {
        return Err(err(
            "the GeoJSON has no \"missions\" member; a fleet's missions are \"missions\": \
             [{\"start\": [x, y, z], \"target\": [x, y, z]}, ...] beside \"features\"",
        ));
    };
    let Some(list) = list.as_array() else {
        return Err(err(
            "\"missions\" must be a list of {\"start\": [x, y, z], \"target\": [x, y, z]}",
        ));
    };
    let point = |v: Option<&Value>, what: String| -> Result<[f64; 3]> {
        let xs: Option<Vec<f64>> = v
            .and_then(Value::as_array)
            .map(|a| a.iter().filter_map(Value::as_f64).collect());
        match xs {
            Some(x) if x.len() == 3 && v.and_then(Value::as_array).map(Vec::len) == Some(3) => {
                if x.iter().all(|c| c.is_finite() && c.abs() <= MAX_COORD_M) {
                    Ok([x[0], x[1], x[2]])
                } else {
                    Err(err(format!(
                        "{what} = {x:?}: every coordinate must be finite, at most {MAX_COORD_M:e} m"
                    )))
                }
            }
            _ => Err(err(format!(
                "{what} must be three numbers [x, y, z] (m), got {}",
                v.map_or("nothing".to_string(), |v| v.to_string())
            ))),
        }
    };
    list.iter()
        .enumerate()
        .map(|(i, m)| {
            let Some(obj) = m.as_object() else {
                return Err(err(format!(
                    "missions[{i}] must be {{\"start\": [x, y, z], \"target\": [x, y, z]}}"
                )));
            };
            if let Some(k) = obj.keys().find(|k| *k != "start" && *k != "target") {
                return Err(err(format!(
                    "missions[{i}] has an unknown key {k:?}; allowed: \"start\", \"target\""
                )));
            }
            Ok((
                point(obj.get("start"), format!("missions[{i}].start"))?,
                point(obj.get("target"), format!("missions[{i}].target"))?,
            ))
        })
        .collect()
}

/// A scenario around `buildings`: bounds of their box plus the margin up to the ceiling, and a
/// start and a target as given or picked on the ground (see [`pick_ground_points`]).
pub fn site_scenario(buildings: Vec<Building>, o: &SiteOptions) -> Result<Scenario> {
    if buildings.is_empty() {
        return Err(err("the map has no buildings"));
    }
    // the limits first: the pick below would otherwise read them as no start and target found
    super::scenario::check_counts(&buildings)?;
    if !(o.margin_m.is_finite() && o.margin_m >= 0.0) {
        return Err(Error::Config(format!(
            "margin = {} must be a finite number >= 0 m",
            o.margin_m
        )));
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for b in &buildings {
        lo = [lo[0].min(b.x0), lo[1].min(b.y0)];
        hi = [hi[0].max(b.x1), hi[1].max(b.y1)];
    }
    let bounds = Bounds {
        min: [lo[0] - o.margin_m, lo[1] - o.margin_m, 0.0],
        max: [hi[0] + o.margin_m, hi[1] + o.margin_m, o.ceiling_m],
    };
    let (start, target) = match (o.start, o.target) {
        (Some(s), Some(t)) => (s, t),
        _ => {
            let probe = Scenario::new(
                o.name.clone(),
                bounds,
                [bounds.min[0], bounds.min[1], 0.0],
                [bounds.min[0], bounds.min[1], 0.0],
                o.cruise_altitude_m,
                Vec::new(),
            )?;
            let (s, t) = pick_ground_points(
                &buildings,
                &probe,
                o.seed,
                o.pick_clearance_m,
                o.start,
                o.target,
            )?;
            (s, t)
        }
    };
    Scenario::new(
        o.name.clone(),
        bounds,
        start,
        target,
        o.cruise_altitude_m,
        buildings,
    )
}

/// A start on the ground and a target at the cruise altitude, each at least `clearance_m`
/// from every footprint and inside the bounds by as much, at least half the bounds' diagonal
/// apart, connected by the exact shortest path under a 2 m clearance; drawn from ChaCha8 of
/// `seed` (the same seed, the same points). A given end is kept.
pub fn pick_ground_points(
    buildings: &[Building],
    frame: &Scenario,
    seed: u64,
    clearance_m: f64,
    start: Option<[f64; 3]>,
    target: Option<[f64; 3]>,
) -> Result<([f64; 3], [f64; 3])> {
    withdraw_offer();
    let b = frame.bounds;
    let c = clearance_m.max(DRONE_RADIUS_M);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let diag = (b.max[0] - b.min[0]).hypot(b.max[1] - b.min[1]);
    let clear = |p: [f64; 2]| {
        buildings.iter().all(|bd| {
            let r = bd.footprint();
            (r.distance(p) >= c) || bd.distance2(p) >= c
        })
    };
    let draw = |rng: &mut ChaCha8Rng| -> Option<[f64; 2]> {
        for _ in 0..2000 {
            let p = [
                rng.random_range(b.min[0] + c..b.max[0] - c),
                rng.random_range(b.min[1] + c..b.max[1] - c),
            ];
            if clear(p) {
                return Some(p);
            }
        }
        None
    };
    let mut obstacles: Option<Arc<Obstacles>> = None;
    for _ in 0..64 {
        let s = match start {
            Some(s) => s,
            None => match draw(&mut rng) {
                Some(p) => [p[0], p[1], 0.0],
                None => break,
            },
        };
        let t = match target {
            Some(t) => t,
            None => match draw(&mut rng) {
                Some(p) => [p[0], p[1], frame.cruise_altitude_m],
                None => break,
            },
        };
        if (t[0] - s[0]).hypot(t[1] - s[1]) < 0.5 * diag && (start.is_none() || target.is_none()) {
            continue;
        }
        let Ok(sc) = Scenario::new(
            frame.name.clone(),
            b,
            s,
            t,
            frame.cruise_altitude_m,
            buildings.to_vec(),
        ) else {
            continue;
        };
        // the obstacles depend on the map, not on the ends: built once for every draw
        if obstacles.is_none() {
            obstacles = Obstacles::new(&sc, LOAD_CHECK_CLEARANCE_M)
                .ok()
                .map(Arc::new);
        }
        let Some(obs) = &obstacles else { break };
        if reachable(obs, [s[0], s[1]], [t[0], t[1]]) {
            // the first optimum or plan on the loaded map takes them over
            offer_obstacles(sc, LOAD_CHECK_CLEARANCE_M, obs.clone());
            return Ok((s, t));
        }
    }
    Err(err(format!(
        "found no start and target on the ground clear of the buildings by {c} m and connected under a 2 m clearance; give them"
    )))
}
