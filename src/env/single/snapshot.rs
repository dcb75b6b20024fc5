//! Snapshots: an [`Env`] mid-episode as bytes and back, bit for bit (what `pickle` needs, so
//! that an env survives `SubprocVecEnv`, multiprocessing or a checkpoint with its episode).
//!
//! The format is a tag ([`SNAPSHOT_TAG`], carrying the layout's version) followed by postcard's
//! serde encoding, which stores every `f64` and `f32` as its bits. The collision world is not
//! stored: it is rebuilt from the scenario. Everything read back is checked before it is used;
//! bytes that are not a snapshot of this layout give an [`Error::Config`] that says so, never a
//! panic and never a half-restored env.

use std::borrow::Cow;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::{
    DrawState, Env, InnerLoops, PoolDraw, ResetRng, ScenarioPool, ScenarioSource, StepOutcome,
};
use crate::env::action::ActionType;
use crate::env::config::EnvConfig;
use crate::env::realism::{Realism, RealismDraws, RealismState};
use crate::env::sensors::{DepthCamera, LidarRings};
use crate::env::task::{ProgressKind, Task};
use crate::error::{Error, Result};
use crate::model::Quadrotor;
use crate::world::{
    CityParams, DRONE_RADIUS_M, GEODESIC_CLEARANCE_M, Geodesic, Scenario, SeenMap, World,
};

/// First bytes of every env snapshot; the last byte is the layout's version.
/// Layout 4: a building carries its base and its polygon footprint (docs/scenarios.md); the
/// episode its task, seen map (with its seen-free cells) and stall state.
pub const SNAPSHOT_TAG: &[u8; 8] = b"DBENVS\x00\x04";

/// Largest snapshot read back (the scenario limits keep real ones far below it).
pub const MAX_SNAPSHOT_BYTES: usize = 64 << 20;

/// Largest speed (m/s) and angular rate (rad/s) a restored drone may have.
const MAX_SPEED: f64 = 1.0e4;
/// Largest magnitude of a controller loop's or the realism options' state value.
const MAX_LOOP_STATE: f64 = 1.0e9;
/// Largest (unwrapped) Euler angle a restored drone may have, rad.
const MAX_ANGLE: f64 = 1.0e9;

/// Whether `p` is what [`RealismState::reset`] can draw from the configuration's nominal
/// parameters under the episode's options `r`: each randomised one within its relative spread,
/// the others equal.
fn params_fit(p: &crate::model::Params, cfg: &EnvConfig, r: &Realism) -> bool {
    let n = &cfg.params;
    let near = |v: f64, nominal: f64, spread: f64| {
        if spread > 0.0 {
            (v - nominal).abs() <= spread * nominal * (1.0 + 1e-12)
        } else {
            v == nominal
        }
    };
    near(p.mass_kg, n.mass_kg, r.spread_mass)
        && near(p.ixx, n.ixx, r.spread_inertia)
        && near(p.iyy, n.iyy, r.spread_inertia)
        && near(p.izz, n.izz, r.spread_inertia)
        && near(p.thrust_coeff, n.thrust_coeff, r.spread_thrust)
        && near(p.drag_coeff, n.drag_coeff, r.spread_drag)
        && near(p.arm_m, n.arm_m, r.spread_arm)
        && p.rotor_inertia == n.rotor_inertia
        && p.gravity == n.gravity
        && p.twr == n.twr
}

fn bad(msg: impl std::fmt::Display) -> Error {
    Error::Config(format!(
        "not a valid drone-buildings snapshot (layout {}): {msg}",
        SNAPSHOT_TAG[7]
    ))
}

/// Where the scenario comes from, as stored.
#[derive(Serialize, Deserialize)]
pub(crate) enum SourceSnapshot<'a> {
    Fixed(Cow<'a, Scenario>),
    /// Cities without `turn` and `shapes` (left out of `CityParams`'s serde form, so that these
    /// keep the bytes they had before the two existed).
    Random(CityParams),
    /// Cities with them: the parameters, then (turn_deg, shapes).
    RandomVaried(CityParams, [f64; 2]),
    /// A pool's entries (after the other variants, so that theirs keep their bytes; entries of
    /// their own type, so that no pool in a pool can be stored).
    Pool(Vec<EntrySnapshot<'a>>),
}

/// A pool's entry as stored: [`SourceSnapshot`] without pools.
#[derive(Serialize, Deserialize)]
pub(crate) enum EntrySnapshot<'a> {
    Fixed(Cow<'a, Scenario>),
    Random(CityParams),
    RandomVaried(CityParams, [f64; 2]),
}

impl<'a> EntrySnapshot<'a> {
    /// `source` as stored; `None` for a pool (no pool holds one).
    fn of(source: &'a ScenarioSource) -> Option<Self> {
        Some(match source {
            ScenarioSource::Fixed(s, _) => EntrySnapshot::Fixed(Cow::Borrowed(s.as_ref())),
            ScenarioSource::Random(p) if p.turn_deg == 0.0 && p.shapes == 0.0 => {
                EntrySnapshot::Random(*p)
            }
            ScenarioSource::Random(p) => EntrySnapshot::RandomVaried(*p, [p.turn_deg, p.shapes]),
            ScenarioSource::Pool(_) => return None,
        })
    }

    /// The source back, its world rebuilt (after the scenario's checks).
    fn into_source(self) -> Result<ScenarioSource> {
        Ok(match self {
            EntrySnapshot::Fixed(s) => {
                let s = s.into_owned();
                s.validate().map_err(bad)?;
                ScenarioSource::fixed(s)
            }
            EntrySnapshot::Random(p) => {
                p.validate().map_err(bad)?;
                ScenarioSource::Random(p)
            }
            EntrySnapshot::RandomVaried(p, [turn_deg, shapes]) => {
                let p = CityParams {
                    turn_deg,
                    shapes,
                    ..p
                };
                p.validate().map_err(bad)?;
                ScenarioSource::Random(p)
            }
        })
    }
}

impl<'a> SourceSnapshot<'a> {
    pub(crate) fn of(source: &'a ScenarioSource) -> Self {
        match source {
            ScenarioSource::Fixed(s, _) => SourceSnapshot::Fixed(Cow::Borrowed(s.as_ref())),
            ScenarioSource::Random(p) if p.turn_deg == 0.0 && p.shapes == 0.0 => {
                SourceSnapshot::Random(*p)
            }
            ScenarioSource::Random(p) => SourceSnapshot::RandomVaried(*p, [p.turn_deg, p.shapes]),
            // (no entry is a pool: ScenarioPool::new refuses one)
            ScenarioSource::Pool(p) => {
                SourceSnapshot::Pool(p.entries().iter().filter_map(EntrySnapshot::of).collect())
            }
        }
    }

    /// The source back, its worlds rebuilt (after the scenarios' checks).
    pub(crate) fn into_source(self) -> Result<ScenarioSource> {
        match self {
            SourceSnapshot::Fixed(s) => EntrySnapshot::Fixed(s).into_source(),
            SourceSnapshot::Random(p) => EntrySnapshot::Random(p).into_source(),
            SourceSnapshot::RandomVaried(p, v) => EntrySnapshot::RandomVaried(p, v).into_source(),
            SourceSnapshot::Pool(entries) => {
                let entries = entries
                    .into_iter()
                    .map(EntrySnapshot::into_source)
                    .collect::<Result<Vec<_>>>()?;
                Ok(ScenarioSource::Pool(Arc::new(
                    ScenarioPool::new(entries).map_err(bad)?,
                )))
            }
        }
    }
}

/// One env's episode: everything [`Env`] holds that is not its configuration, its source or
/// something derived from them (lidar directions, observation limits, the world).
#[derive(Serialize, Deserialize)]
pub(crate) struct EpisodeSnapshot<'a> {
    /// The current city, for a random source (a fixed source's scenario is the source's).
    scenario: Option<Cow<'a, Scenario>>,
    rng: ResetRng,
    drone: Cow<'a, Quadrotor>,
    rotor_cmd: [f64; 4],
    action: [f64; 4],
    inner: Option<Cow<'a, InnerLoops>>,
    realism: Option<Cow<'a, RealismState>>,
    obs: Cow<'a, [f32]>,
    steps: u64,
    max_steps: u64,
    took_off: bool,
    prev_distance_m: f64,
    path_length_m: f64,
    energy_j: f64,
    saturated_steps: u64,
    last: Option<StepOutcome>,
    needs_reset: bool,
    task: Task,
    seen: Option<Cow<'a, SeenMap>>,
    best_distance_m: f64,
    stall_steps: u64,
}

#[derive(Serialize, Deserialize)]
struct EnvSnapshot<'a> {
    cfg: Cow<'a, EnvConfig>,
    source: SourceSnapshot<'a>,
    episode: EpisodeSnapshot<'a>,
}

/// The tagged encoding of `value`.
pub(crate) fn encode<T: Serialize>(value: &T, tag: &[u8; 8]) -> Vec<u8> {
    let mut out = tag.to_vec();
    // postcard only fails on types it cannot encode (none here) or a full buffer (a Vec grows)
    out.extend(postcard::to_stdvec(value).expect("postcard encodes every snapshot type"));
    out
}

/// The sensors' section of a snapshot: after its body, and only when the env has sensors, so
/// that a snapshot of an env without them is byte for byte what it was before they existed.
#[derive(Serialize, Deserialize)]
pub(crate) struct SensorSection<'a> {
    lidar_rings: Option<Cow<'a, LidarRings>>,
    depth_camera: Option<DepthCamera>,
    /// Each env's latest depth frame, m (empty without a camera).
    frames: Vec<Cow<'a, [f32]>>,
}

impl<'a> SensorSection<'a> {
    /// The section of `envs` (one configuration), or `None` when they have no sensors.
    pub(crate) fn of(cfg: &'a EnvConfig, envs: impl Iterator<Item = &'a Env>) -> Option<Self> {
        if cfg.lidar_rings.is_none() && cfg.depth_camera.is_none() {
            return None;
        }
        let frames = if cfg.depth_camera.is_some() {
            envs.map(|e| Cow::Borrowed(e.depth_metres())).collect()
        } else {
            Vec::new()
        };
        Some(SensorSection {
            lidar_rings: cfg.lidar_rings.as_ref().map(Cow::Borrowed),
            depth_camera: cfg.depth_camera,
            frames,
        })
    }

    /// Puts the sensor settings into `cfg` (validated later, with the rest of it).
    pub(crate) fn configure(&self, cfg: &mut EnvConfig) {
        cfg.lidar_rings = self.lidar_rings.as_ref().map(|r| r.clone().into_owned());
        cfg.depth_camera = self.depth_camera;
    }

    /// Env `i`'s frame into `env` (checked: its size and every distance within range).
    pub(crate) fn restore_frame(&self, i: usize, env: &mut Env) -> Result<()> {
        if self.depth_camera.is_none() {
            return Ok(());
        }
        let f = self
            .frames
            .get(i)
            .ok_or_else(|| bad("a depth frame missing".to_string()))?;
        env.restore_depth(f)
    }
}

/// The realism draws' section of a snapshot: after the body and the sensors' section, and only
/// when the env draws its realism per episode, so that a snapshot of an env without ranges is
/// byte for byte what it was before they existed.
#[derive(Serialize, Deserialize)]
pub(crate) struct DrawSection<'a> {
    draws: Cow<'a, RealismDraws>,
    /// Each env's draw stream and its episode's draw.
    envs: Vec<DrawState>,
}

impl<'a> DrawSection<'a> {
    /// The section of `envs` (one configuration), or `None` when it draws nothing.
    pub(crate) fn of(cfg: &'a EnvConfig, envs: impl Iterator<Item = &'a Env>) -> Option<Self> {
        let draws = cfg.realism_draws.as_ref()?;
        Some(DrawSection {
            draws: Cow::Borrowed(draws),
            envs: envs.filter_map(|e| e.draws.as_deref().copied()).collect(),
        })
    }

    /// Puts the ranges into `cfg` (validated later, with the rest of it).
    pub(crate) fn configure(&self, cfg: &mut EnvConfig) {
        cfg.realism_draws = Some(self.draws.clone().into_owned());
    }

    /// Env `i`'s draw state (checked by [`Env::restore_episode`]).
    pub(crate) fn state(&self, i: usize) -> Result<DrawState> {
        self.envs
            .get(i)
            .copied()
            .ok_or_else(|| bad("a realism draw missing".to_string()))
    }
}

/// The pool draws' section of a snapshot: after the body and the other sections, and only
/// when an env is on a pool source, so that a snapshot without pools is byte for byte what it
/// was before they existed.
#[derive(Serialize, Deserialize)]
pub(crate) struct PoolSection {
    /// Each env's entry stream and current entry (`None` for an env not on a pool).
    envs: Vec<Option<PoolDraw>>,
}

impl PoolSection {
    /// The section of `envs`, or `None` when none is on a pool.
    pub(crate) fn of<'a>(envs: impl Iterator<Item = &'a Env>) -> Option<Self> {
        let envs: Vec<_> = envs.map(|e| e.pool.as_deref().copied()).collect();
        envs.iter()
            .any(|d| d.is_some())
            .then_some(PoolSection { envs })
    }

    /// Env `i`'s pool draw (checked by [`Env::restore_episode`]).
    pub(crate) fn state(&self, i: usize) -> Result<Option<PoolDraw>> {
        self.envs
            .get(i)
            .copied()
            .ok_or_else(|| bad("a pool draw missing".to_string()))
    }
}

/// The sections read after a snapshot's body ([`decode_with_sections`]).
pub(crate) struct Sections<'de> {
    pub(crate) sensors: Option<SensorSection<'de>>,
    pub(crate) draws: Option<DrawSection<'de>>,
    pub(crate) pool: Option<PoolSection>,
}

impl Sections<'_> {
    /// Env `i`'s pool draw: `None` without a pool section.
    pub(crate) fn pool_state(&self, i: usize) -> Result<Option<PoolDraw>> {
        self.pool.as_ref().map_or(Ok(None), |p| p.state(i))
    }
}

/// The tag's byte 6: the sections that follow the body.
const SENSORS_FOLLOW: u8 = 1;
const DRAWS_FOLLOW: u8 = 2;
const POOL_FOLLOWS: u8 = 4;

/// `bytes` (a tagged snapshot) with the sensors', the realism draws' and the pool draws'
/// sections appended, if any; its tag then says which (byte 6: bit 1 sensors, 2 draws, 4
/// pool), so that a snapshot cut before a section is refused rather than read as one without
/// it.
pub(crate) fn with_sections(
    mut bytes: Vec<u8>,
    sensors: Option<SensorSection<'_>>,
    draws: Option<DrawSection<'_>>,
    pool: Option<PoolSection>,
) -> Vec<u8> {
    if let Some(s) = sensors {
        bytes[6] |= SENSORS_FOLLOW;
        bytes.extend(postcard::to_stdvec(&s).expect("postcard encodes every snapshot type"));
    }
    if let Some(d) = draws {
        bytes[6] |= DRAWS_FOLLOW;
        bytes.extend(postcard::to_stdvec(&d).expect("postcard encodes every snapshot type"));
    }
    if let Some(p) = pool {
        bytes[6] |= POOL_FOLLOWS;
        bytes.extend(postcard::to_stdvec(&p).expect("postcard encodes every snapshot type"));
    }
    bytes
}

/// `bytes` decoded after checking the tag, with the sections its byte 6 says follow the value
/// (the sensors', then the draws', then the pool's; nothing else may follow).
pub(crate) fn decode_with_sections<'de, T: Deserialize<'de>>(
    bytes: &'de [u8],
    tag: &[u8; 8],
    what: &str,
) -> Result<(T, Sections<'de>)> {
    let none = || Sections {
        sensors: None,
        draws: None,
        pool: None,
    };
    let flags = match bytes.get(..8) {
        Some(h)
            if h[..6] == tag[..6]
                && h[7] == tag[7]
                && (1..=SENSORS_FOLLOW | DRAWS_FOLLOW | POOL_FOLLOWS).contains(&h[6]) =>
        {
            h[6]
        }
        _ => return decode::<T>(bytes, tag, what).map(|v| (v, none())),
    };
    if bytes.len() > MAX_SNAPSHOT_BYTES {
        return Err(bad(format!(
            "{} bytes, more than the {MAX_SNAPSHOT_BYTES} allowed",
            bytes.len()
        )));
    }
    let (value, mut rest) =
        postcard::take_from_bytes(&bytes[8..]).map_err(|e| bad(format!("{what}: {e}")))?;
    let mut sensors = None;
    if flags & SENSORS_FOLLOW != 0 {
        let left = rest.len();
        match postcard::take_from_bytes::<SensorSection<'de>>(rest) {
            Ok((sec, r)) if sec.lidar_rings.is_some() || sec.depth_camera.is_some() => {
                sensors = Some(sec);
                rest = r;
            }
            _ => {
                return Err(bad(format!(
                    "the {what}'s sensors' section ({left} bytes) cannot be read"
                )));
            }
        }
    }
    let mut draws = None;
    if flags & DRAWS_FOLLOW != 0 {
        let left = rest.len();
        match postcard::take_from_bytes::<DrawSection<'de>>(rest) {
            Ok((sec, r)) => {
                draws = Some(sec);
                rest = r;
            }
            _ => {
                return Err(bad(format!(
                    "the {what}'s realism draws' section ({left} bytes) cannot be read"
                )));
            }
        }
    }
    let mut pool = None;
    if flags & POOL_FOLLOWS != 0 {
        let left = rest.len();
        match postcard::take_from_bytes::<PoolSection>(rest) {
            Ok((sec, r)) => {
                pool = Some(sec);
                rest = r;
            }
            _ => {
                return Err(bad(format!(
                    "the {what}'s pool draws' section ({left} bytes) cannot be read"
                )));
            }
        }
    }
    if !rest.is_empty() {
        return Err(bad(format!(
            "{} bytes left over after the {what}'s sections",
            rest.len()
        )));
    }
    Ok((
        value,
        Sections {
            sensors,
            draws,
            pool,
        },
    ))
}

/// `bytes` decoded after checking the tag and that nothing follows the value.
pub(crate) fn decode<'de, T: Deserialize<'de>>(
    bytes: &'de [u8],
    tag: &[u8; 8],
    what: &str,
) -> Result<T> {
    if bytes.len() > MAX_SNAPSHOT_BYTES {
        return Err(bad(format!(
            "{} bytes, more than the {MAX_SNAPSHOT_BYTES} allowed",
            bytes.len()
        )));
    }
    let Some(body) = bytes.strip_prefix(tag.as_slice()) else {
        return Err(match bytes.get(..8) {
            Some(head) if head[..7] == tag[..7] => bad(format!(
                "{what} of layout {} (this version reads layout {})",
                head[7], tag[7]
            )),
            _ => bad(format!("the bytes do not start with the {what} tag")),
        });
    };
    let (value, rest) = postcard::take_from_bytes(body).map_err(|e| bad(format!("{what}: {e}")))?;
    if !rest.is_empty() {
        return Err(bad(format!(
            "{} bytes left over after the {what}",
            rest.len()
        )));
    }
    Ok(value)
}

impl Env {
    /// The env as bytes, mid-episode or not: [`Env::from_snapshot`] gives it back, and it then
    /// steps exactly as this env would.
    pub fn snapshot(&self) -> Vec<u8> {
        let snap = EnvSnapshot {
            cfg: Cow::Borrowed(&self.cfg),
            source: SourceSnapshot::of(self.source.as_ref()),
            episode: self.episode_snapshot(),
        };
        let one = std::iter::once(self);
        with_sections(
            encode(&snap, SNAPSHOT_TAG),
            SensorSection::of(&self.cfg, one.clone()),
            DrawSection::of(&self.cfg, one.clone()),
            PoolSection::of(one),
        )
    }

    /// Puts a snapshot's depth frame (distances, m) back, with the image made from it.
    pub(crate) fn restore_depth(&mut self, frame: &[f32]) -> Result<()> {
        let r = self.cfg.lidar_range_m as f32;
        let Some(f) = self.frame.as_deref_mut() else {
            return Err(bad("a depth frame for an env without a camera".to_string()));
        };
        if frame.len() != f.metres.len() || !frame.iter().all(|d| (0.0..=r).contains(d)) {
            return Err(bad(format!(
                "a depth frame of {} values, not {} distances in [0, {r}] m",
                frame.len(),
                f.metres.len()
            )));
        }
        f.metres.copy_from_slice(frame);
        self.quantize_depth();
        Ok(())
    }

    /// An env from [`Env::snapshot`]'s bytes. Bytes that are not such a snapshot, or hold values
    /// an env cannot have, give [`Error::Config`].
    pub fn from_snapshot(bytes: &[u8]) -> Result<Env> {
        let (snap, sections): (EnvSnapshot<'_>, _) =
            decode_with_sections(bytes, SNAPSHOT_TAG, "env snapshot")?;
        let mut cfg = snap.cfg.into_owned();
        if let Some(s) = &sections.sensors {
            s.configure(&mut cfg);
        }
        if let Some(d) = &sections.draws {
            d.configure(&mut cfg);
        }
        let source = snap.source.into_source()?;
        let mut env = Env::new(cfg, source).map_err(bad)?;
        env.restore_episode(
            snap.episode,
            sections.draws.as_ref().map(|d| d.state(0)).transpose()?,
            sections.pool_state(0)?,
        )?;
        if let Some(s) = &sections.sensors {
            s.restore_frame(0, &mut env)?;
        }
        Ok(env)
    }

    pub(crate) fn episode_snapshot(&self) -> EpisodeSnapshot<'_> {
        EpisodeSnapshot {
            scenario: match self.entry_source() {
                ScenarioSource::Fixed(s, _) if Arc::ptr_eq(s, &self.scenario) => None,
                _ => Some(Cow::Borrowed(self.scenario.as_ref())),
            },
            rng: self.rng,
            drone: Cow::Borrowed(&self.drone),
            rotor_cmd: self.rotor_cmd,
            action: self.action,
            inner: self.inner.as_deref().map(Cow::Borrowed),
            realism: self.realism.as_deref().map(Cow::Borrowed),
            obs: Cow::Borrowed(&self.obs),
            steps: self.steps,
            max_steps: self.max_steps,
            took_off: self.took_off,
            prev_distance_m: self.prev_distance_m,
            path_length_m: self.path_length_m,
            energy_j: self.energy_j,
            saturated_steps: self.saturated_steps,
            last: self.last,
            needs_reset: self.needs_reset,
            task: self.task,
            seen: self.seen.as_deref().map(Cow::Borrowed),
            best_distance_m: self.best_distance_m,
            stall_steps: self.stall_steps,
        }
    }

    /// Puts `ep`, its realism draw `draw` and its pool draw `pool` into this env (made from the
    /// same configuration and source), after checking that they fit them; on an error the env
    /// is left as it was.
    pub(crate) fn restore_episode(
        &mut self,
        ep: EpisodeSnapshot<'_>,
        draw: Option<DrawState>,
        pool: Option<PoolDraw>,
    ) -> Result<()> {
        let cfg = &self.cfg;
        // the source of the episode: the env's, or the pool's entry the draw says
        let entry = match (self.source.as_ref(), pool) {
            (ScenarioSource::Pool(p), Some(d)) => p.entries().get(d.entry).ok_or_else(|| {
                bad(format!(
                    "pool entry {} of a pool of {} entries",
                    d.entry,
                    p.len()
                ))
            })?,
            (ScenarioSource::Pool(_), None) => {
                return Err(bad("a pool env without its pool draw"));
            }
            (_, Some(_)) => return Err(bad("a pool draw for an env not on a pool")),
            (s, None) => s,
        };
        let (scenario, world) = match (entry, ep.scenario) {
            (ScenarioSource::Fixed(s, w), None) => (s.clone(), w.clone()),
            (ScenarioSource::Random(_), Some(s)) => {
                let s = s.into_owned();
                s.validate().map_err(bad)?;
                let w = Arc::new(World::new(&s, DRONE_RADIUS_M));
                (Arc::new(s), w)
            }
            // a task's target on the fixed map: the same buildings and bounds, its own target
            (ScenarioSource::Fixed(f, w), Some(s)) => {
                let s = s.into_owned();
                if s.buildings != f.buildings || s.bounds != f.bounds {
                    return Err(bad("a fixed scenario with a city of its own"));
                }
                s.validate().map_err(bad)?;
                (Arc::new(s), w.clone())
            }
            (ScenarioSource::Random(_), None) => {
                return Err(bad("a random-city env without its city"));
            }
            // ScenarioPool::new refuses a pool in a pool
            (ScenarioSource::Pool(_), _) => return Err(bad("a scenario pool inside a pool")),
        };
        if ep.obs.len() != cfg.observation_len() {
            return Err(bad(format!(
                "an observation of {} values for an env with {}",
                ep.obs.len(),
                cfg.observation_len()
            )));
        }
        let inner_fits = matches!(
            (cfg.action_type, ep.inner.as_deref()),
            (ActionType::Rotor, None)
                | (ActionType::Attitude, Some(InnerLoops::Attitude(_)))
                | (ActionType::Velocity, Some(InnerLoops::Velocity(_)))
        );
        if !inner_fits {
            return Err(bad(format!(
                "controller loops that do not match action_type {:?}",
                cfg.action_type.name()
            )));
        }
        // the loops' settings are the env's own (made from its configuration), their state bounded
        let fresh = InnerLoops::new(cfg)?;
        let loops_ok = match (ep.inner.as_deref(), fresh.as_deref()) {
            (None, None) => true,
            (Some(InnerLoops::Attitude(c)), Some(InnerLoops::Attitude(f))) => {
                c.config == f.config && c.gains == f.gains && c.state_magnitude() <= MAX_LOOP_STATE
            }
            (Some(InnerLoops::Velocity(c)), Some(InnerLoops::Velocity(f))) => {
                c.config == f.config && c.gains == f.gains && c.state_magnitude() <= MAX_LOOP_STATE
            }
            _ => false,
        };
        if !loops_ok {
            return Err(bad(format!(
                "controller loops whose settings are not the env's or whose state exceeds {MAX_LOOP_STATE:e}"
            )));
        }
        let tf_max = cfg.params.tf_max();
        // the episode's options: the configuration's, or a draw its ranges can give
        let episode = match (cfg.realism_draws.as_ref(), draw) {
            (None, None) => cfg.realism,
            (Some(d), Some(s)) if d.admits(&cfg.realism, &s.raw) => {
                s.raw.validated().map_err(bad)?
            }
            _ => {
                return Err(bad(
                    "a realism draw that the configuration's ranges cannot give",
                ));
            }
        };
        match ep.realism.as_deref() {
            None if !episode.active() => {}
            Some(r) if *r.cfg == episode && r.state_magnitude() <= MAX_LOOP_STATE.max(tf_max) => {}
            _ => {
                return Err(bad(
                    "realism state that does not match the configuration's options or is out of range",
                ));
            }
        }
        if !(ep.rotor_cmd.iter().all(|t| (0.0..=tf_max).contains(t))
            && ep.action.iter().all(|a| (-1.0..=1.0).contains(a)))
        {
            return Err(bad(format!(
                "rotor commands outside [0, {tf_max}] or actions outside [-1, 1]"
            )));
        }
        let drone = ep.drone.into_owned();
        drone.params.validate().map_err(bad)?;
        if !params_fit(&drone.params, cfg, &episode) {
            return Err(bad(
                "drone parameters outside the configuration's randomisation of the nominal ones",
            ));
        }
        if !drone.state.is_finite() {
            return Err(bad("a drone state with non-finite values"));
        }
        let s = &drone.state;
        let within = |v: &nalgebra::Vector3<f64>, m: f64| v.iter().all(|x| x.abs() <= m);
        if !(within(&s.vel_world, MAX_SPEED)
            && within(&s.euler, MAX_ANGLE)
            && within(&s.euler_rates, MAX_SPEED))
        {
            return Err(bad(format!(
                "a drone state beyond what a flight reaches (|velocity|, |rates| <= {MAX_SPEED:e}, |angles| <= {MAX_ANGLE:e})"
            )));
        }
        if !ep.needs_reset && !scenario.bounds.contains(s.pos_world.into()) {
            return Err(bad(
                "a running episode with the drone outside the scenario's bounds",
            ));
        }
        if !(ep.path_length_m >= 0.0 && ep.energy_j >= 0.0 && ep.prev_distance_m >= 0.0) {
            return Err(bad("a negative path length, energy or distance"));
        }
        let finite = ep
            .rotor_cmd
            .iter()
            .chain(ep.action.iter())
            .all(|v| v.is_finite())
            && [ep.prev_distance_m, ep.path_length_m, ep.energy_j]
                .iter()
                .all(|v| v.is_finite())
            && ep.obs.iter().all(|v| v.is_finite());
        if !finite {
            return Err(bad("non-finite values in the episode's state"));
        }
        if ep.max_steps == 0 {
            return Err(bad("a time limit of 0 steps"));
        }
        self.check_task(&ep.task).map_err(bad)?;
        if !(ep.best_distance_m.is_finite() && ep.best_distance_m >= 0.0) {
            return Err(bad("a negative or non-finite best distance"));
        }
        let seen = match ep.seen {
            None if cfg.seen_patch == 0 || ep.needs_reset => None,
            Some(m) if cfg.seen_patch > 0 && m.consistent() && m.bounds() == &scenario.bounds => {
                Some(Box::new(m.into_owned()))
            }
            _ => {
                return Err(bad(
                    "a seen map that does not fit the configuration or the scenario",
                ));
            }
        };
        let geodesic = if cfg.progress == ProgressKind::Path && !ep.needs_reset {
            Some(Arc::new(
                Geodesic::new(&scenario, GEODESIC_CLEARANCE_M).map_err(bad)?,
            ))
        } else {
            None
        };
        // every check passed: nothing below can fail
        self.scenario = scenario;
        self.world = world;
        self.nearby.clear(); // a cache only: not stored, refilled by the next step
        self.rng = ep.rng;
        self.drone = drone;
        self.rotor_cmd = ep.rotor_cmd;
        self.action = ep.action;
        self.inner = ep.inner.map(|c| Box::new(c.into_owned()));
        self.realism = ep.realism.map(|r| Box::new(r.into_owned()));
        self.draws = draw.map(Box::new);
        self.pool = pool.map(Box::new);
        self.obs.copy_from_slice(&ep.obs);
        self.steps = ep.steps;
        self.max_steps = ep.max_steps;
        self.took_off = ep.took_off;
        self.prev_distance_m = ep.prev_distance_m;
        self.path_length_m = ep.path_length_m;
        self.energy_j = ep.energy_j;
        self.saturated_steps = ep.saturated_steps;
        self.last = ep.last;
        self.needs_reset = ep.needs_reset;
        self.task = ep.task;
        self.seen = seen;
        self.geodesic = geodesic;
        self.best_distance_m = ep.best_distance_m;
        self.stall_steps = ep.stall_steps;
        Ok(())
    }
}
