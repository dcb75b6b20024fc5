"""Type stubs of the compiled core, ``drone_buildings._core`` (checked with mypy.stubtest)."""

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
    "CoreVecEnv",
    "DroneBuildingsError",
    "FileError",
    "PLANNER_NAMES",
    "PathCost",
    "PidPilot",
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
    "env_arguments",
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
    """The base of every error the package raises."""

class ScenarioError(DroneBuildingsError, ValueError):
    """A bad scenario: its field, value and what is allowed."""

class FileError(ScenarioError, OSError):
    """A file that cannot be read (``errno``, ``filename``, ``strerror``)."""

class ConfigError(DroneBuildingsError, ValueError):
    """A bad argument: its name, value and what is allowed. ``argument`` names the env
    argument at fault and ``allowed`` says what it allows, when the error is about one argument
    (else both are None)."""

    argument: str | None
    allowed: str | None

class ActionError(DroneBuildingsError, ValueError):
    """A NaN, infinite or wrongly shaped action; nothing was stepped."""

class ResetNeeded(DroneBuildingsError, RuntimeError):
    """A step before ``reset`` or after an episode ended."""

class PlanningError(DroneBuildingsError, RuntimeError):
    """No path could be planned."""

@final
class Scenario:
    """A map of buildings (boxes and polygon prisms) with bounds, a start and a target
    (docs/scenarios.md, docs/real-cities.md)."""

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
        """A built-in scenario of the paper city (docs/scenarios.md)."""
    @staticmethod
    def builtin_names() -> list[_Builtin]:
        """The names ``builtin`` takes."""
    @staticmethod
    def from_toml(source: str | os.PathLike[str]) -> Scenario: ...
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
        """A scenario from a GeoJSON FeatureCollection of Polygon / MultiPolygon buildings."""
    @staticmethod
    def from_osm(
        path: str | os.PathLike[str],
        bbox: tuple[float, float, float, float] | None = None,
        **kwargs: Any,
    ) -> Scenario:
        """A scenario from an OpenStreetMap extract (needs the ``[osm]`` extra)."""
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
    ) -> Scenario: ...
    def turned(self, degrees: float) -> Scenario:
        """The whole scenario turned anticlockwise by ``degrees`` about the centre of its bounds
        (bounds: the bounding box of the turned rectangle); multiples of 90 are exact, boxes
        stay boxes; the name gets ``@turn<degrees>``."""
    def reversed(self) -> Scenario:
        """Start and target swapped (start on the ground under the old target for a ground
        start, target at the cruise altitude); the name gets ``@reversed``."""
    def to_toml(self) -> str: ...
    @property
    def name(self) -> str: ...
    @property
    def buildings(self) -> npt.NDArray[np.float64]: ...
    @property
    def footprints(self) -> list[npt.NDArray[np.float64]]: ...
    @property
    def bases(self) -> npt.NDArray[np.float64]: ...
    @property
    def is_polygon(self) -> npt.NDArray[np.bool_]: ...
    @property
    def start(self) -> npt.NDArray[np.float64]: ...
    @property
    def target(self) -> npt.NDArray[np.float64]: ...
    @property
    def bounds(self) -> npt.NDArray[np.float64]: ...
    @property
    def cruise_altitude(self) -> float: ...
    @property
    def straight_line(self) -> float: ...
    def optimal_length(self, clearance: float = 2.0) -> float: ...
    def optimal_path(self, clearance: float = 2.0) -> npt.NDArray[np.float64]: ...
    def clearance(self, points: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]: ...
    def __len__(self) -> int: ...
    def __hash__(self) -> int: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __reduce__(self) -> tuple[Any, tuple[str]]: ...
    def __copy__(self) -> Scenario: ...
    def __deepcopy__(self, memo: Any, /) -> Scenario: ...

class _EnvArguments(TypedDict, total=False):
    """The keyword arguments of ``DroneBuildings-v0``: the core's one table
    (``env_arguments()``, ``src/env/config.rs``); ``tests/test_config.py`` checks these against it."""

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

def env_arguments() -> list[dict[str, Any]]:
    """Every keyword argument of the env, in signature order, from the one table: ``name``,
    ``type``, ``default``, ``allowed``, ``unit``, ``help``, ``choices``, ``keys``."""

def resolve_scenario(scenario: str | Scenario) -> Scenario | None:
    """A ``Scenario`` from a built-in name, a ``.toml`` path or a ``Scenario``; ``None`` for
    ``"random"``."""

@final
class CoreEnv:
    """The Rust environment. Use it through ``gymnasium.make("DroneBuildings-v0")``."""

    def __new__(cls, **kwargs: Unpack[_EnvArguments]) -> CoreEnv:
        """An env from the keyword arguments of ``DroneBuildings-v0``; an unknown or invalid
        one raises ``ConfigError``."""
    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[npt.NDArray[np.float32], dict[str, Any]]: ...
    def set_task(self, **kwargs: Any) -> None: ...
    def task(self) -> dict[str, Any]: ...
    def progress_distance(self) -> float: ...
    def step(self, action: Any) -> tuple[npt.NDArray[np.float32], float, bool, bool, dict[str, Any]]: ...
    def run_actions(self, actions: npt.NDArray[np.float32], seed: int = 0) -> tuple[int, int, float]: ...
    def clone(self) -> CoreEnv: ...
    def snapshot(self) -> bytes: ...
    @staticmethod
    def from_snapshot(data: bytes) -> CoreEnv: ...
    def __reduce__(self) -> tuple[Any, tuple[bytes]]: ...
    def __copy__(self) -> CoreEnv: ...
    def __deepcopy__(self, memo: Any, /) -> CoreEnv: ...
    def observation_bounds(self) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]: ...
    @property
    def depth_shape(self) -> tuple[int, int, int] | None: ...
    def depth(self) -> npt.NDArray[np.uint8] | None: ...
    def depth_metres(self) -> npt.NDArray[np.float32] | None: ...
    def observation_layout(self) -> dict[str, _Slice]:
        """The observation's named slices in order (``position``, ``target_offset``,
        ``velocity``, ``attitude``, ``rates``, ``ranges``)."""
    def state(self) -> npt.NDArray[np.float64]: ...
    def rotor_commands(self) -> npt.NDArray[np.float64]: ...
    @property
    def scenario(self) -> Scenario: ...
    @property
    def observation_len(self) -> int: ...
    @property
    def action_len(self) -> int: ...
    @property
    def action_type(self) -> _ActionType:
        """The action type of the env (see ``env_arguments()``)."""
    @property
    def lidar_rays(self) -> int: ...
    @property
    def lidar_range(self) -> float: ...
    @property
    def control_hz(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def max_steps(self) -> int: ...
    @property
    def max_episode_steps(self) -> int:
        """The time limit in agent steps at the control rate (for random cities the largest)."""
    @property
    def render_mode(self) -> Literal["human", "rgb_array"] | None: ...
    @property
    def render_view(self) -> Literal["top", "chase", "orbit"]: ...
    @property
    def steps(self) -> int: ...
    @property
    def needs_reset(self) -> bool: ...
    @property
    def tf_max(self) -> float: ...
    @property
    def tf_hover(self) -> float: ...
    @property
    def saturated_steps(self) -> int: ...
    @property
    def realism(self) -> dict[str, Any]: ...
    @property
    def draws_realism(self) -> bool: ...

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
    def reset(self, seed: int | None = None) -> npt.NDArray[np.float32]: ...
    def set_task(self, **kwargs: Any) -> None: ...
    def task(self) -> dict[str, Any]: ...
    def step(
        self, actions: Any
    ) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float64], npt.NDArray[np.bool_], npt.NDArray[np.bool_]]: ...
    def step_vector(
        self, actions: Any, mask: npt.NDArray[np.bool_], no_collision: npt.NDArray[np.object_]
    ) -> tuple[
        npt.NDArray[np.float32],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        dict[str, npt.NDArray[Any]],
    ]: ...
    def infos(self) -> dict[str, npt.NDArray[Any]]: ...
    def realism(self) -> list[dict[str, Any]]: ...
    @property
    def draws_realism(self) -> bool: ...
    def vector_infos(
        self, mask: npt.NDArray[np.bool_], no_collision: npt.NDArray[np.object_]
    ) -> dict[str, npt.NDArray[Any]]: ...
    @property
    def depth_shape(self) -> tuple[int, int, int] | None: ...
    def depth_images(self) -> npt.NDArray[np.uint8] | None: ...
    def final_depth_images(self) -> npt.NDArray[np.uint8] | None: ...
    @property
    def parallel_from(self) -> int: ...
    def final_observations(self) -> npt.NDArray[np.float32]: ...
    def observation_bounds(self) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]: ...
    def observation_layout(self) -> dict[str, _Slice]:
        """One env's observation slices (see ``CoreEnv.observation_layout``)."""
    def state(self, index: int) -> npt.NDArray[np.float64]:
        """Env ``index``'s 12 states, as ``CoreEnv.state``."""
    def scenario(self, index: int) -> Scenario: ...
    def run_actions(self, actions: npt.NDArray[np.float32]) -> float: ...
    def snapshot(self) -> bytes: ...
    @staticmethod
    def from_snapshot(data: bytes, num_threads: int | None = None) -> CoreVecEnv: ...
    def __reduce__(self) -> tuple[Any, tuple[bytes]]: ...
    def __deepcopy__(self, memo: Any, /) -> CoreVecEnv: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def num_threads(self) -> int: ...
    @property
    def observation_len(self) -> int: ...
    @property
    def action_len(self) -> int: ...
    @property
    def control_hz(self) -> int: ...
    @property
    def lidar_range(self) -> float: ...
    @property
    def max_episode_steps(self) -> int: ...
    @property
    def render_mode(self) -> Literal["human", "rgb_array"] | None: ...
    @property
    def render_view(self) -> Literal["top", "chase", "orbit"]: ...
    @property
    def bytes_per_env(self) -> int: ...

@final
class Trajectory:
    """The flight path through planned waypoints: take-off, smooth corners, timing."""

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
    def duration(self) -> float: ...
    @property
    def takeoff_duration(self) -> float: ...
    @property
    def length(self) -> float: ...
    @property
    def speed(self) -> float: ...
    @property
    def min_clearance(self) -> float: ...
    @property
    def scenario(self) -> Scenario: ...
    @property
    def waypoints(self) -> npt.NDArray[np.float64]: ...
    def sample(self, t: float) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    def points(self, dt: float = 0.1) -> npt.NDArray[np.float64]: ...
    def equations(self) -> list[dict[str, Any]]: ...

@final
class PidPilot:
    """The six-PID tracking controller flying a trajectory through the env's rotor actions."""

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
    def act(self, obs: npt.NDArray[np.float32]) -> npt.NDArray[np.float32]: ...
    def finish(self, obs: npt.NDArray[np.float32], contact: bool) -> dict[str, Any]: ...
    def metrics(self, contact: bool = False) -> dict[str, Any]: ...
    def log(self) -> dict[str, npt.NDArray[Any]]: ...
    @property
    def tracking_error(self) -> float: ...
    @property
    def time(self) -> float: ...
    @property
    def filtered(self) -> bool: ...
    def disturbance(self) -> npt.NDArray[np.float64] | None: ...

def tune_pid(
    scenario: Scenario,
    trajectory: Trajectory,
    *,
    seed: int | None = None,
    iterations: int = 10,
    population: int = 12,
    window: tuple[float, float] | None = None,
    twr: float = 2.0,
) -> dict[str, Any]: ...
def hand_set_gains() -> dict[str, float]: ...
def gain_bounds() -> dict[str, tuple[float, float]]: ...
def simulate_flight(
    scenario: Scenario,
    trajectory: Trajectory,
    gains: dict[str, float] | None = None,
    *,
    online: bool = False,
    settle: float = 3.0,
    seed: int = 0,
    twr: float = 2.0,
) -> tuple[dict[str, Any], dict[str, npt.NDArray[Any]]]: ...

PLANNER_NAMES: list[_Algorithm]

def plan_path(
    scenario: Scenario | str,
    algorithm: _Algorithm = "hybrid",
    *,
    seed: int | None = None,
    iterations: int = 50,
    population: int = 50,
    clearance: float = 2.0,
    waypoints: int = 3,
    spread: float = 0.3,
    penalty: float = 100.0,
    repair: bool = True,
    polish: bool = True,
) -> dict[str, Any]: ...
def bench_plans(
    scenarios: list[Scenario | str],
    algorithm: _Algorithm,
    seeds: list[int],
    *,
    iterations: int = 50,
    population: int = 50,
    clearance: float = 2.0,
    waypoints: int = 3,
    spread: float = 0.3,
    penalty: float = 100.0,
    repair: bool = True,
    polish: bool = True,
) -> dict[str, npt.NDArray[Any]]: ...

@final
class PathCost:
    """The planners' path cost over waypoint vectors, with its repair decoder."""

    def __new__(
        cls,
        scenario: Scenario | str,
        *,
        clearance: float = 2.0,
        waypoints: int = 3,
        spread: float = 0.3,
        penalty: float = 100.0,
        repair: bool = True,
    ) -> PathCost: ...
    @property
    def dim(self) -> int: ...
    @property
    def lower(self) -> npt.NDArray[np.float64]: ...
    @property
    def upper(self) -> npt.NDArray[np.float64]: ...
    def __call__(self, x: Any) -> float: ...
    def decode(self, x: Any) -> npt.NDArray[np.float64]: ...
    def finish(self, x: Any, polish: bool = True) -> dict[str, Any]: ...

@final
class SceneRenderer:
    """The 3-D picture of one scenario (docs/rendering.md): buildings, ground and grid built
    once, frames drawn into a preallocated ``(height, width, 3)`` uint8 array."""

    def __new__(cls, scenario: Scenario, width: int = 640, height: int = 480) -> SceneRenderer: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def triangles(self) -> int: ...
    def camera(
        self, view: Literal["chase", "orbit"], position: npt.NDArray[np.float64], yaw: float, time: float = 0.0
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], float]: ...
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
    ) -> None: ...

@final
class SeenMap:
    """The occupancy map of what the lidar has seen."""

    def __new__(
        cls,
        bounds_min: tuple[float, ...] | list[float],
        bounds_max: tuple[float, ...] | list[float],
        lidar_rays: int = 16,
        lidar_range: float = 30.0,
        cell: float = 1.0,
    ) -> SeenMap: ...
    def observe(self, pos: tuple[float, ...] | list[float], yaw: float, ranges: npt.NDArray[np.float32]) -> int: ...
    def observe_obs(self, obs: npt.NDArray[np.float32]) -> int: ...
    def cell_of(self, p: tuple[float, ...] | list[float]) -> tuple[int, int] | None: ...
    def is_free(self, p: tuple[float, ...] | list[float]) -> bool: ...
    @property
    def free_count(self) -> int: ...
    def occupied(self, ix: int, iy: int) -> bool: ...
    def occupied_cells(self) -> npt.NDArray[np.int64]: ...
    def hit_points(
        self, pos: tuple[float, ...] | list[float], yaw: float, ranges: npt.NDArray[np.float32]
    ) -> npt.NDArray[np.float64]: ...
    def rects(self) -> npt.NDArray[np.float64]: ...
    def scenario(
        self,
        start: tuple[float, ...] | list[float],
        target: tuple[float, ...] | list[float],
        cruise_altitude: float = 5.0,
        name: str = "sensed",
    ) -> Scenario: ...
    @property
    def cell(self) -> float: ...
    @property
    def shape(self) -> tuple[int, int]: ...
    @property
    def origin(self) -> list[float]: ...
    @property
    def hits(self) -> int: ...

@final
class SensedPilot:
    """The pilot that knows only what its lidar has seen: it replans as it discovers buildings."""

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
        clearance: float = 2.0,
        iterations: int = 50,
        population: int = 50,
        lookahead: float = 8.0,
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
    def act(self, obs: npt.NDArray[np.float32]) -> npt.NDArray[np.float32]: ...
    def finish(self, obs: npt.NDArray[np.float32], contact: bool) -> dict[str, Any]: ...
    def metrics(self, contact: bool = False) -> dict[str, Any]: ...
    def log(self) -> dict[str, npt.NDArray[Any]]: ...
    def replans(self) -> list[dict[str, Any]]: ...
    def reference(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    def last_reference(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    def stopping_path(self) -> npt.NDArray[np.float64]: ...
    def seen_free(self, x: float, y: float) -> bool: ...
    @property
    def rate(self) -> float: ...
    @property
    def settling(self) -> bool: ...
    def seen_rects(self) -> npt.NDArray[np.float64]: ...
    def seen_cells(self) -> npt.NDArray[np.int64]: ...
    @property
    def waypoints(self) -> npt.NDArray[np.float64]: ...
    @property
    def target(self) -> list[float]: ...
    @property
    def braking(self) -> bool: ...
    @property
    def tracking_error(self) -> float: ...
    @property
    def time(self) -> float: ...
