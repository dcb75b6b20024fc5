//! The observation: one home for its layout. The observation vector is a list of named
//! slices (position, target offset, velocity, attitude, rates, then the lidar ranges); this
//! module says where each one lies, its unit and bounds, writes the state part, and is what the
//! env, the realism noise, the pilots, the bindings and Python (`CoreEnv.observation_layout()`)
//! read. Adding a sensor is one new [`Slice`] here and its writer in the env.
//!
//! Two layouts ([`ObservationKind`]): `state` (the default, what the baselines read: world
//! position, offsets and velocities in metres and m/s) and `egocentric` (made for learning,
//! docs/learning.md: no absolute x, y; the target, velocity and ranges in the heading frame,
//! scaled to about unit size; optionally a patch of the seen map). The egocentric vector is a
//! function of the state one (noise included), written by [`write_egocentric`].

use std::ops::Range;

use crate::error::{Error, Result, config_err};
use crate::model::{State, wrap_angle};
use crate::world::SeenMap;

/// Which layout an env's observation has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum ObservationKind {
    /// World position, target offset, velocity, attitude, rates (m, m/s, rad, rad/s), ranges.
    State,
    /// Heading-frame, scaled (see [`EGO_SLICES`]).
    Egocentric,
}

impl ObservationKind {
    pub const NAMES: [&'static str; 2] = ["state", "egocentric"];

    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "state" => Ok(ObservationKind::State),
            "egocentric" => Ok(ObservationKind::Egocentric),
            _ => Err(config_err(format!(
                "observation = {s:?}; allowed: \"state\" or \"egocentric\""
            ))),
        }
    }

    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
}

/// Speed and angular-rate scale of the egocentric layout: values are divided by it.
pub const EGO_SPEED_SCALE: f32 = 5.0;
/// The egocentric target distance is `ln(1 + d / 1 m) / EGO_LOG_DISTANCE_SCALE`.
pub const EGO_LOG_DISTANCE_SCALE: f32 = 6.0;
/// Cell side of the seen-map patch, m.
pub const PATCH_CELL_M: f64 = 2.0;
/// Cell side of the seen map behind the patch, m (the sensed baseline's default).
pub const SEEN_MAP_CELL_M: f64 = 1.0;

/// One named part of the observation vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Slice {
    /// Position x, y, z (world, z up), m.
    Position,
    /// Target minus position (world), m.
    TargetOffset,
    /// Velocity (world), m/s.
    Velocity,
    /// Roll, pitch, yaw, wrapped to [-pi, pi), rad.
    Attitude,
    /// Roll, pitch, yaw rates, rad/s.
    Rates,
    /// Horizontal ranges of the lidar rays (ray k at yaw + 2 pi k / n) over the lidar range.
    Ranges,
    /// Egocentric: unit vector to the target in the heading frame (forward, left, up).
    TargetDirection,
    /// Egocentric: `ln(1 + distance / 1 m) / 6`.
    TargetDistance,
    /// Egocentric: height over the ceiling (bounds' top).
    Altitude,
    /// Egocentric: the seen-map patch, row-major from the back-right cell, forward rows.
    SeenPatch,
    /// The lidar rings' ranges over the lidar range, ring by ring (docs/sensors.md).
    Rings,
    /// Egocentric: distance to the flight volume's sides along the heading frame's forward,
    /// left, back and right over the lidar range (1 beyond it).
    Bounds,
}

/// Values of the egocentric [`Slice::Bounds`] (forward, left, back, right), after the ranges
/// and the patch. Without absolute x, y the sides of the flight volume, which end an episode,
/// would be invisible: this is the geofence a flight controller knows.
pub const EGO_BOUNDS_LEN: usize = 4;

/// The slices of the egocentric state part, in order: (slice, name, length, unit, low, high,
/// doc). The lidar ranges follow them, then the seen patch.
pub const EGO_SLICES: [(Slice, &str, usize, &str, f32, f32, &str); 6] = [
    (
        Slice::TargetDirection,
        "target_direction",
        3,
        "1",
        -1.0,
        1.0,
        "unit vector from the drone to the target in the heading frame (forward, left, up); 0 at the target",
    ),
    (
        Slice::TargetDistance,
        "target_distance",
        1,
        "1",
        0.0,
        3.0,
        "ln(1 + distance to the target / 1 m) / 6",
    ),
    (
        Slice::Velocity,
        "velocity",
        3,
        "5 m/s",
        -200.0,
        200.0,
        "velocity in the heading frame (forward, left, up) over 5 m/s",
    ),
    (
        Slice::Attitude,
        "attitude",
        4,
        "1",
        -1.0,
        1.0,
        "roll / pi, pitch / pi, sin yaw, cos yaw",
    ),
    (
        Slice::Rates,
        "rates",
        3,
        "5 rad/s",
        -200.0,
        200.0,
        "roll, pitch, yaw rates over 5 rad/s",
    ),
    (
        Slice::Altitude,
        "altitude",
        1,
        "1",
        -1.0,
        2.0,
        "height over the flight volume's top (bounds max z)",
    ),
];

/// Values in the egocentric state part (before the lidar ranges): as many as the state one.
pub const EGO_STATE_LEN: usize = 15;

/// What [`ObservationLayout::slices`] says of one slice.
#[derive(Debug, Clone, PartialEq)]
pub struct SliceInfo {
    pub slice: Slice,
    /// The name Python sees (`"position"`, `"target_offset"`, ...).
    pub name: &'static str,
    /// Indices in the observation vector.
    pub range: Range<usize>,
    pub unit: &'static str,
    /// Bounds of each value (observations are clipped into them).
    pub low: f32,
    pub high: f32,
    pub doc: &'static str,
}

/// The slices of the state part, in order: (slice, name, unit, limit, doc). Each is three
/// values; bounds are `+-limit`. Finite so that checkers accept the space; values are clipped
/// into them (positions and distances never reach them: coordinates are at most 1e6 m).
const STATE_SLICES: [(Slice, &str, &str, f32, &str); 5] = [
    (
        Slice::Position,
        "position",
        "m",
        1.0e6,
        "position x, y, z (world, z up)",
    ),
    (
        Slice::TargetOffset,
        "target_offset",
        "m",
        2.0e6,
        "target minus position",
    ),
    (
        Slice::Velocity,
        "velocity",
        "m/s",
        1.0e3,
        "velocity (world)",
    ),
    (
        Slice::Attitude,
        "attitude",
        "rad",
        std::f32::consts::PI,
        "roll, pitch, yaw, wrapped to [-pi, pi)",
    ),
    (
        Slice::Rates,
        "rates",
        "rad/s",
        1.0e3,
        "roll, pitch, yaw rates",
    ),
];

/// Values in the state part (before the lidar ranges).
pub const STATE_LEN: usize = 3 * STATE_SLICES.len();

/// The limit of each state slice, as a plain array for the per-step clip.
const STATE_LIMITS: [f32; 5] = [
    STATE_SLICES[0].3,
    STATE_SLICES[1].3,
    STATE_SLICES[2].3,
    STATE_SLICES[3].3,
    STATE_SLICES[4].3,
];

/// The layout of an env's observation vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ObservationLayout {
    pub lidar_rays: usize,
    pub kind: ObservationKind,
    /// Side of the seen-map patch (egocentric only), cells.
    pub patch: usize,
    /// Values of the lidar rings (rings times rays; after the ranges, before the patch).
    pub ring_rays: usize,
}

impl ObservationLayout {
    pub const POSITION: Range<usize> = 0..3;
    pub const TARGET_OFFSET: Range<usize> = 3..6;
    pub const VELOCITY: Range<usize> = 6..9;
    pub const ATTITUDE: Range<usize> = 9..12;
    pub const RATES: Range<usize> = 12..15;

    /// The state layout (the default, what the baselines read).
    pub fn new(lidar_rays: usize) -> Self {
        ObservationLayout {
            lidar_rays,
            kind: ObservationKind::State,
            patch: 0,
            ring_rays: 0,
        }
    }

    /// The layout of `kind` with `lidar_rays` rays and a `patch` x `patch` seen patch.
    pub fn of(kind: ObservationKind, lidar_rays: usize, patch: usize) -> Self {
        ObservationLayout {
            lidar_rays,
            kind,
            patch: if kind == ObservationKind::State {
                0
            } else {
                patch
            },
            ring_rays: 0,
        }
    }

    /// This layout with `n` ring values after the ranges.
    pub fn with_rings(self, n: usize) -> Self {
        ObservationLayout {
            ring_rays: n,
            ..self
        }
    }

    /// Indices of the ring values (empty without rings).
    pub fn rings_range(&self) -> Range<usize> {
        let a = STATE_LEN + self.lidar_rays;
        a..a + self.ring_rays
    }

    /// Length of the observation vector.
    pub fn len(&self) -> usize {
        let bounds = if self.kind == ObservationKind::Egocentric {
            EGO_BOUNDS_LEN
        } else {
            0
        };
        STATE_LEN + self.lidar_rays + self.ring_rays + self.patch * self.patch + bounds
    }

    /// Indices of the egocentric bounds slice (empty in the state layout).
    pub fn bounds_range(&self) -> Range<usize> {
        let a = self.patch_range().end;
        if self.kind == ObservationKind::Egocentric {
            a..a + EGO_BOUNDS_LEN
        } else {
            a..a
        }
    }

    /// Indices of the seen patch (empty without one).
    pub fn patch_range(&self) -> Range<usize> {
        let a = STATE_LEN + self.lidar_rays + self.ring_rays;
        a..a + self.patch * self.patch
    }

    /// An error unless this is the state layout (what a pilot reading positions needs).
    pub fn require_state(&self, who: &str) -> Result<()> {
        if self.kind != ObservationKind::State {
            return Err(config_err(format!(
                "{who} reads the \"state\" observation; this env has observation={:?} (make it with observation=\"state\")",
                self.kind.name()
            )));
        }
        Ok(())
    }

    /// Never empty: the state part is always there.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Indices of the lidar ranges.
    pub fn ranges(&self) -> Range<usize> {
        STATE_LEN..STATE_LEN + self.lidar_rays
    }

    /// Indices of `slice` (the lidar ranges for a slice this layout does not have).
    pub fn range(&self, slice: Slice) -> Range<usize> {
        if slice == Slice::SeenPatch {
            return self.patch_range();
        }
        if slice == Slice::Rings {
            return self.rings_range();
        }
        if slice == Slice::Bounds {
            return self.bounds_range();
        }
        self.slices()
            .into_iter()
            .find(|s| s.slice == slice)
            .map_or_else(|| self.ranges(), |s| s.range)
    }

    /// Every slice in order, with its indices, unit and bounds.
    pub fn slices(&self) -> Vec<SliceInfo> {
        let ego = self.kind == ObservationKind::Egocentric;
        let mut v: Vec<SliceInfo> = if ego {
            let mut at = 0;
            EGO_SLICES
                .iter()
                .map(|&(slice, name, n, unit, low, high, doc)| {
                    at += n;
                    SliceInfo {
                        slice,
                        name,
                        range: at - n..at,
                        unit,
                        low,
                        high,
                        doc,
                    }
                })
                .collect()
        } else {
            STATE_SLICES
                .iter()
                .enumerate()
                .map(|(k, &(slice, name, unit, limit, doc))| SliceInfo {
                    slice,
                    name,
                    range: 3 * k..3 * k + 3,
                    unit,
                    low: -limit,
                    high: limit,
                    doc,
                })
                .collect()
        };
        v.push(SliceInfo {
            slice: Slice::Ranges,
            name: "ranges",
            range: self.ranges(),
            unit: "1",
            low: 0.0,
            high: 1.0,
            doc: if ego {
                "range of ray k (at yaw + 2 pi k / n, k = 0 straight ahead) over lidar_range"
            } else {
                "range of ray k (at yaw + 2 pi k / n) over lidar_range"
            },
        });
        if self.ring_rays > 0 {
            v.push(SliceInfo {
                slice: Slice::Rings,
                name: "rings",
                range: self.rings_range(),
                unit: "1",
                low: 0.0,
                high: 1.0,
                doc: "range of ring j's ray k (elevation j of lidar_rings, azimuth 2 pi k / rays from straight ahead) at j * rays + k, over lidar_range; ground and buildings",
            });
        }
        if ego && self.patch > 0 {
            v.push(SliceInfo {
                slice: Slice::SeenPatch,
                name: "seen_patch",
                range: self.patch_range(),
                unit: "1",
                low: 0.0,
                high: 1.0,
                doc: "seen map around the drone, heading frame, 2 m cells: 1 where the lidar has seen a building (or outside the bounds); row r (backward to forward), column c (right to left) at r * side + c",
            });
        }
        if ego {
            v.push(SliceInfo {
                slice: Slice::Bounds,
                name: "bounds",
                range: self.bounds_range(),
                unit: "lidar_range",
                low: 0.0,
                high: 1.0,
                doc: "distance to the flight volume's sides (bounds x, y) along the heading frame's forward, left, back and right over lidar_range, 1 beyond it, 0 outside",
            });
        }
        v
    }

    /// Bounds of the observation, one value each; observations are clipped into them so that
    /// they always lie in the observation space.
    pub fn bounds(&self) -> (Vec<f32>, Vec<f32>) {
        let mut low = Vec::with_capacity(self.len());
        let mut high = Vec::with_capacity(self.len());
        for s in self.slices() {
            low.extend(std::iter::repeat_n(s.low, s.range.len()));
            high.extend(std::iter::repeat_n(s.high, s.range.len()));
        }
        (low, high)
    }

    /// Writes the state part of `obs` from the drone's state and the target.
    #[inline(always)]
    pub fn write_state(obs: &mut [f32], s: &State, target: &[f64; 3]) {
        for i in 0..3 {
            obs[i] = s.pos_world[i] as f32;
            obs[3 + i] = (target[i] - s.pos_world[i]) as f32;
            obs[6 + i] = s.vel_world[i] as f32;
            obs[9 + i] = wrap_angle(s.euler[i]) as f32;
            obs[12 + i] = s.euler_rates[i] as f32;
        }
    }

    /// Clips the state part into its bounds (NaN, which a finite state cannot give, maps to 0
    /// rather than leave the space).
    #[inline(always)]
    pub fn clip_state(obs: &mut [f32]) {
        for (k, v) in obs[..STATE_LEN].iter_mut().enumerate() {
            let l = STATE_LIMITS[k / 3];
            *v = if v.is_nan() { 0.0 } else { v.clamp(-l, l) };
        }
    }

    /// The drone's state as an observation of this layout gives it (position, velocity,
    /// attitude, rates), the target it implies (position + target offset) and the lidar ranges;
    /// an error names the length expected (and a layout other than the state one).
    pub fn read<'a>(&self, obs: &'a [f32]) -> Result<(State, [f64; 3], &'a [f32])> {
        if self.kind != ObservationKind::State {
            return Err(Error::Action(format!(
                "this reader needs the \"state\" observation, not {:?} (make the env with observation=\"state\")",
                self.kind.name()
            )));
        }
        if obs.len() < self.len() {
            return Err(Error::Action(format!(
                "obs has {} values; expected at least {} ({STATE_LEN} state values + {} lidar rays)",
                obs.len(),
                self.len(),
                self.lidar_rays
            )));
        }
        let (s, tg) = Self::state_and_target(obs);
        Ok((s, tg, &obs[self.ranges()]))
    }

    /// The drone's state as an observation gives it (position, velocity, attitude, rates) and
    /// the target it implies (position + target offset); `obs` holds at least [`STATE_LEN`]
    /// values.
    pub fn state_and_target(obs: &[f32]) -> (State, [f64; 3]) {
        let v = |r: Range<usize>| {
            nalgebra::Vector3::new(
                obs[r.start] as f64,
                obs[r.start + 1] as f64,
                obs[r.start + 2] as f64,
            )
        };
        let pos = v(Self::POSITION);
        let tg = pos + v(Self::TARGET_OFFSET);
        let s = State {
            pos_world: pos,
            vel_world: v(Self::VELOCITY),
            euler: v(Self::ATTITUDE),
            euler_rates: v(Self::RATES),
        };
        (s, [tg.x, tg.y, tg.z])
    }
}

/// Writes the egocentric vector `out` (its state part, ranges and patch) from the state-layout
/// observation `state_obs` (noise included, clipped) with `rays` ranges after its state part;
/// `ceiling_m` is the flight volume's top; `seen` the seen map (already updated with this scan)
/// when the layout has a patch of side `patch`; `sides` the flight volume's x, y extent
/// `[x_min, y_min, x_max, y_max]` and `range_m` the lidar range, for the bounds slice.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn write_egocentric(
    out: &mut [f32],
    state_obs: &[f32],
    rays: usize,
    ceiling_m: f64,
    seen: Option<&SeenMap>,
    patch: usize,
    sides: [f64; 4],
    range_m: f64,
) {
    let g = |i: usize| state_obs[i] as f64;
    let (roll, pitch, yaw) = (g(9), g(10), g(11));
    let (sy, cy) = yaw.sin_cos();
    // world to heading frame: forward = (cos, sin), left = (-sin, cos)
    let fwd = |x: f64, y: f64| (cy * x + sy * y, -sy * x + cy * y);
    let (ox, oy, oz) = (g(3), g(4), g(5));
    let d = (ox * ox + oy * oy + oz * oz).sqrt();
    let (fx, fy) = fwd(ox, oy);
    if d > 0.0 {
        out[0] = (fx / d) as f32;
        out[1] = (fy / d) as f32;
        out[2] = (oz / d) as f32;
    } else {
        out[0] = 0.0;
        out[1] = 0.0;
        out[2] = 0.0;
    }
    out[3] = (d.ln_1p() as f32) / EGO_LOG_DISTANCE_SCALE;
    let (vx, vy) = fwd(g(6), g(7));
    out[4] = vx as f32 / EGO_SPEED_SCALE;
    out[5] = vy as f32 / EGO_SPEED_SCALE;
    out[6] = state_obs[8] / EGO_SPEED_SCALE;
    out[7] = (roll / std::f64::consts::PI) as f32;
    out[8] = (pitch / std::f64::consts::PI) as f32;
    out[9] = sy as f32;
    out[10] = cy as f32;
    out[11] = state_obs[12] / EGO_SPEED_SCALE;
    out[12] = state_obs[13] / EGO_SPEED_SCALE;
    out[13] = state_obs[14] / EGO_SPEED_SCALE;
    out[14] = (g(2) / ceiling_m) as f32;
    let mut k = 0;
    for &(_, _, n, _, low, high, _) in &EGO_SLICES {
        for v in &mut out[k..k + n] {
            *v = if v.is_nan() { 0.0 } else { v.clamp(low, high) };
        }
        k += n;
    }
    out[EGO_STATE_LEN..EGO_STATE_LEN + rays]
        .copy_from_slice(&state_obs[STATE_LEN..STATE_LEN + rays]);
    if let Some(map) = seen {
        let base = EGO_STATE_LEN + rays;
        let h = (patch as f64 - 1.0) / 2.0;
        let (px, py) = (g(0), g(1));
        // each patch cell: occupied when any of its four quarter-cell centres is
        let q = PATCH_CELL_M / 4.0;
        for r in 0..patch {
            for c in 0..patch {
                let f = (r as f64 - h) * PATCH_CELL_M;
                let l = (c as f64 - h) * PATCH_CELL_M;
                let mut occ = false;
                for (df, dl) in [(-q, -q), (-q, q), (q, -q), (q, q)] {
                    let (a, b) = (f + df, l + dl);
                    let p = [px + cy * a - sy * b, py + sy * a + cy * b];
                    if map.occupied_at(p) {
                        occ = true;
                        break;
                    }
                }
                out[base + r * patch + c] = if occ { 1.0 } else { 0.0 };
            }
        }
    }
    let base = EGO_STATE_LEN + rays + patch * patch;
    let (px, py) = (g(0), g(1));
    for (k, (dx, dy)) in [(cy, sy), (-sy, cy), (-cy, -sy), (sy, -cy)]
        .into_iter()
        .enumerate()
    {
        out[base + k] = (side_distance(px, py, dx, dy, sides) / range_m).clamp(0.0, 1.0) as f32;
    }
}

/// Distance from (px, py) along the unit direction (dx, dy) to the side of the rectangle
/// `[x_min, y_min, x_max, y_max]`; 0 outside it.
#[inline]
pub fn side_distance(px: f64, py: f64, dx: f64, dy: f64, r: [f64; 4]) -> f64 {
    if !(px >= r[0] && px <= r[2] && py >= r[1] && py <= r[3]) {
        return 0.0;
    }
    let mut t = f64::INFINITY;
    if dx > 0.0 {
        t = t.min((r[2] - px) / dx);
    } else if dx < 0.0 {
        t = t.min((r[0] - px) / dx);
    }
    if dy > 0.0 {
        t = t.min((r[3] - py) / dy);
    } else if dy < 0.0 {
        t = t.min((r[1] - py) / dy);
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slices_tile_the_vector() {
        for rays in [0, 1, 16, 360] {
            let l = ObservationLayout::new(rays);
            let mut next = 0;
            for s in l.slices() {
                assert_eq!(s.range.start, next, "{}", s.name);
                assert_eq!(l.range(s.slice), s.range);
                next = s.range.end;
            }
            assert_eq!(next, l.len());
            let (lo, hi) = l.bounds();
            assert_eq!((lo.len(), hi.len()), (l.len(), l.len()));
        }
        assert_eq!(
            ObservationLayout::new(4).range(Slice::Velocity),
            ObservationLayout::VELOCITY
        );
        assert_eq!(
            ObservationLayout::new(4).range(Slice::Rates),
            ObservationLayout::RATES
        );
    }
}
