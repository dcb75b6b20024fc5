"""Type stubs of the compiled core, ``drone_buildings._core`` (checked with mypy.stubtest).

The docstrings are the compiled module's ``__doc__``s (the ``///`` doc comments of ``src/python/``),
written by ``python3 scripts/stub_docs.py --update``; edit those comments, not the docstrings here.
"""

import os
from collections.abc import Mapping, Sequence
from typing import Any, Literal, TypedDict, final

import numpy as np
import numpy.typing as npt
from typing_extensions import Unpack

__all__ = [
    "ActionError",
    "ConfigError",
    "CoreEnv",
    "CoreFleet",
    "CoreFleetVecEnv",
    "CoreVecEnv",
    "DroneBuildingsError",
    "FileError",
    "FleetPilot",
    "MAX_DRONES",
    "PLANNER_NAMES",
    "PLAN_DEFAULTS",
    "PathCost",
    "PidPilot",
    "Pilot",
    "PlanningError",
    "ResetNeeded",
    "Scenario",
    "ScenarioError",
    "SceneRenderer",
    "SeenMap",
    "SensedPilot",
    "Trajectory",
    "__version__",
    "bench_plans",
    "baseline_kinds",
    "env_arguments",
    "fly_fleet_baseline",
    "resolve_scenario",
    "gain_bounds",
    "hand_set_gains",
    "plan_path",
    "simulate_flight",
    "tune_pid",
]

__version__: str

#: The planners' names (``PLANNER_NAMES``; ``visibility`` is the exact shortest path).
_Algorithm = Literal["cpso", "firefly", "bees", "hybrid", "visibility"]
#: The action types (``action_type``).
_ActionType = Literal["rotor", "attitude", "velocity"]
#: The built-in scenarios (``Scenario.builtin``; also ``"paper-city/case1"``, ...).
_Builtin = Literal["case1", "case2", "paper-city/case1", "paper-city/case2"]

class DroneBuildingsError(Exception):
    """Base of every error raised by drone_buildings."""

class ScenarioError(DroneBuildingsError, ValueError):
    """A scenario with bad values, or malformed scenario TOML."""

class FileError(ScenarioError, OSError):
    """A file that cannot be read: an OSError (.errno, .filename, .strerror), and a ScenarioError as the files read are scenarios and maps."""

class ConfigError(DroneBuildingsError, ValueError):
    """A configuration value outside its allowed range. .argument names the env argument at fault and .allowed says what it allows, when the error is about one argument (else both are None)."""

    argument: str | None
    allowed: str | None

class ActionError(DroneBuildingsError, ValueError):
    """An action of the wrong shape or with non-finite values."""

class ResetNeeded(DroneBuildingsError, RuntimeError):
    """step() before reset() or after the episode ended."""

class PlanningError(DroneBuildingsError, RuntimeError):
    """No collision-free path could be found."""

@final
class Scenario:
    """A map of buildings (boxes and polygon prisms) with bounds, a start and a target
    (docs/scenarios.md).

    Build one with ``Scenario(buildings=[(x0, y0, x1, y1, height), {"footprint": [[x, y], ...],
    "height": h, "base": 0.0}, ...], start=(x, y, z), target=(x, y, z), bounds=(x0, y0, z0, x1,
    y1, z1), cruise_altitude=5.0, name="custom")``, ``Scenario.builtin("case1")``,
    ``Scenario.from_toml(text_or_path)``, ``Scenario.random(seed=0)``,
    ``Scenario.from_geojson(path_or_mapping)`` or ``Scenario.from_osm(path)``
    (docs/real-cities.md). All lengths are metres. Invalid values raise
    ``ScenarioError`` (a ``ValueError``) naming the field and the value."""

    def __new__(
        cls,
        *,
        buildings: Any,
        start: Any,
        target: Any,
        bounds: Any,
        cruise_altitude: float = 5.0,
        name: str | None = None,
    ) -> Scenario: ...
    @staticmethod
    def builtin(name: _Builtin) -> Scenario:
        """A built-in scenario of the paper city: ``"case1"`` or ``"case2"``."""
    @staticmethod
    def builtin_names() -> list[_Builtin]:
        """The names ``builtin`` accepts."""
    @staticmethod
    def from_toml(source: str | os.PathLike[str]) -> Scenario:
        """Parses TOML text, or reads a file when given a path (``str`` naming an existing file, or
        ``os.PathLike``)."""
    @staticmethod
    def from_geojson(
        source: str | os.PathLike[str] | Mapping[str, Any],
        *,
        lonlat: bool = True,
        origin: tuple[float, float] | list[float] | None = None,
        height_property: str = "height",
        default_height: float = 10.0,
        skip_invalid: bool = False,
        start: tuple[float, float, float] | list[float] | None = None,
        target: tuple[float, float, float] | list[float] | None = None,
        margin: float = 20.0,
        ceiling: float = 12.0,
        cruise_altitude: float = 5.0,
        seed: int = 0,
        name: str = "geojson",
    ) -> Scenario:
        """A scenario from a GeoJSON FeatureCollection of Polygon / MultiPolygon buildings
        (docs/real-cities.md): ``source`` is a path, GeoJSON text or a mapping. Coordinates are
        longitude/latitude (``lonlat=True``), projected to metres east and north of ``origin``
        (lon, lat; default the buildings' centre), or metres (``lonlat=False``). Heights from
        ``height_property``, else ``building:levels`` x 3 m, else ``default_height``; courtyards
        are filled. Start and target (local metres) are given or picked on the ground clear of
        the buildings (``seed``)."""
    @staticmethod
    def from_osm(
        path: str | os.PathLike[str],
        bbox: tuple[float, float, float, float] | None = None,
        **kwargs: Any,
    ) -> Scenario:
        """A scenario from an OpenStreetMap extract (``.osm.pbf`` or ``.osm``), needs the ``[osm]``
        extra (pyosmium): its building ways and multipolygon relations, optionally within
        ``bbox = (min_lon, min_lat, max_lon, max_lat)``, read as by ``from_geojson`` (keyword
        arguments as there)."""
    @staticmethod
    def random(
        seed: int | None = None,
        *,
        size_x: float = 360.0,
        size_y: float = 200.0,
        density: float = 0.7,
        block_min: float = 20.0,
        block_max: float = 45.0,
        street_min: float = 8.0,
        street_max: float = 16.0,
        height_min: float = 15.0,
        height_max: float = 60.0,
        ceiling: float = 12.0,
        cruise_altitude: float = 5.0,
        setback: float = 3.0,
        walls: float = 0.0,
        turn: float = 0.0,
        shapes: float = 0.0,
    ) -> Scenario:
        """A seeded procedural city whose target is reachable (checked with the exact planner)."""
    def turned(self, degrees: float) -> Scenario:
        """The whole scenario turned anticlockwise by ``degrees`` about the centre of its bounds;
        the bounds become the bounding box of the turned bounds rectangle. A multiple of 90 is
        exact (boxes stay boxes); other angles make boxes polygon prisms. The name gets
        ``@turn<degrees>`` (docs/scenarios.md)."""
    def reversed(self) -> Scenario:
        """The flight the other way: start under (or at) the old target, target above the old
        start at the cruise altitude; the name gets ``@reversed``. Raises ``ScenarioError`` when
        the new start is inside a building or outside the bounds."""
    def with_ends(self, start: Sequence[float], target: Sequence[float], *, name: str | None = None) -> Scenario:
        """The same map with another ``start`` and ``target`` (a fleet drone's mission, m),
        checked as a scenario's own: ``ScenarioError`` for a point outside the bounds or in a
        building. ``name``: the copy's name (default: the same), so that copies flown side by
        side in the harness are told apart."""
    def to_toml(self) -> str:
        """The scenario as TOML text; ``Scenario.from_toml(s.to_toml()) == s``."""
    @property
    def name(self) -> str:
        """The scenario's name: the built-in's, the TOML's or the constructor's ``name``
        (``"custom"`` by default), ``random/<seed>`` for ``Scenario.random``; ``turned`` and
        ``reversed`` append ``@turn<degrees>`` / ``@reversed``."""
    @property
    def buildings(self) -> npt.NDArray[np.float64]:
        """Buildings as an (N, 5) float64 array of (x0, y0, x1, y1, height), m: a box, or the
        bounding box of a polygon footprint (``footprints`` has the polygons)."""
    @property
    def footprints(self) -> list[npt.NDArray[np.float64]]:
        """Each building's footprint as an (M, 2) float64 array of vertices, anticlockwise (a box's
        four corners from (x0, y0))."""
    @property
    def bases(self) -> npt.NDArray[np.float64]:
        """Each building's base (bottom) height, m, as an (N,) float64 array."""
    @property
    def is_polygon(self) -> npt.NDArray[np.bool_]:
        """Whether each building is a polygon prism (else a box), as an (N,) bool array."""
    @property
    def start(self) -> npt.NDArray[np.float64]:
        """Start (x, y, z), m, as a float64 array."""
    @property
    def target(self) -> npt.NDArray[np.float64]:
        """Target (x, y, z), m, as a float64 array."""
    @property
    def bounds(self) -> npt.NDArray[np.float64]:
        """Bounds (x0, y0, z0, x1, y1, z1), m, as a float64 array."""
    @property
    def cruise_altitude(self) -> float:
        """Altitude of the planned flight, m: the planners plan in the plane at this height."""
    @property
    def straight_line(self) -> float:
        """Straight-line distance from start to target in the plane of flight, m."""
    def optimal_length(self, clearance: float = 2.0) -> float:
        """Length of the exact shortest path under the clearance (visibility graph), m."""
    def optimal_path(self, clearance: float = 2.0) -> npt.NDArray[np.float64]:
        """The exact shortest path under the clearance as an (M, 2) array from start to target."""
    def clearance(self, points: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        """Distance from each point of ``points`` ((N, 3) float, m) to the nearest building's
        surface, m (0 inside; infinite with no buildings): the clearance of a flown path, its
        drone's ball touching a building where this falls to 0.35 m."""
    def __len__(self) -> int: ...
    def __hash__(self) -> int: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __reduce__(self) -> tuple[Any, tuple[str]]: ...
    def __copy__(self) -> Scenario: ...
    def __deepcopy__(self, memo: Any, /) -> Scenario: ...

class _EnvArguments(TypedDict, total=False):
    """The keyword arguments of ``DroneBuildings-v0``: the core's one table
    (``env_arguments()``, ``src/env/arguments.rs``); ``tests/test_config.py`` checks these against it."""

    # env-arguments:begin
    scenario: str | Scenario
    action_type: Literal["rotor", "attitude", "velocity"]
    lidar_rays: int
    lidar_range: float
    control_hz: int
    max_episode_s: float | None
    max_episode_steps: int | None
    twr: float
    success_radius: float
    effort_weight: float
    success_reward: float
    crash_penalty: float
    wind: Sequence[float] | dict[str, Any] | None
    drag: float | tuple[float, float] | dict[str, float | tuple[float, float]] | None
    randomize: float | tuple[float, float] | dict[str, float | tuple[float, float]] | None
    motor_tau: float | tuple[float, float] | None
    obs_noise: dict[str, float | tuple[float, float]] | None
    observation: Literal["state", "egocentric"]
    seen_patch: int
    velocity_frame: Literal["world", "body", "yaw_hold"]
    start: Literal["ground", "air"]
    target_distance: float | tuple[float, float] | None
    progress: Literal["euclidean", "path"]
    time_cost: float
    clearance_weight: float
    stall_s: float | None
    city: dict[str, float] | None
    lidar_rings: Sequence[float] | dict[str, Any] | None
    depth_camera: dict[str, float] | None
    render_mode: Literal["human", "rgb_array"] | None
    render_view: Literal["top", "chase", "orbit"]
    # env-arguments:end

class _Slice(TypedDict):
    """One named slice of the observation: ``obs[start:stop]``."""

    start: int
    stop: int
    unit: str
    low: float
    high: float
    doc: str

def baseline_kinds() -> list[dict[str, Any]]:
    """Every baseline ``Pilot.build`` makes, from the core's one table: a list of dicts ``name``,
    ``help`` and ``options`` (a list of dicts ``name``, ``default``, ``help``; a flag's default
    is 0 or 1)."""

def env_arguments() -> list[dict[str, Any]]:
    """Every keyword argument of the env, in signature order, from the one table
    (``with_env_arguments`` in src/env/arguments.rs): ``name``, ``type`` (the annotation), ``default``, ``allowed`` (text),
    ``unit``, ``help``, ``choices`` (the names of a choice, else ``None``) and ``keys`` (a
    group's keys: ``name``, ``min``, ``max``, ``unit``, ``help``, ``default`` (the camera's and
    the city's; ``None`` for a realism key, off unless given); else ``None``)."""

def resolve_scenario(scenario: str | Scenario) -> Scenario | None:
    """A ``Scenario`` from a built-in name, a path to a ``.toml`` file or a ``Scenario``; ``None``
    for ``"random"`` (a new procedural city per reset). Anything else raises ``ConfigError``
    (or ``ScenarioError`` for an unknown name or a bad file)."""

@final
class CoreEnv:
    """The Rust environment. Use it through ``gymnasium.make("DroneBuildings-v0")``."""

    def __new__(cls, **kwargs: Unpack[_EnvArguments]) -> CoreEnv:
        """An env from the keyword arguments of ``DroneBuildings-v0``; an unknown or invalid
        one raises ``ConfigError``."""
    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[npt.NDArray[np.float32], dict[str, Any]]:
        """Starts an episode; returns ``(observation, info)``. ``options``: this episode's
        ``start`` and ``target_distance`` (as the env arguments take them), or ``None``."""
    def set_task(self, **kwargs: Any) -> None:
        """Sets ``start`` and / or ``target_distance`` for every later episode (a curriculum's
        knob); a bad value raises ``ConfigError`` and changes nothing."""
    def task(self) -> dict[str, Any]:
        """The task of later episodes: ``{"start": ..., "target_distance": None | (low, high)}``."""
    def progress_distance(self) -> float:
        """The distance the reward's progress term measures now, m: straight to the target, or with
        ``progress="path"`` along the exact shortest path (``sqrt(path^2 + dz^2)``)."""
    def step(self, action: Any) -> tuple[npt.NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """One step; returns ``(observation, reward, terminated, truncated, info)``."""
    def run_actions(self, actions: npt.NDArray[np.float32], seed: int = 0) -> tuple[int, int, float]:
        """Steps through a (T, action_len) float32 array of actions drawn beforehand, resetting
        (seed, seed + 1, ...) whenever an episode ends, with the GIL released. Returns
        ``(steps, episodes, seconds)``: the raw Rust step rate for the bench."""
    def clone(self) -> CoreEnv:
        """An exact copy: the same configuration and the same point of the same episode (the
        collision world is shared, not copied)."""
    def snapshot(self) -> bytes:
        """The env as bytes, mid-episode or not (``CoreEnv.from_snapshot`` gives it back, and it
        then steps bit for bit as this one would). ``pickle`` uses it."""
    @staticmethod
    def from_snapshot(data: bytes) -> CoreEnv:
        """An env from ``snapshot()``'s bytes; bytes that are not such a snapshot raise
        ``ConfigError`` (a ``ValueError``)."""
    def __reduce__(self) -> tuple[Any, tuple[bytes]]: ...
    def __copy__(self) -> CoreEnv: ...
    def __deepcopy__(self, memo: Any, /) -> CoreEnv: ...
    def observation_bounds(self) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
        """``(low, high)`` float32 arrays of the observation space."""
    @property
    def depth_shape(self) -> tuple[int, int, int] | None:
        """``(1, height, width)`` of the depth camera's image, or ``None`` without a camera."""
    def depth(self) -> npt.NDArray[np.uint8] | None:
        """The depth camera's latest image, a new ``(1, height, width)`` uint8 array (255 *
        distance / lidar_range, rounded; docs/sensors.md); ``None`` without a camera."""
    def depth_metres(self) -> npt.NDArray[np.float32] | None:
        """The depth camera's latest frame as exact distances along the pixels' rays, m, a new
        ``(height, width)`` float32 array; ``None`` without a camera."""
    def observation_layout(self) -> dict[str, _Slice]:
        """The observation's named slices: ``{name: {"start", "stop", "unit", "low", "high", "doc"}}``
        in order (``position``, ``target_offset``, ``velocity``, ``attitude``, ``rates``,
        ``ranges``); ``obs[l["position"]["start"]:l["position"]["stop"]]`` is the position."""
    def state(self) -> npt.NDArray[np.float64]:
        """The 12 states (x, y, z, vx, vy, vz, roll, pitch, yaw wrapped to [-pi, pi), and the three
        Euler rates) as float64."""
    def rotor_commands(self) -> npt.NDArray[np.float64]:
        """Rotor commands held during the last step, rad^2/s^2."""
    @property
    def scenario(self) -> Scenario:
        """The scenario of the current episode."""
    @property
    def observation_len(self) -> int:
        """Length of the observation vector (the end of ``observation_layout()``'s last slice)."""
    @property
    def action_len(self) -> int:
        """Length of an action vector (4 for every ``action_type``)."""
    @property
    def action_type(self) -> _ActionType:
        """The ``action_type`` argument: ``"rotor"``, ``"attitude"`` or ``"velocity"``
        (see ``env_arguments()``)."""
    @property
    def lidar_rays(self) -> int:
        """Number of horizontal lidar rays (the ``lidar_rays`` argument)."""
    @property
    def lidar_range(self) -> float:
        """Range of the lidar, m (the observed ranges are divided by it)."""
    @property
    def control_hz(self) -> int:
        """Rate at which the agent acts, Hz (the ``control_hz`` argument; ``dt`` is its inverse)."""
    @property
    def dt(self) -> float:
        """Agent step length, s."""
    @property
    def max_steps(self) -> int:
        """Agent steps after which the current episode is truncated: ``max_episode_s`` (or
        ``max_episode_steps``; by default 1.5 s per metre of the scenario's straight line plus
        2 s per metre of cruise altitude plus 60 s) at ``control_hz``."""
    @property
    def max_episode_steps(self) -> int:
        """The time limit in agent steps at the control rate, for ``env.spec.max_episode_steps``:
        ``max_steps`` for a fixed scenario; for random cities the largest any city can have
        (each episode still ends at its own ``max_steps``)."""
    @property
    def render_mode(self) -> Literal["human", "rgb_array"] | None:
        """The ``render_mode`` argument (checked here, drawn by the Python env)."""
    @property
    def render_view(self) -> Literal["top", "chase", "orbit"]:
        """The ``render_view`` argument: ``"top"``, ``"chase"`` or ``"orbit"`` (checked here, drawn
        by the Python env)."""
    @property
    def steps(self) -> int:
        """Agent steps taken since the last ``reset``."""
    @property
    def needs_reset(self) -> bool:
        """Whether the episode has ended (or never started): ``step`` then raises
        ``ResetNeeded`` until ``reset`` is called."""
    @property
    def tf_max(self) -> float:
        """Largest rotor command, rad^2/s^2: ``twr`` times ``tf_hover`` (the nominal drone's; the
        rotor commands are clipped to [0, ``tf_max``] whatever ``randomize`` draws)."""
    @property
    def tf_hover(self) -> float:
        """Rotor command that holds the nominal drone in hover, M g / 4b, rad^2/s^2."""
    @property
    def saturated_steps(self) -> int:
        """Physics steps whose rotor commands were clipped since reset."""
    @property
    def realism(self) -> dict[str, Any]:
        """The realism options in force this episode (validated: the gust time and the wind's
        default drag filled in; with ranges, the values drawn at the last reset), a dict:
        ``wind`` (3,), ``gust``, ``gust_tau``, ``drag_linear``, ``drag_angular``, ``motor_tau``,
        ``obs_noise`` (a dict of ``position``, ``velocity``, ``attitude``, ``rates``, ``lidar``,
        ``lidar_dropout``), ``randomize`` (a dict of ``mass``, ``inertia``, ``thrust``, ``drag``,
        ``arm``)."""
    @property
    def draws_realism(self) -> bool:
        """Whether the realism options are drawn per episode (some given as a range, or the wind's
        ``speed``): ``reset``'s info then carries ``realism``, this episode's values."""

@final
class CoreVecEnv:
    """N environments stepped in one call, in Rust, without the GIL."""

    def __new__(
        cls,
        num_envs: int,
        *,
        autoreset: Literal["next_step", "same_step"] = "next_step",
        num_threads: int = 0,
        **kwargs: Unpack[_EnvArguments],
    ) -> CoreVecEnv:
        """``num_envs`` envs from the keyword arguments of ``DroneBuildings-v0``."""
    def reset(self, seed: int | None = None) -> npt.NDArray[np.float32]:
        """Resets every env (env i with seed + i); returns the (N, obs_len) observations."""
    def set_task(self, **kwargs: Any) -> None:
        """Sets ``start`` and / or ``target_distance`` for every env's later episodes, autoresets
        included (a curriculum's knob); a bad value raises ``ConfigError`` and changes nothing."""
    def task(self) -> dict[str, Any]:
        """The task of later episodes (env 0's; ``set_task`` sets every env's)."""
    def step(
        self, actions: Any
    ) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float64], npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
        """Steps every env with its row of the (N, action_len) actions; returns
        ``(obs, rewards, terminated, truncated)``. Per-env details: ``infos()``."""
    def step_vector(
        self, actions: Any, mask: npt.NDArray[np.bool_], no_collision: npt.NDArray[np.object_]
    ) -> tuple[
        npt.NDArray[np.float32],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        dict[str, npt.NDArray[Any]],
    ]:
        """``step`` and ``vector_infos`` in one call: ``(obs, rewards, terminated, truncated, infos)``."""
    def infos(self) -> dict[str, npt.NDArray[Any]]:
        """Per-env details of the last step as arrays: ``distance``, ``is_success``,
        ``collision_kind`` (0 none, 1 building, 2 ground, 3 out of bounds),
        ``collision_building``, ``path_length``, ``energy``, ``time``, ``was_reset``."""
    def realism(self) -> list[dict[str, Any]]:
        """The realism options in force in each env's current episode, a list of
        ``CoreEnv.realism``'s dicts (with ranges: each env's own draw at its last reset)."""
    @property
    def draws_realism(self) -> bool:
        """Whether the realism options are drawn per episode (some given as a range, or the wind's
        ``speed``)."""
    def vector_infos(
        self, mask: npt.NDArray[np.bool_], no_collision: npt.NDArray[np.object_]
    ) -> dict[str, npt.NDArray[Any]]:
        """The infos of the last step as ``gymnasium.vector`` has them (``DroneBuildingsVectorEnv``'s):
        ``distance``, ``is_success``, ``path_length``, ``energy``, ``time`` and ``collision`` (an
        object array of ``None`` / ``"building K"`` / ``"ground"`` / ``"out_of_bounds"``, or
        ``no_collision`` itself when nothing was hit), each with ``mask`` as its ``_key``."""
    @property
    def depth_shape(self) -> tuple[int, int, int] | None:
        """``(1, height, width)`` of each env's depth image, or ``None`` without a camera."""
    def depth_images(self) -> npt.NDArray[np.uint8] | None:
        """The depth images of the last step or reset, a new ``(N, 1, height, width)`` uint8 array
        copied from the batch's buffer; ``None`` without a camera."""
    def final_depth_images(self) -> npt.NDArray[np.uint8] | None:
        """Same-step mode: the depth images of the episodes that just ended (as
        ``final_observations``); ``None`` without a camera."""
    @property
    def parallel_from(self) -> int:
        """The batch size from which the pool steps this batch (smaller batches step on the
        calling thread; docs/sensors.md)."""
    def final_observations(self) -> npt.NDArray[np.float32]:
        """Same-step mode: the (N, obs_len) last observations of the episodes that just ended."""
    def observation_bounds(self) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
        """``(low, high)`` of one env's observation."""
    def observation_layout(self) -> dict[str, _Slice]:
        """One env's observation slices (see ``CoreEnv.observation_layout``)."""
    def state(self, index: int) -> npt.NDArray[np.float64]:
        """Env ``index``'s 12 states, as ``CoreEnv.state``."""
    def scenario(self, index: int) -> Scenario:
        """The scenario of env ``index``'s current episode."""
    def run_actions(self, actions: npt.NDArray[np.float32]) -> float:
        """Steps the batch through a (T, N, action_len) float32 array drawn beforehand, GIL
        released; returns seconds (the bench's raw batched rate)."""
    def snapshot(self) -> bytes:
        """The batch as bytes: every env mid-episode and the last step's outputs
        (``CoreVecEnv.from_snapshot`` gives it back). ``pickle`` and ``copy.deepcopy`` use it."""
    @staticmethod
    def from_snapshot(data: bytes, num_threads: int | None = None) -> CoreVecEnv:
        """A batch from ``snapshot()``'s bytes, with ``num_threads`` threads (``None``: as many as
        the snapshot's batch had; results do not depend on it). Bytes that are not such a
        snapshot raise ``ConfigError`` (a ``ValueError``)."""
    def __reduce__(self) -> tuple[Any, tuple[bytes]]: ...
    def __deepcopy__(self, memo: Any, /) -> CoreVecEnv: ...
    @property
    def num_envs(self) -> int:
        """Number of envs in the batch."""
    @property
    def num_threads(self) -> int:
        """Number of threads in the pool that steps the batch (``num_threads=0`` gives one
        per core)."""
    @property
    def observation_len(self) -> int:
        """Length of one env's observation (the columns of ``reset``'s and ``step``'s
        observations)."""
    @property
    def action_len(self) -> int:
        """Length of one env's action (the columns of ``step``'s actions)."""
    @property
    def control_hz(self) -> int:
        """Rate at which the agents act, Hz (the same for every env)."""
    @property
    def lidar_range(self) -> float:
        """Range of the lidar, m (the observed ranges are divided by it)."""
    @property
    def max_episode_steps(self) -> int:
        """The time limit in agent steps (see ``CoreEnv.max_episode_steps``)."""
    @property
    def render_mode(self) -> Literal["human", "rgb_array"] | None:
        """The ``render_mode`` argument (the Python wrappers draw env 0)."""
    @property
    def render_view(self) -> Literal["top", "chase", "orbit"]:
        """The ``render_view`` argument: ``"top"``, ``"chase"`` or ``"orbit"`` (checked here, drawn
        by the Python env)."""
    @property
    def bytes_per_env(self) -> int:
        """Bytes each env holds beyond the world its scenario shares."""

@final
class CoreFleet:
    """The Rust fleet: ``n_drones`` drones (or one per mission of ``missions``) in one world,
    stepped in lock step. Use it through ``drone_buildings.fleet.parallel_env``."""

    def __new__(
        cls,
        *,
        n_drones: int | None = None,
        missions: list[dict[str, Sequence[float]]] | list[tuple[Sequence[float], Sequence[float]]] | None = None,
        neighbours: int = 4,
        separation_weight: float = 0.0,
        separation_distance: float = 2.0,
        **kwargs: Unpack[_EnvArguments],
    ) -> CoreFleet: ...
    def reset(self, seed: int | None = None) -> tuple[npt.NDArray[np.float32], list[dict[str, Any]]]:
        """Starts an episode; returns ``(observations, infos)``: a float32 array of shape
        ``(n_drones, observation_len)`` and one info dict per drone."""
    def step(
        self, actions: Any
    ) -> tuple[
        npt.NDArray[np.float32],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        list[dict[str, Any]],
    ]:
        """One step of every live drone: ``actions`` of shape ``(n_drones, action_len)`` (the
        rows of ended drones are not read). Returns ``(observations, rewards, terminated,
        truncated, infos)``, one row / entry per drone (an ended drone's as at its end)."""
    def snapshot(self) -> bytes:
        """The fleet as bytes, mid-episode or not (``CoreFleet.from_snapshot`` gives it back, every
        drone included, and it then steps bit for bit as this one would). ``pickle`` uses it."""
    @staticmethod
    def from_snapshot(data: bytes) -> CoreFleet:
        """A fleet from ``snapshot()``'s bytes; bytes that are not such a snapshot raise
        ``ConfigError``."""
    def __reduce__(self) -> tuple[Any, tuple[bytes]]: ...
    def observations(self) -> npt.NDArray[np.float32]:
        """The latest observations, shape ``(n_drones, observation_len)``."""
    @property
    def depth_shape(self) -> tuple[int, int, int] | None:
        """``(1, height, width)`` of each drone's depth image, or ``None`` without a camera."""
    def depth_images(self) -> npt.NDArray[np.uint8] | None:
        """Every drone's latest depth image, a new ``(n_drones, 1, height, width)`` uint8 array
        (255 * distance / lidar_range, rounded; the other drones seen as balls; an ended
        drone's image its last); ``None`` without a camera."""
    def state(self) -> npt.NDArray[np.float64]:
        """The global state, shape ``(n_drones, 16)``: live (1 or 0), position, velocity, Euler
        angles, Euler rates and target, world frame, SI units."""
    def observation_bounds(self) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
        """``(low, high)`` of one drone's observation."""
    @property
    def live(self) -> list[bool]:
        """Which drones are still flying."""
    @property
    def missions(self) -> list[tuple[list[float], list[float]]]:
        """This episode's missions, ``[(start, target), ...]``."""
    @property
    def n_drones(self) -> int:
        """Number of drones."""
    @property
    def neighbours(self) -> int:
        """Neighbour slots in each observation."""
    @property
    def observation_len(self) -> int:
        """Length of one drone's observation: the single env's, then 7 values per neighbour slot."""
    @property
    def single_observation_len(self) -> int:
        """Length of the single env's part of an observation (the neighbour slots follow)."""
    @property
    def action_len(self) -> int:
        """Length of one drone's action."""
    @property
    def max_steps(self) -> int:
        """The most agent steps of an episode (the longest mission's time limit)."""
    @property
    def control_hz(self) -> int:
        """The control rate, Hz."""
    @property
    def separation(self) -> tuple[float, float]:
        """The reward's separation term, ``(weight, distance_m)``."""
    @property
    def min_separation(self) -> float:
        """The smallest distance between two flying drones' centres this episode, m."""
    @property
    def scenario(self) -> Scenario:
        """The map of the current episode (with drone 0's start and target)."""

@final
class CoreFleetVecEnv:
    """A batch of fleets in Rust, one slot per drone (slot ``e * n_drones + i`` is drone ``i`` of
    fleet ``e``), stepped in one call without the GIL. Use it through
    ``drone_buildings.fleet.FleetVecEnv`` (stable-baselines3) or ``FleetVectorEnv``
    (Gymnasium)."""

    def __new__(
        cls,
        num_envs: int,
        *,
        autoreset: Literal["same_step", "next_step"] = "same_step",
        num_threads: int = 0,
        n_drones: int | None = None,
        missions: list[dict[str, Sequence[float]]] | list[tuple[Sequence[float], Sequence[float]]] | None = None,
        neighbours: int = 4,
        separation_weight: float = 0.0,
        separation_distance: float = 2.0,
        **kwargs: Unpack[_EnvArguments],
    ) -> CoreFleetVecEnv:
        """x"""
    def reset(self, seed: int | None = None) -> npt.NDArray[np.float32]:
        """Resets every fleet (fleet ``e`` with ``seed + e``); returns the (slots, obs_len)
        observations."""
    def step(
        self, actions: Any
    ) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float64], npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
        """Steps every fleet with its slots' rows of the (slots, action_len) actions (an idle
        slot's row is not read); returns ``(obs, rewards, terminated, truncated)``."""
    def infos(self) -> dict[str, npt.NDArray[Any]]:
        """Per-slot details of the last step as arrays: ``distance``, ``is_success``,
        ``collision_kind`` (0 none, 1 building, 2 ground, 3 out of bounds, 4 a drone),
        ``collision_index`` (the building's or the drone's), ``path_length``, ``energy``,
        ``time``, ``was_reset`` and ``active`` (the slot flew this step)."""
    def final_observations(self) -> npt.NDArray[np.float32]:
        """SameStep: the last observations of the drones that ended in the last step, (slots,
        obs_len) (other rows stale)."""
    def observation_bounds(self) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
        """``(low, high)`` of one slot's observation."""
    def run_actions(self, actions: npt.NDArray[np.float32]) -> float:
        """Steps through a (T, slots, action_len) float32 array drawn beforehand, with the GIL
        released; returns the seconds it took (the bench's raw rate)."""
    def solo_vec_env(self, seed: int = 0) -> CoreVecEnv:
        """The same drones alone, as a new ``CoreVecEnv`` of ``num_slots`` envs (env ``e * N + i``
        on drone ``i`` of fleet ``e``'s current mission, the map and world shared; this batch's
        configuration, threads and autoreset), reset with ``seed``: the bench's like-for-like
        comparison, stepped in turn with the fleet batch."""
    @property
    def num_envs(self) -> int:
        """Number of fleets."""
    @property
    def n_drones(self) -> int:
        """Drones per fleet."""
    @property
    def num_slots(self) -> int:
        """Slots: fleets times drones."""
    @property
    def num_threads(self) -> int:
        """Threads stepping the batch."""
    @property
    def observation_len(self) -> int:
        """Length of one slot's observation."""
    @property
    def action_len(self) -> int:
        """Length of one slot's action."""
    @property
    def control_hz(self) -> int:
        """The control rate, Hz."""

MAX_DRONES: int

@final
class FleetPilot:
    """The deconflicting fleet baseline: each drone's exact shortest path and flight path, then,
    in priority order (drone 0 first), the smallest start delay on a grid that keeps its
    reference ``separation`` metres from every drone before it at every physics step; flown
    by one PID pilot a drone, waiting on the ground (zero rotors) until its delay is over."""

    @staticmethod
    def build(
        fleet: CoreFleet,
        *,
        speed: float = 1.0,
        separation: float = 2.0,
        delay_step: float = 0.25,
        clearance: float = 2.0,
        deconflict: bool = True,
    ) -> FleetPilot:
        """The pilot for the episode ``fleet`` (a ``CoreFleet`` with ``action_type="rotor"``,
        ``control_hz=100``, ``observation="state"``) has just been reset to, planned on its
        map and missions with the GIL released: ``speed`` (m/s, in (0, 20]), ``separation``
        (m, in (0, 100]), ``delay_step`` (the delays' grid, s: a whole number of 0.01 s steps
        up to 60), ``clearance`` (the exact planner's, m, 0 to 50) and ``deconflict`` (False:
        every delay zero, the drones flown at once as if each were alone). A bad value or a
        time limit shorter than a delayed flight raises ``ConfigError`` naming what is
        allowed; a mission the exact planner cannot serve, ``PlanningError``."""
    def act(self, observations: npt.NDArray[np.float32], live: Sequence[bool]) -> npt.NDArray[np.float32]:
        """The rotor actions, float32 ``(n_drones, 4)`` in [-1, 1], for the fleet's
        ``observations`` (``(n_drones, observation_len)``) with ``live`` the fleet's live
        flags (``CoreFleet.live``); the rows of ended drones are -1 and their observations
        are not read. Call once per fleet step. A malformed input raises ``ActionError``."""
    @property
    def delays(self) -> list[float]:
        """Each drone's start delay, s."""
    @property
    def optimal_lengths(self) -> list[float]:
        """Each drone's exact optimum under the clearance, m."""
    @property
    def durations(self) -> list[float]:
        """Each drone's flight-path duration (take-off to target, without its delay), s."""
    @property
    def planned_min_separation(self) -> float:
        """The smallest distance between two drones' planned references (both in the world, not
        both resting on the ground), m, sampled at every physics step."""
    @property
    def planned_makespan(self) -> float:
        """When the last planned reference ends, s."""
    def conflicts(self, distance: float | None = None) -> list[tuple[int, int]]:
        """The pairs ``(i, j)`` of drones whose planned references come closer than
        ``distance`` m (default: the separation planned for)."""
    def reference_positions(self, t: float) -> npt.NDArray[np.float64]:
        """Every drone's planned reference position at episode time ``t`` s (the nearest physics
        step), float ``(n_drones, 3)``; NaN for a drone whose reference has ended."""

def fly_fleet_baseline(
    fleet: CoreFleet,
    seed: int | None = None,
    *,
    speed: float = 1.0,
    separation: float = 2.0,
    delay_step: float = 0.25,
    clearance: float = 2.0,
    deconflict: bool = True,
) -> dict[str, Any]:
    """One episode of ``fleet`` from ``reset(seed)``, flown by the fleet baseline (the options
    of ``FleetPilot.build``) in the core with the GIL released. Returns a dict: ``drones`` (one
    dict a drone: ``success``, ``collision`` (None or ``"drone 2"``, ``"building 3"``, ...),
    ``truncated``, ``time`` (its end, s), ``flown_length`` and ``optimal_length`` (m),
    ``delay`` (s)), ``success`` (every drone reached), ``min_separation`` (the fleet's, m),
    ``makespan`` (the last drone's end, s), ``planned_min_separation``, ``planned_makespan``
    and ``planned_conflicts`` (pairs of references closer than the separation)."""

@final
class Trajectory:
    """A flyable reference from a plan: the paper's Region I vertical take-off, then a C2-smooth
    curve through the waypoints at the cruise altitude, timed at ``speed`` with smooth
    speed-up and slow-down; its corridor is checked against the buildings (ball 0.35 m plus
    ``margin``) and repaired where a corner cuts too close."""

    def __new__(
        cls,
        scenario: Scenario,
        waypoints: Any,
        *,
        speed: float = 1.0,
        climb_rate: float = 0.5,
        max_accel: float = 0.2,
        margin: float = 0.5,
        corner_length: float = 8.0,
        takeoff_blend: float = 1.0,
    ) -> Trajectory: ...
    @property
    def duration(self) -> float:
        """Total duration, take-off included, s."""
    @property
    def takeoff_duration(self) -> float:
        """Duration of the vertical take-off (the paper's Region I), s."""
    @property
    def length(self) -> float:
        """Length of the curve at cruise altitude, m."""
    @property
    def speed(self) -> float:
        """The cruise speed actually used, m/s: the ``speed`` asked, or less when the curve
        is too short to reach it."""
    @property
    def min_clearance(self) -> float:
        """Smallest distance from the corridor's centre line to a building, m."""
    @property
    def scenario(self) -> Scenario:
        """The scenario the trajectory was built for."""
    @property
    def waypoints(self) -> npt.NDArray[np.float64]:
        """The waypoints the curve passes, (M, 2)."""
    def sample(self, t: float) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Position, velocity and acceleration references at time ``t`` (s), each (3,)."""
    def points(self, dt: float = 0.1) -> npt.NDArray[np.float64]:
        """Positions every ``dt`` s, (N, 3)."""
    def equations(self) -> list[dict[str, Any]]:
        """The per-region polynomial flight-path equations, in the form of the paper's Eqs. 30-34:
        a list of dicts with ``name``, ``t_start``, ``t_end``, ``independent``, ``coeffs``
        (ascending powers), ``z``, ``max_fit_error`` and ``text``."""

class Pilot:
    """A baseline pilot stepped by the env's observations (the base of ``PidPilot`` and
    ``SensedPilot``; not made directly). ``act`` returns the rotor action in [-1, 1]
    (``action_type="rotor"``, 100 Hz) for the env's ``state`` observation (lidar ranges after
    it, read by pilots that use them)."""

    @staticmethod
    def build(kind: str, env: CoreEnv, **options: Any) -> Pilot:
        """The baseline ``kind`` (a name of ``baseline_kinds()``) with its ``options``, for the
        episode ``env`` (a ``CoreEnv`` with ``action_type="rotor"``, ``control_hz=100``,
        ``observation="state"``) has just been reset to: built from its first observation, its
        scenario (only a kind that knows the map reads the buildings), configuration and episode
        realism, the GIL released (the full baseline plans here). An unknown kind or option, or
        a value an option does not take, raises ``ConfigError`` naming what is allowed; a plan
        that fails, ``PlanningError``."""
    def act(self, obs: npt.NDArray[np.float32]) -> npt.NDArray[np.float32]:
        """The rotor action (float32, (4,), in [-1, 1]) for this observation. A malformed
        observation raises ``ActionError`` and changes nothing."""
    def finish(self, obs: npt.NDArray[np.float32], contact: bool) -> dict[str, Any]:
        """Records the final observation and returns the flight's metrics (a dict; a sensed
        pilot's ``retunes`` counts its replans after the first plan, ``tuning_cpu_s`` their CPU
        time)."""
    def metrics(self, contact: bool = False) -> dict[str, Any]:
        """Metrics so far (a dict)."""
    def log(self) -> dict[str, npt.NDArray[Any]]:
        """The per-step log: ``t``, ``pos_des``, ``pos``, ``vel_des``, ``vel``, ``euler_des``,
        ``euler``, ``rotor`` (TF, rad^2/s^2), ``speed``, ``saturated``."""
    def reference(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """The reference (position, velocity, acceleration; (3,) each, m, m/s, m/s^2) the next
        ``act`` tracks (a sensed pilot's: unless it replans)."""
    @property
    def tracking_error(self) -> float:
        """Largest tracking error after take-off so far, m."""
    @property
    def time(self) -> float:
        """Time of the next action, s."""
    @property
    def filtered(self) -> bool:
        """Whether an estimator sits between the observation and the loops."""
    def disturbance(self) -> npt.NDArray[np.float64] | None:
        """The disturbance acceleration being fed forward (world, m/s^2, (3,)), or None without
        the disturbance observer."""

@final
class PidPilot(Pilot):
    """The six-PID controller flying a ``Trajectory`` from the env's observations: ``act(obs)``
    returns the rotor action in [-1, 1] for ``action_type="rotor"`` at 100 Hz.

    ``obs_noise`` (a dict of the deviations ``position`` m, ``velocity`` m/s, ``attitude`` rad,
    ``rates`` rad/s) puts a Kalman filter tuned to them between the observation and the loops;
    ``disturbance_observer=True`` adds a disturbance acceleration per axis to it and feeds the
    estimate forward into the position loops, with ``drag`` (N s/m) the linear drag its model
    knows. With neither, the observation goes to the loops untouched."""

    def __new__(
        cls,
        trajectory: Trajectory,
        gains: dict[str, float] | None = None,
        *,
        online: bool = False,
        online_period: float = 5.0,
        online_horizon: float = 2.0,
        seed: int = 0,
        twr: float = 2.0,
        record: bool = True,
        obs_noise: dict[str, float] | None = None,
        disturbance_observer: bool = False,
        drag: float = 0.0,
        accel_sigma: float | None = None,
        disturbance_sigma: float | None = None,
    ) -> PidPilot: ...

def tune_pid(
    scenario: Scenario,
    trajectory: Trajectory,
    *,
    seed: int | None = None,
    iterations: int = 10,
    population: int = 12,
    window: tuple[float, float] | None = None,
    twr: float = 2.0,
) -> dict[str, Any]:
    """Chaotic PSO over the 18 gains within the paper's Table 6 box, fitness the tracking MSE of a
    closed-loop simulation of ``trajectory``. Returns a dict: ``gains`` (the 18 named gains),
    ``cost``, ``hand_set_cost``, ``history``, ``evaluations``."""

def hand_set_gains() -> dict[str, float]:
    """The hand-set default gains, a dict of the 18 names."""

def gain_bounds() -> dict[str, tuple[float, float]]:
    """``(lower, upper)`` of each of the 18 gains (the paper's Table 6 box), a dict."""

def simulate_flight(
    scenario: Scenario,
    trajectory: Trajectory,
    gains: dict[str, float] | None = None,
    *,
    online: bool = False,
    settle: float = 3.0,
    seed: int = 0,
    twr: float = 2.0,
) -> tuple[dict[str, Any], dict[str, npt.NDArray[Any]]]:
    """Flies ``trajectory`` in Rust alone (model, controller and collision sweeps at 100 Hz, no
    env); returns ``(metrics, log)`` dicts. For tuning studies; the baseline flies through the env."""

PLANNER_NAMES: list[_Algorithm]
#: The planner's settings' defaults by their argument names (the paper's Table 5 budget).
PLAN_DEFAULTS: dict[str, Any]

def plan_path(
    scenario: Scenario | str,
    algorithm: _Algorithm = "hybrid",
    *,
    seed: int | None = None,
    iterations: int = ...,
    population: int = ...,
    clearance: float = ...,
    waypoints: int = ...,
    spread: float = ...,
    penalty: float = ...,
    repair: bool = ...,
    polish: bool = ...,
    corridor: float = ...,
) -> dict[str, Any]:
    """Plans a path in the plane of flight from the scenario's start to its target, keeping
    ``clearance`` m from every building (``collision_free`` in the result says whether the
    returned path does), with ``algorithm`` (one of ``PLANNER_NAMES``;
    ``"visibility"`` is the exact shortest path); ``scenario`` is a ``Scenario`` or a built-in
    name. The metaheuristics place ``waypoints`` guide waypoints (sideways up to ``spread``
    times the start-target distance) over ``iterations`` iterations of ``population``
    candidates, seeded by ``seed`` (``None``: 0), with ``penalty`` per metre inside a building
    grown by the clearance, the repair decoder (``repair``) and the shortcut post-processing
    (``polish``), then, when ``corridor`` > 0 (m), the corridor search (the shortest path that
    bends only at corners within ``corridor`` m of the polished path; docs/scale.md); the GIL is
    released. The map's obstacles are built once and shared by its later plans. Returns a dict: ``algorithm``, ``waypoints`` ((M, 2)
    float64, m, start and target included), ``length`` (m), ``cost``, ``history`` (best cost
    per iteration), ``history_evaluations``, ``evaluations``, ``polish_evaluations``,
    ``evaluations_to_1pct``, ``raw_length`` (m, before polishing), ``raw_collision_free``,
    ``collision_free``, ``seconds``, ``optimal_length`` (m, or ``None`` when unreachable) and
    ``gap`` (``length / optimal_length - 1``). Bad arguments raise ``ConfigError``, an
    unknown built-in name ``ScenarioError``, and a start or target inside a grown building or
    outside the bounds (or, for ``"visibility"``, an unreachable target) ``PlanningError``."""

def bench_plans(
    scenarios: list[Scenario | str],
    algorithm: _Algorithm,
    seeds: list[int],
    *,
    iterations: int = ...,
    population: int = ...,
    clearance: float = ...,
    waypoints: int = ...,
    spread: float = ...,
    penalty: float = ...,
    repair: bool = ...,
    polish: bool = ...,
    corridor: float = ...,
) -> dict[str, npt.NDArray[Any]]:
    """Plans every scenario of ``scenarios`` (``Scenario``s or built-in names) with every seed of
    ``seeds`` as ``plan_path`` does (same keyword arguments), one after the other with the GIL
    released; each scenario's exact optimum is computed once. Returns a dict of numpy arrays
    with one entry per run: ``scenario`` (its index), ``seed``, ``length`` and
    ``optimal_length`` (m, NaN when unreachable), ``gap``, ``raw_gap``, ``collision_free``,
    ``raw_collision_free``, ``evaluations``, ``evaluations_to_1pct``,
    ``evaluations_to_1pct_of_optimum`` (-1: never) and ``seconds``. Raises as ``plan_path``."""

@final
class PathCost:
    """The planners' cost function as a callable, for outside optimizers (mealpy):
    ``PathCost(scenario, clearance=2.0, waypoints=3, spread=0.3, penalty=100.0, repair=True)``;
    ``cost(x)`` for a flat array of ``2 * waypoints`` values in ``[lower, upper]``."""

    def __new__(
        cls,
        scenario: Scenario | str,
        *,
        clearance: float = ...,
        waypoints: int = ...,
        spread: float = ...,
        penalty: float = ...,
        repair: bool = ...,
    ) -> PathCost: ...
    @property
    def dim(self) -> int:
        """Number of decision variables (2 per waypoint)."""
    @property
    def lower(self) -> npt.NDArray[np.float64]:
        """Lower bounds of ``x``, a (dim,) float64 array: per waypoint i of K, its fraction of
        the way from start to target (from i/K) and its sideways offset from the start-target
        line, m (from -w; w is ``spread`` times the start-target distance, at most the farthest
        corner of the flight area from that line, at least 1 m)."""
    @property
    def upper(self) -> npt.NDArray[np.float64]:
        """Upper bounds of ``x``, a (dim,) float64 array: per waypoint i of K, its fraction of
        the way from start to target (up to (i + 1)/K) and its sideways offset, m (up to w;
        see ``lower``)."""
    def __call__(self, x: Any) -> float: ...
    def decode(self, x: Any) -> npt.NDArray[np.float64]:
        """The polyline (start to target, an (M, 2) array) that `x` decodes to."""
    def finish(self, x: Any, polish: bool = True) -> dict[str, Any]:
        """What `plan` does with an optimizer's best point, for an outside optimizer's result:
        decode, the same post-processing (if `polish`), the exact collision check. Returns a
        dict with `waypoints`, `length`, `raw_length`, `collision_free`, `raw_collision_free`,
        `polish_evaluations`."""

@final
class SceneRenderer:
    """The 3-D picture of one scenario (docs/rendering.md): its buildings, ground and grid built
    once, then frames of the drone, its trail, the target and the lidar rays drawn into a
    preallocated ``(height, width, 3)`` uint8 array with the GIL released."""

    def __new__(cls, scenario: Scenario, width: int = 640, height: int = 480) -> SceneRenderer: ...
    @property
    def width(self) -> int:
        """Frame width, pixels (``draw``'s ``out`` is ``(height, width, 3)``)."""
    @property
    def height(self) -> int:
        """Frame height, pixels."""
    @property
    def triangles(self) -> int:
        """Number of static triangles (buildings and ground)."""
    def camera(
        self, view: Literal["chase", "orbit"], position: npt.NDArray[np.float64], yaw: float, time: float = 0.0
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], float]:
        """The camera of a 3-D view (``"chase"`` or ``"orbit"``) for the drone at ``position`` with
        heading ``yaw`` (rad) at episode time ``time`` (s): ``(eye, target, fov_y_deg)``."""
    def draw(
        self,
        out: npt.NDArray[np.uint8],
        eye: npt.NDArray[np.float64],
        look_at: npt.NDArray[np.float64],
        fov_y_deg: float,
        position: npt.NDArray[np.float64],
        euler: npt.NDArray[np.float64],
        target: npt.NDArray[np.float64],
        trail: npt.NDArray[np.float64] | None = None,
        rays: npt.NDArray[np.float64] | None = None,
        arm: float = 0.23,
        segments: npt.NDArray[np.float64] | None = None,
        colour: tuple[int, int, int] | None = None,
        others: list[tuple[Any, ...]] | None = None,
    ) -> None:
        """Draws a frame into ``out`` (a C-contiguous ``(height, width, 3)`` uint8 array) seen from
        the camera ``eye`` -> ``look_at`` with vertical field of view ``fov_y_deg``: the drone at
        ``position`` turned by ``euler`` (roll, pitch, yaw, rad), ``arm`` m long arms, its
        ``trail`` ((N, 3) m), the ``target``, the lidar ``rays`` ((M, 3) end points, m) and
        other ``segments`` ((K, 6): x0, y0, z0, x1, y1, z1 in m; a camera sensor's frustum, say).
        ``colour`` ((r, g, b), 0-255) is the drone's body and, beside ``others``, its trail's.
        ``others`` are a fleet's other drones, each ``(position, euler, target, colour, trail,
        ended)``: drawn as the drone is, in its colour, with its trail ((N, 3) m or ``None``) and
        its target; an ended one greyed, without its target."""

@final
class SeenMap:
    """The occupancy grid of what a horizontal lidar has seen over ``bounds``: each hit marks its
    cell (side ``cell`` m, origin ``bounds_min - cell/2``) occupied and grows the cell's box of
    hit points; ``rects()`` merges the occupied cells into rectangles. Deterministic."""

    def __new__(
        cls,
        bounds_min: tuple[float, ...] | list[float],
        bounds_max: tuple[float, ...] | list[float],
        lidar_rays: int = 16,
        lidar_range: float = 30.0,
        cell: float = 1.0,
    ) -> SeenMap: ...
    def observe(self, pos: tuple[float, ...] | list[float], yaw: float, ranges: npt.NDArray[np.float32]) -> int:
        """Adds one scan (``ranges`` over the range, 1 = no hit) taken at ``pos`` with heading
        ``yaw``; returns the number of cells that are new or whose hit box grew."""
    def observe_obs(self, obs: npt.NDArray[np.float32]) -> int:
        """Adds the scan of a DroneBuildings observation (position, yaw, lidar from ``obs``)."""
    def cell_of(self, p: tuple[float, ...] | list[float]) -> tuple[int, int] | None:
        """The (ix, iy) cell holding point ``p``, or None outside the grid."""
    def is_free(self, p: tuple[float, ...] | list[float]) -> bool:
        """Whether the cell holding ``p`` (x, y, m) has been seen free: some scan's triangle held
        its centre (see the pilot's speed governor)."""
    @property
    def free_count(self) -> int:
        """Number of cells seen free so far."""
    def occupied(self, ix: int, iy: int) -> bool:
        """Whether cell (ix, iy) is occupied."""
    def occupied_cells(self) -> npt.NDArray[np.int64]:
        """The occupied cells, (N, 2) int64 (ix, iy), in the order first seen."""
    def hit_points(
        self, pos: tuple[float, ...] | list[float], yaw: float, ranges: npt.NDArray[np.float32]
    ) -> npt.NDArray[np.float64]:
        """The hit points of one scan, (N, 2): what ``observe`` would mark."""
    def rects(self) -> npt.NDArray[np.float64]:
        """The seen obstacles: merged rectangles, (M, 4) ``x0, y0, x1, y1``, m."""
    def scenario(
        self,
        start: tuple[float, ...] | list[float],
        target: tuple[float, ...] | list[float],
        cruise_altitude: float = 5.0,
        name: str = "sensed",
    ) -> Scenario:
        """A synthetic scenario of the seen rectangles (as buildings taller than the bounds)."""
    @property
    def cell(self) -> float:
        """Cell side, m."""
    @property
    def shape(self) -> tuple[int, int]:
        """(cells along x, cells along y)."""
    @property
    def origin(self) -> list[float]:
        """Lower-left corner of cell (0, 0), m."""
    @property
    def hits(self) -> int:
        """Hit points recorded so far."""

@final
class SensedPilot(Pilot):
    """The planner + six-PID baseline that knows only what its lidar has seen, flying from the
    env's observations: built from the first observation (state, target offset, lidar), it
    plans toward the target with unseen space free, and on every ``act(obs)`` adds the scan to
    its ``SeenMap``, replans when the trajectory ahead meets a newly seen obstacle within
    ``lookahead`` m, and governs its speed so that it can always stop, braking at
    ``brake_accel``, inside space its lidar has seen free and before any conflict, with at most
    ``turn_accel`` sideways in turns. ``obs_noise`` (a dict of ``position``, ``velocity``,
    ``attitude``, ``rates`` deviations), ``disturbance_observer`` and ``drag`` put the same state
    estimator as ``PidPilot``'s between the observation and the pilot (its map, governor and
    loops). At ``speed`` above 1 m/s the trajectory's speed-up ramps
    are steeper (``0.2 + 0.3 (speed - 1)`` m/s^2, at most 1.4: a restart from rest after a replan
    regains the cruise speed in seconds). ``act`` returns the rotor action in [-1, 1]
    (``action_type="rotor"``, 100 Hz). The flight volume (``bounds_min``, ``bounds_max``) and
    ``cruise_altitude`` are the mission's, given up front."""

    def __new__(
        cls,
        obs: npt.NDArray[np.float32],
        algorithm: _Algorithm = "hybrid",
        *,
        speed: float = 1.0,
        gains: dict[str, float] | None = None,
        seed: int = 0,
        twr: float = 2.0,
        lidar_rays: int = 16,
        lidar_range: float = 30.0,
        bounds_min: tuple[float, ...] | list[float] = ...,
        bounds_max: tuple[float, ...] | list[float] = ...,
        cruise_altitude: float = 5.0,
        clearance: float = ...,
        iterations: int = ...,
        population: int = ...,
        lookahead: float = ...,
        trigger: float = 0.85,
        brake_accel: float = 2.0,
        turn_accel: float = 2.0,
        cell: float = 1.0,
        margin: float = 0.5,
        flying: bool = True,
        record: bool = True,
        obs_noise: dict[str, float] | None = None,
        disturbance_observer: bool = False,
        drag: float = 0.0,
    ) -> SensedPilot: ...
    def replans(self) -> list[dict[str, Any]]:
        """Every plan so far (the first included): a list of dicts ``t``, ``cpu_s`` (thread CPU time), ``wall_s``, ``plan_s``,
        ``clearance``, ``obstacles``, ``waypoints`` ((K, 2)), ``ok``."""
    def last_reference(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """The reference (position, velocity, acceleration) the last ``act`` tracked."""
    def stopping_path(self) -> npt.NDArray[np.float64]:
        """The stopping path of the current reference, (K, 2) x, y, m: the trajectory from the
        reference over its braking distance at ``brake_accel``; empty at rest."""
    def seen_free(self, x: float, y: float) -> bool:
        """Whether the cell holding ``(x, y)`` has been seen free."""
    @property
    def rate(self) -> float:
        """The speed governor's clock rate (1: the trajectory's own speed, 0: at rest)."""
    @property
    def settling(self) -> bool:
        """Whether the pilot still sits on the ground, rotors idle, waiting for its filter (told of
        position noise, it waits a second and then plans from its estimate)."""
    def seen_rects(self) -> npt.NDArray[np.float64]:
        """The seen obstacles so far, (M, 4) ``x0, y0, x1, y1``, m."""
    def seen_cells(self) -> npt.NDArray[np.int64]:
        """The occupied cells so far, (N, 2) (ix, iy)."""
    @property
    def waypoints(self) -> npt.NDArray[np.float64]:
        """Waypoints of the current plan, (K, 2)."""
    @property
    def target(self) -> list[float]:
        """The target read from the first observation, m."""
    @property
    def braking(self) -> bool:
        """Whether the reference is braking toward a replan."""
