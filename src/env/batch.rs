//! The batched environment: N [`Env`]s stepped in one call into preallocated buffers, spread
//! over a thread pool of its own. Each env only ever touches its own state and its own rows of
//! the buffers, so the results do not depend on the number of threads.
//!
//! Seeding follows Gymnasium and stable-baselines3: `reset(Some(s))` resets env `i` with seed
//! `s + i`; an autoreset calls `reset(None)`, so env `i` goes on exactly as a single env would.
//!
//! Two autoreset modes:
//! - [`Autoreset::NextStep`] (Gymnasium's default): the step after an episode ended resets that
//!   env and ignores its action, reporting reward 0 and neither terminated nor truncated.
//! - [`Autoreset::SameStep`] (stable-baselines3): an env whose episode ends is reset in the same
//!   step; the final observation is kept in [`VecEnv::final_observations`].

use std::borrow::Cow;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::config::EnvConfig;
use super::single::{
    DrawSection, Env, EpisodeSnapshot, PoolSection, ScenarioSource, SensorSection, SourceSnapshot,
    decode_with_sections, encode, with_sections,
};
use super::termination::Collision;
use crate::error::{Error, Result};

/// When an env whose episode ended is reset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Autoreset {
    NextStep,
    SameStep,
}

/// Per-env outputs of one batched step, one row per env.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub reward: f64,
    pub terminated: bool,
    pub truncated: bool,
    pub is_success: bool,
    /// 0 none, 1 building, 2 ground, 3 out of bounds, 4 another drone (a fleet's).
    pub collision_kind: u8,
    /// Building index when `collision_kind == 1`, drone index when it is 4.
    pub collision_building: u32,
    /// This step reset the env (NextStep: its action was ignored).
    pub was_reset: bool,
    pub distance_m: f64,
    pub path_length_m: f64,
    pub energy_j: f64,
    pub time_s: f64,
    /// Ended by the stall limit (`stall_s`).
    pub stalled: bool,
}

impl Row {
    pub(crate) fn collision_code(c: Option<Collision>) -> (u8, u32) {
        match c {
            None => (0, 0),
            Some(Collision::Building(k)) => (1, k as u32),
            Some(Collision::Ground) => (2, 0),
            Some(Collision::OutOfBounds) => (3, 0),
            Some(Collision::Drone(k)) => (4, k as u32),
        }
    }

    /// What the step hit, back from `collision_kind` and `collision_building`.
    pub fn collision(&self) -> Option<Collision> {
        match self.collision_kind {
            0 => None,
            1 => Some(Collision::Building(self.collision_building as usize)),
            2 => Some(Collision::Ground),
            4 => Some(Collision::Drone(self.collision_building as usize)),
            _ => Some(Collision::OutOfBounds),
        }
    }
}

/// N environments of one configuration and scenario source.
pub struct VecEnv {
    envs: Vec<Env>,
    obs: Vec<f32>,
    final_obs: Vec<f32>,
    /// The depth images (`num_envs * pixels`; one unused byte per env without a camera, so
    /// that the per-env chunks line up), and SameStep's final ones.
    depth: Vec<u8>,
    final_depth: Vec<u8>,
    /// Pixels of one env's depth image (0 without a camera).
    pixels: usize,
    /// Batches smaller than this step on the calling thread (see [`sequential_below`]).
    sequential_below: usize,
    rows: Vec<Row>,
    obs_len: usize,
    act_len: usize,
    mode: Autoreset,
    pool: rayon::ThreadPool,
    num_threads: usize,
    /// Env `i` was made from source `i % num_sources`.
    num_sources: usize,
}

impl std::fmt::Debug for VecEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VecEnv")
            .field("num_envs", &self.envs.len())
            .field("mode", &self.mode)
            .finish()
    }
}

/// Batches smaller than this are stepped on the calling thread: measured on the 2-core machine,
/// waking the pool costs more than it saves below about 512 envs of the default config
/// (`drone-buildings bench --vector`). Sensor-heavy configs lower it ([`sequential_below`]).
const SEQUENTIAL_BELOW: usize = 512;

/// Sensor rays that cost about as much CPU as a whole default env-step: 0.22 us a step (physics,
/// 16 rays, copies) against 12 ns a ring ray and 5 ns a depth pixel (`perf stat` and the
/// criterion benches, docs/sensors.md).
const RAYS_PER_STEP_COST: usize = 16;

/// The batch size from which the pool takes a batch of `cfg`: [`SEQUENTIAL_BELOW`] over the
/// work of one env-step in units of a default one (docs/sensors.md, the threading finding).
pub fn sequential_below(cfg: &EnvConfig) -> usize {
    let pixels = cfg
        .depth_camera
        .map_or(0, |c| c.pixels() as u64 / c.steps_per_frame(cfg.control_hz));
    let rays = pixels as usize + cfg.lidar_rings.as_ref().map_or(0, |r| r.len());
    (SEQUENTIAL_BELOW / (1 + rays / RAYS_PER_STEP_COST)).max(2)
}

/// Largest batch.
pub const MAX_ENVS: usize = 1 << 20;

impl VecEnv {
    /// `num_envs` envs sharing `source` (a fixed scenario's world is shared, not copied), stepped
    /// by `num_threads` threads (0 means one per core).
    pub fn new(
        cfg: EnvConfig,
        source: ScenarioSource,
        num_envs: usize,
        num_threads: usize,
        mode: Autoreset,
    ) -> Result<Self> {
        Self::with_sources(cfg, vec![source], num_envs, num_threads, mode)
    }

    /// A batch over several scenario sources: env `i` takes `sources[i % sources.len()]` (a list
    /// of scenarios, cities among them, trained on at once; a [`ScenarioSource::Pool`] among
    /// them draws its entry per reset); one source is [`VecEnv::new`].
    pub fn with_sources(
        cfg: EnvConfig,
        sources: Vec<ScenarioSource>,
        num_envs: usize,
        num_threads: usize,
        mode: Autoreset,
    ) -> Result<Self> {
        if sources.is_empty() || sources.len() > num_envs.max(1) {
            return Err(Error::Config(format!(
                "a batch takes between 1 and num_envs = {num_envs} scenarios, got {}",
                sources.len()
            )));
        }
        if num_envs == 0 || num_envs > MAX_ENVS {
            return Err(Error::Config(format!(
                "num_envs = {num_envs} must be between 1 and {MAX_ENVS}"
            )));
        }
        if num_threads > 1024 {
            return Err(Error::Config(format!(
                "num_threads = {num_threads} must be between 0 (one per core) and 1024"
            )));
        }
        let firsts = sources
            .into_iter()
            .map(|s| Env::new(cfg.clone(), s))
            .collect::<Result<Vec<_>>>()?;
        let obs_len = cfg.observation_len();
        let act_len = cfg.action_type.action_len();
        let pixels = cfg.depth_camera.map_or(0, |c| c.pixels());
        let sequential_below = sequential_below(&cfg);
        let num_sources = firsts.len();
        let envs = (0..num_envs)
            .map(|i| firsts[i % num_sources].clone())
            .collect();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(num_threads)
            .thread_name(|i| format!("drone-buildings-{i}"))
            .build()
            .map_err(|e| Error::Config(format!("cannot start {num_threads} threads: {e}")))?;
        let num_threads = pool.current_num_threads();
        Ok(VecEnv {
            envs,
            obs: vec![0.0; num_envs * obs_len],
            final_obs: vec![0.0; num_envs * obs_len],
            depth: vec![0; num_envs * pixels.max(1)],
            final_depth: vec![0; num_envs * pixels.max(1)],
            pixels,
            sequential_below,
            rows: vec![Row::default(); num_envs],
            obs_len,
            act_len,
            mode,
            pool,
            num_threads,
            num_sources,
        })
    }

    /// Sets the start and target choice of every env's later episodes ([`Env::set_task`]);
    /// checked on every env first, so an error changes nothing.
    pub fn set_task(&mut self, task: super::task::Task) -> Result<()> {
        for e in &self.envs {
            e.check_task(&task)?;
        }
        for e in &mut self.envs {
            e.set_task(task)?;
        }
        Ok(())
    }

    /// The start and target choice of env 0's later episodes.
    pub fn task(&self) -> super::task::Task {
        self.envs[0].task()
    }

    pub fn num_envs(&self) -> usize {
        self.envs.len()
    }

    pub fn num_threads(&self) -> usize {
        self.num_threads
    }

    pub fn observation_len(&self) -> usize {
        self.obs_len
    }

    pub fn action_len(&self) -> usize {
        self.act_len
    }

    pub fn mode(&self) -> Autoreset {
        self.mode
    }

    pub fn envs(&self) -> &[Env] {
        &self.envs
    }

    /// Observations, `num_envs * observation_len`, row-major.
    pub fn observations(&self) -> &[f32] {
        &self.obs
    }

    /// SameStep mode: the last observation of the episodes that ended in the last step (rows of
    /// envs whose episode did not end hold stale values).
    pub fn final_observations(&self) -> &[f32] {
        &self.final_obs
    }

    pub fn rows(&self) -> &[Row] {
        &self.rows
    }

    /// Pixels of one env's depth image (0 without a camera).
    pub fn pixels(&self) -> usize {
        self.pixels
    }

    /// The depth images, `num_envs * pixels`, row-major (empty without a camera).
    pub fn depth_images(&self) -> &[u8] {
        if self.pixels == 0 { &[] } else { &self.depth }
    }

    /// SameStep mode: the depth images of the episodes that ended in the last step (as
    /// [`VecEnv::final_observations`]).
    pub fn final_depth_images(&self) -> &[u8] {
        if self.pixels == 0 {
            &[]
        } else {
            &self.final_depth
        }
    }

    /// The batch size from which the pool steps this batch.
    pub fn parallel_from(&self) -> usize {
        self.sequential_below
    }

    /// Bytes the largest env holds beyond what the batch shares (the world, the configuration):
    /// its struct, its own heap buffers and its rows of the batch's buffers.
    pub fn bytes_per_env(&self) -> usize {
        self.envs
            .iter()
            .map(|e| e.memory_bytes())
            .max()
            .unwrap_or(0)
            + self.obs_len * 4 * 2
            + self.pixels * 2
            + std::mem::size_of::<Row>()
    }

    /// Resets every env: env `i` with seed `seed + i` (or each going on from its own state with
    /// `None`).
    pub fn reset(&mut self, seed: Option<u64>) -> Result<()> {
        let n = self.obs_len;
        let (px, stride) = (self.pixels, self.pixels.max(1));
        let rows = &mut self.rows;
        let obs = &mut self.obs;
        let depth = &mut self.depth;
        let envs = &mut self.envs;
        self.pool.install(|| {
            envs.par_iter_mut()
                .zip(obs.par_chunks_mut(n))
                .zip(depth.par_chunks_mut(stride))
                .zip(rows.par_iter_mut())
                .enumerate()
                .try_for_each(|(i, (((env, o), d), row))| -> Result<()> {
                    env.reset(seed.map(|s| s.wrapping_add(i as u64)))?;
                    o.copy_from_slice(env.observation());
                    d[..px].copy_from_slice(env.depth_image());
                    *row = Row {
                        distance_m: env.distance_m(),
                        ..Row::default()
                    };
                    Ok(())
                })
        })
    }

    /// Checks a batch of actions without stepping anything: the length and finiteness.
    pub fn check_actions(&self, actions: &[f32]) -> Result<()> {
        let want = self.envs.len() * self.act_len;
        if actions.len() != want {
            return Err(Error::Action(format!(
                "expected actions of shape ({}, {}) ({want} values), got {} values",
                self.envs.len(),
                self.act_len,
                actions.len()
            )));
        }
        if let Some(k) = actions.iter().position(|v| !v.is_finite()) {
            return Err(Error::Action(format!(
                "actions[{}, {}] = {} is not finite; nothing was stepped",
                k / self.act_len,
                k % self.act_len,
                actions[k]
            )));
        }
        Ok(())
    }

    /// Steps every env with its row of `actions` (`num_envs * action_len`, row-major). A bad
    /// batch returns an error and steps nothing.
    pub fn step(&mut self, actions: &[f32]) -> Result<()> {
        self.check_actions(actions)?;
        let (n, a, mode) = (self.obs_len, self.act_len, self.mode);
        let (px, stride) = (self.pixels, self.pixels.max(1));
        let envs = &mut self.envs;
        let obs = &mut self.obs;
        let fin = &mut self.final_obs;
        let depth = &mut self.depth;
        let fin_depth = &mut self.final_depth;
        let rows = &mut self.rows;
        if envs.len() < self.sequential_below || self.num_threads == 1 {
            // too few envs to pay for waking the pool: the same per-env work, in order
            return envs
                .iter_mut()
                .zip(obs.chunks_mut(n))
                .zip(fin.chunks_mut(n))
                .zip(depth.chunks_mut(stride).zip(fin_depth.chunks_mut(stride)))
                .zip(rows.iter_mut())
                .zip(actions.chunks(a))
                .try_for_each(|(((((env, o), f), (d, fd)), row), act)| {
                    step_one(env, act, o, f, (&mut d[..px], &mut fd[..px]), row, mode)
                });
        }
        // a few large contiguous pieces per thread: rayon's default splitting down to single
        // envs costs more than a step of a few envs (with sensors, one env per piece is
        // enough work)
        let min_len = if px > 0 || self.sequential_below < SEQUENTIAL_BELOW {
            (envs.len() / (4 * self.num_threads)).max(1)
        } else {
            (envs.len() / (4 * self.num_threads)).max(16)
        };
        self.pool.install(|| {
            envs.par_iter_mut()
                .zip(obs.par_chunks_mut(n))
                .zip(fin.par_chunks_mut(n))
                .zip(
                    depth
                        .par_chunks_mut(stride)
                        .zip(fin_depth.par_chunks_mut(stride)),
                )
                .zip(rows.par_iter_mut())
                .zip(actions.par_chunks(a))
                .with_min_len(min_len)
                .try_for_each(|(((((env, o), f), (d, fd)), row), act)| {
                    step_one(env, act, o, f, (&mut d[..px], &mut fd[..px]), row, mode)
                })
        })
    }
}

/// First bytes of every batch snapshot; the last byte is the layout's version.
/// Layout 4: its envs' scenarios carry bases and polygon footprints (docs/scenarios.md); its
/// envs their tasks and seen maps, and the batch its list of sources.
pub const VEC_SNAPSHOT_TAG: &[u8; 8] = b"DBVECS\x00\x04";

/// A batch as stored: the shared configuration and source once, then each env's episode and
/// the buffers of the last step.
#[derive(Serialize, Deserialize)]
struct VecSnapshot<'a> {
    cfg: Cow<'a, EnvConfig>,
    /// Env `i`'s source is `sources[i % sources.len()]`.
    sources: Vec<SourceSnapshot<'a>>,
    mode: Autoreset,
    num_threads: usize,
    envs: Vec<EpisodeSnapshot<'a>>,
    obs: Cow<'a, [f32]>,
    final_obs: Cow<'a, [f32]>,
    rows: Cow<'a, [Row]>,
}

impl VecEnv {
    /// The batch as bytes (every env mid-episode, the last step's outputs): [`VecEnv::from_snapshot`]
    /// gives it back, sharing one world again for a fixed scenario.
    pub fn snapshot(&self) -> Vec<u8> {
        let first = &self.envs[0];
        let snap = VecSnapshot {
            cfg: Cow::Borrowed(first.config()),
            sources: self.envs[..self.num_sources]
                .iter()
                .map(|e| SourceSnapshot::of(e.source()))
                .collect(),
            mode: self.mode,
            num_threads: self.num_threads,
            envs: self.envs.iter().map(|e| e.episode_snapshot()).collect(),
            obs: Cow::Borrowed(&self.obs),
            final_obs: Cow::Borrowed(&self.final_obs),
            rows: Cow::Borrowed(&self.rows),
        };
        let (sensors, draws, pool) = (
            SensorSection::of(first.config(), self.envs.iter()),
            DrawSection::of(first.config(), self.envs.iter()),
            PoolSection::of(self.envs.iter()),
        );
        with_sections(encode(&snap, VEC_SNAPSHOT_TAG), sensors, draws, pool)
    }

    /// A batch from [`VecEnv::snapshot`]'s bytes, stepped by `num_threads` threads (`None`: as
    /// many as the snapshot's batch had; the results do not depend on it).
    pub fn from_snapshot(bytes: &[u8], num_threads: Option<usize>) -> Result<VecEnv> {
        let (snap, sections): (VecSnapshot<'_>, _) =
            decode_with_sections(bytes, VEC_SNAPSHOT_TAG, "batch snapshot")?;
        let (sensors, draws) = (&sections.sensors, &sections.draws);
        let bad =
            |m: String| Error::Config(format!("not a valid drone-buildings batch snapshot: {m}"));
        let n = snap.envs.len();
        let mut cfg = snap.cfg.into_owned();
        if let Some(s) = sensors {
            s.configure(&mut cfg);
        }
        if let Some(d) = draws {
            d.configure(&mut cfg);
        }
        // sources stored alike (a list's repeated entries) share one source, worlds included
        let mut made: Vec<(Vec<u8>, ScenarioSource)> = Vec::new();
        let mut sources = Vec::with_capacity(snap.sources.len());
        for s in snap.sources {
            let key = postcard::to_stdvec(&s).map_err(|e| bad(e.to_string()))?;
            if let Some((_, same)) = made.iter().find(|(k, _)| *k == key) {
                sources.push(same.clone());
                continue;
            }
            let source = s.into_source()?;
            sources.push(source.clone());
            made.push((key, source));
        }
        let mut v = VecEnv::with_sources(
            cfg,
            sources,
            n,
            num_threads.unwrap_or(snap.num_threads),
            snap.mode,
        )
        .map_err(|e| bad(e.to_string()))?;
        let rows_ok = snap.rows.len() == n;
        if snap.obs.len() != v.obs.len() || snap.final_obs.len() != v.final_obs.len() || !rows_ok {
            return Err(bad(format!("buffers of the wrong size for {n} envs")));
        }
        for (i, (env, ep)) in v.envs.iter_mut().zip(snap.envs).enumerate() {
            env.restore_episode(
                ep,
                draws.as_ref().map(|d| d.state(i)).transpose()?,
                sections.pool_state(i)?,
            )?;
            if let Some(s) = sensors {
                s.restore_frame(i, env)?;
            }
        }
        // the batch's image buffers from the envs' frames (final images: as the last step left them)
        let px = v.pixels;
        if px > 0 {
            for (env, d) in v.envs.iter().zip(v.depth.chunks_mut(px)) {
                d.copy_from_slice(env.depth_image());
            }
            v.final_depth.copy_from_slice(&v.depth);
        }
        v.obs.copy_from_slice(&snap.obs);
        v.final_obs.copy_from_slice(&snap.final_obs);
        v.rows.copy_from_slice(&snap.rows);
        Ok(v)
    }
}

fn step_one(
    env: &mut Env,
    act: &[f32],
    o: &mut [f32],
    f: &mut [f32],
    depth: (&mut [u8], &mut [u8]),
    row: &mut Row,
    mode: Autoreset,
) -> Result<()> {
    let (d, fd) = depth;
    if mode == Autoreset::NextStep && env.needs_reset() {
        env.reset(None)?;
        o.copy_from_slice(env.observation());
        d.copy_from_slice(env.depth_image());
        *row = Row {
            distance_m: env.distance_m(),
            was_reset: true,
            ..Row::default()
        };
        return Ok(());
    }
    let out = env.step(act)?;
    let (kind, building) = Row::collision_code(out.collision);
    *row = Row {
        reward: out.reward,
        terminated: out.terminated,
        truncated: out.truncated,
        is_success: out.is_success,
        collision_kind: kind,
        collision_building: building,
        was_reset: false,
        distance_m: env.distance_m(),
        path_length_m: env.path_length_m(),
        energy_j: env.energy_j(),
        time_s: env.time_s(),
        stalled: out.stalled,
    };
    if mode == Autoreset::SameStep && (out.terminated || out.truncated) {
        f.copy_from_slice(env.observation());
        fd.copy_from_slice(env.depth_image());
        env.reset(None)?;
        row.was_reset = true;
    }
    o.copy_from_slice(env.observation());
    d.copy_from_slice(env.depth_image());
    Ok(())
}
