//! One environment: `reset` and `step` as a transition, with dynamics, reward, termination
//! and truncation each their own function (termination and truncation from the one rule in
//! [`super::termination`]). Nothing is allocated per step: the observation buffer and the lidar
//! directions are made once. The reward's terms are all in [`Env::reward`]; the observation
//! writers are in `single/observe.rs`, the snapshots in `single/snapshot.rs`.

use std::sync::Arc;

use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::action::{self, ActionType};
use super::config::EnvConfig;
use super::observation::{ObservationKind, SEEN_MAP_CELL_M, STATE_LEN};
use super::onboard::{AttitudeController, ControllerConfig, Gains, VelocityController};
use super::realism::{DRAW_STREAM, Realism, RealismState};
use super::task::{
    CLEARANCE_TERM_M, ProgressKind, STALL_PROGRESS_M, StartKind, TASK_PATH_CLEARANCE_M, Task,
    VelocityFrame,
};
use super::termination::{self, Collision, Ending, Termination};
use crate::error::{Error, Result};
use crate::model::{DT_S, Quadrotor, rotor_power_w};
use crate::world::CameraModel;
use crate::world::{
    CityParams, DRONE_RADIUS_M, GEODESIC_CLEARANCE_M, Geodesic, Nearby, Scenario, SeenMap, World,
    point_along, scenario_shortest_path,
};

mod observe;
mod snapshot;

pub(crate) use snapshot::{
    DrawSection, EpisodeSnapshot, PoolSection, SensorSection, SourceSnapshot, decode,
    decode_with_sections, encode, with_sections,
};
pub use snapshot::{MAX_SNAPSHOT_BYTES, SNAPSHOT_TAG};

/// The controller loops behind `attitude` and `velocity` actions (boxed: rotor envs carry none).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
enum InnerLoops {
    Attitude(AttitudeController),
    Velocity(VelocityController),
}

impl InnerLoops {
    fn new(cfg: &EnvConfig) -> Result<Option<Box<Self>>> {
        let cc = ControllerConfig {
            params: cfg.params,
            ..ControllerConfig::default()
        };
        Ok(match cfg.action_type {
            ActionType::Rotor => None,
            ActionType::Attitude => Some(Box::new(InnerLoops::Attitude(AttitudeController::new(
                Gains::hand_set(),
                cc,
            )?))),
            ActionType::Velocity => Some(Box::new(InnerLoops::Velocity(VelocityController::new(
                Gains::hand_set(),
                cc,
            )?))),
        })
    }

    fn reset(&mut self) {
        match self {
            InnerLoops::Attitude(c) => c.reset(),
            InnerLoops::Velocity(c) => c.reset(),
        }
    }
}

/// Where the env's scenario comes from.
#[derive(Debug, Clone)]
pub enum ScenarioSource {
    /// One scenario for every episode (its collision world shared by every env that has it).
    Fixed(Arc<Scenario>, Arc<World>),
    /// A new procedural city per reset, from the reset seed.
    Random(CityParams),
    /// Fixed and random sources, one of them drawn at each reset ([`ScenarioPool`]); shared by
    /// the envs of a batch, worlds included.
    Pool(Arc<ScenarioPool>),
}

impl ScenarioSource {
    /// A fixed scenario and its collision world.
    pub fn fixed(scenario: Scenario) -> Self {
        let world = Arc::new(World::new(&scenario, DRONE_RADIUS_M));
        ScenarioSource::Fixed(Arc::new(scenario), world)
    }

    /// A pool of `entries` ([`ScenarioPool::new`]).
    pub fn pool(entries: Vec<ScenarioSource>) -> Result<Self> {
        Ok(ScenarioSource::Pool(Arc::new(ScenarioPool::new(entries)?)))
    }
}

/// Most entries of a [`ScenarioPool`].
pub const MAX_POOL_ENTRIES: usize = 4096;

/// The seed of a pool env's entry stream is the reset seed xor this ("POOLDRAW" in ASCII), so
/// that the entry draw takes nothing from the env's own generator: an episode of entry `k`
/// is the episode an env on entry `k` alone has from the same reset seed.
pub(crate) const POOL_STREAM: u64 = 0x504f_4f4c_4452_4157;

/// A list of fixed and random sources (no pools), 1 to [`MAX_POOL_ENTRIES`] of them. An env
/// on a pool draws one entry at each reset from its own stream of the reset seed
/// (`POOL_STREAM`), each with probability 1 / len (to within len / 2^64), and flies that
/// entry's episode.
#[derive(Debug)]
pub struct ScenarioPool {
    entries: Vec<ScenarioSource>,
    /// Each fixed entry's shortest-path length at the task clearance, computed the first time
    /// a target-distance task needs it (never set for random entries).
    path_m: Vec<std::sync::OnceLock<f64>>,
}

impl ScenarioPool {
    /// A pool of `entries`; refused ([`Error::Config`]) when empty, longer than
    /// [`MAX_POOL_ENTRIES`] or holding a pool.
    pub fn new(entries: Vec<ScenarioSource>) -> Result<Self> {
        if entries.is_empty() || entries.len() > MAX_POOL_ENTRIES {
            return Err(Error::Config(format!(
                "a scenario pool of {} entries; allowed: 1 to {MAX_POOL_ENTRIES} fixed scenarios \
                 or \"random\" sources",
                entries.len()
            )));
        }
        if let Some(k) = entries
            .iter()
            .position(|e| matches!(e, ScenarioSource::Pool(_)))
        {
            return Err(Error::Config(format!(
                "scenario pool entry {k} is itself a pool; allowed: fixed scenarios or \
                 \"random\" sources (no pool in a pool)"
            )));
        }
        let path_m = entries.iter().map(|_| std::sync::OnceLock::new()).collect();
        Ok(ScenarioPool { entries, path_m })
    }

    /// The entries, each a fixed or a random source.
    pub fn entries(&self) -> &[ScenarioSource] {
        &self.entries
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Always false: a pool has at least one entry.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The entry a draw `u` (a uniform `u64`) picks: `floor(u * len / 2^64)`.
    fn pick(&self, u: u64) -> usize {
        ((u as u128 * self.entries.len() as u128) >> 64) as usize
    }

    /// Entry `k`'s shortest-path length at the task clearance (a fixed entry; computed once).
    fn path_m(&self, k: usize, s: &Scenario) -> Result<f64> {
        if let Some(l) = self.path_m[k].get() {
            return Ok(*l);
        }
        let l = scenario_shortest_path(s, TASK_PATH_CLEARANCE_M)?.length_m;
        // two envs computing it at once both set the same value; the first one stays
        let _ = self.path_m[k].set(l);
        Ok(l)
    }
}

/// A pool env's draw: its entry stream (seeded from the reset seed xor [`POOL_STREAM`], kept
/// as [`ResetRng`] is) and the entry of the current episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub(crate) struct PoolDraw {
    rng: ResetRng,
    entry: usize,
}

/// What a step returns besides the observation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepOutcome {
    pub reward: f64,
    pub terminated: bool,
    pub truncated: bool,
    pub is_success: bool,
    pub collision: Option<Collision>,
    /// Ended by the stall limit (`stall_s`).
    pub stalled: bool,
}

/// The env's own generator, ChaCha8 seeded by `reset(seed)`, kept as its seed and position:
/// it is drawn from only at reset, so 48 bytes stand for ChaCha8Rng's 300-odd (per-env memory
/// of the batch) and the stream is the same, bit for bit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub(crate) struct ResetRng {
    seed: [u8; 32],
    word_pos: u128,
}

impl ResetRng {
    fn seed_from_u64(s: u64) -> Self {
        ResetRng {
            seed: ChaCha8Rng::seed_from_u64(s).get_seed(),
            word_pos: 0,
        }
    }

    /// The next `u64` of the stream, as `ChaCha8Rng::random::<u64>()` gives it.
    fn next_u64(&mut self) -> u64 {
        let mut r = ChaCha8Rng::from_seed(self.seed);
        r.set_word_pos(self.word_pos);
        let v = r.random::<u64>();
        self.word_pos = r.get_word_pos();
        v
    }
}

/// The per-episode draw of the realism options (an env whose configuration has ranges): the
/// draws' own stream, seeded from the reset seed xor [`DRAW_STREAM`] and kept as
/// [`ResetRng`] is, and this episode's draw before the defaults are filled.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct DrawState {
    rng: ResetRng,
    raw: Realism,
}

/// One DroneBuildings environment.
#[derive(Debug, Clone)]
pub struct Env {
    /// Shared by the envs of a batch, as are the lidar directions (per-env memory).
    cfg: Arc<EnvConfig>,
    /// Shared by the envs of a batch (a random source holds the city parameters).
    source: Arc<ScenarioSource>,
    scenario: Arc<Scenario>,
    world: Arc<World>,
    rng: ResetRng,
    drone: Quadrotor,
    /// Rotor commands held during the last step, rad^2/s^2.
    rotor_cmd: [f64; 4],
    /// The held action, clipped to [-1, 1] (set-points for attitude / velocity actions).
    action: [f64; 4],
    inner: Option<Box<InnerLoops>>,
    /// Realism options' state (boxed: envs with every option off carry none; with ranges, none
    /// in an episode whose draw has every option off).
    realism: Option<Box<RealismState>>,
    /// The per-episode draw of the realism options (boxed: envs without ranges carry none).
    draws: Option<Box<DrawState>>,
    /// The entry draw of a pool source (boxed: envs on other sources carry none).
    pool: Option<Box<PoolDraw>>,
    /// The sensors' directions and the camera's geometry, shared (per-env memory).
    rays: Arc<Rays>,
    /// The depth camera's latest frame (boxed: envs without a camera carry none).
    frame: Option<Box<DepthFrame>>,
    obs: Vec<f32>,
    /// The buildings near the drone, for the range scan and the swept ball (a cache).
    nearby: Nearby,
    steps: u64,
    max_steps: u64,
    took_off: bool,
    prev_distance_m: f64,
    path_length_m: f64,
    energy_j: f64,
    saturated_steps: u64,
    last: Option<StepOutcome>,
    needs_reset: bool,
    /// The start and target choice of later episodes ([`Env::set_task`]; the config's at first).
    task: Task,
    /// The fixed scenario's shortest-path length at the task clearance, when a task needs it.
    fixed_path_m: Option<f64>,
    /// The state-layout observation the egocentric one is made from (empty for `state`).
    scratch: Vec<f32>,
    /// What the lidar has seen this episode (for the seen patch).
    seen: Option<Box<SeenMap>>,
    /// The path-progress distance field of the episode's target (`progress="path"`).
    geodesic: Option<Arc<Geodesic>>,
    geo_scratch: Vec<f64>,
    /// Best progress distance so far and agent steps since it last improved by 1 m (stall).
    best_distance_m: f64,
    stall_steps: u64,
    /// The centres of the other drones of a fleet that the sensors see, as balls of
    /// [`DRONE_RADIUS_M`] (set by [`crate::env::Fleet`] before each observation; empty, and
    /// never read, for a single drone).
    pub(crate) others: Vec<[f64; 3]>,
}

/// The sensors' rays, made once per configuration: the horizontal lidar's `(cos, sin)` per ray,
/// the lidar rings' directions in their frame (empty without rings), the camera's geometry.
#[derive(Debug)]
struct Rays {
    lidar: Vec<(f64, f64)>,
    rings: Vec<[f64; 3]>,
    camera: Option<CameraModel>,
}

/// The depth camera's latest frame: distances along the pixels' rays, m, and the observed
/// image (255 * distance / range, rounded).
#[derive(Debug, Clone)]
struct DepthFrame {
    metres: Vec<f32>,
    image: Vec<u8>,
}

/// Checks `task` against every fixed entry of `pool` (their path lengths computed once).
fn check_pool_task(pool: &ScenarioPool, task: &Task) -> Result<()> {
    for (k, e) in pool.entries.iter().enumerate() {
        if let ScenarioSource::Fixed(s, _) = e {
            task.check_path(pool.path_m(k, s)?, &s.name)?;
        }
    }
    Ok(())
}

/// A uniform draw in [0, 1) from a `u64`.
fn unit(u: u64) -> f64 {
    (u >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

impl Env {
    /// A new environment; call [`Env::reset`] before [`Env::step`].
    pub fn new(mut cfg: EnvConfig, source: ScenarioSource) -> Result<Self> {
        cfg.validate()?;
        cfg.realism = cfg.realism.validated()?;
        if let Some(d) = cfg.realism_draws.clone() {
            // the defaults are filled per episode, into the draws: each drawn field stays at
            // its low bound
            for x in &d.ranges {
                if let Some(f) = super::realism::realism_field(&mut cfg.realism, &x.arg, &x.key) {
                    *f = x.low;
                }
            }
        }
        let realism = cfg
            .realism
            .active()
            .then(|| Box::new(RealismState::new(cfg.realism)));
        let draws = cfg.realism_draws.as_ref().map(|_| {
            Box::new(DrawState {
                rng: ResetRng::seed_from_u64(DRAW_STREAM),
                raw: cfg.realism,
            })
        });
        // a start within the success radius of its target would end the first step in success
        let fixed: Vec<&Scenario> = match &source {
            ScenarioSource::Fixed(s, _) => vec![s.as_ref()],
            ScenarioSource::Pool(p) => p
                .entries
                .iter()
                .filter_map(|e| match e {
                    ScenarioSource::Fixed(s, _) => Some(s.as_ref()),
                    _ => None,
                })
                .collect(),
            ScenarioSource::Random(_) => Vec::new(),
        };
        for s in fixed {
            let d = (0..3)
                .map(|i| (s.target[i] - s.start[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            if d <= cfg.success_radius_m {
                return Err(Error::Scenario(format!(
                    "scenario {:?}: its start {:?} lies {d:.3} m from its target {:?}, within the success radius {} m; \
                     the start must lie farther than the success radius from the target",
                    s.name, s.start, s.target, cfg.success_radius_m
                )));
            }
        }
        let pool = match &source {
            ScenarioSource::Pool(_) => Some(Box::new(PoolDraw {
                rng: ResetRng::seed_from_u64(POOL_STREAM),
                entry: 0,
            })),
            _ => None,
        };
        // before the first reset, a pool env is on its first entry
        let first = match &source {
            ScenarioSource::Pool(p) => &p.entries[0],
            s => s,
        };
        let (scenario, world) = match first {
            ScenarioSource::Fixed(s, w) => (s.clone(), w.clone()),
            ScenarioSource::Random(p) => {
                let s = Scenario::random(0, p)?;
                let w = Arc::new(World::new(&s, DRONE_RADIUS_M));
                (Arc::new(s), w)
            }
            // ScenarioPool::new refuses a pool in a pool
            ScenarioSource::Pool(_) => {
                return Err(Error::Config("a scenario pool inside a pool".into()));
            }
        };
        let n = cfg.lidar_rays;
        let lidar_dirs = (0..n)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                (a.cos(), a.sin())
            })
            .collect();
        let rings = cfg
            .lidar_rings
            .as_ref()
            .map_or_else(Vec::new, |r| r.directions());
        let camera = cfg
            .depth_camera
            .map(|c| CameraModel::new(c.width, c.height, c.fov_deg, c.pitch_deg));
        let frame = cfg.depth_camera.map(|c| {
            Box::new(DepthFrame {
                metres: vec![0.0; c.pixels()],
                image: vec![0; c.pixels()],
            })
        });
        let drone = Quadrotor::new(cfg.params, Vector3::from(scenario.start));
        let inner = InnerLoops::new(&cfg)?;
        let obs = vec![0.0; cfg.observation_len()];
        let scratch = if cfg.observation == ObservationKind::State {
            Vec::new()
        } else {
            vec![0.0; STATE_LEN + n + rings.len()]
        };
        let task = cfg.task;
        let fixed_path_m = match &source {
            ScenarioSource::Fixed(s, _) if task.target_distance_m.is_some() => {
                let l = crate::world::scenario_shortest_path(s, TASK_PATH_CLEARANCE_M)?.length_m;
                task.check_path(l, &s.name)?;
                Some(l)
            }
            ScenarioSource::Pool(p) if task.target_distance_m.is_some() => {
                check_pool_task(p, &task)?;
                None
            }
            _ => None,
        };
        let mut env = Env {
            cfg: Arc::new(cfg),
            source: Arc::new(source),
            scenario,
            world,
            rng: ResetRng::seed_from_u64(0),
            drone,
            rotor_cmd: [0.0; 4],
            action: [0.0; 4],
            inner,
            realism,
            draws,
            pool,
            rays: Arc::new(Rays {
                lidar: lidar_dirs,
                rings,
                camera,
            }),
            frame,
            obs,
            nearby: Nearby::default(),
            steps: 0,
            max_steps: 0,
            took_off: false,
            prev_distance_m: 0.0,
            path_length_m: 0.0,
            energy_j: 0.0,
            saturated_steps: 0,
            last: None,
            needs_reset: true,
            task,
            fixed_path_m,
            scratch,
            seen: None,
            geodesic: None,
            geo_scratch: Vec::new(),
            best_distance_m: 0.0,
            stall_steps: 0,
            others: Vec::new(),
        };
        env.max_steps = env.time_limit_steps();
        Ok(env)
    }

    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }

    /// Where the env's scenarios come from.
    pub fn source(&self) -> &ScenarioSource {
        &self.source
    }

    /// The source of the current episode: [`Env::source`], or for a pool the entry drawn at
    /// the last reset (its first entry before the first reset); never a pool.
    pub fn entry_source(&self) -> &ScenarioSource {
        match (self.source.as_ref(), self.pool.as_deref()) {
            // the draw and the snapshot's check keep the entry within the pool
            (ScenarioSource::Pool(p), Some(d)) => &p.entries[d.entry],
            (s, _) => s,
        }
    }

    /// For a pool source, the index of the entry drawn at the last reset (0 before the first).
    pub fn pool_entry(&self) -> Option<usize> {
        self.pool.as_deref().map(|d| d.entry)
    }

    /// The scenario of the current episode.
    pub fn scenario(&self) -> &Arc<Scenario> {
        &self.scenario
    }

    /// The collision world of the current episode.
    pub fn world(&self) -> &Arc<World> {
        &self.world
    }

    pub fn drone(&self) -> &Quadrotor {
        &self.drone
    }

    /// The latest observation.
    pub fn observation(&self) -> &[f32] {
        &self.obs
    }

    /// The depth camera's latest image (row-major, height x width, 255 * distance / range
    /// rounded); empty without a camera.
    pub fn depth_image(&self) -> &[u8] {
        self.frame.as_ref().map_or(&[], |f| &f.image)
    }

    /// The depth camera's latest frame as distances along the pixels' rays, m (at most the
    /// lidar range); empty without a camera.
    pub fn depth_metres(&self) -> &[f32] {
        self.frame.as_ref().map_or(&[], |f| &f.metres)
    }

    /// Agent steps since reset.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Agent steps after which an episode is truncated.
    pub fn max_steps(&self) -> u64 {
        self.max_steps
    }

    /// The most agent steps an episode of this env can last: [`Env::max_steps`] for a fixed
    /// scenario; for procedural cities, the time limit of a straight line across the whole
    /// city (no city's start and target are further apart); for a pool, the largest over its
    /// entries (a fixed entry's time limit being that of its own start and target).
    pub fn time_limit_bound(&self) -> u64 {
        let city = |p: &CityParams| {
            termination::time_limit_steps_for(
                p.size_x_m.hypot(p.size_y_m),
                p.cruise_altitude_m,
                self.cfg.max_episode_s,
                self.cfg.control_hz,
            )
        };
        match self.source.as_ref() {
            ScenarioSource::Fixed(..) => self.max_steps,
            ScenarioSource::Random(p) => city(p),
            ScenarioSource::Pool(pool) => pool
                .entries
                .iter()
                .map(|e| match e {
                    ScenarioSource::Fixed(s, _) => termination::time_limit_steps(
                        s,
                        self.cfg.max_episode_s,
                        self.cfg.control_hz,
                    ),
                    ScenarioSource::Random(p) => city(p),
                    // ScenarioPool::new refuses a pool in a pool
                    ScenarioSource::Pool(_) => 0,
                })
                .max()
                .unwrap_or(self.max_steps)
                .max(self.max_steps),
        }
    }

    /// Distance from the drone to the target, m.
    pub fn distance_m(&self) -> f64 {
        (self.drone.state.pos_world - Vector3::from(self.scenario.target)).norm()
    }

    /// Flown path length since reset, m.
    pub fn path_length_m(&self) -> f64 {
        self.path_length_m
    }

    /// Rotor energy since reset, J ([`rotor_power_w`]).
    pub fn energy_j(&self) -> f64 {
        self.energy_j
    }

    /// Physics steps whose commanded rotor values were clipped.
    pub fn saturated_steps(&self) -> u64 {
        self.saturated_steps
    }

    /// Rotor commands held during the last step, rad^2/s^2.
    pub fn rotor_commands(&self) -> [f64; 4] {
        self.rotor_cmd
    }

    /// Time since reset, s.
    pub fn time_s(&self) -> f64 {
        self.steps as f64 * self.cfg.substeps() as f64 * DT_S
    }

    /// The outcome of the last step, if any since reset.
    pub fn last_outcome(&self) -> Option<StepOutcome> {
        self.last
    }

    /// Bytes this env holds beyond what it shares with its clones (the scenario, the world, the
    /// configuration and the sensors' directions): the struct and its own heap buffers (the
    /// observation, the controller and realism state, the nearby-buildings cache, the depth
    /// frame).
    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of::<Self>()
            + self
                .inner
                .as_ref()
                .map_or(0, |_| std::mem::size_of::<InnerLoops>())
            + self
                .realism
                .as_ref()
                .map_or(0, |_| std::mem::size_of::<RealismState>())
            + self
                .draws
                .as_ref()
                .map_or(0, |_| std::mem::size_of::<DrawState>())
            + self
                .pool
                .as_ref()
                .map_or(0, |_| std::mem::size_of::<PoolDraw>())
            + self.obs.capacity() * std::mem::size_of::<f32>()
            + self.nearby.memory_bytes()
            + self.scratch.capacity() * std::mem::size_of::<f32>()
            + self
                .seen
                .as_ref()
                .map_or(0, |m| std::mem::size_of::<SeenMap>() + m.memory_bytes())
            + self.geo_scratch.capacity() * std::mem::size_of::<f64>()
            + self.others.capacity() * std::mem::size_of::<[f64; 3]>()
            + self.frame.as_ref().map_or(0, |f| {
                std::mem::size_of::<DepthFrame>()
                    + f.metres.capacity() * std::mem::size_of::<f32>()
                    + f.image.capacity()
            })
    }

    /// The realism options of the current episode: the configuration's, or with ranges
    /// ([`EnvConfig::realism_draws`]) the ones drawn at the last reset, defaults filled (before
    /// the first reset: each drawn one at its low bound).
    pub fn realism(&self) -> Realism {
        match self.draws.as_deref() {
            Some(d) => d.raw.validated().unwrap_or(d.raw),
            None => self.cfg.realism,
        }
    }

    /// The start and target choice of later episodes.
    pub fn task(&self) -> Task {
        self.task
    }

    /// Sets the start and target choice of every later episode (autoresets included), after
    /// checking it (a fixed scenario, or any fixed entry of a pool, refuses a target distance
    /// beyond its shortest path); on an error the env is left as it was.
    pub fn set_task(&mut self, task: Task) -> Result<()> {
        self.check_task(&task)?;
        if task.target_distance_m.is_some()
            && self.fixed_path_m.is_none()
            && let ScenarioSource::Fixed(s, _) = self.source.as_ref()
        {
            self.fixed_path_m =
                Some(crate::world::scenario_shortest_path(s, TASK_PATH_CLEARANCE_M)?.length_m);
        }
        self.task = task;
        Ok(())
    }

    /// Checks `task` against this env's source (for a pool, against every entry).
    pub fn check_task(&self, task: &Task) -> Result<()> {
        task.validate()?;
        if task.target_distance_m.is_none() {
            return Ok(());
        }
        match self.source.as_ref() {
            ScenarioSource::Fixed(s, _) => {
                let l = match self.fixed_path_m {
                    Some(l) => l,
                    None => {
                        crate::world::scenario_shortest_path(s, TASK_PATH_CLEARANCE_M)?.length_m
                    }
                };
                task.check_path(l, &s.name)?;
            }
            ScenarioSource::Random(_) => {}
            ScenarioSource::Pool(p) => check_pool_task(p, task)?,
        }
        Ok(())
    }

    /// The distance the reward's progress term measures: straight, or along the exact
    /// shortest path (`progress="path"`; straight where the path distance is undefined,
    /// inside a grown building).
    pub fn progress_distance_m(&mut self) -> f64 {
        let euclid = self.distance_m();
        match &self.geodesic {
            None => euclid,
            Some(g) => {
                let p = self.drone.state.pos_world;
                let dz = self.scenario.target[2] - p.z;
                match g.distance([p.x, p.y], &mut self.geo_scratch) {
                    Some(d) => d.hypot(dz),
                    None => euclid,
                }
            }
        }
    }

    /// The seen map of this episode (with a seen patch).
    pub fn seen_map(&self) -> Option<&SeenMap> {
        self.seen.as_deref()
    }

    /// Replaces the scenario source (a fleet's drone gets its mission's scenario this way before
    /// each reset); the task and the time limit follow at the next reset.
    pub(crate) fn set_source(&mut self, source: Arc<ScenarioSource>) {
        if let ScenarioSource::Fixed(s, w) = source.as_ref() {
            // a fixed source's reset takes its scenario but keeps the world it has
            self.world = w.clone();
            self.scenario = s.clone();
        }
        self.source = source;
    }

    /// Whether the episode has ended (or never started) and `reset` is due.
    pub fn needs_reset(&self) -> bool {
        self.needs_reset
    }

    fn time_limit_steps(&self) -> u64 {
        termination::time_limit_steps(&self.scenario, self.cfg.max_episode_s, self.cfg.control_hz)
    }

    /// Starts an episode. With `Some(seed)` the episode is a pure function of the seed and the
    /// actions; with `None` the env's generator goes on from its last seed.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<&[f32]> {
        self.reset_with(seed, None)
    }

    /// [`Env::reset`] with this episode's start and target choice (`None`: [`Env::task`]); a
    /// bad task is refused before anything changes.
    pub fn reset_with(&mut self, seed: Option<u64>, task: Option<Task>) -> Result<&[f32]> {
        let task = match task {
            Some(t) => {
                self.check_task(&t)?;
                t
            }
            None => self.task,
        };
        if let Some(s) = seed {
            self.rng = ResetRng::seed_from_u64(s);
        }
        if let (ScenarioSource::Pool(pool), Some(d)) =
            (self.source.as_ref(), self.pool.as_deref_mut())
        {
            // the entry, from the pool's own stream: the env's generator draws below exactly
            // what it draws for an env on that entry alone
            if let Some(s) = seed {
                d.rng = ResetRng::seed_from_u64(s ^ POOL_STREAM);
            }
            d.entry = pool.pick(d.rng.next_u64());
            if let ScenarioSource::Fixed(s, w) = &pool.entries[d.entry] {
                self.scenario = s.clone();
                self.world = w.clone();
                self.max_steps =
                    termination::time_limit_steps(s, self.cfg.max_episode_s, self.cfg.control_hz);
            }
        }
        if let ScenarioSource::Random(p) = self.entry_source() {
            let p = *p;
            let city_seed = match seed {
                Some(s) => s,
                None => self.rng.next_u64(),
            };
            let s = Scenario::random(city_seed, &p)?;
            self.world = Arc::new(World::new(&s, DRONE_RADIUS_M));
            self.scenario = Arc::new(s);
            self.max_steps = self.time_limit_steps();
        }
        if let (Some(d), Some(draws)) = (self.draws.as_deref_mut(), self.cfg.realism_draws.as_ref())
        {
            // this episode's options, from the draws' own stream: the streams below draw
            // exactly what they draw for an env with these values fixed
            if let Some(s) = seed {
                d.rng = ResetRng::seed_from_u64(s ^ DRAW_STREAM);
            }
            let rng = &mut d.rng;
            d.raw = draws.draw(&self.cfg.realism, || unit(rng.next_u64()));
            let episode = d.raw.validated()?;
            self.realism = match (episode.active(), self.realism.take()) {
                (false, _) => None,
                (true, Some(mut r)) => {
                    r.cfg = Arc::new(episode);
                    Some(r)
                }
                (true, None) => Some(Box::new(RealismState::new(episode))),
            };
        }
        let params = match self.realism.as_mut() {
            Some(r) => {
                let s = self.rng.next_u64();
                r.reset(s, &self.cfg.params)
            }
            None => self.cfg.params,
        };
        if let Some((lo, hi)) = task.target_distance_m {
            let base = match self.entry_source() {
                ScenarioSource::Fixed(s, _) => s.clone(),
                _ => self.scenario.clone(),
            };
            let d = if hi > lo {
                lo + (hi - lo) * unit(self.rng.next_u64())
            } else {
                lo
            };
            let (p, length) = point_along(&base, TASK_PATH_CLEARANCE_M, d)?;
            self.scenario = if d < length {
                let mut s = (*base).clone();
                s.target = [p[0], p[1], base.target[2]];
                Arc::new(s)
            } else {
                base
            };
            self.max_steps = self.time_limit_steps();
        } else if let ScenarioSource::Fixed(s, _) = self.entry_source()
            && !Arc::ptr_eq(s, &self.scenario)
        {
            self.scenario = s.clone();
            self.max_steps = self.time_limit_steps();
        }
        let mut start = self.scenario.start;
        if task.start == StartKind::Air {
            start[2] = self.scenario.cruise_altitude_m;
        }
        self.drone = Quadrotor::new(params, Vector3::from(start));
        if self.cfg.progress == ProgressKind::Path {
            self.geodesic = Some(Arc::new(Geodesic::new(
                &self.scenario,
                GEODESIC_CLEARANCE_M,
            )?));
        }
        if self.cfg.seen_patch > 0 {
            let b = self.scenario.bounds;
            self.seen = Some(Box::new(SeenMap::new(
                b,
                self.cfg.lidar_rays,
                self.cfg.lidar_range_m,
                SEEN_MAP_CELL_M,
            )?));
        }
        self.rotor_cmd = [0.0; 4];
        self.action = [0.0; 4];
        if let Some(c) = self.inner.as_mut() {
            c.reset();
        }
        self.steps = 0;
        self.took_off = termination::airborne(self.drone.state.pos_world.z);
        self.prev_distance_m = self.progress_distance_m();
        self.best_distance_m = self.prev_distance_m;
        self.stall_steps = 0;
        self.path_length_m = 0.0;
        self.energy_j = 0.0;
        self.saturated_steps = 0;
        self.last = None;
        self.needs_reset = false;
        self.write_observation();
        Ok(&self.obs)
    }

    /// Checks an action without touching the state: its length and that it is finite.
    pub fn check_action(&self, action: &[f32]) -> Result<()> {
        action::check(self.cfg.action_type, action)
    }

    /// One agent step: `substeps` physics steps with the action held. A bad action or a step
    /// before reset returns an error and leaves the episode as it was.
    pub fn step(&mut self, action: &[f32]) -> Result<StepOutcome> {
        self.begin_step(action)?;
        let ending = self.advance();
        Ok(self.finish_step(ending))
    }

    /// The first part of [`Env::step`]: checks the state and the action and holds the action
    /// (nothing changes on an error). A fleet ([`crate::env::Fleet`]) runs the physics steps of
    /// its drones in lock step between this and [`Env::finish_step`].
    pub(crate) fn begin_step(&mut self, action: &[f32]) -> Result<()> {
        if self.needs_reset {
            return Err(Error::State(
                "step() called before reset() or after the episode ended; call reset() first"
                    .into(),
            ));
        }
        self.check_action(action)?;
        self.hold_action(action);
        Ok(())
    }

    /// Holds an action already checked ([`Env::check_action`]) on an env that does not need a
    /// reset: [`Env::begin_step`] without its checks (the fleet checks every row first).
    #[inline]
    pub(crate) fn hold_action(&mut self, action: &[f32]) {
        self.action = action::clipped(action);
    }

    /// The last part of [`Env::step`], after its physics steps ended with `ending`
    /// ((terminated, success, collision)): progress, stall, truncation, the observation and the
    /// reward.
    pub(crate) fn finish_step(&mut self, ending: (bool, bool, Option<Collision>)) -> StepOutcome {
        self.steps += 1;
        let (mut terminated, is_success, collision) = ending;
        let progress = self.progress_step();
        // counted on every step (as the snapshot records it), ending only an episode going on
        let stalled = self.stall_step() && !terminated;
        terminated |= stalled;
        let truncated = !terminated && self.truncated();
        self.write_observation();
        let reward = self.reward(progress, is_success, collision, stalled);
        let out = StepOutcome {
            reward,
            terminated,
            truncated,
            is_success,
            collision,
            stalled,
        };
        self.last = Some(out);
        self.needs_reset = terminated || truncated;
        out
    }

    /// Rotor commands for this physics step from the held action: directly for `rotor`, through
    /// the onboard loops for `attitude` and `velocity`. The loops run on the state the drone
    /// senses: the true state, or under `obs_noise` the true state with a fresh sensor error per
    /// physics step ([`RealismState::sense`]), as a flight controller on an IMU would. They use
    /// the nominal parameters whatever `randomize` drew, and know nothing of the rotor lag.
    #[inline]
    fn command(&mut self) -> ([f64; 4], bool) {
        let a = &self.action;
        let p = &self.cfg.params;
        let sensed;
        let s = match self.realism.as_mut() {
            Some(r) if self.inner.is_some() && r.senses_noise() => {
                sensed = r.sense(&self.drone.state);
                &sensed
            }
            _ => &self.drone.state,
        };
        match self.inner.as_deref_mut() {
            None => (action::rotor_commands(a, p.tf_max()), false),
            Some(InnerLoops::Attitude(c)) => {
                let (thrust_n, roll, pitch, yaw_rate) = action::attitude_setpoints(a, p);
                let out = c.step(s, thrust_n, roll, pitch, yaw_rate);
                (out.tf, out.saturated)
            }
            Some(InnerLoops::Velocity(c)) => {
                let (mut v, mut yaw_rate) = action::velocity_setpoints(a);
                match self.cfg.velocity_frame {
                    VelocityFrame::World => {}
                    VelocityFrame::Body => {
                        let (sy, cy) = s.euler.z.sin_cos();
                        let (f, l) = (v[0], v[1]);
                        v[0] = cy * f - sy * l;
                        v[1] = sy * f + cy * l;
                    }
                    VelocityFrame::YawHold => yaw_rate = 0.0,
                }
                let out = c.step(s, v, yaw_rate);
                (out.tf, out.saturated)
            }
        }
    }

    /// The dynamics: physics steps until the agent step is over or the episode ends.
    /// Returns (terminated, success, collision).
    fn advance(&mut self) -> (bool, bool, Option<Collision>) {
        for _ in 0..self.cfg.substeps() {
            if let Some(end) = self.physics_step() {
                return end;
            }
        }
        (false, false, None)
    }

    /// One physics step with the held action: the rotor commands, the dynamics, the flown
    /// length and energy, and the termination rule on the swept step. Returns the ending
    /// ((terminated, success, collision)) when the step ended the episode.
    #[inline]
    pub(crate) fn physics_step(&mut self) -> Option<(bool, bool, Option<Collision>)> {
        let (mut tf, limited) = self.command();
        // the rotors' limits are the nominal drone's, whatever the episode's parameters
        let tf_max = self.cfg.params.tf_max();
        let mut clipped = limited;
        for t in tf.iter_mut() {
            let c = t.clamp(0.0, tf_max);
            clipped |= c != *t;
            *t = c;
        }
        if clipped {
            self.saturated_steps += 1;
        }
        self.rotor_cmd = tf;
        let before = self.drone.state.pos_world;
        let touched_ground = match self.realism.as_mut() {
            None => self.drone.step(&tf, DT_S),
            Some(r) => {
                tf = r.lag(&tf, DT_S);
                let ext = r.disturbance(DT_S);
                self.drone.step_disturbed(&tf, DT_S, ext.as_ref())
            }
        };
        let after = self.drone.state.pos_world;
        self.energy_j += rotor_power_w(&self.drone.params, &tf) * DT_S;
        self.path_length_m += (after - before).norm();
        if termination::airborne(after.z) {
            self.took_off = true;
        }
        let rule = Termination::new(&self.world, &self.scenario, self.cfg.success_radius_m);
        match rule.check(
            before,
            after,
            touched_ground,
            self.took_off,
            &mut self.nearby,
        ) {
            Some(Ending::Collision(c)) => Some((true, false, Some(c))),
            Some(Ending::Success) => Some((true, true, None)),
            None => None,
        }
    }

    /// Truncation: the episode time limit.
    #[inline]
    fn truncated(&self) -> bool {
        termination::truncated(self.steps, self.max_steps)
    }

    /// Metres closer to the target this step (the progress distance of `progress`); moves the
    /// previous distance on.
    #[inline]
    fn progress_step(&mut self) -> f64 {
        let d = self.progress_distance_m();
        let progress = self.prev_distance_m - d;
        self.prev_distance_m = d;
        progress
    }

    /// Counts this step against the stall limit (`stall_s`): true when the progress distance
    /// has not improved by [`STALL_PROGRESS_M`] for that long. Called after
    /// [`Env::progress_step`].
    #[inline]
    fn stall_step(&mut self) -> bool {
        let Some(limit) = self.cfg.stall_s else {
            return false;
        };
        if self.prev_distance_m < self.best_distance_m - STALL_PROGRESS_M {
            self.best_distance_m = self.prev_distance_m;
            self.stall_steps = 0;
            false
        } else {
            self.stall_steps += 1;
            self.stall_steps as f64 * self.agent_dt_s() >= limit
        }
    }

    /// The reward, every term in one place: `progress` (metres closer to the target this step),
    /// minus `effort_weight` times the mean squared normalised rotor command (`2 TF / TF_max -
    /// 1`, zero at hover with TWR 2), plus `success_reward` on success, minus `crash_penalty` on
    /// a crash or a stall, minus `time_cost` per second, minus `clearance_weight` times how far
    /// the nearest lidar range is inside [`CLEARANCE_TERM_M`] (0 to 1; read from the new
    /// observation, so called after it is written). The terms are summed in this order.
    #[inline]
    fn reward(
        &self,
        progress: f64,
        is_success: bool,
        collision: Option<Collision>,
        stalled: bool,
    ) -> f64 {
        let tf_max = self.cfg.params.tf_max();
        let effort = self
            .rotor_cmd
            .iter()
            .map(|t| (2.0 * t / tf_max - 1.0).powi(2))
            .sum::<f64>()
            / 4.0;
        let mut r = progress - self.cfg.effort_weight * effort;
        if is_success {
            r += self.cfg.success_reward;
        }
        if collision.is_some() {
            r -= self.cfg.crash_penalty;
        }
        if self.cfg.time_cost > 0.0 {
            r -= self.cfg.time_cost * self.agent_dt_s();
        }
        if stalled {
            r -= self.cfg.crash_penalty;
        }
        if self.cfg.clearance_weight > 0.0 && self.cfg.lidar_rays > 0 {
            let ranges = self.cfg.observation_layout().ranges();
            let nearest = self.obs[ranges].iter().fold(1.0f32, |a, &b| a.min(b)) as f64
                * self.cfg.lidar_range_m;
            r -= self.cfg.clearance_weight * (1.0 - nearest / CLEARANCE_TERM_M).max(0.0);
        }
        r
    }

    /// One agent step, s.
    #[inline]
    fn agent_dt_s(&self) -> f64 {
        self.cfg.substeps() as f64 * DT_S
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reset_rng_is_chacha8_bit_for_bit() {
        for seed in [0, 1, 42, u64::MAX] {
            let mut full = ChaCha8Rng::seed_from_u64(seed);
            let mut compact = ResetRng::seed_from_u64(seed);
            // past several 64-word blocks, so across the block boundaries
            for k in 0..200 {
                assert_eq!(
                    compact.next_u64(),
                    full.random::<u64>(),
                    "seed {seed}, draw {k}"
                );
            }
        }
    }
}
