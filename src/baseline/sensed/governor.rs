//! The sensed pilot's speed governor: the reference runs along the current segment on its own
//! clock `tau`, advanced at a rate `w` in [0, 1], steered every step toward the largest speed
//! from which it can still stop short of unseen space and of a conflict, and slow enough for
//! the turns it must pass (the speed-governor notes of [`super`]).

use super::ReactivePilot;

/// Time constant of the speed governor, s; the stopping distance it keeps includes the speed
/// times this lag.
pub const GOVERNOR_LAG_S: f64 = 0.1;

/// The governor stops the reference this far before a conflict, m.
pub const STOP_MARGIN_M: f64 = 1.0;

/// ... and this far before the first trajectory sample ahead that is not seen free: the drone's
/// ball (0.35 m) and the trajectory's margin (0.5 m), rounded up, m.
pub const FREE_AHEAD_M: f64 = 1.0;

/// Held at rest this long short of unseen space, the pilot treats it as an obstacle, s.
pub const STALL_S: f64 = 1.0;

impl ReactivePilot {
    /// Index of the sample at (or just after) the governor's clock.
    pub(super) fn i_now(&self) -> usize {
        self.samples
            .partition_point(|x| x.tau < self.tau)
            .min(self.samples.len().saturating_sub(1))
    }

    /// Distance the governor keeps for stopping from speed `v`: braking at `brake_accel` plus
    /// the governor's lag, m.
    pub(super) fn stop_distance_m(&self, v: f64) -> f64 {
        v * v / (2.0 * self.cfg.brake_accel_mps2) + v * GOVERNOR_LAG_S
    }

    /// The largest speed the reference may have now (see the module's notes), m/s.
    pub(super) fn speed_cap(&self) -> f64 {
        if self.samples.is_empty() {
            return 0.0;
        }
        let a = self.cfg.brake_accel_mps2;
        let l = GOVERNOR_LAG_S;
        // v^2 / 2a + v lag <= d + v_there^2 / 2a
        let allowed = |d: f64, v_there: f64| {
            let reach = d.max(0.0) + v_there * v_there / (2.0 * a);
            a * (-l + (l * l + 2.0 * reach / a).sqrt())
        };
        let vc = self
            .seg
            .traj
            .cruise_speed_mps()
            .max(self.seg.traj.config().climb_rate_mps);
        let horizon = self.stop_distance_m(vc) + FREE_AHEAD_M + 2.0;
        let i0 = self.i_now();
        let s0 = self.samples[i0].s;
        // where the reference must be able to stop: short of the first sample ahead that is not
        // seen free, and of a conflict
        let mut stop_at = self.conflict_s.map_or(f64::INFINITY, |c| c - STOP_MARGIN_M);
        let mut cap = f64::INFINITY;
        for (i, x) in self.samples.iter().enumerate().skip(i0) {
            let d = x.s - s0;
            if d > horizon || x.s >= stop_at {
                break;
            }
            if self.unseen_at(i).is_some() {
                stop_at = stop_at.min(x.s - FREE_AHEAD_M);
                break;
            }
            if x.v_turn.is_finite() {
                cap = cap.min(allowed(d, x.v_turn));
            }
        }
        if stop_at.is_finite() {
            // the turns' limits past the stop point do not matter
            cap = cap.min(allowed(stop_at - s0, 0.0));
        }
        cap
    }

    /// The first sample ahead (within the governor's horizon) that is not seen free.
    pub(super) fn first_unseen(&self) -> Option<[f64; 2]> {
        let i0 = self.i_now();
        let s0 = self.samples.get(i0)?.s;
        let vc = self
            .seg
            .traj
            .cruise_speed_mps()
            .max(self.seg.traj.config().climb_rate_mps);
        let horizon = self.stop_distance_m(vc) + FREE_AHEAD_M + 2.0;
        (i0..self.samples.len())
            .take_while(|&i| self.samples[i].s - s0 <= horizon)
            .find_map(|i| self.unseen_at(i))
    }

    /// Sample `i`'s point, if it is not seen free. (Only the path itself is checked: a
    /// face the path runs along, hidden between two rays, is the planner's to avoid once a ray
    /// sees it; asking the cells beside the path to be free too stalled the pilot along walls
    /// it had seen, for fewer successes.)
    ///
    /// On an escape's way out (its first `exempt_s.0` m), a cell that holds hits, those of the
    /// wall being left, does not stop the drone: those hits are known, the leg moves away from
    /// them, and the conflict check keeps its floor. Without this a drone braked to rest in a
    /// cell with a hit of the wall beside it never moved again (docs/scale.md, section 5).
    /// Unseen space still stops it.
    pub(super) fn unseen_at(&self, i: usize) -> Option<[f64; 2]> {
        let x = &self.samples[i];
        if self.map.is_free(x.xy) || (x.s < self.exempt_s.0 && self.map.occupied_at(x.xy)) {
            None
        } else {
            Some(x.xy)
        }
    }

    /// Advances the governor by one control period after an action.
    pub(super) fn govern(&mut self) {
        let dt = self.ctl_cfg.dt_s;
        let vb = self.seg.base(self.tau).vel_world.norm();
        let target = if self.hold {
            0.0
        } else if vb > 1e-6 {
            (self.speed_cap() / vb).min(1.0)
        } else {
            1.0
        };
        let vb = vb.max(0.1);
        let up = 0.5 * self.cfg.brake_accel_mps2 / vb;
        let down = self.cfg.brake_accel_mps2 / vb;
        let wdot = ((target - self.w) / GOVERNOR_LAG_S).clamp(-down, up);
        let mut w = (self.w + wdot * dt).clamp(0.0, 1.0);
        if target == 0.0 && w * vb < 1e-3 {
            w = 0.0; // at rest (the approach to a stop is exponential)
        }
        self.wdot = if self.hold && w == 0.0 {
            0.0
        } else {
            (w - self.w) / dt
        };
        self.w = w;
        self.tau += self.w * dt;
    }

    /// The stopping path of the current reference: the trajectory samples from the reference to
    /// where braking at `brake_accel` from its speed ends, as (x, y) points, m. Empty at rest.
    pub fn stopping_path(&self) -> Vec<[f64; 2]> {
        let v = self.reference().vel_world.norm();
        if self.samples.is_empty() || v < 1e-9 {
            return Vec::new();
        }
        let d = v * v / (2.0 * self.cfg.brake_accel_mps2);
        let i = self.i_now();
        let s0 = self.samples[i].s;
        self.samples[i..]
            .iter()
            .take_while(|x| x.s - s0 <= d)
            .map(|x| x.xy)
            .collect()
    }
}
