//! The flight path (the paper's Eqs. 30-34): a vertical take-off (Region I, `z = climb_rate t`)
//! followed by a C2-smooth curve through the plan's waypoints at the cruise altitude, timed
//! at a cruise speed with smooth speed-up and slow-down.
//!
//! - Corners: every interior waypoint `w` is replaced by a quintic Hermite blend from
//!   `w - L d_in` to `w + L d_out` with the end velocities along the legs and zero second
//!   derivative at both ends, so position, tangent and curvature (zero) match the straight
//!   legs: the curve is G2 and, timed by a C2 arc-length profile, C2 in time.
//! - Timing: the arc length `s(t)` is rest-to-rest with a quintic-smoothstep speed ramp
//!   (`v = V (10 tau^3 - 15 tau^4 + 6 tau^5)`), so speed, acceleration and jerk are
//!   continuous; the ramp time is set by the peak tangential acceleration.
//! - Region I: `z = z0 + climb_rate (t - blend/2)` with short quintic blends at its ends
//!   (`takeoff_blend_s`, 0 gives the paper's literal `z = 0.5 t`, whose velocity jumps at both
//!   ends and whose top makes the altitude overshoot the paper reports).
//! - Safety: the corridor is sampled every `check_step_m` and every sample must keep the
//!   drone's ball plus `margin_m` (plus half the sample step) away from every building box.
//!   A blend that cuts into that clearance is shrunk (its tangent length times 0.7) until it is
//!   safe; a straight leg or the take-off column that is unsafe is an error, never returned.
//! - Sampling ([`Trajectory::sample`]) is exact (Newton on a Gauss-Legendre arc-length table
//!   precomputed per blend) and allocation-free.

use super::quintic::Quintic;
use nalgebra::Vector3;

use crate::error::{Error, Result, config_err};
use crate::world::{DRONE_RADIUS_M, NearIndex, Scenario};

/// How a flight path is built from a plan. Every field says its unit and default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryConfig {
    /// Cruise speed along the curve, m/s. Default 1.0 (the paper's ~1 m/s).
    pub cruise_speed_mps: f64,
    /// Peak tangential acceleration of the speed-up / slow-down ramps, m/s^2. Default 0.2 (a
    /// tilt of 0.02 rad, inside the paper's 0.025 rad roll band).
    pub max_accel_mps2: f64,
    /// Region I climb rate, m/s. Default 0.5 (the paper's `z = 0.5 t`).
    pub climb_rate_mps: f64,
    /// Duration of each smooth blend at the start and top of the climb, s. Default 1.0; 0 gives
    /// the paper's literal ramp.
    pub takeoff_blend_s: f64,
    /// Tangent length of each corner blend before any repair, m. Default 8.0.
    pub corner_length_m: f64,
    /// Clearance kept beyond the drone's ball radius (0.35 m) from every building, m. Default 0.5.
    pub margin_m: f64,
    /// Arc-length spacing of the corridor check, m. Default 0.1.
    pub check_step_m: f64,
}

impl Default for TrajectoryConfig {
    fn default() -> Self {
        TrajectoryConfig {
            cruise_speed_mps: 1.0,
            max_accel_mps2: 0.2,
            climb_rate_mps: 0.5,
            takeoff_blend_s: 1.0,
            corner_length_m: 8.0,
            margin_m: 0.5,
            check_step_m: 0.1,
        }
    }
}

impl TrajectoryConfig {
    /// Default configuration at `cruise_speed_mps`.
    pub fn with_speed(cruise_speed_mps: f64) -> Self {
        TrajectoryConfig {
            cruise_speed_mps,
            ..Default::default()
        }
    }

    /// Checks every field's range. Speeds and rates have floors (0.01 m/s, 0.001 m/s^2) so that
    /// a flight's duration, and every buffer sized by it, stays bounded.
    pub fn validate(&self) -> Result<()> {
        for (name, v, min) in [
            ("cruise_speed_mps", self.cruise_speed_mps, 0.01),
            ("max_accel_mps2", self.max_accel_mps2, 0.001),
            ("climb_rate_mps", self.climb_rate_mps, 0.01),
        ] {
            if v.is_finite() && v < min {
                return Err(config_err(format!(
                    "{name} must be at least {min}, got {v}"
                )));
            }
        }
        let pos = [
            ("cruise_speed_mps", self.cruise_speed_mps, 50.0),
            ("max_accel_mps2", self.max_accel_mps2, 20.0),
            ("climb_rate_mps", self.climb_rate_mps, 10.0),
            ("corner_length_m", self.corner_length_m, 1.0e4),
            ("check_step_m", self.check_step_m, 10.0),
        ];
        for (name, v, max) in pos {
            if !(v.is_finite() && v > 0.0 && v <= max) {
                return Err(config_err(format!("{name} must be in (0, {max}], got {v}")));
            }
        }
        for (name, v) in [
            ("takeoff_blend_s", self.takeoff_blend_s),
            ("margin_m", self.margin_m),
        ] {
            if !(v.is_finite() && (0.0..=100.0).contains(&v)) {
                return Err(config_err(format!("{name} must be in [0, 100], got {v}")));
            }
        }
        Ok(())
    }
}

/// Position, velocity and acceleration references at one time (world frame, m, m/s, m/s^2).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Reference {
    pub pos_world: Vector3<f64>,
    pub vel_world: Vector3<f64>,
    pub acc_world: Vector3<f64>,
}

/// One region's flight-path equation in the form of the paper's Eqs. 30-34.
#[derive(Debug, Clone, PartialEq)]
pub struct RegionEquation {
    /// "Region I", "Region II", ...
    pub name: String,
    /// Time span of the region, s.
    pub t_start_s: f64,
    pub t_end_s: f64,
    /// The independent horizontal axis, 'x' or 'y' (the paper uses `X_d = t`, i.e. x); for
    /// Region I, 't'.
    pub independent: char,
    /// Coefficients, ascending powers, of the dependent horizontal coordinate as a cubic of the
    /// independent one (least-squares fit to the exact curve); Region I: `[x0]` and `[y0]`
    /// constant, see `text`.
    pub coeffs: Vec<f64>,
    /// Altitude in this region, m (Region I: `z0 + climb_rate (t - blend/2)` between blends).
    pub z_m: f64,
    /// Largest distance between the cubic and the exact curve in this region, m.
    pub max_fit_error_m: f64,
    /// The equation as text, e.g. `Y_d = 1.0e-6 X_d^3 + ... ; Z_d = 5`.
    pub text: String,
}

// A path's pieces are built once and sampled in the control loop: boxing the blends would put a
// pointer chase in every sample to save memory that a handful of pieces does not use.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum Piece {
    Line { a: [f64; 2], dir: [f64; 2] },
    Blend(Blend),
}

const ARC_N: usize = 32;
// 5-point Gauss-Legendre on [-1, 1].
const GL_X: [f64; 5] = [
    -0.906_179_845_938_664,
    -0.538_469_310_105_683,
    0.0,
    0.538_469_310_105_683,
    0.906_179_845_938_664,
];
const GL_W: [f64; 5] = [
    0.236_926_885_056_189,
    0.478_628_670_499_366,
    0.568_888_888_888_889,
    0.478_628_670_499_366,
    0.236_926_885_056_189,
];

/// A quintic Hermite corner blend `p(u)`, `u` in [0, 1], with its arc-length table.
#[derive(Debug, Clone)]
struct Blend {
    q: Quintic<2>,
    /// Arc length at `u = i / ARC_N`.
    s_tab: [f64; ARC_N + 1],
}

impl Blend {
    fn new(p0: [f64; 2], v0: [f64; 2], p1: [f64; 2], v1: [f64; 2]) -> Self {
        let mut b = Blend {
            q: Quintic::hermite(p0, v0, p1, v1),
            s_tab: [0.0; ARC_N + 1],
        };
        for i in 0..ARC_N {
            let (u0, u1) = (i as f64 / ARC_N as f64, (i + 1) as f64 / ARC_N as f64);
            b.s_tab[i + 1] = b.s_tab[i] + b.arc(u0, u1);
        }
        b
    }

    #[inline]
    fn eval(&self, u: f64) -> ([f64; 2], [f64; 2], [f64; 2]) {
        self.q.eval(u)
    }

    #[inline]
    fn speed(&self, u: f64) -> f64 {
        let (_, d1, _) = self.eval(u);
        d1[0].hypot(d1[1])
    }

    #[inline]
    fn arc(&self, u0: f64, u1: f64) -> f64 {
        let (m, h) = ((u0 + u1) / 2.0, (u1 - u0) / 2.0);
        let mut s = 0.0;
        for j in 0..5 {
            s += GL_W[j] * self.speed(m + h * GL_X[j]);
        }
        s * h
    }

    fn length(&self) -> f64 {
        self.s_tab[ARC_N]
    }

    /// The parameter `u` at arc length `s` (Newton from the table).
    #[inline]
    fn u_at(&self, s: f64) -> f64 {
        let s = s.clamp(0.0, self.length());
        let i = match self.s_tab.binary_search_by(|v| v.partial_cmp(&s).unwrap()) {
            Ok(i) => i.min(ARC_N - 1),
            Err(i) => i.saturating_sub(1).min(ARC_N - 1),
        };
        let u0 = i as f64 / ARC_N as f64;
        let span = self.s_tab[i + 1] - self.s_tab[i];
        let mut u = if span > 0.0 {
            u0 + (s - self.s_tab[i]) / span / ARC_N as f64
        } else {
            u0
        };
        for _ in 0..4 {
            let f = self.s_tab[i] + self.arc(u0, u) - s;
            let sp = self.speed(u);
            if sp <= 0.0 {
                break;
            }
            u = (u - f / sp).clamp(0.0, 1.0);
            if f.abs() < 1e-12 {
                break;
            }
        }
        u
    }

    /// Point, unit tangent and d^2 p / ds^2 at arc length `s`.
    #[inline]
    fn at_s(&self, s: f64) -> ([f64; 2], [f64; 2], [f64; 2]) {
        let u = self.u_at(s);
        let (p, d1, d2) = self.eval(u);
        let sp = d1[0].hypot(d1[1]).max(1e-12);
        let t = [d1[0] / sp, d1[1] / sp];
        let td2 = t[0] * d2[0] + t[1] * d2[1];
        let k = [
            (d2[0] - td2 * t[0]) / (sp * sp),
            (d2[1] - td2 * t[1]) / (sp * sp),
        ];
        (p, t, k)
    }
}

/// Rest-to-rest arc-length profile with quintic-smoothstep speed ramps.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SpeedProfile {
    length_m: f64,
    speed_mps: f64,
    ramp_s: f64,
    duration_s: f64,
}

impl SpeedProfile {
    fn new(length_m: f64, speed: f64, a_max: f64) -> Self {
        let mut v = speed;
        let mut ta = 1.875 * v / a_max;
        if v * ta > length_m {
            v = (length_m * a_max / 1.875).sqrt();
            ta = 1.875 * v / a_max;
        }
        let duration_s = if length_m > 0.0 {
            length_m / v + ta
        } else {
            0.0
        };
        SpeedProfile {
            length_m,
            speed_mps: v,
            ramp_s: ta,
            duration_s,
        }
    }

    /// (s, s', s'') of the ramp from rest at time `t` in [0, ramp].
    #[inline]
    fn ramp(&self, t: f64) -> (f64, f64, f64) {
        let (v, ta) = (self.speed_mps, self.ramp_s);
        let x = (t / ta).clamp(0.0, 1.0);
        let x2 = x * x;
        let x3 = x2 * x;
        (
            v * ta * x3 * x * (2.5 - 3.0 * x + x2),
            v * x3 * (10.0 - 15.0 * x + 6.0 * x2),
            v / ta * 30.0 * x2 * (1.0 - 2.0 * x + x2),
        )
    }

    #[inline]
    fn at(&self, t: f64) -> (f64, f64, f64) {
        if self.length_m <= 0.0 || t <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        if t >= self.duration_s {
            return (self.length_m, 0.0, 0.0);
        }
        if t < self.ramp_s {
            return self.ramp(t);
        }
        let tr = self.duration_s - t;
        if tr < self.ramp_s {
            let (s, v, a) = self.ramp(tr);
            return (self.length_m - s, v, -a);
        }
        (
            self.ramp_s * self.speed_mps / 2.0 + (t - self.ramp_s) * self.speed_mps,
            self.speed_mps,
            0.0,
        )
    }
}

/// Region I: z(t) with blends of `blend` s at both ends, climbing `height` at `rate`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Climb {
    z0: f64,
    height: f64,
    rate: f64,
    blend: f64,
    duration_s: f64,
}

impl Climb {
    fn new(z0: f64, height: f64, rate: f64, blend: f64) -> Self {
        let height = height.max(0.0);
        // The blends cover `rate * blend / 2` each; shorten them on a short climb.
        let blend = blend.min(height / rate);
        let duration_s = if height > 0.0 {
            height / rate + blend
        } else {
            0.0
        };
        Climb {
            z0,
            height,
            rate,
            blend,
            duration_s,
        }
    }

    /// (z, z', z'').
    #[inline]
    fn at(&self, t: f64) -> (f64, f64, f64) {
        if self.height <= 0.0 {
            return (self.z0, 0.0, 0.0);
        }
        let t = t.clamp(0.0, self.duration_s);
        let (c, b) = (self.rate, self.blend);
        let ramp = |t: f64| -> (f64, f64, f64) {
            if b <= 0.0 {
                return (0.0, c, 0.0);
            }
            let x = (t / b).clamp(0.0, 1.0);
            let x2 = x * x;
            let x3 = x2 * x;
            (
                c * b * x3 * x * (2.5 - 3.0 * x + x2),
                c * x3 * (10.0 - 15.0 * x + 6.0 * x2),
                c / b * 30.0 * x2 * (1.0 - 2.0 * x + x2),
            )
        };
        if t < b {
            let (z, v, a) = ramp(t);
            return (self.z0 + z, v, a);
        }
        let tr = self.duration_s - t;
        if tr < b {
            let (z, v, a) = ramp(tr);
            return (self.z0 + self.height - z, v, -a);
        }
        (self.z0 + c * (t - b / 2.0), c, 0.0)
    }
}

/// The flight path: Region I take-off, then the smoothed plan at the cruise altitude.
#[derive(Debug, Clone)]
pub struct Trajectory {
    config: TrajectoryConfig,
    start: [f64; 3],
    cruise_altitude_m: f64,
    climb: Climb,
    profile: SpeedProfile,
    pieces: Vec<Piece>,
    /// Cumulative arc length at the start of each piece, and the total at the end.
    s_start: Vec<f64>,
    /// Waypoints of the plan (start .. target).
    waypoints: Vec<[f64; 2]>,
    /// Corner blend tangent lengths after repair, m (one per interior waypoint).
    corner_lengths_m: Vec<f64>,
    /// Smallest distance of the corridor's centre line to any building, m.
    min_clearance_m: f64,
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}
fn norm(a: [f64; 2]) -> f64 {
    a[0].hypot(a[1])
}

impl Trajectory {
    /// Builds the flight path for `scenario` through `waypoints` (2-D, start .. target, e.g. a
    /// planner's path): take-off from the scenario's start to its cruise altitude, then the
    /// smoothed plan. Errors if the config is out of range, the waypoints do not begin and end
    /// at the scenario's start and target, or the corridor cannot be made safe.
    pub fn new(
        scenario: &Scenario,
        waypoints: &[[f64; 2]],
        config: TrajectoryConfig,
    ) -> Result<Self> {
        config.validate()?;
        if waypoints.len() < 2 {
            return Err(config_err(
                "a trajectory needs at least two waypoints (start and target)",
            ));
        }
        if waypoints
            .iter()
            .any(|w| !(w[0].is_finite() && w[1].is_finite()))
        {
            return Err(config_err("waypoints must be finite"));
        }
        let st = [scenario.start[0], scenario.start[1]];
        let tg = [scenario.target[0], scenario.target[1]];
        if norm(sub(waypoints[0], st)) > 1e-6 || norm(sub(*waypoints.last().unwrap(), tg)) > 1e-6 {
            return Err(config_err(format!(
                "waypoints must run from the start {st:?} to the target {tg:?}, got {:?} .. {:?}",
                waypoints[0],
                waypoints.last().unwrap()
            )));
        }
        // Drop repeated points.
        let mut wps: Vec<[f64; 2]> = Vec::with_capacity(waypoints.len());
        for &w in waypoints {
            if wps.last().is_none_or(|l| norm(sub(w, *l)) > 1e-9) {
                wps.push(w);
            }
        }
        if wps.len() < 2 {
            wps.push(wps[0]);
        }
        let zc = scenario.cruise_altitude_m;
        let climb = Climb::new(
            scenario.start[2],
            zc - scenario.start[2],
            config.climb_rate_mps,
            config.takeoff_blend_s,
        );
        let n_corner = wps.len().saturating_sub(2);
        let seg: Vec<f64> = wps.windows(2).map(|w| norm(sub(w[1], w[0]))).collect();
        let mut lens = vec![0.0; n_corner];
        for k in 0..n_corner {
            let (a, b, c) = (wps[k], wps[k + 1], wps[k + 2]);
            let (d0, d1) = (sub(b, a), sub(c, b));
            let cosang = (d0[0] * d1[0] + d0[1] * d1[1]) / (norm(d0) * norm(d1));
            if cosang > 1.0 - 1e-9 {
                continue; // collinear: no blend
            }
            let share = |i: usize| {
                if i == 0 || i == seg.len() - 1 {
                    0.9
                } else {
                    0.5
                }
            };
            lens[k] = config
                .corner_length_m
                .min(share(k) * seg[k])
                .min(share(k + 1) * seg[k + 1]);
        }
        let required = DRONE_RADIUS_M + config.margin_m + config.check_step_m / 2.0;
        let mut traj = Trajectory {
            config,
            start: scenario.start,
            cruise_altitude_m: zc,
            climb,
            profile: SpeedProfile::new(0.0, 1.0, 1.0),
            pieces: Vec::new(),
            s_start: Vec::new(),
            waypoints: wps,
            corner_lengths_m: lens,
            min_clearance_m: f64::INFINITY,
        };
        // The take-off column.
        let near = NearIndex::new(scenario);
        let steps = ((zc - scenario.start[2]).abs() / config.check_step_m).ceil() as usize + 1;
        for i in 0..=steps {
            let z = scenario.start[2] + (zc - scenario.start[2]) * i as f64 / steps as f64;
            // exact below `required`, the only answer asked of it
            let d = near.min_distance3_below(scenario, [st[0], st[1], z], required);
            if d < required {
                return Err(Error::Plan(format!(
                    "the take-off column at {st:?} passes {d:.3} m from a building, needs {required:.3} m"
                )));
            }
        }
        for _round in 0..60 {
            traj.build_pieces();
            match traj.check(&near, scenario, required) {
                Ok(minc) => {
                    traj.min_clearance_m = minc;
                    traj.profile = SpeedProfile::new(
                        *traj.s_start.last().unwrap(),
                        config.cruise_speed_mps,
                        config.max_accel_mps2,
                    );
                    return Ok(traj);
                }
                Err(Some(corner)) => {
                    traj.corner_lengths_m[corner] *= 0.7;
                    if traj.corner_lengths_m[corner] < 1e-3 {
                        traj.corner_lengths_m[corner] = 0.0;
                    }
                }
                Err(None) => {
                    return Err(Error::Plan(format!(
                        "a straight leg of the plan passes closer than {required:.3} m to a building \
                         (ball radius {DRONE_RADIUS_M} m + margin {} m); plan with a larger clearance",
                        config.margin_m
                    )));
                }
            }
        }
        Err(Error::Plan(
            "could not repair the corner blends to clear the buildings".into(),
        ))
    }

    fn build_pieces(&mut self) {
        let w = &self.waypoints;
        self.pieces.clear();
        self.s_start.clear();
        let mut s = 0.0;
        let mut cursor = w[0];
        for k in 0..w.len() - 1 {
            let (a, b) = (w[k], w[k + 1]);
            let d = sub(b, a);
            let len = norm(d);
            let dir = [d[0] / len, d[1] / len];
            // End of the straight part: before the blend at corner k (waypoint k + 1).
            let lb = if k + 1 < w.len() - 1 {
                self.corner_lengths_m[k]
            } else {
                0.0
            };
            let end = [b[0] - lb * dir[0], b[1] - lb * dir[1]];
            let l = norm(sub(end, cursor));
            if l > 1e-9 {
                self.pieces.push(Piece::Line { a: cursor, dir });
                self.s_start.push(s);
                s += l;
            }
            cursor = end;
            if lb > 0.0 {
                let d1 = sub(w[k + 2], b);
                let dir1 = [d1[0] / norm(d1), d1[1] / norm(d1)];
                let p1 = [b[0] + lb * dir1[0], b[1] + lb * dir1[1]];
                let lam = 2.0 * lb;
                let bl = Blend::new(
                    end,
                    [lam * dir[0], lam * dir[1]],
                    p1,
                    [lam * dir1[0], lam * dir1[1]],
                );
                let l = bl.length();
                self.pieces.push(Piece::Blend(bl));
                self.s_start.push(s);
                s += l;
                cursor = p1;
            }
        }
        self.s_start.push(s);
    }

    /// Ok(min distance) or Err(Some(corner index)) / Err(None) for a leg.
    fn check(
        &self,
        near: &NearIndex,
        scenario: &Scenario,
        required: f64,
    ) -> std::result::Result<f64, Option<usize>> {
        let total = *self.s_start.last().unwrap();
        let n = (total / self.config.check_step_m).ceil() as usize + 1;
        let mut minc = f64::INFINITY;
        let mut worst: Option<(usize, f64)> = None;
        for i in 0..=n {
            let s = total * i as f64 / n as f64;
            let (p, _, _, piece) = self.curve_at(s);
            // Exact below the minimum so far, which is all the minimum and the worst sample
            // (the minimum, when below `required`) need: the same as the exact distance at
            // every sample, at the cost of the buildings within the minimum.
            let d = near.min_distance3_below(scenario, [p[0], p[1], self.cruise_altitude_m], minc);
            minc = minc.min(d);
            if d < required && worst.is_none_or(|(_, w)| d < w) {
                worst = Some((piece, d));
            }
        }
        match worst {
            None => Ok(minc),
            Some((piece, _)) => match self.pieces[piece] {
                Piece::Blend(_) => {
                    // Which corner: count blends before this piece.
                    let corner_ids: Vec<usize> = (0..self.corner_lengths_m.len())
                        .filter(|&c| self.corner_lengths_m[c] > 0.0)
                        .collect();
                    let nb = self.pieces[..piece]
                        .iter()
                        .filter(|p| matches!(p, Piece::Blend(_)))
                        .count();
                    Err(corner_ids.get(nb).copied())
                }
                Piece::Line { .. } => Err(None),
            },
        }
    }

    /// Point, unit tangent, d2p/ds2 and piece index at arc length `s` of the horizontal curve.
    #[inline]
    fn curve_at(&self, s: f64) -> ([f64; 2], [f64; 2], [f64; 2], usize) {
        let total = *self.s_start.last().unwrap();
        let s = s.clamp(0.0, total);
        if self.pieces.is_empty() {
            return (self.waypoints[0], [1.0, 0.0], [0.0, 0.0], 0);
        }
        let np = self.pieces.len();
        let i = match self.s_start[..np].binary_search_by(|v| v.partial_cmp(&s).unwrap()) {
            Ok(i) => i,
            Err(i) => i.saturating_sub(1),
        }
        .min(np - 1);
        let ls = s - self.s_start[i];
        match &self.pieces[i] {
            Piece::Line { a, dir } => (
                [a[0] + ls * dir[0], a[1] + ls * dir[1]],
                *dir,
                [0.0, 0.0],
                i,
            ),
            Piece::Blend(b) => {
                let (p, t, k) = b.at_s(ls);
                (p, t, k, i)
            }
        }
    }

    /// The references at time `t` (s from the start of the flight; clamped to [0, duration]).
    /// Allocation-free.
    #[inline]
    pub fn sample(&self, t: f64) -> Reference {
        let tc = self.climb.duration_s;
        if t < tc {
            let (z, vz, az) = self.climb.at(t);
            return Reference {
                pos_world: Vector3::new(self.start[0], self.start[1], z),
                vel_world: Vector3::new(0.0, 0.0, vz),
                acc_world: Vector3::new(0.0, 0.0, az),
            };
        }
        let (s, sd, sdd) = self.profile.at(t - tc);
        let (p, tan, k, _) = self.curve_at(s);
        Reference {
            pos_world: Vector3::new(p[0], p[1], self.cruise_altitude_m),
            vel_world: Vector3::new(tan[0] * sd, tan[1] * sd, 0.0),
            acc_world: Vector3::new(
                tan[0] * sdd + k[0] * sd * sd,
                tan[1] * sdd + k[1] * sd * sd,
                0.0,
            ),
        }
    }

    /// Total duration: take-off plus the timed curve, s.
    pub fn duration_s(&self) -> f64 {
        self.climb.duration_s + self.profile.duration_s
    }

    /// Duration of Region I (the take-off), s.
    pub fn takeoff_duration_s(&self) -> f64 {
        self.climb.duration_s
    }

    /// Length of the horizontal curve, m (the take-off adds the climb height).
    pub fn curve_length_m(&self) -> f64 {
        *self.s_start.last().unwrap()
    }

    /// The cruise speed actually used, m/s (lower than asked when the curve is too short to reach it).
    pub fn cruise_speed_mps(&self) -> f64 {
        self.profile.speed_mps
    }

    /// Cruise altitude, m.
    pub fn cruise_altitude_m(&self) -> f64 {
        self.cruise_altitude_m
    }

    /// The configuration it was built with.
    pub fn config(&self) -> &TrajectoryConfig {
        &self.config
    }

    /// The plan's waypoints (start .. target).
    pub fn waypoints(&self) -> &[[f64; 2]] {
        &self.waypoints
    }

    /// Tangent length of each corner blend after repair, m.
    pub fn corner_lengths_m(&self) -> &[f64] {
        &self.corner_lengths_m
    }

    /// Smallest distance from the corridor's centre line to a building, m (at least the ball
    /// radius plus the margin).
    pub fn min_clearance_m(&self) -> f64 {
        self.min_clearance_m
    }

    /// End point (the target), m.
    pub fn end(&self) -> Vector3<f64> {
        self.sample(self.duration_s()).pos_world
    }

    /// Times at which the pieces of the path join (end of take-off, and each line / blend
    /// join), s: where C2 continuity is to be checked.
    pub fn join_times_s(&self) -> Vec<f64> {
        let mut out = vec![self.climb.duration_s];
        for &s in &self.s_start[1..self.s_start.len() - 1] {
            out.push(self.climb.duration_s + self.time_at_s(s));
        }
        out
    }

    /// Time (after the take-off) at which the profile reaches arc length `s`.
    fn time_at_s(&self, s: f64) -> f64 {
        let (mut lo, mut hi) = (0.0, self.profile.duration_s);
        for _ in 0..100 {
            let m = 0.5 * (lo + hi);
            if self.profile.at(m).0 < s {
                lo = m;
            } else {
                hi = m;
            }
        }
        0.5 * (lo + hi)
    }

    /// The per-region flight-path equations in the form of the paper's Eqs. 30-34: Region I
    /// the take-off, then one region per leg of the plan (bounded at the middle of each corner
    /// blend), each a least-squares cubic of the dependent horizontal coordinate in the
    /// independent one (the axis the region spans most), at `Z_d` = the cruise altitude.
    pub fn equations(&self) -> Vec<RegionEquation> {
        const ROMAN: [&str; 12] = [
            "I", "II", "III", "IV", "V", "VI", "VII", "VIII", "IX", "X", "XI", "XII",
        ];
        let name = |i: usize| {
            format!(
                "Region {}",
                ROMAN
                    .get(i)
                    .map(|s| s.to_string())
                    .unwrap_or(format!("{}", i + 1))
            )
        };
        let (x0, y0, z0) = (self.start[0], self.start[1], self.start[2]);
        let c = self.climb;
        let mut out = vec![RegionEquation {
            name: name(0),
            t_start_s: 0.0,
            t_end_s: c.duration_s,
            independent: 't',
            coeffs: vec![z0 - c.rate * c.blend / 2.0, c.rate],
            z_m: self.cruise_altitude_m,
            max_fit_error_m: c.rate * c.blend / 2.0,
            text: if c.blend > 0.0 {
                format!(
                    "X_d = {x0}; Y_d = {y0}; Z_d = {:.4} + {} t for t in [{:.2}, {:.2}] s (quintic blends of {} s at both ends)",
                    z0 - c.rate * c.blend / 2.0,
                    c.rate,
                    c.blend,
                    c.duration_s - c.blend,
                    c.blend
                )
            } else {
                format!("X_d = {x0}; Y_d = {y0}; Z_d = {z0} + {} t", c.rate)
            },
        }];
        // Region boundaries in arc length: 0, the middle of each blend, the end.
        let mut bounds = vec![0.0];
        for (i, p) in self.pieces.iter().enumerate() {
            if let Piece::Blend(b) = p {
                bounds.push(self.s_start[i] + b.length() / 2.0);
            }
        }
        bounds.push(self.curve_length_m());
        for r in 0..bounds.len() - 1 {
            let (sa, sb) = (bounds[r], bounds[r + 1]);
            const NS: usize = 64;
            let pts: Vec<[f64; 2]> = (0..=NS)
                .map(|i| self.curve_at(sa + (sb - sa) * i as f64 / NS as f64).0)
                .collect();
            let (xr, yr) = range2(&pts);
            let ind = if xr >= yr { 0 } else { 1 };
            let (u, v): (Vec<f64>, Vec<f64>) = pts.iter().map(|p| (p[ind], p[1 - ind])).unzip();
            let coeffs = fit_cubic(&u, &v);
            let err = u
                .iter()
                .zip(&v)
                .map(|(&a, &b)| (poly(&coeffs, a) - b).abs())
                .fold(0.0, f64::max);
            let (iv, dv) = if ind == 0 {
                ("X_d", "Y_d")
            } else {
                ("Y_d", "X_d")
            };
            let mut text = format!("{dv} = ");
            for (p, &cf) in coeffs.iter().enumerate().rev() {
                let term = match p {
                    0 => format!("{cf:+.6e}"),
                    1 => format!("{cf:+.6e} {iv}"),
                    _ => format!("{cf:+.6e} {iv}^{p}"),
                };
                text.push_str(&term);
                text.push(' ');
            }
            text.push_str(&format!("; Z_d = {}", self.cruise_altitude_m));
            let t0 = c.duration_s + self.time_at_s(sa);
            let t1 = c.duration_s + self.time_at_s(sb);
            out.push(RegionEquation {
                name: name(r + 1),
                t_start_s: t0,
                t_end_s: t1,
                independent: if ind == 0 { 'x' } else { 'y' },
                coeffs: coeffs.to_vec(),
                z_m: self.cruise_altitude_m,
                max_fit_error_m: err,
                text,
            });
        }
        out
    }
}

fn range2(p: &[[f64; 2]]) -> (f64, f64) {
    let f = |k: usize| {
        let (lo, hi) = p
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), q| {
                (l.min(q[k]), h.max(q[k]))
            });
        hi - lo
    };
    (f(0), f(1))
}

fn poly(c: &[f64; 4], x: f64) -> f64 {
    c[0] + x * (c[1] + x * (c[2] + x * c[3]))
}

/// Least-squares cubic `v = c0 + c1 u + c2 u^2 + c3 u^3`, fitted in a centred and scaled
/// variable and expanded back to raw `u` (the paper's form).
fn fit_cubic(u: &[f64], v: &[f64]) -> [f64; 4] {
    let n = u.len() as f64;
    let m = u.iter().sum::<f64>() / n;
    let h = u
        .iter()
        .map(|x| (x - m).abs())
        .fold(0.0, f64::max)
        .max(1e-9);
    let mut a = [[0.0; 5]; 4];
    for (&x, &y) in u.iter().zip(v) {
        let xi = (x - m) / h;
        let pw = [1.0, xi, xi * xi, xi * xi * xi];
        for r in 0..4 {
            for c in 0..4 {
                a[r][c] += pw[r] * pw[c];
            }
            a[r][4] += pw[r] * y;
        }
    }
    // Gaussian elimination with partial pivoting (regularised for degenerate spans).
    for (r, row) in a.iter_mut().enumerate() {
        row[r] += 1e-12;
    }
    for col in 0..4 {
        let piv = (col..4)
            .max_by(|&i, &j| a[i][col].abs().partial_cmp(&a[j][col].abs()).unwrap())
            .unwrap();
        a.swap(col, piv);
        for r in 0..4 {
            if r != col {
                let f = a[r][col] / a[col][col];
                for c in col..5 {
                    a[r][c] -= f * a[col][c];
                }
            }
        }
    }
    let q: [f64; 4] = std::array::from_fn(|i| a[i][4] / a[i][i]);
    // v = sum q_k ((u - m)/h)^k  ->  raw coefficients.
    let mut out = [0.0; 4];
    let binom = [
        [1.0, 0.0, 0.0, 0.0],
        [1.0, 1.0, 0.0, 0.0],
        [1.0, 2.0, 1.0, 0.0],
        [1.0, 3.0, 3.0, 1.0],
    ];
    for k in 0..4 {
        let scale = q[k] / h.powi(k as i32);
        for j in 0..=k {
            // (u - m)^k = sum_j C(k, j) u^j (-m)^(k - j)
            out[j] += scale * binom[k][j] * (-m).powi((k - j) as i32);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_profile_is_rest_to_rest_and_c2() {
        let p = SpeedProfile::new(100.0, 2.0, 0.5);
        assert_eq!(p.at(0.0), (0.0, 0.0, 0.0));
        let (s, v, a) = p.at(p.duration_s);
        assert!((s - 100.0).abs() < 1e-9 && v == 0.0 && a == 0.0);
        let e = 1e-7;
        for t in [p.ramp_s, p.duration_s - p.ramp_s] {
            let (s0, v0, a0) = p.at(t - e);
            let (s1, v1, a1) = p.at(t + e);
            assert!((s1 - s0).abs() < 1e-5 && (v1 - v0).abs() < 1e-5 && (a1 - a0).abs() < 1e-5);
        }
        // Numerical derivative agrees.
        let t = 3.0;
        let (s0, v0, _) = p.at(t - 1e-5);
        let (s1, v1, _) = p.at(t + 1e-5);
        let (_, v, a) = p.at(t);
        assert!(((s1 - s0) / 2e-5 - v).abs() < 1e-6);
        assert!(((v1 - v0) / 2e-5 - a).abs() < 1e-6);
    }

    #[test]
    fn blend_arc_length_inverts() {
        let b = Blend::new([0.0, 0.0], [8.0, 0.0], [4.0, 4.0], [0.0, 8.0]);
        for s in [0.0, 0.3, 1.7, 3.3, b.length()] {
            let u = b.u_at(s);
            // Independent: a fine composite quadrature from 0 to u.
            let back: f64 = (0..200)
                .map(|i| b.arc(u * i as f64 / 200.0, u * (i + 1) as f64 / 200.0))
                .sum();
            assert!((back - s).abs() < 1e-6, "{s} -> {u} -> {back}");
        }
    }

    #[test]
    fn cubic_fit_recovers_a_cubic() {
        let u: Vec<f64> = (0..40).map(|i| 100.0 + i as f64 * 3.0).collect();
        let c = [15.0, 2.17e-4, 5e-4, 1e-6];
        let v: Vec<f64> = u.iter().map(|&x| poly(&c, x)).collect();
        let f = fit_cubic(&u, &v);
        for &x in &u {
            assert!((poly(&f, x) - poly(&c, x)).abs() < 1e-6);
        }
    }
}
