//! The sensed pilot's replanning: a plan on the seen map from the reference (at rest, or in
//! flight through a quintic transition), down a ladder of clearances and planners within a CPU
//! budget, an escape step first when the stop point is too close to a seen face, and the
//! conflict check of newly seen cells against the rest of the current segment (the replan and
//! escape notes of [`super`]).

use std::sync::Arc;
use std::time::Instant;

use nalgebra::Vector3;

use super::{CHUNK, ReactivePilot, Sample, thread_cpu_s};
use crate::baseline::plan::{Algorithm, PlanOptions, plan};
use crate::baseline::quintic::Quintic;
use crate::baseline::trajectory::{Reference, Trajectory};
use crate::world::{Rect, Scenario};

/// A replan at rest that failed is tried again after this long, with the next seed, s.
pub const RETRY_S: f64 = 0.2;

/// CPU budget of one replan, s (the 10 ms target).
pub const REPLAN_BUDGET_S: f64 = 0.010;

/// On an escape leg, a newly seen hit conflicts only closer than this, m (the ball's radius
/// plus 0.15).
pub(super) const ESCAPE_FLOOR_M: f64 = crate::world::DRONE_RADIUS_M + 0.15;

/// One (re)plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Replan {
    /// Flight time at which the plan was made, s.
    pub t_s: f64,
    /// CPU time of the plan (the thread's): merging the map, planning and building the
    /// trajectory, s.
    pub cpu_s: f64,
    /// Wall time of the same, s.
    pub wall_s: f64,
    /// Of which the metaheuristic (the planner's own timing), s.
    pub plan_s: f64,
    /// Clearance that succeeded, m (NaN if none did).
    pub clearance_m: f64,
    /// Seen rectangles handed to the planner.
    pub obstacles: usize,
    /// The plan's waypoints (empty if it failed).
    pub waypoints: Vec<[f64; 2]>,
    /// Whether a trajectory was built.
    pub ok: bool,
}

/// An in-flight transition: the C2 quintic in time from one reference (p, v, a) to another over
/// `dur_s`, from `t_start`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Transition {
    pub(super) t_start: f64,
    pub(super) dur_s: f64,
    pub(super) q: Quintic<3>,
}

impl Transition {
    pub(super) fn new(t_start: f64, dur_s: f64, a: &Reference, b: &Reference) -> Self {
        let ends = |r: &Reference| -> ([f64; 3], [f64; 3], [f64; 3]) {
            (r.pos_world.into(), r.vel_world.into(), r.acc_world.into())
        };
        Transition {
            t_start,
            dur_s,
            q: Quintic::between(ends(a), ends(b), dur_s),
        }
    }

    pub(super) fn at(&self, t: f64) -> Reference {
        let u = (t - self.t_start).clamp(0.0, self.dur_s);
        let (p, v, a) = self.q.eval(u);
        Reference {
            pos_world: p.into(),
            vel_world: v.into(),
            acc_world: a.into(),
        }
    }
}

/// The current trajectory: its local time 0 is segment time `t0`, entered through an optional
/// quintic transition. Segment time is the governor's clock `tau`.
#[derive(Debug, Clone)]
pub(super) struct Segment {
    pub(super) traj: Arc<Trajectory>,
    pub(super) t0: f64,
    pub(super) trans: Option<Transition>,
}

impl Segment {
    pub(super) fn base(&self, t: f64) -> Reference {
        match &self.trans {
            Some(q) if t < q.t_start + q.dur_s => q.at(t),
            _ => self.traj.sample(t - self.t0),
        }
    }

    /// The reference at segment time `tau` with the clock running at rate `w` (changing at
    /// `wdot`): the trajectory's position, `w` times its velocity, `w^2 a + wdot v`.
    pub(super) fn warped(&self, tau: f64, w: f64, wdot: f64) -> Reference {
        let r = self.base(tau);
        Reference {
            pos_world: r.pos_world,
            vel_world: r.vel_world * w,
            acc_world: r.acc_world * (w * w) + r.vel_world * wdot,
        }
    }

    /// Segment time at which the trajectory ends at rest.
    pub(super) fn end_s(&self) -> f64 {
        self.t0 + self.traj.duration_s()
    }
}

impl ReactivePilot {
    /// Plans from the reference `from` at global time `t`; true if a new trajectory took over.
    /// At rest (or below the cruise altitude) the new trajectory starts at `from`; in flight
    /// (`flying`) a quintic transition joins `from` to the new trajectory at the end of its
    /// speed-up, and the plan fails if that transition is not clear of the seen obstacles.
    pub(super) fn replan(&mut self, t: f64, from: Reference, flying: bool) -> bool {
        let c0 = Instant::now();
        self.plans += 1;
        let p = from.pos_world;
        let start = [p.x, p.y, p.z.min(self.cfg.cruise_altitude_m).max(0.0)];
        let cpu0 = thread_cpu_s();
        let mut rec = Replan {
            t_s: t,
            cpu_s: 0.0,
            wall_s: 0.0,
            plan_s: 0.0,
            clearance_m: f64::NAN,
            obstacles: 0,
            waypoints: Vec::new(),
            ok: false,
        };
        let (sc, left_out) = match self.map.scenario_and_left_out(
            "sensed",
            start,
            self.target,
            self.cfg.cruise_altitude_m,
        ) {
            Ok(x) => x,
            Err(_) => {
                rec.wall_s = c0.elapsed().as_secs_f64();
                rec.cpu_s = thread_cpu_s() - cpu0;
                self.replans.push(rec);
                return false;
            }
        };
        rec.obstacles = sc.buildings.len();
        let tc = &self.cfg.trajectory;
        let required = crate::world::DRONE_RADIUS_M + tc.margin_m + tc.check_step_m / 2.0;
        let c_min = required + 0.1;
        let c_first = self.cfg.plan.clearance_m.max(c_min);
        // The start must lie outside the grown obstacles: clearances below its distance. The
        // planners grow a box by `c` on each side (square corners), so what counts is the
        // largest per-axis gap (the L-infinity distance), not the Euclidean one, near a corner.
        let d_start = sc
            .buildings
            .iter()
            .map(|b| b.footprint().distance([start[0], start[1]]))
            .fold(f64::INFINITY, f64::min);
        let d_box = sc
            .buildings
            .iter()
            .map(|b| box_gap(&b.footprint(), [start[0], start[1]]))
            .fold(f64::INFINITY, f64::min);
        let mut ladder: Vec<(Algorithm, f64)> = Vec::new();
        for (alg, c) in [
            (self.cfg.algorithm, c_first),
            (self.cfg.algorithm, 0.75 * c_first + 0.25 * c_min),
            (self.cfg.algorithm, 0.5 * (c_first + c_min)),
            (self.cfg.algorithm, c_min),
            (Algorithm::Visibility, 0.5 * (c_first + c_min)),
            (Algorithm::Visibility, c_min),
        ] {
            let c = c.min(d_box - 0.02);
            if c >= required && !ladder.contains(&(alg, c)) {
                ladder.push((alg, c));
            }
        }
        let seed = self.cfg.plan.seed.wrapping_add(self.plans - 1);
        // Closer than the clearance to a seen obstacle: first step straight out to the full
        // clearance (away from the nearest obstacle if that is clear, else the clear direction
        // closest to the target), and plan from there.
        // The seen boxes the scenario left out (within the drone's radius of the start: the
        // hits of a wall the drone hovers beside) count for the escape too. Without them the
        // plan runs straight through that wall, whose cells are never seen free, and the
        // governor holds the drone there for good (docs/scale.md, section 5). Escaping, the
        // plan starts where they are back in the scenario.
        let near_start =
            |b: &&crate::world::Building| b.distance3(start) < crate::world::DRONE_RADIUS_M * 1.01;
        let hidden: Vec<crate::world::Building> =
            left_out.iter().filter(near_start).cloned().collect();
        let d_hidden = hidden
            .iter()
            .map(|b| box_gap(&b.footprint(), [start[0], start[1]]))
            .fold(f64::INFINITY, f64::min);
        // the nearest seen box, the left-out ones included (Euclidean)
        let d_near = hidden
            .iter()
            .map(|b| b.footprint().distance([start[0], start[1]]))
            .fold(d_start, f64::min);
        let d_esc = d_box.min(d_hidden);
        let mut escape: Option<(Scenario, [f64; 2])> = None;
        if d_esc < c_first {
            let mut all = sc.clone();
            all.buildings.extend(hidden.iter().cloned());
            escape = escape_point(
                &all,
                [start[0], start[1]],
                [self.target[0], self.target[1]],
                d_esc,
                c_first,
            )
            .and_then(|e| {
                all.start = [e[0], e[1], start[2]];
                all.validate().ok().map(|_| (all, e))
            });
        }
        if escape.is_some() {
            ladder.insert(0, (self.cfg.algorithm, c_first));
        }
        for (li, (alg, c)) in ladder.into_iter().enumerate() {
            // A replan keeps to its CPU budget: once half of it is spent, only the (fast) exact
            // planner is tried.
            if li > 0
                && alg != Algorithm::Visibility
                && thread_cpu_s() - cpu0 > 0.5 * REPLAN_BUDGET_S
            {
                continue;
            }
            let o = PlanOptions {
                clearance_m: c,
                seed,
                reference: false,
                ..self.cfg.plan
            };
            let (scp, pre) = match (&escape, li) {
                (Some((se, e)), 0) => (se, Some(*e)),
                _ => (&sc, None),
            };
            let Ok(mut r) = plan(scp, alg, &o) else {
                continue;
            };
            rec.plan_s += r.seconds;
            if !r.collision_free {
                continue;
            }
            if pre.is_some() {
                r.waypoints.insert(0, [start[0], start[1]]);
            }
            let mut tcfg = self.cfg.trajectory;
            if d_start < required + 0.01 {
                // Already closer than the margin (seen late): fly out with the margin it has,
                // and closer than half the check's sample step allows (braked to rest beside a
                // wall seen late), with a finer step: else no trajectory from here passes the
                // check, and the drone hovers there for good (docs/scale.md, section 5).
                let room = d_start - crate::world::DRONE_RADIUS_M - 0.005;
                if room > 1e-3 && room < tcfg.check_step_m / 2.0 {
                    tcfg.check_step_m = 2.0 * room;
                }
                tcfg.margin_m =
                    (d_start - crate::world::DRONE_RADIUS_M - tcfg.check_step_m / 2.0 - 0.02)
                        .max(0.0);
            }
            let Ok(traj) = Trajectory::new(&sc, &r.waypoints, tcfg) else {
                continue;
            };
            let traj = Arc::new(traj);
            let trans = if flying {
                match self.transition(t, &from, &traj, &sc, required) {
                    Some(q) => Some(q),
                    None => continue,
                }
            } else {
                None
            };
            rec.clearance_m = c;
            self.exempt_s = match pre {
                // (a stop point closer than the floor to a wall: only hits closer than the
                // stop point itself conflict on the way out)
                Some(e) => (
                    (e[0] - start[0]).hypot(e[1] - start[1]) + 0.3,
                    ESCAPE_FLOOR_M
                        .min(d_near - 0.01)
                        .max(crate::world::DRONE_RADIUS_M),
                ),
                None => (0.0, 0.0),
            };
            rec.waypoints = r.waypoints;
            rec.ok = true;
            match trans {
                Some((q, t0)) => self.install(traj, t, t0, Some(q)),
                None => self.install(traj, t, t, None),
            }
            break;
        }
        rec.wall_s = c0.elapsed().as_secs_f64();
        rec.cpu_s = thread_cpu_s() - cpu0;
        self.replans.push(rec);
        self.replans.last().unwrap().ok
    }

    /// A quintic from `from` (at `t`) onto `traj` at the end of its speed-up; (transition, the
    /// global time of the trajectory's local 0), if clear of the seen obstacles by `required`
    /// and within 1.5 m/s^2.
    pub(super) fn transition(
        &self,
        t: f64,
        from: &Reference,
        traj: &Trajectory,
        sc: &Scenario,
        required: f64,
    ) -> Option<(Transition, f64)> {
        let v1 = traj.cruise_speed_mps();
        let ramp = 1.875 * v1 / traj.config().max_accel_mps2;
        let tau1 = traj.takeoff_duration_s()
            + ramp.min(0.5 * (traj.duration_s() - traj.takeoff_duration_s()));
        let to = traj.sample(tau1);
        let d = (to.pos_world - from.pos_world).norm();
        let v0 = from.vel_world.norm();
        let dur = (2.0 * d / (v0 + to.vel_world.norm()).max(0.1)).max(0.5);
        let q = Transition::new(t, dur, from, &to);
        let n = (dur / 0.05).ceil() as usize;
        for i in 0..=n {
            let r = q.at(t + dur * i as f64 / n as f64);
            if r.acc_world.norm() > 1.5 {
                return None;
            }
            let p = [r.pos_world.x, r.pos_world.y, r.pos_world.z];
            if sc.buildings.iter().any(|b| b.distance3(p) < required) || !sc.bounds.contains(p) {
                return None;
            }
        }
        Some((q, t + dur - tau1))
    }

    pub(super) fn install(
        &mut self,
        traj: Arc<Trajectory>,
        t_start: f64,
        t0: f64,
        trans: Option<Transition>,
    ) {
        let step = self.cfg.check_step_m;
        self.seg = Segment { traj, t0, trans };
        // The new segment starts where the old reference was (position, velocity and
        // acceleration, or at rest): its clock starts at `t_start`, at its own speed.
        self.tau = t_start;
        self.w = 1.0;
        self.wdot = 0.0;
        self.hold = false;
        let end = self.seg.end_s().max(t_start);
        self.samples.clear();
        self.chunks.clear();
        let mut s = 0.0;
        let mut last = self.seg.base(t_start).pos_world;
        // Time step: the check step at the fastest of cruise and climb speed.
        let c = self.seg.traj.config();
        let vmax = c.cruise_speed_mps.max(c.climb_rate_mps);
        let dt = (step / vmax).max(1e-3);
        let n = ((end - t_start) / dt).ceil() as usize + 1;
        let a_turn = self.cfg.turn_accel_mps2;
        for i in 0..=n {
            let tg = (t_start + i as f64 * dt).min(end);
            let r = self.seg.base(tg);
            let p = r.pos_world;
            s += (p - last).norm();
            last = p;
            // curvature |v x a| / |v|^3 of the path; the turn allows sqrt(a_turn / kappa)
            let v = r.vel_world.norm();
            let v_turn = if v > 1e-6 {
                let kappa = r.vel_world.cross(&r.acc_world).norm() / (v * v * v);
                if kappa > 1e-9 {
                    (a_turn / kappa).sqrt()
                } else {
                    f64::INFINITY
                }
            } else {
                f64::INFINITY
            };
            self.samples.push(Sample {
                tau: tg,
                s,
                xy: [p.x, p.y],
                v_turn,
            });
        }
        for c in self.samples.chunks(CHUNK) {
            let mut r = Rect {
                x0: f64::INFINITY,
                y0: f64::INFINITY,
                x1: f64::NEG_INFINITY,
                y1: f64::NEG_INFINITY,
            };
            for x in c {
                r.x0 = r.x0.min(x.xy[0]);
                r.y0 = r.y0.min(x.xy[1]);
                r.x1 = r.x1.max(x.xy[0]);
                r.y1 = r.y1.max(x.xy[1]);
            }
            self.chunks.push(r);
        }
        self.conflict_s = None;
        self.replan_at = None;
        // The new trajectory clears everything seen so far (it was built on it): only what is
        // seen from now on can conflict.
    }

    /// Checks the changed cells (or all cells) against the rest of the current segment.
    pub(super) fn check_conflicts(&mut self, all: bool) {
        if self.hold || self.samples.is_empty() {
            return;
        }
        let i_now = self.i_now();
        let trig = self.cfg.trigger_m;
        let boxes: Vec<Rect> = if all {
            self.map.cells().iter().map(|c| c.hits).collect()
        } else {
            self.map.changed().map(|c| c.hits).collect()
        };
        for b in boxes {
            let mut ci = i_now / CHUNK;
            while ci < self.chunks.len() {
                let cb = self.chunks[ci];
                if rect_gap(&cb, &b) < trig {
                    let lo = (ci * CHUNK).max(i_now);
                    let hi = ((ci + 1) * CHUNK).min(self.samples.len());
                    let (ex_s, ex_d) = self.exempt_s;
                    if let Some(x) = self.samples[lo..hi].iter().find(|x| {
                        let d = b.distance(x.xy);
                        d < trig && !(x.s < ex_s && d >= ex_d)
                    }) {
                        if self.conflict_s.is_none_or(|c| x.s < c) {
                            self.conflict_s = Some(x.s);
                        }
                        break;
                    }
                }
                ci += 1;
            }
        }
    }

    /// Plans again from `p` at rest on the ground (after the filter settled); if that fails,
    /// the current plan is kept, moved nowhere: the pilot then holds and retries as after a
    /// stop.
    pub(super) fn start_from(&mut self, p: Vector3<f64>) {
        let t = self.time_s();
        let from = Reference {
            pos_world: Vector3::new(p.x, p.y, p.z.max(0.0)),
            ..Default::default()
        };
        if !self.replan(t, from, false) {
            self.hold = true;
            self.w = 0.0;
            self.replan_at = Some(t + RETRY_S);
        }
        self.last_ref = self.reference();
    }
}

/// A point at clearance `c_first` + 0.1 from every obstacle of `sc`, reached from `p` (at
/// `d_start` from the nearest) by a straight step that never gets closer than `d_start` - 0.01:
/// away from the nearest obstacle if possible, else the direction closest to `target`.
pub(super) fn escape_point(
    sc: &Scenario,
    p: [f64; 2],
    target: [f64; 2],
    d_start: f64,
    c_first: f64,
) -> Option<[f64; 2]> {
    let dist = |q: [f64; 2]| {
        sc.buildings
            .iter()
            .map(|b| box_gap(&b.footprint(), q))
            .fold(f64::INFINITY, f64::min)
    };
    let mut dirs: Vec<[f64; 2]> = Vec::with_capacity(17);
    if let Some(b) = sc.buildings.iter().min_by(|a, b| {
        a.footprint()
            .distance(p)
            .total_cmp(&b.footprint().distance(p))
    }) {
        let f = b.footprint();
        let q = [p[0].clamp(f.x0, f.x1), p[1].clamp(f.y0, f.y1)];
        let (dx, dy) = (p[0] - q[0], p[1] - q[1]);
        let n = dx.hypot(dy);
        if n > 1e-6 {
            dirs.push([dx / n, dy / n]);
        }
    }
    let (tx, ty) = (target[0] - p[0], target[1] - p[1]);
    let tn = tx.hypot(ty).max(1e-9);
    let mut ring: Vec<[f64; 2]> = (0..16)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 16.0;
            [a.cos(), a.sin()]
        })
        .collect();
    ring.sort_by(|a, b| (b[0] * tx + b[1] * ty).total_cmp(&(a[0] * tx + a[1] * ty)));
    let _ = tn;
    dirs.extend(ring);
    for d in dirs {
        for go in [
            c_first + 0.1 - d_start,
            c_first + 0.6 - d_start,
            c_first + 1.5 - d_start,
        ] {
            let e = [p[0] + d[0] * go, p[1] + d[1] * go];
            if dist(e) < c_first || !sc.bounds.contains([e[0], e[1], sc.cruise_altitude_m]) {
                continue;
            }
            let n = (go / 0.05).ceil() as usize;
            if (1..n).all(|i| {
                let u = go * i as f64 / n as f64;
                dist([p[0] + d[0] * u, p[1] + d[1] * u]) >= d_start - 0.01
            }) {
                return Some(e);
            }
        }
    }
    None
}

/// The L-infinity distance from `p` to the rectangle (0 inside): `p` is outside the rectangle
/// grown by `c` on each side exactly when this exceeds `c`.
pub(super) fn box_gap(r: &Rect, p: [f64; 2]) -> f64 {
    let dx = (r.x0 - p[0]).max(p[0] - r.x1).max(0.0);
    let dy = (r.y0 - p[1]).max(p[1] - r.y1).max(0.0);
    dx.max(dy)
}

pub(super) fn rect_gap(a: &Rect, b: &Rect) -> f64 {
    let dx = (a.x0 - b.x1).max(b.x0 - a.x1).max(0.0);
    let dy = (a.y0 - b.y1).max(b.y0 - a.y1).max(0.0);
    dx.hypot(dy)
}
