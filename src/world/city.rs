//! Procedural cities: a seeded grid of blocks and streets with a box building on most blocks,
//! a start on the ground in a street on the west side and a target at cruise altitude on the
//! east side, reachable under a 2 m clearance (checked with the exact planner).
//!
//! Random numbers come from ChaCha8 seeded with the seed alone, so a seed gives the same city
//! on every machine and with every rand version.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::scenario::{Bounds, Building, Scenario};
use crate::error::{Error, Result};
use super::shortest_path::scenario_shortest_path;

/// Most blocks a procedural city may have (64 x 64): each may hold a building, and the
/// exact planner checks every city for a path.
pub const MAX_CITY_BLOCKS: usize = 4096;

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
                return bad(format!("{name} = {v} must be finite, > 0 and at most 1e5 m"));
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
            return bad(format!("walls = {} must be a probability in [0, 1]", self.walls));
        }
        if !(self.setback_max_m.is_finite() && self.setback_max_m >= 0.0 && 2.0 * self.setback_max_m < self.block_min_m) {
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
            if let Some(last) = streets.last_mut() {
                if size - (x - w) < 2.0 * w {
                    *last = (x - w + size) / 2.0;
                }
            }
            break;
        }
        blocks.push((x, x + b));
        x += b;
    }
    (blocks, streets)
}

/// A seeded procedural city (see the module docs). The same seed and parameters give the same
/// scenario on every machine.
pub fn random_city(seed: u64, p: &CityParams) -> Result<Scenario> {
    p.validate()?;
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
                    buildings.push(Building::new(x0 + s[0], y0 + s[1], x1 - s[2], y1 - s[3], h));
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
        let west: Vec<f64> = sx.iter().copied().filter(|&x| x < p.size_x_m / 3.0).collect();
        let east: Vec<f64> = sx.iter().copied().filter(|&x| x > 2.0 * p.size_x_m / 3.0).collect();
        if west.is_empty() || east.is_empty() || sy.is_empty() {
            continue;
        }
        let pick = |rng: &mut ChaCha8Rng, v: &[f64]| v[rng.random_range(0..v.len())];
        let start = [pick(&mut rng, &west), pick(&mut rng, &sy), 0.0];
        let target = [pick(&mut rng, &east), pick(&mut rng, &sy), p.cruise_altitude_m];
        let scenario = Scenario::new(
            format!("random/{seed}"),
            Bounds { min: [0.0, 0.0, 0.0], max: [p.size_x_m, p.size_y_m, p.ceiling_m] },
            start,
            target,
            p.cruise_altitude_m,
            buildings,
        );
        let Ok(scenario) = scenario else { continue };
        if scenario_shortest_path(&scenario, 2.0).is_ok() {
            return Ok(scenario);
        }
    }
    Err(Error::Scenario(format!("no reachable city found for seed {seed} with {p:?}")))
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

    #[test]
    fn same_seed_same_city_and_reachable() {
        let p = CityParams::default();
        for seed in 0..20 {
            let a = random_city(seed, &p).unwrap();
            let b = random_city(seed, &p).unwrap();
            assert_eq!(a, b);
            assert!(a.buildings.len() >= 5, "seed {seed}: {} buildings", a.buildings.len());
            let sp = scenario_shortest_path(&a, 2.0).unwrap();
            assert!(sp.length_m >= a.straight_line_m() - 1e-9);
        }
        assert_ne!(random_city(1, &p).unwrap(), random_city(2, &p).unwrap());
    }

    #[test]
    fn too_many_blocks_are_refused_before_anything_is_built() {
        let tiny = CityParams { size_x_m: 1e5, size_y_m: 1e5, block_min_m: 1e-3, block_max_m: 1e-3, ..CityParams::default() };
        // validate() is random_city's first step: nothing is cut or allocated before it
        let err = tiny.validate().unwrap_err().to_string();
        assert!(err.contains("at most 4096"), "{err}");
        assert_eq!(random_city(0, &tiny).unwrap_err().to_string(), err);
        // the largest square city of default blocks and streets that fits is accepted
        let side = 63.0 * 28.0;
        let big = CityParams { size_x_m: side, size_y_m: side, ..CityParams::default() };
        assert!(big.max_blocks() <= MAX_CITY_BLOCKS as f64 && big.validate().is_ok());
    }
}
