//! Procedural cities: a seeded grid of blocks and streets with a box building on most blocks,
//! a start on the ground in a street on the west side and a target at cruise altitude on the
//! east side, reachable under a 2 m clearance (checked with the exact planner).
//!
//! Two options break the "fly east between boxes" pattern (docs/scenarios.md, "Procedural
//! cities"), each drawing its random numbers only when it is on, so that the defaults give the
//! cities they always gave, bit for bit:
//!
//! - `shapes` (a probability): a block's building gets one of [`SHAPE_KINDS`] instead of the
//!   box: the lot's rectangle rotated by up to +-35 degrees and shrunk to fit, an L (a corner of
//!   35-65 % cut away), a T, a U, a courtyard (a ring of 2.5-4 m wings open by a 4-8 m gap: a
//!   dead-end pocket under the 2 m clearance) or a row of 2-5 houses along the long side with
//!   1.5-4 m gaps (too narrow for the clearance). Every footprint lies in the block after the
//!   setback, so the streets are as open as without it; lots under 8 m keep the box.
//! - `turn` (degrees): the city, generated in its local frame as before, turned about its
//!   centre by an angle drawn in [-turn, turn] (the math of [`Scenario::turned`]); the bounds
//!   are the bounding box of the turned city rectangle.
//!
//! Random numbers come from ChaCha8 seeded with the seed alone, so a seed gives the same city
//! on every machine and with every rand version.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::scenario::{Bounds, Building, Scenario, Turn};
use super::shortest_path::{
    LOAD_CHECK_CLEARANCE_M, Obstacles, offer_obstacles, reachable, withdraw_offer,
};
use crate::error::{Error, Result};
use std::sync::Arc;

/// Most blocks a procedural city may have: a city of 10 km x 10 km at the default block and
/// street sizes (357 x 357 blocks at the smallest). Each may hold a building (and a scenario at
/// most `MAX_BUILDINGS`); the lazy search checks every city for a path (docs/scale.md).
pub const MAX_CITY_BLOCKS: usize = 131_072;

/// Parameters of a procedural city. Every length is in metres.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CityParams {
    /// Extent of the city along x, m (360).
    pub size_x_m: f64,
    /// Extent along y, m (200).
    pub size_y_m: f64,
    /// Block side, drawn uniformly in [min, max], m (20 .. 45).
    pub block_min_m: f64,
    pub block_max_m: f64,
    /// Street width, drawn uniformly in [min, max], m (8 .. 16).
    pub street_min_m: f64,
    pub street_max_m: f64,
    /// Probability that a block holds a building (0.7).
    pub density: f64,
    /// Building height, drawn uniformly in [min, max], m (15 .. 60).
    pub height_min_m: f64,
    pub height_max_m: f64,
    /// Ceiling of the flight volume, m (12).
    pub ceiling_m: f64,
    /// Cruise altitude and target altitude, m (5).
    pub cruise_altitude_m: f64,
    /// Largest setback of a building from each side of its block, drawn uniformly in
    /// [0, setback], m (3): large setbacks leave irregular open space between smaller buildings,
    /// as in the paper city.
    pub setback_max_m: f64,
    /// Probability that the east-west street beside a block is closed by a wall across it (a
    /// face square to the west-east target line), making dead ends (0: none). Cities whose
    /// target the walls cut off are redrawn.
    pub walls: f64,
    /// Largest turn of the whole city about its centre, degrees in [0, 180]: the angle is drawn
    /// uniformly in [-turn, turn] (180: any direction of the start-to-target line); the bounds
    /// are the bounding box of the turned city rectangle (0: not turned). This and `shapes` are
    /// left out of the serde form, so that the env snapshots of cities without them keep their
    /// bytes; a snapshot stores them beside it (`SourceSnapshot::RandomVaried`).
    #[serde(skip)]
    pub turn_deg: f64,
    /// Probability that a block's building has a footprint other than a box (0: none): a
    /// rectangle rotated by up to 35 degrees, an L, T or U, a courtyard or a row of houses.
    #[serde(skip)]
    pub shapes: f64,
}

impl Default for CityParams {
    fn default() -> Self {
        CityParams {
            size_x_m: 360.0,
            size_y_m: 200.0,
            block_min_m: 20.0,
            block_max_m: 45.0,
            street_min_m: 8.0,
            street_max_m: 16.0,
            density: 0.7,
            height_min_m: 15.0,
            height_max_m: 60.0,
            ceiling_m: 12.0,
            cruise_altitude_m: 5.0,
            setback_max_m: 3.0,
            walls: 0.0,
            turn_deg: 0.0,
            shapes: 0.0,
        }
    }
}

impl CityParams {
    /// Checks ranges: positive sizes, min <= max, streets wide enough for a 2 m clearance.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(Error::Config(m));
        for (name, v) in [
            ("size_x", self.size_x_m),
            ("size_y", self.size_y_m),
            ("block_min", self.block_min_m),
            ("block_max", self.block_max_m),
            ("street_min", self.street_min_m),
            ("street_max", self.street_max_m),
            ("height_min", self.height_min_m),
            ("height_max", self.height_max_m),
            ("ceiling", self.ceiling_m),
            ("cruise_altitude", self.cruise_altitude_m),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 1.0e5) {
                return bad(format!(
                    "{name} = {v} must be finite, > 0 and at most 1e5 m"
                ));
            }
        }
        if self.block_min_m > self.block_max_m
            || self.street_min_m > self.street_max_m
            || self.height_min_m > self.height_max_m
        {
            return bad("each *_min must be at most its *_max".into());
        }
        if self.street_min_m < 6.0 {
            return bad(format!(
                "street_min = {} must be at least 6 m (a 2 m clearance on each side plus the drone)",
                self.street_min_m
            ));
        }
        if !(0.0..=1.0).contains(&self.density) {
            return bad(format!("density = {} must be in [0, 1]", self.density));
        }
        if self.cruise_altitude_m >= self.ceiling_m {
            return bad(format!(
                "cruise_altitude = {} must be below the ceiling {}",
                self.cruise_altitude_m, self.ceiling_m
            ));
        }
        if self.size_x_m < 2.0 * (self.block_max_m + self.street_max_m)
            || self.size_y_m < 2.0 * (self.block_max_m + self.street_max_m)
        {
            return bad("size_x and size_y must hold at least two blocks and streets".into());
        }
        // refused before anything is built: the blocks the smallest block and street allow (a
        // 1e5 m city of 1 mm blocks once made 3e8 buildings, and the exact planner's check
        // grows faster than the square of the buildings: about 4 s at 2,000)
        let blocks = self.max_blocks();
        if blocks > MAX_CITY_BLOCKS as f64 {
            return bad(format!(
                "these sizes allow up to {blocks:.0} blocks; at most {MAX_CITY_BLOCKS} are allowed (a larger \
                 block_min or street_min, or a smaller size_x / size_y)"
            ));
        }
        if !(0.0..=1.0).contains(&self.walls) {
            return bad(format!(
                "walls = {} must be a probability in [0, 1]",
                self.walls
            ));
        }
        if !(0.0..=180.0).contains(&self.turn_deg) {
            return bad(format!(
                "turn = {} must be in [0, 180] degrees",
                self.turn_deg
            ));
        }
        if !(0.0..=1.0).contains(&self.shapes) {
            return bad(format!(
                "shapes = {} must be a probability in [0, 1]",
                self.shapes
            ));
        }
        if !(self.setback_max_m.is_finite()
            && self.setback_max_m >= 0.0
            && 2.0 * self.setback_max_m < self.block_min_m)
        {
            return bad(format!(
                "setback = {} must be >= 0 m and less than half of block_min ({} m)",
                self.setback_max_m, self.block_min_m
            ));
        }
        Ok(())
    }

    /// The most blocks the sizes allow: per axis, the size over the smallest block plus street.
    pub fn max_blocks(&self) -> f64 {
        let per_axis = |size: f64| (size / (self.block_min_m + self.street_min_m)).floor() + 1.0;
        per_axis(self.size_x_m) * per_axis(self.size_y_m)
    }
}

/// Cuts `[0, size]` into alternating street / block intervals, starting and ending with a
/// street. Returns the blocks and the street centre lines.
fn cut(rng: &mut ChaCha8Rng, size: f64, p: &CityParams) -> (Vec<(f64, f64)>, Vec<f64>) {
    let mut blocks = Vec::new();
    let mut streets = Vec::new();
    let mut x = 0.0;
    loop {
        let w = rng.random_range(p.street_min_m..=p.street_max_m);
        streets.push(x + w / 2.0);
        x += w;
        let b = rng.random_range(p.block_min_m..=p.block_max_m);
        if x + b + p.street_min_m > size {
            // close with one street filling what is left
            if let Some(last) = streets.last_mut()
                && size - (x - w) < 2.0 * w
            {
                *last = (x - w + size) / 2.0;
            }
            break;
        }
        blocks.push((x, x + b));
        x += b;
    }
    (blocks, streets)
}

/// The footprint kinds of [`CityParams::shapes`], in the order they are drawn.
pub const SHAPE_KINDS: [&str; 6] = ["rotated", "L", "T", "U", "courtyard", "row"];

/// Below this lot side (m) a shaped building falls back to the box: the shapes' arms and walls
/// would be thinner than a few metres.
const MIN_SHAPED_LOT_M: f64 = 8.0;

/// The building(s) of a shaped lot `[x0, y0, x1, y1]` (inside the block after the setback), of
/// height `h`: one of [`SHAPE_KINDS`] drawn uniformly, every footprint inside the lot,
/// anticlockwise and simple.
fn shaped(rng: &mut ChaCha8Rng, lot: [f64; 4], h: f64, out: &mut Vec<Building>) {
    let [ax, ay, bx, by] = lot;
    let (w, d) = (bx - ax, by - ay);
    if w.min(d) < MIN_SHAPED_LOT_M {
        out.push(Building::new(ax, ay, bx, by, h));
        return;
    }
    let kind = rng.random_range(0..SHAPE_KINDS.len());
    // L, T, U and courtyard: drawn in a local frame [0, lw] x [0, lh], then turned by k quarter
    // turns into the lot, so that the cut corner, the bar or the opening faces any side
    let k = rng.random_range(0..4u8);
    let (lw, lh) = if k % 2 == 0 { (w, d) } else { (d, w) };
    let place = |q: [f64; 2]| -> [f64; 2] {
        let p = match k {
            0 => [ax + q[0], ay + q[1]],
            1 => [bx - q[1], ay + q[0]],
            2 => [bx - q[0], by - q[1]],
            _ => [ax + q[1], by - q[0]],
        };
        // bx - (bx - ax) may miss ax by an ulp
        [p[0].clamp(ax, bx), p[1].clamp(ay, by)]
    };
    let prism =
        |v: &[[f64; 2]]| Building::prism(&v.iter().map(|&q| place(q)).collect::<Vec<_>>(), 0.0, h);
    let mut u = |lo: f64, hi: f64| rng.random_range(lo..=hi);
    match SHAPE_KINDS[kind] {
        "rotated" => {
            // the lot's rectangle turned by up to +-35 degrees about the lot's centre and shrunk
            // until its bounding box fits the lot
            let t = u(-35.0f64, 35.0).to_radians();
            let (c, s) = (t.cos(), t.sin());
            let fit = (w / (w * c + d * s.abs())).min(d / (w * s.abs() + d * c)) * 0.999;
            let (hw, hd) = (0.5 * fit * w, 0.5 * fit * d);
            let (mx, my) = (0.5 * (ax + bx), 0.5 * (ay + by));
            let v: Vec<[f64; 2]> = [[-hw, -hd], [hw, -hd], [hw, hd], [-hw, hd]]
                .iter()
                .map(|q| [mx + (c * q[0] - s * q[1]), my + (s * q[0] + c * q[1])])
                .collect();
            out.push(Building::prism(&v, 0.0, h));
        }
        "L" => {
            let (cx, cy) = (lw * u(0.35, 0.65), lh * u(0.35, 0.65));
            out.push(prism(&[
                [0.0, 0.0],
                [lw, 0.0],
                [lw, cy],
                [cx, cy],
                [cx, lh],
                [0.0, lh],
            ]));
        }
        "T" => {
            let bar = lh * u(0.45, 0.7);
            let stem = lw * u(0.3, 0.5);
            let (a0, a1) = (0.5 * (lw - stem), 0.5 * (lw + stem));
            out.push(prism(&[
                [a0, 0.0],
                [a1, 0.0],
                [a1, bar],
                [lw, bar],
                [lw, lh],
                [0.0, lh],
                [0.0, bar],
                [a0, bar],
            ]));
        }
        "U" => {
            let base = lh * u(0.3, 0.6);
            let gap = lw * u(0.3, 0.5);
            let (a0, a1) = (0.5 * (lw - gap), 0.5 * (lw + gap));
            out.push(prism(&[
                [0.0, 0.0],
                [lw, 0.0],
                [lw, lh],
                [a1, lh],
                [a1, base],
                [a0, base],
                [a0, lh],
                [0.0, lh],
            ]));
        }
        "courtyard" => {
            // a ring of wings of thickness t round a yard, open by a narrow gap g (4-8 m: a
            // dead-end pocket under the 2 m clearance); too small a lot gets the box
            let (t, g) = (u(2.5, 4.0), u(4.0, 8.0));
            if lw - 2.0 * t < g + 2.0 || lh - 2.0 * t < 4.0 {
                out.push(Building::new(ax, ay, bx, by, h));
                return;
            }
            let (g0, g1) = (0.5 * (lw - g), 0.5 * (lw + g));
            out.push(prism(&[
                [0.0, 0.0],
                [lw, 0.0],
                [lw, lh],
                [g1, lh],
                [g1, lh - t],
                [lw - t, lh - t],
                [lw - t, t],
                [t, t],
                [t, lh - t],
                [g0, lh - t],
                [g0, lh],
                [0.0, lh],
            ]));
        }
        _ => {
            // a row of 2-5 houses along the lot's long side, gaps of 1.5-4 m between them (too
            // narrow for the 2 m clearance), each house at least 4 m long
            let along_x = w >= d;
            let (long, short) = if along_x { (w, d) } else { (d, w) };
            let mut n = rng.random_range(2..=5usize);
            let gaps: Vec<f64> = (0..4).map(|_| rng.random_range(1.5..=4.0)).collect();
            let depth = short * rng.random_range(0.5..=1.0);
            let far = rng.random_bool(0.5);
            let house = |n: usize| (long - gaps[..n - 1].iter().sum::<f64>()) / n as f64;
            while n > 2 && house(n) < 4.0 {
                n -= 1;
            }
            if house(n) < 4.0 {
                out.push(Building::new(ax, ay, bx, by, h));
                return;
            }
            let len = house(n);
            let mut at = 0.0;
            for i in 0..n {
                let (s0, s1) = (at, if i + 1 == n { long } else { at + len });
                let (c0, c1) = if far {
                    (short - depth, short)
                } else {
                    (0.0, depth)
                };
                out.push(if along_x {
                    Building::new(ax + s0, ay + c0, (ax + s1).min(bx), (ay + c1).min(by), h)
                } else {
                    Building::new(ax + c0, ay + s0, (ax + c1).min(bx), (ay + s1).min(by), h)
                });
                at = s1 + gaps.get(i).copied().unwrap_or(0.0);
            }
        }
    }
}

/// A seeded procedural city (see the module docs). The same seed and parameters give the same
/// scenario on every machine.
pub fn random_city(seed: u64, p: &CityParams) -> Result<Scenario> {
    p.validate()?;
    withdraw_offer();
    for attempt in 0..64u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ attempt.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let (bx, sx) = cut(&mut rng, p.size_x_m, p);
        let (by, sy) = cut(&mut rng, p.size_y_m, p);
        let mut buildings = Vec::new();
        for &(x0, x1) in &bx {
            for &(y0, y1) in &by {
                if rng.random_bool(p.density) {
                    let s = [0, 1, 2, 3].map(|_| rng.random_range(0.0..=p.setback_max_m));
                    let h = rng.random_range(p.height_min_m..=p.height_max_m);
                    let lot = [x0 + s[0], y0 + s[1], x1 - s[2], y1 - s[3]];
                    // drawn only when asked, so that cities of boxes stay what they were
                    if p.shapes > 0.0 && rng.random_bool(p.shapes) {
                        shaped(&mut rng, lot, h, &mut buildings);
                    } else {
                        buildings.push(Building::new(lot[0], lot[1], lot[2], lot[3], h));
                    }
                }
            }
        }
        // walls across the east-west streets, at a block's middle (drawn only when asked, so
        // that cities without walls stay what they were)
        if p.walls > 0.0 {
            for &(x0, x1) in &bx {
                for w in by.windows(2) {
                    if rng.random_bool(p.walls) {
                        let xm = 0.5 * (x0 + x1);
                        let h = rng.random_range(p.height_min_m..=p.height_max_m);
                        buildings.push(Building::new(xm - 1.5, w[0].1, xm + 1.5, w[1].0, h));
                    }
                }
            }
        }
        // start at a street crossing in the western third, target in the eastern third
        let west: Vec<f64> = sx
            .iter()
            .copied()
            .filter(|&x| x < p.size_x_m / 3.0)
            .collect();
        let east: Vec<f64> = sx
            .iter()
            .copied()
            .filter(|&x| x > 2.0 * p.size_x_m / 3.0)
            .collect();
        if west.is_empty() || east.is_empty() || sy.is_empty() {
            continue;
        }
        let pick = |rng: &mut ChaCha8Rng, v: &[f64]| v[rng.random_range(0..v.len())];
        let start = [pick(&mut rng, &west), pick(&mut rng, &sy), 0.0];
        let target = [
            pick(&mut rng, &east),
            pick(&mut rng, &sy),
            p.cruise_altitude_m,
        ];
        let scenario = Scenario::new(
            format!("random/{seed}"),
            Bounds {
                min: [0.0, 0.0, 0.0],
                max: [p.size_x_m, p.size_y_m, p.ceiling_m],
            },
            start,
            target,
            p.cruise_altitude_m,
            buildings,
        );
        let Ok(mut scenario) = scenario else { continue };
        // the whole city turned about its centre (drawn only when asked)
        if p.turn_deg > 0.0 {
            let deg = rng.random_range(-p.turn_deg..=p.turn_deg);
            let turn = Turn::new(deg, scenario.centre());
            let Ok(turned) = turn.scenario(&scenario, scenario.name.clone()) else {
                continue;
            };
            scenario = turned;
        }
        let Ok(obs) = Obstacles::new(&scenario, LOAD_CHECK_CLEARANCE_M) else {
            continue;
        };
        let (s, t) = (scenario.start, scenario.target);
        if reachable(&obs, [s[0], s[1]], [t[0], t[1]]) {
            // the first optimum or plan on the city takes them over
            offer_obstacles(scenario.clone(), LOAD_CHECK_CLEARANCE_M, Arc::new(obs));
            return Ok(scenario);
        }
    }
    Err(Error::Scenario(format!(
        "no reachable city found for seed {seed} with {p:?}"
    )))
}

impl Scenario {
    /// A seeded procedural city; see [`random_city`].
    pub fn random(seed: u64, params: &CityParams) -> Result<Scenario> {
        random_city(seed, params)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::shortest_path::scenario_shortest_path;

    #[test]
    fn same_seed_same_city_and_reachable() {
        let p = CityParams::default();
        for seed in 0..20 {
            let a = random_city(seed, &p).unwrap();
            let b = random_city(seed, &p).unwrap();
            assert_eq!(a, b);
            assert!(
                a.buildings.len() >= 5,
                "seed {seed}: {} buildings",
                a.buildings.len()
            );
            let sp = scenario_shortest_path(&a, 2.0).unwrap();
            assert!(sp.length_m >= a.straight_line_m() - 1e-9);
        }
        assert_ne!(random_city(1, &p).unwrap(), random_city(2, &p).unwrap());
    }

    /// FNV-1a (64 bits) of the text: a hash that never changes with the Rust version.
    fn fnv1a(text: &str) -> u64 {
        text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
        })
    }

    #[test]
    fn default_cities_are_the_ones_before_turn_and_shapes() {
        // FNV-1a of to_toml() of the cities of seeds 0..=20, recorded with the generator before
        // `turn` and `shapes` existed (main at fa7487e, through the Python build)
        let p = CityParams::default();
        for (seed, want) in BEFORE.iter().enumerate() {
            assert_eq!(
                fnv1a(&random_city(seed as u64, &p).unwrap().to_toml()),
                *want,
                "seed {seed}"
            );
        }
    }

    #[test]
    fn shaped_lots_hold_every_kind_inside_the_lot_as_valid_polygons() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut seen = [0usize; 6]; // rotated, L, T, U (8 vertices), courtyard, row
        for _ in 0..600 {
            let (x0, y0) = (rng.random_range(-50.0..50.0), rng.random_range(-50.0..50.0));
            let lot = [
                x0,
                y0,
                x0 + rng.random_range(14.0..45.0),
                y0 + rng.random_range(14.0..45.0),
            ];
            let mut out = Vec::new();
            shaped(&mut rng, lot, 20.0, &mut out);
            for b in &out {
                for q in b.vertices() {
                    assert!(
                        q[0] >= lot[0] && q[0] <= lot[2] && q[1] >= lot[1] && q[1] <= lot[3],
                        "{q:?} outside {lot:?}"
                    );
                }
                if let Some(v) = &b.polygon {
                    // valid, already anticlockwise, no repeated vertex: normalising changes nothing
                    assert_eq!(
                        super::super::polygon::normalize_footprint(v, 1e6).unwrap(),
                        v.to_vec()
                    );
                    assert!(super::super::polygon::signed_area2(v) > 0.0);
                }
            }
            match (out.len(), out[0].polygon.as_ref().map(|v| v.len())) {
                (1, Some(4)) => seen[0] += 1,
                (1, Some(6)) => seen[1] += 1,
                (1, Some(8)) => seen[2] += 1, // T or U
                (1, Some(12)) => seen[4] += 1,
                (n, None) if n >= 2 => {
                    seen[5] += 1;
                    // the gaps between neighbouring houses are 1.5-4 m
                    for w in out.windows(2) {
                        let gap = (w[1].x0 - w[0].x1).max(w[1].y0 - w[0].y1);
                        assert!((1.5 - 1e-9..=4.0 + 1e-9).contains(&gap), "gap {gap}");
                    }
                }
                _ => {}
            }
        }
        assert!(
            seen.iter().enumerate().all(|(i, &n)| i == 3 || n > 20),
            "{seen:?}"
        );
    }

    #[test]
    fn turned_and_shaped_cities_are_seeded_reachable_and_inside_their_bounds() {
        let p = CityParams {
            turn_deg: 180.0,
            shapes: 1.0,
            ..CityParams::default()
        };
        for seed in 0..6 {
            let a = random_city(seed, &p).unwrap();
            assert_eq!(a, random_city(seed, &p).unwrap());
            assert!(scenario_shortest_path(&a, 2.0).is_ok());
            assert!(a.buildings.iter().any(|b| b.polygon.is_some()));
            for q in a.buildings.iter().flat_map(|b| b.vertices()) {
                assert!(a.bounds.contains([q[0], q[1], 0.0]), "seed {seed}: {q:?}");
            }
        }
        assert_ne!(
            random_city(3, &p).unwrap(),
            random_city(
                3,
                &CityParams {
                    turn_deg: 90.0,
                    ..p
                }
            )
            .unwrap()
        );
    }

    #[test]
    fn bad_turn_and_shapes_are_refused_with_their_range() {
        for (p, want) in [
            (
                CityParams {
                    turn_deg: -1.0,
                    ..CityParams::default()
                },
                "turn = -1 must be in [0, 180]",
            ),
            (
                CityParams {
                    turn_deg: 181.0,
                    ..CityParams::default()
                },
                "turn = 181 must be in [0, 180]",
            ),
            (
                CityParams {
                    turn_deg: f64::NAN,
                    ..CityParams::default()
                },
                "turn = NaN must be in [0, 180]",
            ),
            (
                CityParams {
                    shapes: 1.5,
                    ..CityParams::default()
                },
                "shapes = 1.5 must be a probability in [0, 1]",
            ),
            (
                CityParams {
                    shapes: f64::NAN,
                    ..CityParams::default()
                },
                "shapes = NaN must be a probability in [0, 1]",
            ),
        ] {
            let e = p.validate().unwrap_err().to_string();
            assert!(e.contains(want), "{e}");
        }
    }

    #[test]
    fn too_many_blocks_are_refused_before_anything_is_built() {
        let tiny = CityParams {
            size_x_m: 1e5,
            size_y_m: 1e5,
            block_min_m: 1e-3,
            block_max_m: 1e-3,
            ..CityParams::default()
        };
        // validate() is random_city's first step: nothing is cut or allocated before it
        let err = tiny.validate().unwrap_err().to_string();
        assert!(err.contains("at most 131072"), "{err}");
        assert_eq!(random_city(0, &tiny).unwrap_err().to_string(), err);
        // the largest square city of default blocks and streets that fits is accepted
        let side = 357.0 * 28.0;
        let big = CityParams {
            size_x_m: side,
            size_y_m: side,
            ..CityParams::default()
        };
        assert!(big.max_blocks() <= MAX_CITY_BLOCKS as f64 && big.validate().is_ok());
    }

    const BEFORE: [u64; 21] = [
        0xbb31b467117818df,
        0xec7fd034b8f704cd,
        0xaab6777bbaf88729,
        0x8c2009b819b24cea,
        0x5a2b91f14f494c11,
        0xc44942469a17fb26,
        0xb16d12d0a9c2452d,
        0xbe0fbf3e43ff4b6a,
        0x40f35420f00cd5a4,
        0xe6fea59546dfa32c,
        0xb5ee96758a2d5246,
        0x25c6a06c6c011cd6,
        0x469535d38ee512c0,
        0xeb539fe1fa139917,
        0xa1644a4b4d092d04,
        0x1a3b45e0f922986c,
        0x036a47ac91375acf,
        0x6824d9db8befd63e,
        0xc57bf0eb2b9ddbf4,
        0xd5c9fdc7dc41cff3,
        0x9897a49a6618c9d6,
    ];
}
