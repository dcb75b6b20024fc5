"""The ``DroneBuildings-v0`` environment: a Gymnasium front over the Rust core."""

from __future__ import annotations

import copy
import inspect
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import EnvSpec

from drone_buildings import config
from drone_buildings._core import ConfigError, CoreEnv, Scenario
from drone_buildings._core import resolve_scenario as _resolve_scenario


def resolve_scenario(scenario: str | Scenario) -> Scenario | None:
    """A ``Scenario`` from a built-in name, a real-map tile's name (``"helsinki/r1c3/0"``,
    docs/benchmark.md), a path to a ``.toml`` file or a ``Scenario``; ``None`` for ``"random"``
    (a new procedural city per reset). The core resolves it, as it does the env's ``scenario``
    argument."""
    tile = config.named_tiles(scenario)
    return tile if isinstance(tile, Scenario) else _resolve_scenario(scenario)


#: The observation's named slices (``CoreEnv.observation_layout()``) of an env without lidar
#: rays: the state's slices are the same for every env; ``ranges`` come last.
STATE_LAYOUT: dict[str, dict[str, Any]] = CoreEnv(lidar_rays=0).observation_layout()


def observation_slice(name: str) -> slice:
    """The observation's slice ``name`` (``position``, ``target_offset``, ``velocity``,
    ``attitude``, ``rates``), from the core's layout: ``obs[observation_slice("position")]``."""
    s = STATE_LAYOUT[name]
    return slice(s["start"], s["stop"])


def observation_table(layout: dict[str, dict[str, Any]]) -> str:
    """The Observation Space table of the docstring, from ``CoreEnv.observation_layout()``."""
    rows = ["| index | observation | unit | bounds |", "|-------|-------------|------|--------|"]
    for name, s in layout.items():
        stop = "" if name == "ranges" else str(s["stop"] - 1)
        index = f"{s['start']}-{stop}" if s["stop"] - s["start"] != 1 or not stop else str(s["start"])
        lo, hi = s["low"], s["high"]
        bounds = f"+-{hi:g}" if lo == -hi else f"[{lo:g}, {hi:g}]"
        rows.append(f"| {index} | ``{name}``: {s['doc']} | {s['unit'] or '-'} | {bounds} |")
    return "\n".join(rows)


def observation_space(state: spaces.Box, depth_shape: tuple[int, int, int] | None) -> spaces.Space[Any]:
    """The observation space: the state vector's ``Box``, or with a depth camera
    (``depth_shape`` = (1, height, width)) a ``Dict`` of it as ``"state"`` and the image as
    ``"depth"``, a uint8 ``Box(0, 255)`` channel first (what stable-baselines3's
    ``MultiInputPolicy`` sends through its CNN; docs/sensors.md)."""
    if depth_shape is None:
        return state
    return spaces.Dict({"state": state, "depth": spaces.Box(0, 255, depth_shape, np.uint8)})


class DroneBuildingsEnv(gym.Env[Any, np.ndarray]):
    """A quadrotor takes off among buildings and must reach a target without touching them.

    ## Description

    The quadrotor is the model of the source paper (its Eqs. 1-11, corrected as
    docs/model.md says: a plus frame, Table 1 parameters, RK4 at 0.01 s). It starts
    resting on the ground at the scenario's start and must fly to the target, at the cruise
    altitude, between box buildings, under a ceiling (12 m in the paper city), without
    touching a building, the ground after take-off, or the bounds. Physics runs at 100 Hz in
    Rust; the collision world is rapier3d.

    ## Action Space

    Every action type is ``Box(-1, 1, (4,), float32)``:

    - ``action_type="rotor"`` (default): the four rotor commands ``TF_i = TF_max (a_i + 1) / 2``
      with ``TF_max = twr * TF_hover`` (rad^2/s^2). Zeros hover at the default ``twr=2``.
      Rotor 1 is at +x, 2 at -y, 3 at -x, 4 at +y; 1 and 3 spin anticlockwise seen from above.
    - ``"attitude"``: collective thrust ``TF_max * 4 b (a_0 + 1) / 2`` N (zero: hover at
      ``twr=2``), roll and pitch set-points ``0.5 a_1``, ``0.5 a_2`` rad, yaw rate ``a_3`` rad/s,
      flown by the baseline controller's attitude loops at 100 Hz.
    - ``"velocity"``: velocity set-points (world frame) ``5 a_0``, ``5 a_1``, ``2 a_2`` m/s and yaw
      rate ``a_3`` rad/s, flown by the controller's velocity and attitude loops at 100 Hz.

    Out-of-range values are clipped; a non-finite action or a wrong shape raises
    ``ActionError`` (a ``ValueError``) and leaves the episode as it was.

    ## Observation Space

    ``Box(float32)`` of shape ``(15 + lidar_rays,)``:

    {observation_table}

    Values are clipped into the bounds (only the rates and velocity can reach them, in a
    tumbling fall).

    With ``lidar_rings`` the rings' ranges follow the ``ranges`` (slice ``rings``). With a
    ``depth_camera`` the observation is a ``Dict``: ``"state"``, the vector above, and
    ``"depth"``, a uint8 ``(1, height, width)`` image (255 * distance along the pixel's ray /
    ``lidar_range``), what stable-baselines3's ``MultiInputPolicy`` sends through its CNN
    (docs/sensors.md).

    ## Rewards

    Each step: the metres the drone came closer to the target (3-D distance), minus
    ``effort_weight`` times the mean of ``(2 TF_i / TF_max - 1)^2`` (zero at hover with
    ``twr=2``); plus ``success_reward`` on reaching the target; minus ``crash_penalty`` on a
    crash (building, ground after take-off, out of bounds). Defaults: see Arguments.

    ## Starting State

    At rest on the ground at the scenario's start, level, yaw 0. The ground holds the drone
    until the vertical thrust exceeds its weight. With ``scenario="random"`` each reset builds a
    new procedural city from the reset seed (``Scenario.random(seed)``).

    ## Episode End

    Terminated: the target is reached (within ``success_radius``; ``info["is_success"]``),
    the drone's 0.35 m ball touches a building (``info["collision"] == "building K"``, K its index
    in ``scenario.buildings``), it touches the ground after rising above 0.2 m
    (``"ground"``), or it leaves the bounds (``"out_of_bounds"``). Truncated: the time limit,
    ``max_episode_s``, ``max_episode_steps`` (agent steps), or by default ``1.5 * straight line /
    (1 m/s) + cruise altitude / (0.5 m/s) + 60 s``, long enough for the paper's baseline at 1 m/s.
    ``env.spec.max_episode_steps`` is that limit in agent steps. Given to ``gym.make``,
    ``max_episode_steps`` is gymnasium's own: its ``TimeLimit`` wrapper truncates at that step
    unless the env's own limit comes first; given to ``make_vec``, the SB3 VecEnv or
    ``DroneBuildingsEnv`` itself, it is the env's limit.

    ``info``: ``distance`` (m to the target), ``is_success``, ``collision`` (``None`` or what was
    hit), ``path_length`` (flown, m), ``energy`` (rotor energy, J, from the power
    ``d * sum w_i^3``), ``time`` (s); and, for evaluation only, the true state the observation
    may hide under noise: ``true_position`` (m) and ``true_velocity`` (m/s), float64 arrays
    (docs/evaluation.md). The vector envs' infos do not carry them.

    ## Rendering

    ``render_mode="rgb_array"``: ``render()`` returns an (H, W, 3) uint8 picture in
    ``render_view``: ``"top"`` (default: the map from above, 800 px wide, with the trail, the
    lidar rays, a scale bar, time, altitude and speed), ``"chase"`` or ``"orbit"`` (3-D views,
    640 x 480, drawn by the core's rasterizer); ``"human"`` shows the same in a matplotlib
    window. ``render_frame(view)`` draws any view. ``metadata["render_fps"]`` is ``control_hz``,
    so one frame per step plays in real time (docs/rendering.md).

    ## Arguments

    Every argument, its default and what it allows come from the core's one table
    (``drone_buildings.config.ARGUMENTS``, ``src/env/arguments.rs``); an unknown or invalid one
    raises ``ConfigError`` (a ``ValueError``) naming it, its value and what is allowed. The
    realism options are each off by default (the default env is the paper's model exactly);
    all their random draws come from the reset seed.

    {arguments}

    Seeding: ``reset(seed=s)`` makes the episode a pure function of ``s`` and the actions, bit for
    bit, in any process.

    ## Version History

    - v0: initial version (realism options added, off by default).
    """

    metadata = {
        "render_modes": list(config.BY_NAME["render_mode"]["choices"]),
        "render_fps": config.DEFAULTS["control_hz"],
    }

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        # the signature is the table's (__signature__ below); the core converts and checks
        # every argument, and refuses an unknown one
        kwargs = config.bind(args, kwargs)
        scen = kwargs.get("scenario")
        if isinstance(scen, (list, tuple)):
            # a list of scenarios: each reset flies one entry, drawn from the reset seed (the
            # batch's list puts env i on entry i % len instead); one core per entry
            self._cores = _cores_for(list(scen), kwargs)
        else:
            self._cores = [CoreEnv(**kwargs)]
        self._core = self._cores[0]
        self._mix_rng = np.random.default_rng(0)
        self._init_kwargs = kwargs
        self.render_mode = self._core.render_mode
        self.render_view = self._core.render_view
        self.action_space = spaces.Box(-1.0, 1.0, (self._core.action_len,), np.float32)
        low, high = self._core.observation_bounds()
        self.observation_space = observation_space(spaces.Box(low, high, dtype=np.float32), self._core.depth_shape)
        self._depth = self._core.depth_shape is not None
        self.metadata = {**self.metadata, "render_fps": self._core.control_hz}
        self._trail: list[np.ndarray] | None = [] if self.render_mode is not None else None
        self._planned_path: np.ndarray | None = None
        self._renderer: Any = None
        self._pictures: dict[str, Any] | None = None
        # the last observation, for the picture's lidar rays
        self._last_obs: np.ndarray | None = None

    @property
    def spec(self) -> EnvSpec | None:
        """The env's spec (``gym.make`` sets it). Its ``max_episode_steps`` is the time limit
        in agent steps at the control rate (``CoreEnv.max_episode_steps``), so that wrappers
        such as ``TimeAwareObservation`` accept the env; a ``TimeLimit`` made from it ends an
        episode at the step the env itself does."""
        return self.__dict__.get("_spec")

    @spec.setter
    def spec(self, value: EnvSpec | None) -> None:
        if value is not None and value.max_episode_steps is None:
            value = copy.copy(value)
            value.max_episode_steps = max(int(c.max_episode_steps) for c in self._cores)
        self.__dict__["_spec"] = value

    @property
    def core(self) -> CoreEnv:
        """The Rust environment."""
        return self._core

    @property
    def scenario(self) -> Scenario:
        """The scenario of the current episode."""
        return self._core.scenario

    @property
    def dt(self) -> float:
        """Agent step, s."""
        return self._core.dt

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        # validates the seed and the options (start, target_distance) first: ConfigError
        if len(self._cores) > 1:
            if seed is not None:
                if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
                    raise ConfigError(f"seed = {seed!r}; allowed: None or an integer >= 0")
                self._mix_rng = np.random.default_rng([int(seed), 0x5CE7])
            core = self._cores[int(self._mix_rng.integers(len(self._cores)))]
            obs, info = core.reset(seed, options)
            self._core = core
        else:
            obs, info = self._core.reset(seed, options)
        if self._depth:
            obs = {"state": obs, "depth": self._core.depth()}
        super().reset(seed=seed)
        if self._trail is not None:
            self._trail = [self._core.state()[:3].copy()]
            self._last_obs = obs["state"] if self._depth else obs  # the vector (its ranges)
        self._planned_path = None
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: np.ndarray) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        out = self._core.step(action)
        if self._depth:
            out = ({"state": out[0], "depth": self._core.depth()}, *out[1:])
        if self._trail is not None:
            self._trail.append(self._core.state()[:3].copy())
            self._last_obs = out[0]["state"] if self._depth else out[0]
            if self.render_mode == "human":
                self.render()
        return out

    def set_task(self, **task: Any) -> None:
        """Sets ``start`` and / or ``target_distance`` for every later episode (what a
        curriculum turns; ``reset(options=...)`` sets them for one episode). A bad value raises
        ``ConfigError`` and changes nothing."""
        before = [c.task() for c in self._cores]
        try:
            for c in self._cores:
                c.set_task(**task)
        except Exception:
            for c, t in zip(self._cores, before):
                c.set_task(**t)
            raise

    @property
    def task(self) -> dict[str, Any]:
        """The ``start`` and ``target_distance`` of later episodes."""
        return self._core.task()

    def set_planned_path(self, waypoints: np.ndarray | None) -> None:
        """A planned path ((M, 2) or (M, 3) array, m) to draw in the picture."""
        self._planned_path = None if waypoints is None else np.asarray(waypoints, dtype=np.float64)

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        from drone_buildings.render import Picture

        if self.render_mode == "rgb_array":
            return self.render_frame()
        if self._renderer is None:
            self._renderer = Picture(self.render_mode, self.__dict__.get("render_view", "top"))
        state = self._core.state()
        return self._renderer.render(
            self._core.scenario,
            state,
            self._trail,
            self._planned_path,
            self.metadata["render_fps"],
            rays=self._rays(state),
            time=self._core.steps * self._core.dt,
            segments=self._frustum(state),
        )

    def render_frame(self, view: str | None = None) -> np.ndarray:
        """The current picture in ``view`` (``"top"``, ``"chase"`` or ``"orbit"``; default: the
        env's ``render_view``) as an (H, W, 3) uint8 array, whatever the ``render_mode`` (the
        trail is kept only with a ``render_mode``): what ``render()`` returns for
        ``"rgb_array"``, and how ``drone-buildings fly --video`` draws another view. An unknown
        view raises ``ConfigError``."""
        from drone_buildings.render import Picture

        # (an env pickled before render_view existed has neither it nor _pictures)
        view = self.__dict__.get("render_view", "top") if view is None else view
        if self.__dict__.get("_pictures") is None:
            self._pictures = {}
        assert self._pictures is not None
        if view not in self._pictures:
            self._pictures[view] = Picture("rgb_array", view)
        state = self._core.state()
        frame = self._pictures[view].render(
            self._core.scenario,
            state,
            self._trail,
            self._planned_path,
            self.metadata["render_fps"],
            rays=self._rays(state),
            time=self._core.steps * self._core.dt,
            segments=self._frustum(state),
        )
        assert frame is not None
        return frame

    def _frustum(self, state: np.ndarray) -> np.ndarray | None:
        """The depth camera's frustum as segments for the 3-D views, or ``None`` without one."""
        from drone_buildings.render import camera_frustum

        cam = self.__dict__.get("_init_kwargs", {}).get("depth_camera")
        if not cam:
            return None
        return camera_frustum(state, dict(cam), self._core.lidar_range)

    def _rays(self, state: np.ndarray) -> np.ndarray | None:
        """The lidar rays' end points from the last observation's ranges (as observed: with
        their noise, if any), or ``None`` without rays."""
        from drone_buildings.render import ray_ends

        ranges = self._core.observation_layout().get("ranges")
        last = self.__dict__.get("_last_obs")
        if last is None or ranges is None or ranges["stop"] <= ranges["start"]:
            return None
        return ray_ends(state[:3], float(state[8]), last[ranges["start"] : ranges["stop"]], self._core.lidar_range)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        self._pictures = None

    # Copies. ``copy.deepcopy`` and ``pickle`` both give an exact copy: the same configuration
    # and the same point of the same episode, so the copy steps bit for bit as the original
    # would (what SubprocVecEnv, multiprocessing and checkpoints need). pickle carries the Rust
    # env as its snapshot bytes (``CoreEnv.snapshot``, versioned and checked when read back);
    # deepcopy clones it and shares the collision world. The window of render_mode="human" is
    # not copied: a copy opens its own when it first renders.

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None
        state["_pictures"] = None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        # (an env pickled before scenario lists existed has one core and no draw)
        self.__dict__.setdefault("_cores", [self._core])
        self.__dict__.setdefault("_mix_rng", np.random.default_rng(0))

    def __deepcopy__(self, memo: dict[int, Any]) -> DroneBuildingsEnv:
        new = self.__class__.__new__(self.__class__)
        memo[id(self)] = new
        for k, v in self.__dict__.items():
            if k == "_cores":
                new._cores = [c.clone() for c in v]
                new._core = new._cores[self._cores.index(self._core)]
            elif k == "_core":
                continue
            elif k in ("_renderer", "_pictures"):
                new.__dict__[k] = None
            else:
                new.__dict__[k] = copy.deepcopy(v, memo)
        return new


DroneBuildingsEnv.__init__.__signature__ = config.signature(  # type: ignore[attr-defined]
    inspect.Parameter("self", inspect.Parameter.POSITIONAL_OR_KEYWORD)
)
DroneBuildingsEnv.__doc__ = (
    (DroneBuildingsEnv.__doc__ or "")
    .replace("{arguments}", config.arguments_doc().replace("\n", "\n    "))
    .replace(
        "{observation_table}", observation_table(CoreEnv(lidar_rays=1).observation_layout()).replace("\n", "\n    ")
    )
)


def _cores_for(scenarios: list[Any], kwargs: dict[str, Any]) -> list[CoreEnv]:
    """One core per entry of a scenario list, each with the same other arguments (the ``city``
    parameters go to the ``"random"`` entries); the entries must give the same spaces."""
    if not scenarios:
        raise ConfigError("scenario: an empty list; allowed: a scenario or a list of 1 or more scenarios")
    is_random = [isinstance(v, str) and v == "random" for v in scenarios]
    if kwargs.get("city") is not None and not any(is_random):
        raise ConfigError('city needs a "random" entry in the scenario list; allowed otherwise: None')
    for k, item in enumerate(scenarios):
        if isinstance(item, (list, tuple)):
            raise ConfigError(
                f"scenario[{k}] is a list: gym.make's list already draws one entry per reset; "
                "allowed: scenarios (a pool, a list inside the list, is for make_vec's batch)"
            )
    cores = []
    for item, rnd in zip(scenarios, is_random):
        kw = {**kwargs, "scenario": item}
        if not rnd:
            kw.pop("city", None)
        cores.append(CoreEnv(**kw))
    return cores
