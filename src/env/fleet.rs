//! A fleet: 1 to [`MAX_DRONES`] drones in one world (docs/fleets.md). Each drone is a single
//! [`Env`] on its own mission (its start and target in the fleet's map; all share the map's
//! collision world and the configuration), so its physics, realism, onboard loops and reward
//! are the single env's. The fleet steps them in lock step, one physics step at a time, and
//! adds what the single env cannot know:
//!
//! - drone-drone contact: two drones touch when their balls of [`DRONE_RADIUS_M`] meet at any
//!   time within a physics step (the exact minimum distance of two straight, uniformly flown
//!   segments, [`swept_min_distance`]); both end with `Collision::Drone(other)`;
//! - the sensors see the other drones as those balls (the lidar, the rings and the depth
//!   camera, `Env::others`); each drone's depth image is its env's ([`Fleet::depth_image`]);
//! - each drone's observation ends with the relative position and velocity of its
//!   `neighbours` nearest drones ([`NEIGHBOUR_LEN`] values each).
//!
//! A drone that has ended (success, contact, stall or time limit) leaves the world: it is
//! neither seen nor touched, and its row holds its last observation. With one drone, a fleet's
//! episode is the single env's, bit for bit (`tests/fleet.rs`). Nothing is allocated per step.

use std::sync::Arc;

use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::config::EnvConfig;
use super::observation::ObservationKind;
use super::single::{Env, ScenarioSource, SourceSnapshot, StepOutcome, decode, encode};
use super::task::TASK_PATH_CLEARANCE_M;
use super::termination::Collision;
use crate::error::{Error, Result};
use crate::world::{DRONE_RADIUS_M, Obstacles, Scenario, World, reachable, shared_obstacles};

/// Most drones in one fleet.
pub const MAX_DRONES: usize = 64;
/// Drawn missions: every start and target at least this far from every building footprint,
/// from the bounds' sides and from every other start and target, m.
pub const MISSION_CLEARANCE_M: f64 = 3.0;
/// Given missions: two starts (and two targets) at least this far apart, m.
pub const MIN_MISSION_SEPARATION_M: f64 = 1.0;
/// The separation term's default distance, m: the deconfliction's default separation.
pub const DEFAULT_SEPARATION_M: f64 = 2.0;
/// Most weight of the separation term (as the single env's reward terms).
pub const MAX_SEPARATION_WEIGHT: f64 = crate::env::MAX_REWARD_TERM;
/// Values per neighbour in an observation: present (1, or 0 for an empty slot), the relative
/// position (3) and the relative velocity (3).
pub const NEIGHBOUR_LEN: usize = 7;
/// Values per drone in [`Fleet::state`]: live (1 or 0), position (3), velocity (3), Euler
/// angles (3), Euler rates (3) and target (3), world frame, SI units.
pub const FLEET_STATE_LEN: usize = 16;
/// The seed of the missions' draw is the reset seed xor this ("FLEETMIS" in ASCII): the
/// draw takes nothing from any drone's generator.
const MISSION_STREAM: u64 = 0x464c_4545_544d_4953;
/// Drone `i` is reset with the fleet's seed plus `i` times this (drone 0 with the seed itself,
/// so that a fleet of one is the single env).
const DRONE_SEED_STEP: u64 = 0x9e37_79b9_7f4a_7c15;
/// Draws per point before a mission draw gives up.
const DRAW_TRIES: usize = 4000;
/// Starts per mission, and targets per start, before a mission draw gives up.
const MISSION_TRIES: usize = 16;
/// The egocentric neighbour slice's position scale is the lidar range; its velocity scale
/// this, m/s (as the egocentric velocity slice's).
const NEIGHBOUR_VELOCITY_SCALE: f64 = 5.0;

/// One drone's mission: where it starts and where it must go, m.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Mission {
    pub start: [f64; 3],
    pub target: [f64; 3],
}

/// Where a fleet's missions come from.
#[derive(Debug, Clone, PartialEq)]
pub enum Missions {
    /// These missions, one per drone, in every episode (a fixed scenario only).
    Given(Vec<Mission>),
    /// This many drones: drone 0 flies the map's own start and target, the others missions
    /// drawn from the reset seed ([`MISSION_CLEARANCE_M`]).
    Drawn(usize),
}

impl Missions {
    /// Number of drones.
    pub fn len(&self) -> usize {
        match self {
            Missions::Given(m) => m.len(),
            Missions::Drawn(n) => *n,
        }
    }

    /// Never true for a valid fleet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The exact minimum distance between two points moving uniformly along straight segments
/// over the same interval, `a0 -> a1` and `b0 -> b1` (the relative motion is a straight
/// segment, the nearest point of which to the origin is the answer).
#[inline]
pub fn swept_min_distance(
    a0: &Vector3<f64>,
    a1: &Vector3<f64>,
    b0: &Vector3<f64>,
    b1: &Vector3<f64>,
) -> f64 {
    let d0 = a0 - b0;
    let v = (a1 - a0) - (b1 - b0);
    let vv = v.dot(&v);
    let t = if vv > 0.0 {
        (-d0.dot(&v) / vv).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (d0 + v * t).norm()
}

/// A fleet of drones in one world.
#[derive(Debug, Clone)]
pub struct Fleet {
    envs: Vec<Env>,
    /// The map: a fixed scenario or procedural cities (never a pool).
    map: ScenarioSource,
    missions: Missions,
    neighbours: usize,
    /// The current map scenario (its own start and target) and its world.
    scenario: Arc<Scenario>,
    world: Arc<World>,
    /// This episode's missions.
    current: Vec<Mission>,
    /// The generator of the reset seeds when `reset(None)`.
    rng: ChaCha8Rng,
    single_len: usize,
    obs: Vec<f32>,
    outcomes: Vec<StepOutcome>,
    live: Vec<bool>,
    // per-step scratch, sized once
    before: Vec<Vector3<f64>>,
    after: Vec<Vector3<f64>>,
    moving: Vec<bool>,
    /// How far each moving drone moved in the physics step just taken, m.
    moved: Vec<f64>,
    endings: Vec<Option<(bool, bool, Option<Collision>)>>,
    /// The candidates of one row ((squared distance, index), nearest first once sorted), and
    /// each drone's other flying drones in the order of the last step's distances (row `i` of
    /// `n`, `order_len[i]` long).
    cand: Vec<(f64, usize)>,
    order: Vec<usize>,
    order_len: Vec<usize>,
    /// Each drone's velocity and whether it still flies, gathered once per observation.
    vel: Vec<Vector3<f64>>,
    flying: Vec<bool>,
    /// The drones that still fly, in order (gathered with `flying`; in a physics step, the
    /// drones that move in it).
    fly: Vec<usize>,
    /// The smallest distance between the centres of two live drones this episode, m.
    min_separation_m: f64,
    /// The separation term of the reward: (weight, distance m) ([`Fleet::set_separation`]).
    separation: (f64, f64),
    needs_reset: bool,
}

fn config_err(msg: String) -> Error {
    Error::Config(msg)
}

impl Fleet {
    /// A fleet with the env configuration `cfg` on `map`'s scenarios, flying `missions`, each
    /// drone observing its `neighbours` nearest drones.
    pub fn new(
        cfg: EnvConfig,
        map: ScenarioSource,
        missions: Missions,
        neighbours: usize,
    ) -> Result<Self> {
        let n = missions.len();
        if !(1..=MAX_DRONES).contains(&n) {
            return Err(config_err(format!(
                "a fleet of {n} drones; allowed: 1 to {MAX_DRONES} (n_drones, or one mission each)"
            )));
        }
        if neighbours >= MAX_DRONES {
            return Err(config_err(format!(
                "neighbours = {neighbours}; allowed: 0 to {}",
                MAX_DRONES - 1
            )));
        }
        if cfg.task.target_distance_m.is_some() {
            return Err(config_err(
                "target_distance is not available with a fleet: each drone's target is its \
                 mission's (give missions, or n_drones to draw them)"
                    .into(),
            ));
        }
        let (scenario, world) = match &map {
            ScenarioSource::Fixed(s, w) => (s.clone(), w.clone()),
            ScenarioSource::Random(p) => {
                if matches!(missions, Missions::Given(_)) {
                    return Err(config_err(
                        "missions need a fixed scenario; with scenario=\"random\" give \
                         n_drones and the missions are drawn in each city"
                            .into(),
                    ));
                }
                let s = Scenario::random(0, p)?;
                let w = Arc::new(World::new(&s, DRONE_RADIUS_M));
                (Arc::new(s), w)
            }
            ScenarioSource::Pool(_) => {
                return Err(config_err(
                    "a fleet's scenario is a fixed scenario or \"random\", not a pool".into(),
                ));
            }
        };
        if let Missions::Given(m) = &missions {
            check_missions(&scenario, m)?;
        }
        let first = Env::new(cfg, ScenarioSource::Fixed(scenario.clone(), world.clone()))?;
        let single_len = first.observation().len();
        let mut envs = Vec::with_capacity(n);
        envs.push(first);
        for _ in 1..n {
            let mut e = envs[0].clone();
            e.others = Vec::with_capacity(n - 1);
            envs.push(e);
        }
        envs[0].others = Vec::with_capacity(n - 1);
        let row = single_len + neighbours * NEIGHBOUR_LEN;
        let zero = StepOutcome {
            reward: 0.0,
            terminated: false,
            truncated: false,
            is_success: false,
            collision: None,
            stalled: false,
        };
        Ok(Fleet {
            envs,
            map,
            missions,
            neighbours,
            scenario,
            world,
            current: Vec::with_capacity(n),
            rng: ChaCha8Rng::seed_from_u64(0),
            single_len,
            obs: vec![0.0; n * row],
            outcomes: vec![zero; n],
            live: vec![false; n],
            before: vec![Vector3::zeros(); n],
            after: vec![Vector3::zeros(); n],
            moving: vec![false; n],
            moved: vec![0.0; n],
            endings: vec![None; n],
            cand: vec![(0.0, 0); n],
            order: vec![0; n * n],
            order_len: vec![0; n],
            vel: vec![Vector3::zeros(); n],
            flying: vec![false; n],
            fly: Vec::with_capacity(n),
            min_separation_m: f64::INFINITY,
            separation: (0.0, DEFAULT_SEPARATION_M),
            needs_reset: true,
        })
    }

    /// The reward's separation term: each step, a flying drone's reward loses `weight` times
    /// how far its nearest flying drone is inside `distance_m` (0 to 1: `1 - d / distance_m`,
    /// `d` between their centres after the step). Off (weight 0) by default; refused outside
    /// `[0, MAX_SEPARATION_WEIGHT]` and a distance in `(0, 1000]` m.
    pub fn set_separation(&mut self, weight: f64, distance_m: f64) -> Result<()> {
        if !(weight.is_finite() && (0.0..=MAX_SEPARATION_WEIGHT).contains(&weight)) {
            return Err(config_err(format!(
                "separation_weight = {weight}; allowed: 0 to {MAX_SEPARATION_WEIGHT}"
            )));
        }
        if !(distance_m.is_finite() && distance_m > 0.0 && distance_m <= 1000.0) {
            return Err(config_err(format!(
                "separation_distance = {distance_m}; allowed: more than 0 and at most 1000 m"
            )));
        }
        self.separation = (weight, distance_m);
        Ok(())
    }

    /// The separation term's (weight, distance m).
    pub fn separation(&self) -> (f64, f64) {
        self.separation
    }

    pub fn n_drones(&self) -> usize {
        self.envs.len()
    }

    pub fn neighbours(&self) -> usize {
        self.neighbours
    }

    /// Drone `i`'s latest depth image (row-major, height x width, 255 * distance / range,
    /// rounded; empty without a camera), as the single env's: it sees the other flying drones
    /// as balls. The image of a drone that has ended stays its last.
    pub fn depth_image(&self, i: usize) -> &[u8] {
        self.envs[i].depth_image()
    }

    /// The drones' envs (drone `i` is `envs()[i]`).
    pub fn envs(&self) -> &[Env] {
        &self.envs
    }

    pub fn config(&self) -> &EnvConfig {
        self.envs[0].config()
    }

    /// Length of one drone's observation: the single env's plus the neighbour slots.
    pub fn observation_len(&self) -> usize {
        self.single_len + self.neighbours * NEIGHBOUR_LEN
    }

    /// Length of the single env's part of an observation.
    pub fn single_len(&self) -> usize {
        self.single_len
    }

    /// One drone's observation bounds: the single env's, then per neighbour slot present in
    /// [0, 1], position and velocity (state layout: m within +-2e6 and m/s within +-2e3, world
    /// frame; egocentric: over the lidar range and 5 m/s in the drone's heading frame, within
    /// +-1e6 and +-400).
    pub fn observation_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        let (mut lo, mut hi) = self.config().observation_bounds();
        let (p, v) = match self.config().observation {
            ObservationKind::State => (2e6f32, 2e3f32),
            _ => (1e6f32, 400.0f32),
        };
        for _ in 0..self.neighbours {
            lo.extend_from_slice(&[0.0, -p, -p, -p, -v, -v, -v]);
            hi.extend_from_slice(&[1.0, p, p, p, v, v, v]);
        }
        (lo, hi)
    }

    /// The latest observations, drone after drone ([`Fleet::observation_len`] each).
    pub fn observations(&self) -> &[f32] {
        &self.obs
    }

    /// The outcome of each drone's last step (a drone that had already ended keeps its last).
    pub fn outcomes(&self) -> &[StepOutcome] {
        &self.outcomes
    }

    /// Which drones are still flying.
    pub fn live(&self) -> &[bool] {
        &self.live
    }

    /// This episode's missions.
    pub fn missions(&self) -> &[Mission] {
        &self.current
    }

    /// The current map scenario (with its own start and target).
    pub fn scenario(&self) -> &Arc<Scenario> {
        &self.scenario
    }

    /// The smallest distance between the centres of two drones while both flew, this episode,
    /// m (infinite with one drone).
    pub fn min_separation_m(&self) -> f64 {
        self.min_separation_m
    }

    /// Whether every drone has ended (or no episode has started): `reset` is due.
    pub fn needs_reset(&self) -> bool {
        self.needs_reset
    }

    /// Starts an episode: the map (a new city for procedural maps, from the seed), the
    /// missions (drawn from the seed for [`Missions::Drawn`]) and every drone reset, drone `i`
    /// from the seed plus `i` times a constant. With `None`, the seed is the next draw of the
    /// fleet's generator. On an error (no room for the missions), nothing has changed.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<()> {
        let seed = match seed {
            Some(s) => {
                self.rng = ChaCha8Rng::seed_from_u64(s);
                s
            }
            None => self.rng.random::<u64>(),
        };
        let (scenario, world) = match &self.map {
            ScenarioSource::Random(p) => {
                let s = Scenario::random(seed, p)?;
                let w = Arc::new(World::new(&s, DRONE_RADIUS_M));
                (Arc::new(s), w)
            }
            _ => (self.scenario.clone(), self.world.clone()),
        };
        let missions = match &self.missions {
            Missions::Given(m) => m.clone(),
            Missions::Drawn(n) => draw_missions_shared(&scenario, *n, seed ^ MISSION_STREAM)?,
        };
        // each drone's sensors see the others where they start, from its first observation
        let air = self.config().task.start == super::task::StartKind::Air;
        for (i, e) in self.envs.iter_mut().enumerate() {
            e.others.clear();
            for (j, m) in missions.iter().enumerate() {
                if j != i {
                    let z = if air {
                        scenario.cruise_altitude_m
                    } else {
                        m.start[2]
                    };
                    e.others.push([m.start[0], m.start[1], z]);
                }
            }
        }
        for (i, m) in missions.iter().enumerate() {
            let s = if m.start == scenario.start && m.target == scenario.target {
                scenario.clone()
            } else {
                let mut s = (*scenario).clone();
                s.start = m.start;
                s.target = m.target;
                Arc::new(s)
            };
            let e = &mut self.envs[i];
            e.set_source(Arc::new(ScenarioSource::Fixed(s, world.clone())));
            e.reset(Some(
                seed.wrapping_add((i as u64).wrapping_mul(DRONE_SEED_STEP)),
            ))?;
        }
        self.scenario = scenario;
        self.world = world;
        self.current = missions;
        self.live.fill(true);
        self.needs_reset = false;
        self.min_separation_m = f64::INFINITY;
        for (i, e) in self.envs.iter().enumerate() {
            self.before[i] = e.drone().state.pos_world;
        }
        self.track_separation_at_rest();
        self.write_observations();
        Ok(())
    }

    /// Checks every live drone's action (`actions`: one row of the action length per drone;
    /// the rows of ended drones are not read).
    pub fn check_actions(&self, actions: &[f32]) -> Result<()> {
        let a = self.config().action_type.action_len();
        let n = self.envs.len();
        if actions.len() != n * a {
            return Err(Error::Action(format!(
                "expected {n} actions of length {a} ({} values), got {} values",
                n * a,
                actions.len()
            )));
        }
        for (i, e) in self.envs.iter().enumerate() {
            if self.live[i] {
                e.check_action(&actions[i * a..(i + 1) * a])
                    .map_err(|err| Error::Action(format!("drone {i}: {err}")))?;
            }
        }
        Ok(())
    }

    /// One agent step of every live drone, in lock step. A bad action or a step with no live
    /// drone is refused before anything changes.
    pub fn step(&mut self, actions: &[f32]) -> Result<()> {
        if self.needs_reset {
            return Err(Error::State(
                "step() called before reset() or after every drone ended; call reset() first"
                    .into(),
            ));
        }
        self.check_actions(actions)?;
        let a = self.config().action_type.action_len();
        let n = self.envs.len();
        for i in 0..n {
            self.endings[i] = None;
            if self.live[i] {
                // checked above, and a live drone's env never needs a reset
                self.envs[i].hold_action(&actions[i * a..(i + 1) * a]);
            }
        }
        let substeps = self.config().substeps();
        for _ in 0..substeps {
            let mut any = false;
            for i in 0..n {
                self.moving[i] = self.live[i] && self.endings[i].is_none();
                if !self.moving[i] {
                    continue;
                }
                any = true;
                let e = &mut self.envs[i];
                self.before[i] = e.drone().state.pos_world;
                if let Some(end) = e.physics_step() {
                    self.endings[i] = Some(end);
                }
                self.after[i] = self.envs[i].drone().state.pos_world;
            }
            if !any {
                break;
            }
            self.drone_contacts();
        }
        self.refresh_others_after_step();
        for i in 0..n {
            if self.live[i] {
                let end = self.endings[i].unwrap_or((false, false, None));
                self.outcomes[i] = self.envs[i].finish_step(end);
            }
        }
        self.write_observations();
        if self.separation.0 > 0.0 {
            self.separation_term();
        }
        for i in 0..n {
            if self.live[i] && self.envs[i].needs_reset() {
                self.live[i] = false;
            }
        }
        self.needs_reset = !self.live.iter().any(|&l| l);
        Ok(())
    }

    /// Drone-drone contacts in the physics step just taken: every pair of drones that moved in
    /// it (an ending in the same step included), swept; a drone that touches another ends with
    /// it (a contact found before, with a building, the ground or the bounds, stands).
    fn drone_contacts(&mut self) {
        let n = self.envs.len();
        let touch = 2.0 * DRONE_RADIUS_M;
        // each moving drone's move, once per physics step rather than once per pair
        self.fly.clear();
        for i in 0..n {
            if self.moving[i] {
                self.moved[i] = (self.after[i] - self.before[i]).norm();
                self.fly.push(i);
            }
        }
        // the reach beyond both moves: the touch distance, or the separation so far when
        // larger (made again whenever the separation shrinks)
        let mut base = touch.max(self.min_separation_m.min(1e6));
        for (a, &i) in self.fly.iter().enumerate() {
            let (bi, ai, reach_i) = (self.before[i], self.after[i], self.moved[i]);
            for &j in &self.fly[a + 1..] {
                // far apart at the start of the step by more than both moved: no contact,
                // and no nearer approach than the separation so far can record
                let d0 = (bi - self.before[j]).norm_squared();
                let reach = base + reach_i + self.moved[j];
                if d0 > reach * reach {
                    continue;
                }
                let d = swept_min_distance(&bi, &ai, &self.before[j], &self.after[j]);
                self.min_separation_m = self.min_separation_m.min(d);
                base = touch.max(self.min_separation_m.min(1e6));
                if d <= touch {
                    if self.endings[i].is_none() {
                        self.endings[i] = Some((true, false, Some(Collision::Drone(j))));
                    }
                    if self.endings[j].is_none() {
                        self.endings[j] = Some((true, false, Some(Collision::Drone(i))));
                    }
                }
            }
        }
    }

    /// Subtracts the separation term from the reward of every drone that flew this step.
    fn separation_term(&mut self) {
        let (w, dist) = self.separation;
        let n = self.envs.len();
        for i in 0..n {
            if !self.live[i] {
                continue;
            }
            let p = self.envs[i].drone().state.pos_world;
            let nearest = (0..n)
                .filter(|&j| j != i && self.live[j] && !self.envs[j].needs_reset())
                .map(|j| (self.envs[j].drone().state.pos_world - p).norm())
                .fold(f64::INFINITY, f64::min);
            self.outcomes[i].reward -= w * (1.0 - nearest / dist).max(0.0);
        }
    }

    /// The separation of the drones where they start.
    fn track_separation_at_rest(&mut self) {
        let n = self.envs.len();
        for i in 0..n {
            for j in i + 1..n {
                let d = (self.before[i] - self.before[j]).norm();
                self.min_separation_m = self.min_separation_m.min(d);
            }
        }
    }

    /// Each live drone's view of the other drones after the physics of a step: the drones
    /// still flying, where they are (those the physics ended have left the world).
    fn refresh_others_after_step(&mut self) {
        let n = self.envs.len();
        self.fly.clear();
        for i in 0..n {
            self.after[i] = self.envs[i].drone().state.pos_world;
            if self.live[i] && self.endings[i].is_none() {
                self.fly.push(i);
            }
        }
        for i in 0..n {
            let mut others = std::mem::take(&mut self.envs[i].others);
            others.clear();
            if self.live[i] {
                for &j in &self.fly {
                    if j != i {
                        others.push(self.after[j].into());
                    }
                }
            }
            self.envs[i].others = others;
        }
    }

    /// The row of every drone that flew this step (or was just reset): its own observation,
    /// then its neighbour slots (the drones still flying, nearest first; empty slots zero). The
    /// row of a drone that ended before stays its last.
    fn write_observations(&mut self) {
        let n = self.envs.len();
        let row = self.observation_len();
        let k = self.neighbours;
        let ego = self.config().observation != ObservationKind::State;
        let range = self.config().lidar_range_m;
        // positions, velocities and who flies, gathered once (each Env is large: reading them
        // pair by pair costs more than the arithmetic)
        self.fly.clear();
        for (i, e) in self.envs.iter().enumerate() {
            let s = &e.drone().state;
            self.after[i] = s.pos_world;
            self.vel[i] = s.vel_world;
            self.flying[i] = self.live[i] && !e.needs_reset();
            if self.flying[i] {
                self.fly.push(i);
            }
        }
        // the k nearest flying drones, nearest first (ties: the lower index): every other
        // flying drone sorted by (distance, index) from the last step's order
        // (`tests/fleet.rs`'s `neighbour_slots_are_the_nearest_flying_drones` checks the slots
        // against a sort of its own)
        for i in 0..n {
            if !self.live[i] {
                continue;
            }
            let (own, slots) = self.obs[i * row..(i + 1) * row].split_at_mut(self.single_len);
            let e = &self.envs[i];
            own.copy_from_slice(e.observation());
            if k == 0 {
                continue;
            }
            let (pi, vi) = (self.after[i], self.vel[i]);
            // the other flying drones in the order of the last step's distances (they change
            // little from one step to the next, so the sort below seldom moves one, and its
            // branches go the same way step after step), made again from the flying list when
            // a drone has joined (a new episode)
            let row_order = &mut self.order[i * n..(i + 1) * n];
            let mut m = 0;
            for q in 0..self.order_len[i] {
                let j = row_order[q];
                row_order[m] = j;
                m += self.flying[j] as usize;
            }
            let others = self.fly.len() - self.flying[i] as usize;
            if m != others {
                m = 0;
                for &j in &self.fly {
                    row_order[m] = j;
                    m += (j != i) as usize;
                }
            }
            self.order_len[i] = m;
            let cand = &mut self.cand[..m];
            for (c, &j) in cand.iter_mut().zip(row_order.iter()) {
                *c = ((self.after[j] - pi).norm_squared(), j);
            }
            // by (distance, drone): nearest first, ties to the lower index (a flying drone is
            // inside the bounds, so every distance is finite and the order total)
            for a in 1..m {
                let x = cand[a];
                let mut b = a;
                while b > 0
                    && (cand[b - 1].0 > x.0 || (cand[b - 1].0 == x.0 && cand[b - 1].1 > x.1))
                {
                    cand[b] = cand[b - 1];
                    b -= 1;
                }
                cand[b] = x;
            }
            for (o, c) in row_order.iter_mut().zip(cand.iter()) {
                *o = c.1;
            }
            let len = k.min(m);
            let (sy, cy) = if ego {
                e.drone().state.euler.z.sin_cos()
            } else {
                (0.0, 1.0)
            };
            for (s, &(_, j)) in slots.chunks_exact_mut(NEIGHBOUR_LEN).zip(&self.cand[..len]) {
                let s: &mut [f32; NEIGHBOUR_LEN] = s.try_into().expect("a whole slot");
                let dp = self.after[j] - pi;
                let dv = self.vel[j] - vi;
                s[0] = 1.0;
                if ego {
                    // the heading frame: forward, left, up
                    let turn = |v: &Vector3<f64>| [cy * v.x + sy * v.y, -sy * v.x + cy * v.y, v.z];
                    let (p, v) = (turn(&dp), turn(&dv));
                    for a in 0..3 {
                        s[1 + a] = (p[a] / range).clamp(-1e6, 1e6) as f32;
                        s[4 + a] = (v[a] / NEIGHBOUR_VELOCITY_SCALE).clamp(-400.0, 400.0) as f32;
                    }
                } else {
                    for a in 0..3 {
                        s[1 + a] = dp[a].clamp(-2e6, 2e6) as f32;
                        s[4 + a] = dv[a].clamp(-2e3, 2e3) as f32;
                    }
                }
            }
            // the empty slots
            slots[len * NEIGHBOUR_LEN..].fill(0.0);
        }
    }

    /// The global state, [`FLEET_STATE_LEN`] values per drone into `out`.
    pub fn state(&self, out: &mut [f64]) {
        for (i, e) in self.envs.iter().enumerate() {
            let s = &e.drone().state;
            let o = &mut out[i * FLEET_STATE_LEN..(i + 1) * FLEET_STATE_LEN];
            o[0] = if self.live[i] { 1.0 } else { 0.0 };
            for a in 0..3 {
                o[1 + a] = s.pos_world[a];
                o[4 + a] = s.vel_world[a];
                o[7 + a] = crate::model::wrap_angle(s.euler[a]);
                o[10 + a] = s.euler_rates[a];
                o[13 + a] = e.scenario().target[a];
            }
        }
    }
}

/// First bytes of every fleet snapshot; the last byte is the layout's version.
pub const FLEET_SNAPSHOT_TAG: &[u8; 8] = b"DBFLTS\x00\x01";

/// A fleet as stored: its map source, missions and state, and each drone's env snapshot
/// (`Env::snapshot`, which carries the configuration and the drone's mission).
#[derive(serde::Serialize, serde::Deserialize)]
struct FleetSnapshot<'a> {
    map: SourceSnapshot<'a>,
    /// `None`: drawn, this many drones; else the given missions.
    given: Option<Vec<Mission>>,
    drones: usize,
    neighbours: usize,
    separation: (f64, f64),
    /// The current map scenario (with its own start and target).
    scenario: std::borrow::Cow<'a, Scenario>,
    current: Vec<Mission>,
    rng: ChaCha8Rng,
    obs: std::borrow::Cow<'a, [f32]>,
    outcomes: Vec<StepOutcome>,
    live: Vec<bool>,
    min_separation_m: f64,
    needs_reset: bool,
    envs: Vec<Vec<u8>>,
}

impl Fleet {
    /// The fleet as bytes, mid-episode or not: [`Fleet::from_snapshot`] gives it back, and it
    /// then steps exactly as this fleet would.
    pub fn snapshot(&self) -> Vec<u8> {
        let snap = FleetSnapshot {
            map: SourceSnapshot::of(&self.map),
            given: match &self.missions {
                Missions::Given(m) => Some(m.clone()),
                Missions::Drawn(_) => None,
            },
            drones: self.envs.len(),
            neighbours: self.neighbours,
            separation: self.separation,
            scenario: std::borrow::Cow::Borrowed(self.scenario.as_ref()),
            current: self.current.clone(),
            rng: self.rng.clone(),
            obs: std::borrow::Cow::Borrowed(&self.obs),
            outcomes: self.outcomes.clone(),
            live: self.live.clone(),
            min_separation_m: self.min_separation_m,
            needs_reset: self.needs_reset,
            envs: self.envs.iter().map(|e| e.snapshot()).collect(),
        };
        encode(&snap, FLEET_SNAPSHOT_TAG)
    }

    /// A fleet from [`Fleet::snapshot`]'s bytes, its drones sharing one world again. Bytes that
    /// are not such a snapshot, or hold values a fleet cannot have, give [`Error::Config`].
    pub fn from_snapshot(bytes: &[u8]) -> Result<Fleet> {
        let bad =
            |m: String| Error::Config(format!("not a valid drone-buildings fleet snapshot: {m}"));
        let snap: FleetSnapshot<'_> = decode(bytes, FLEET_SNAPSHOT_TAG, "fleet snapshot")?;
        let n = snap.drones;
        if snap.envs.len() != n
            || snap.live.len() != n
            || snap.outcomes.len() != n
            || snap.current.len() != n
        {
            return Err(bad(format!(
                "a fleet of {n} drones with parts for another size"
            )));
        }
        let envs = snap
            .envs
            .iter()
            .map(|b| Env::from_snapshot(b))
            .collect::<Result<Vec<_>>>()?;
        let missions = match snap.given {
            Some(m) => Missions::Given(m),
            None => Missions::Drawn(n),
        };
        let map = snap.map.into_source()?;
        let mut f = Fleet::new(envs[0].config().clone(), map, missions, snap.neighbours)?;
        f.set_separation(snap.separation.0, snap.separation.1)?;
        if snap.obs.len() != f.obs.len() {
            return Err(bad(format!(
                "{} observation values for {n} drones of {}",
                snap.obs.len(),
                f.observation_len()
            )));
        }
        let scenario = snap.scenario.into_owned();
        scenario.validate().map_err(|e| bad(e.to_string()))?;
        let (scenario, world) = match &f.map {
            ScenarioSource::Fixed(s, w) if **s == scenario => (s.clone(), w.clone()),
            ScenarioSource::Fixed(..) => return Err(bad("a map other than the fleet's".into())),
            _ => {
                let w = Arc::new(World::new(&scenario, DRONE_RADIUS_M));
                (Arc::new(scenario), w)
            }
        };
        for (i, mut e) in envs.into_iter().enumerate() {
            let s = e.scenario().clone();
            if s.buildings != scenario.buildings || s.bounds != scenario.bounds {
                return Err(bad(format!("drone {i} on another map")));
            }
            // the drones share the map's world again (each snapshot built its own)
            e.set_source(Arc::new(ScenarioSource::Fixed(s, world.clone())));
            e.others = Vec::with_capacity(n - 1);
            f.envs[i] = e;
        }
        f.scenario = scenario;
        f.world = world;
        f.current = snap.current;
        f.rng = snap.rng;
        f.obs.copy_from_slice(&snap.obs);
        f.outcomes = snap.outcomes;
        f.live = snap.live;
        f.min_separation_m = snap.min_separation_m;
        f.needs_reset = snap.needs_reset;
        // what the sensors see of the others, as after the last step
        f.refresh_others_now();
        Ok(f)
    }

    /// Each flying drone's view of the other flying drones, where they are now.
    fn refresh_others_now(&mut self) {
        let n = self.envs.len();
        for i in 0..n {
            self.after[i] = self.envs[i].drone().state.pos_world;
            self.flying[i] = self.live[i] && !self.envs[i].needs_reset();
        }
        for i in 0..n {
            let mut others = std::mem::take(&mut self.envs[i].others);
            others.clear();
            if self.flying[i] {
                for j in 0..n {
                    if j != i && self.flying[j] {
                        others.push(self.after[j].into());
                    }
                }
            }
            self.envs[i].others = others;
        }
    }
}

/// Checks given missions on `map`: each a valid start and target of the map (inside the
/// bounds, clear of every building by the drone radius), no two starts, no two targets and no
/// start and another mission's target within [`MIN_MISSION_SEPARATION_M`] (a drone would sit
/// where another is to arrive).
pub fn check_missions(map: &Scenario, missions: &[Mission]) -> Result<()> {
    for (i, m) in missions.iter().enumerate() {
        let mut s = map.clone();
        s.start = m.start;
        s.target = m.target;
        s.validate()
            .map_err(|e| Error::Scenario(format!("mission {i}: {e}")))?;
    }
    for i in 0..missions.len() {
        for j in i + 1..missions.len() {
            for (what, a, b) in [
                ("starts", missions[i].start, missions[j].start),
                ("targets", missions[i].target, missions[j].target),
                (
                    "start (of the first) and target (of the second)",
                    missions[i].start,
                    missions[j].target,
                ),
                (
                    "target (of the first) and start (of the second)",
                    missions[i].target,
                    missions[j].start,
                ),
            ] {
                let d = (Vector3::from(a) - Vector3::from(b)).norm();
                if d < MIN_MISSION_SEPARATION_M {
                    return Err(Error::Scenario(format!(
                        "missions {i} and {j}: their {what} {a:?} and {b:?} are {d:.3} m apart; \
                         allowed: at least {MIN_MISSION_SEPARATION_M} m"
                    )));
                }
            }
        }
    }
    Ok(())
}

/// `n` missions on `map`: the map's own first, the rest drawn from ChaCha8 of `seed` (starts
/// on the ground, targets at the map's target height), each point at least
/// [`MISSION_CLEARANCE_M`] from every footprint, the bounds' sides and every other point, each
/// target at least a quarter of the bounds' diagonal from its start and reachable from it (the
/// exact shortest path under the task clearance, 2 m, exists).
pub fn draw_missions(map: &Scenario, n: usize, seed: u64) -> Result<Vec<Mission>> {
    draw_with(map, n, seed, || {
        Ok(Arc::new(Obstacles::new(map, TASK_PATH_CLEARANCE_M)?))
    })
}

/// [`draw_missions`] on a shared map: its obstacles under the task clearance are the ones every
/// plan and optimum of the same map shares ([`shared_obstacles`]), built once, not at every
/// reset (on a district, building them is most of a reset). The same missions.
pub fn draw_missions_shared(map: &Arc<Scenario>, n: usize, seed: u64) -> Result<Vec<Mission>> {
    draw_with(map, n, seed, || {
        shared_obstacles(map, TASK_PATH_CLEARANCE_M)
    })
}

fn draw_with(
    map: &Scenario,
    n: usize,
    seed: u64,
    obstacles: impl FnOnce() -> Result<Arc<Obstacles>>,
) -> Result<Vec<Mission>> {
    let mut out = Vec::with_capacity(n);
    out.push(Mission {
        start: map.start,
        target: map.target,
    });
    if n == 1 {
        return Ok(out);
    }
    let b = map.bounds;
    let c = MISSION_CLEARANCE_M;
    if b.max[0] - b.min[0] <= 2.0 * c || b.max[1] - b.min[1] <= 2.0 * c {
        return Err(Error::Scenario(format!(
            "{}: the bounds leave no room for drawn missions ({c} m from the sides)",
            map.name
        )));
    }
    let diag = (b.max[0] - b.min[0]).hypot(b.max[1] - b.min[1]);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut points: Vec<[f64; 2]> =
        vec![[map.start[0], map.start[1]], [map.target[0], map.target[1]]];
    let clear = |p: [f64; 2], points: &[[f64; 2]]| {
        map.buildings.iter().all(|bd| bd.distance2(p) >= c)
            && points.iter().all(|q| (p[0] - q[0]).hypot(p[1] - q[1]) >= c)
    };
    let draw = |rng: &mut ChaCha8Rng, points: &[[f64; 2]]| -> Option<[f64; 2]> {
        for _ in 0..DRAW_TRIES {
            let p = [
                rng.random_range(b.min[0] + c..b.max[0] - c),
                rng.random_range(b.min[1] + c..b.max[1] - c),
            ];
            if clear(p, points) {
                return Some(p);
            }
        }
        None
    };
    // every drawn mission has a path: the exact shortest path under the task clearance (a start
    // in a courtyard, or a target cut off, is drawn again)
    let obstacles = obstacles()?;
    let obstacles = obstacles.as_ref();
    // the ends of the missions drawn so far, all in one component of the free space (that of
    // the first): a point with a free straight segment to one of them is in it too, so two
    // such points join without a search (the same answer as `reachable`, found sooner)
    let mut anchors: Vec<[f64; 2]> = Vec::with_capacity(2 * n);
    let joined =
        |p: [f64; 2], anchors: &[[f64; 2]]| anchors.iter().any(|&q| obstacles.segment_free(p, q));
    let connected = |s: [f64; 2], t: [f64; 2], anchors: &mut Vec<[f64; 2]>| {
        if obstacles.blocked(s) || obstacles.blocked(t) {
            return false;
        }
        let (js, jt) = (joined(s, anchors), joined(t, anchors));
        if js && jt {
            anchors.push(s);
            anchors.push(t);
            return true;
        }
        if !reachable(obstacles, s, t) {
            return false;
        }
        if anchors.is_empty() || js || jt {
            anchors.push(s);
            anchors.push(t);
        }
        true
    };
    while out.len() < n {
        let k = out.len();
        let fail = || {
            Error::Scenario(format!(
                "{}: no room for mission {k} of {n} (every start and target {c} m from the \
                 buildings, the sides and each other, its target at least a quarter of the \
                 bounds' diagonal away and reachable under a {TASK_PATH_CLEARANCE_M} m \
                 clearance); allowed: fewer drones or a larger map",
                map.name
            ))
        };
        let mut found = None;
        'starts: for _ in 0..MISSION_TRIES {
            let s = draw(&mut rng, &points).ok_or_else(fail)?;
            points.push(s);
            for _ in 0..MISSION_TRIES {
                let t = draw(&mut rng, &points).ok_or_else(fail)?;
                if (t[0] - s[0]).hypot(t[1] - s[1]) >= diag / 4.0 && connected(s, t, &mut anchors) {
                    found = Some((s, t));
                    break 'starts;
                }
            }
            points.pop();
        }
        let (s, t) = found.ok_or_else(fail)?;
        points.push(t);
        out.push(Mission {
            start: [s[0], s[1], 0.0],
            target: [t[0], t[1], map.target[2]],
        });
    }
    Ok(out)
}
