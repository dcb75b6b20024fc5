//! The observation: one home for its layout. The observation vector is a list of named
//! slices (position, target offset, velocity, attitude, rates, then the lidar ranges); this
//! module says where each one lies, its unit and bounds, writes the state part, and is what the
//! env, the realism noise, the pilots, the bindings and Python (`CoreEnv.observation_layout()`)
//! read. Adding a sensor is one new [`Slice`] here and its writer in the env.

use std::ops::Range;

use crate::error::{Error, Result};
use crate::model::{State, wrap_angle};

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
}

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
    (Slice::Position, "position", "m", 1.0e6, "position x, y, z (world, z up)"),
    (Slice::TargetOffset, "target_offset", "m", 2.0e6, "target minus position"),
    (Slice::Velocity, "velocity", "m/s", 1.0e3, "velocity (world)"),
    (Slice::Attitude, "attitude", "rad", std::f32::consts::PI, "roll, pitch, yaw, wrapped to [-pi, pi)"),
    (Slice::Rates, "rates", "rad/s", 1.0e3, "roll, pitch, yaw rates"),
];

/// Values in the state part (before the lidar ranges).
pub const STATE_LEN: usize = 3 * STATE_SLICES.len();

/// The limit of each state slice, as a plain array for the per-step clip.
const STATE_LIMITS: [f32; 5] =
    [STATE_SLICES[0].3, STATE_SLICES[1].3, STATE_SLICES[2].3, STATE_SLICES[3].3, STATE_SLICES[4].3];

/// The layout of an env's observation vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ObservationLayout {
    pub lidar_rays: usize,
}

impl ObservationLayout {
    pub const POSITION: Range<usize> = 0..3;
    pub const TARGET_OFFSET: Range<usize> = 3..6;
    pub const VELOCITY: Range<usize> = 6..9;
    pub const ATTITUDE: Range<usize> = 9..12;
    pub const RATES: Range<usize> = 12..15;

    pub fn new(lidar_rays: usize) -> Self {
        ObservationLayout { lidar_rays }
    }

    /// Length of the observation vector.
    pub fn len(&self) -> usize {
        STATE_LEN + self.lidar_rays
    }

    /// Never empty: the state part is always there.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Indices of the lidar ranges.
    pub fn ranges(&self) -> Range<usize> {
        STATE_LEN..STATE_LEN + self.lidar_rays
    }

    /// Indices of `slice`.
    pub fn range(&self, slice: Slice) -> Range<usize> {
        match STATE_SLICES.iter().position(|s| s.0 == slice) {
            Some(k) => 3 * k..3 * k + 3,
            None => self.ranges(),
        }
    }

    /// Every slice in order, with its indices, unit and bounds.
    pub fn slices(&self) -> Vec<SliceInfo> {
        let mut v: Vec<SliceInfo> = STATE_SLICES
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
            .collect();
        v.push(SliceInfo {
            slice: Slice::Ranges,
            name: "ranges",
            range: self.ranges(),
            unit: "1",
            low: 0.0,
            high: 1.0,
            doc: "range of ray k (at yaw + 2 pi k / n) over lidar_range",
        });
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
    /// an error names the length expected.
    pub fn read<'a>(&self, obs: &'a [f32]) -> Result<(State, [f64; 3], &'a [f32])> {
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
        let v = |r: Range<usize>| nalgebra::Vector3::new(obs[r.start] as f64, obs[r.start + 1] as f64, obs[r.start + 2] as f64);
        let pos = v(Self::POSITION);
        let tg = pos + v(Self::TARGET_OFFSET);
        let s = State { pos_world: pos, vel_world: v(Self::VELOCITY), euler: v(Self::ATTITUDE), euler_rates: v(Self::RATES) };
        (s, [tg.x, tg.y, tg.z])
    }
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
        assert_eq!(ObservationLayout::new(4).range(Slice::Velocity), ObservationLayout::VELOCITY);
        assert_eq!(ObservationLayout::new(4).range(Slice::Rates), ObservationLayout::RATES);
    }
}
