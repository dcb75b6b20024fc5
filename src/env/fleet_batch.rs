//! A batch of fleets: E fleets of N drones stepped in one call into preallocated buffers, one
//! slot per drone (slot `e * N + i` is drone `i` of fleet `e`), for parameter sharing: every
//! drone's transition is a row, as a single-drone batch's env is (docs/fleets.md).
//!
//! A drone that ends reports it in its row (terminated or truncated, its last observation in
//! [`FleetBatch::final_observations`] for [`Autoreset::SameStep`]); until its fleet resets, its
//! slot is idle: observation zero, reward 0, never done, its actions not read
//! ([`FleetBatch::active`] says which slots flew). A fleet resets when all its drones have
//! ended: in the same step ([`Autoreset::SameStep`], stable-baselines3's convention: the
//! returned observation is the new episode's) or at the next one ([`Autoreset::NextStep`],
//! Gymnasium's: that step's actions are not read). Fleet `e` is reset with seed `seed + e`,
//! autoresets from its own generator, so the results do not depend on the thread count.

use rayon::prelude::*;

use super::batch::{Autoreset, MAX_ENVS, Row, VecEnv};
use super::config::EnvConfig;
use super::fleet::{Fleet, Missions};
use super::single::ScenarioSource;
use crate::error::{Error, Result};

/// E fleets of N drones.
pub struct FleetBatch {
    fleets: Vec<Fleet>,
    drones: usize,
    obs_len: usize,
    act_len: usize,
    obs: Vec<f32>,
    final_obs: Vec<f32>,
    rows: Vec<Row>,
    active: Vec<bool>,
    mode: Autoreset,
    pool: rayon::ThreadPool,
    num_threads: usize,
}

impl std::fmt::Debug for FleetBatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FleetBatch")
            .field("num_envs", &self.fleets.len())
            .field("drones", &self.drones)
            .field("mode", &self.mode)
            .finish()
    }
}

impl FleetBatch {
    /// `num_envs` fleets alike (`Fleet::new`'s arguments, then the separation term), stepped
    /// by `num_threads` threads (0: one per core).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        cfg: EnvConfig,
        map: ScenarioSource,
        missions: Missions,
        neighbours: usize,
        separation: (f64, f64),
        num_envs: usize,
        num_threads: usize,
        mode: Autoreset,
    ) -> Result<Self> {
        if num_envs == 0 || num_envs * missions.len().max(1) > MAX_ENVS {
            return Err(Error::Config(format!(
                "num_envs = {num_envs} fleets of {} drones; allowed: at least 1 fleet and at \
                 most {MAX_ENVS} drones in all",
                missions.len()
            )));
        }
        if num_threads > 1024 {
            return Err(Error::Config(format!(
                "num_threads = {num_threads} must be between 0 (one per core) and 1024"
            )));
        }
        if cfg.depth_camera.is_some() {
            // the batch's buffers hold the vectors only; a fleet with a camera is the
            // PettingZoo env (`Fleet` itself)
            return Err(Error::Config(
                "depth_camera is not available in the fleet batch; allowed: the state or \
                 egocentric vector with lidar_rays and lidar_rings (a fleet with a depth camera: \
                 drone_buildings.fleet.parallel_env)"
                    .into(),
            ));
        }
        let mut first = Fleet::new(cfg, map, missions, neighbours)?;
        first.set_separation(separation.0, separation.1)?;
        let drones = first.n_drones();
        let obs_len = first.observation_len();
        let act_len = first.config().action_type.action_len();
        let fleets = vec![first; num_envs];
        let slots = num_envs * drones;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(num_threads)
            .thread_name(|i| format!("drone-buildings-fleet-{i}"))
            .build()
            .map_err(|e| Error::Config(format!("cannot start {num_threads} threads: {e}")))?;
        let num_threads = pool.current_num_threads();
        Ok(FleetBatch {
            fleets,
            drones,
            obs_len,
            act_len,
            obs: vec![0.0; slots * obs_len],
            final_obs: vec![0.0; slots * obs_len],
            rows: vec![Row::default(); slots],
            active: vec![false; slots],
            mode,
            pool,
            num_threads,
        })
    }

    /// Number of fleets.
    pub fn num_envs(&self) -> usize {
        self.fleets.len()
    }

    /// Drones per fleet.
    pub fn drones(&self) -> usize {
        self.drones
    }

    /// Slots: fleets times drones.
    pub fn num_slots(&self) -> usize {
        self.fleets.len() * self.drones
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

    pub fn fleets(&self) -> &[Fleet] {
        &self.fleets
    }

    /// Observations, `num_slots * observation_len`, row-major.
    pub fn observations(&self) -> &[f32] {
        &self.obs
    }

    /// SameStep: the last observation of the drones that ended in the last step (other rows
    /// stale).
    pub fn final_observations(&self) -> &[f32] {
        &self.final_obs
    }

    /// Each slot's last step (an idle slot's: all zero).
    pub fn rows(&self) -> &[Row] {
        &self.rows
    }

    /// Which slots flew in the last step (or were just reset).
    pub fn active(&self) -> &[bool] {
        &self.active
    }

    /// The same drones alone: a single-drone batch of [`FleetBatch::num_slots`] envs, env
    /// `e * N + i` on drone `i` of fleet `e`'s current mission (its map and world shared), with
    /// this batch's configuration and threads (the bench's like-for-like comparison).
    pub fn solo_batch(&self) -> Result<VecEnv> {
        let mut sources = Vec::with_capacity(self.num_slots());
        for f in &self.fleets {
            for e in f.envs() {
                sources.push(ScenarioSource::Fixed(
                    e.scenario().clone(),
                    e.world().clone(),
                ));
            }
        }
        let cfg = self.fleets[0].config().clone();
        VecEnv::with_sources(cfg, sources, self.num_slots(), self.num_threads, self.mode)
    }

    /// Resets every fleet: fleet `e` with seed `seed + e` (`None`: from its own generator).
    pub fn reset(&mut self, seed: Option<u64>) -> Result<()> {
        let (len, n) = (self.obs_len, self.drones);
        let fleets = &mut self.fleets;
        let obs = &mut self.obs;
        let rows = &mut self.rows;
        let active = &mut self.active;
        self.pool.install(|| {
            fleets
                .par_iter_mut()
                .zip(obs.par_chunks_mut(n * len))
                .zip(rows.par_chunks_mut(n))
                .zip(active.par_chunks_mut(n))
                .enumerate()
                .try_for_each(|(e, (((f, o), r), a))| -> Result<()> {
                    f.reset(seed.map(|s| s.wrapping_add(e as u64)))?;
                    fresh(f, o, r, a, false);
                    Ok(())
                })
        })
    }

    /// Checks a batch of actions: `num_slots * action_len` finite values.
    pub fn check_actions(&self, actions: &[f32]) -> Result<()> {
        let want = self.num_slots() * self.act_len;
        if actions.len() != want {
            return Err(Error::Action(format!(
                "expected actions of shape ({}, {}) ({want} values), got {} values",
                self.num_slots(),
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

    /// Steps every fleet with its slots' rows of `actions`; a bad batch steps nothing.
    pub fn step(&mut self, actions: &[f32]) -> Result<()> {
        self.check_actions(actions)?;
        let (len, n, a, mode) = (self.obs_len, self.drones, self.act_len, self.mode);
        let fleets = &mut self.fleets;
        let obs = &mut self.obs;
        let fin = &mut self.final_obs;
        let rows = &mut self.rows;
        let active = &mut self.active;
        let one = |t: FleetSlice<'_>| -> Result<()> {
            let (((((f, o), fo), r), act), acts) = t;
            step_fleet(f, acts, o, fo, r, act, len, mode)
        };
        if fleets.len() < 2 || self.num_threads == 1 {
            return fleets
                .iter_mut()
                .zip(obs.chunks_mut(n * len))
                .zip(fin.chunks_mut(n * len))
                .zip(rows.chunks_mut(n))
                .zip(active.chunks_mut(n))
                .zip(actions.chunks(n * a))
                .try_for_each(one);
        }
        let min_len = (fleets.len() / (4 * self.num_threads)).max(1);
        self.pool.install(|| {
            fleets
                .par_iter_mut()
                .zip(obs.par_chunks_mut(n * len))
                .zip(fin.par_chunks_mut(n * len))
                .zip(rows.par_chunks_mut(n))
                .zip(active.par_chunks_mut(n))
                .zip(actions.par_chunks(n * a))
                .with_min_len(min_len)
                .try_for_each(one)
        })
    }
}

/// One fleet's part of a step: the fleet, its observation, final-observation, row and
/// active chunks, and its actions.
type FleetSlice<'a> = (
    (
        (
            ((&'a mut Fleet, &'a mut [f32]), &'a mut [f32]),
            &'a mut [Row],
        ),
        &'a mut [bool],
    ),
    &'a [f32],
);

/// A just-reset fleet's rows: its observations, rows with only the distance (and `was_reset`),
/// every slot active.
fn fresh(f: &Fleet, o: &mut [f32], rows: &mut [Row], active: &mut [bool], was_reset: bool) {
    o.copy_from_slice(f.observations());
    for (i, r) in rows.iter_mut().enumerate() {
        *r = Row {
            distance_m: f.envs()[i].distance_m(),
            was_reset,
            ..Row::default()
        };
    }
    active.fill(true);
}

#[allow(clippy::too_many_arguments)]
fn step_fleet(
    f: &mut Fleet,
    actions: &[f32],
    o: &mut [f32],
    fo: &mut [f32],
    rows: &mut [Row],
    active: &mut [bool],
    len: usize,
    mode: Autoreset,
) -> Result<()> {
    if f.needs_reset() {
        // NextStep: this step resets (SameStep fleets never stay ended)
        f.reset(None)?;
        fresh(f, o, rows, active, true);
        return Ok(());
    }
    active.copy_from_slice(f.live());
    f.step(actions)?;
    let out = f.outcomes();
    for i in 0..rows.len() {
        let slot = i * len..(i + 1) * len;
        if !active[i] {
            rows[i] = Row::default();
            o[slot].fill(0.0);
            continue;
        }
        let e = &f.envs()[i];
        let (kind, building) = Row::collision_code(out[i].collision);
        rows[i] = Row {
            reward: out[i].reward,
            terminated: out[i].terminated,
            truncated: out[i].truncated,
            is_success: out[i].is_success,
            collision_kind: kind,
            collision_building: building,
            was_reset: false,
            distance_m: e.distance_m(),
            path_length_m: e.path_length_m(),
            energy_j: e.energy_j(),
            time_s: e.time_s(),
            stalled: out[i].stalled,
        };
        let row = &f.observations()[slot.clone()];
        let ended = out[i].terminated || out[i].truncated;
        match (mode, ended) {
            (Autoreset::SameStep, true) => {
                fo[slot.clone()].copy_from_slice(row);
                o[slot].fill(0.0);
            }
            _ => o[slot].copy_from_slice(row),
        }
    }
    if mode == Autoreset::SameStep && f.needs_reset() {
        f.reset(None)?;
        o.copy_from_slice(f.observations());
        for r in rows.iter_mut() {
            r.was_reset = true;
        }
    }
    Ok(())
}
