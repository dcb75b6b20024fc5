"""The ``DroneBuildings-v0`` environment: a Gymnasium front over the Rust core."""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from drone_buildings._core import ConfigError, CoreEnv, Scenario



def resolve_scenario(scenario: str | Scenario) -> Scenario | None:
    """A ``Scenario`` from a built-in name, a path to a ``.toml`` file or a ``Scenario``;
    ``None`` for ``"random"`` (a new procedural city per reset)."""
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, str):
        if scenario == "random":
            return None
        if scenario.endswith(".toml"):
            return Scenario.from_toml(scenario)
        return Scenario.builtin(scenario)
    raise ConfigError(
        f"scenario must be a built-in name ({', '.join(Scenario.builtin_names())}), "
        f"'random', a path to a .toml file or a Scenario; got {scenario!r}"
    )


def _vec3(name: str, v: Any) -> list[float]:
    a = np.asarray(v, dtype=np.float64).reshape(-1)
    if a.shape == (2,):
        a = np.append(a, 0.0)
    if a.shape != (3,):
        raise ConfigError(f"{name} must be a vector (x, y) or (x, y, z) in m/s, got {v!r}")
    return [float(x) for x in a]


def _number(name: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise ConfigError(f"{name} must be a number, got {v!r}")
    return float(v)


def _options(name: str, v: Any, keys: dict[str, str], scalar: tuple[str, ...]) -> dict[str, float]:
    """``v`` as a dict of canonical keys: a number sets every key in ``scalar``; a dict maps its
    keys through ``keys`` (unknown keys are refused, naming the allowed ones)."""
    if v is None:
        return {}
    if isinstance(v, dict):
        out = {}
        for k, x in v.items():
            if k not in keys:
                raise ConfigError(f"unknown {name} key {k!r}; allowed: {', '.join(keys)}")
            out[keys[k]] = _number(f"{name}[{k!r}]", x)
        return out
    x = _number(name, v)
    return {k: x for k in scalar}


REALISM_KEYS = ("wind", "drag", "randomize", "motor_tau", "obs_noise")


def realism_options(wind: Any = None, drag: Any = None, randomize: Any = None, motor_tau: Any = None,
                    obs_noise: Any = None) -> dict[str, Any] | None:
    """The realism keyword arguments of the env as the core's option dict (``None``: all off).

    - ``wind``: a steady wind vector ``(wx, wy[, wz])`` m/s, or a dict ``{"velocity": (wx, wy, wz),
      "gust": sigma m/s, "gust_tau": s}`` (gusts: an Ornstein-Uhlenbeck process with standard
      deviation sigma on x and y, sigma / 2 on z, correlation time ``gust_tau``, default 2 s).
      Wind acts through the drag: without ``drag`` it uses 0.25 N s/m.
    - ``drag``: a translational coefficient (N s/m, force ``-k (v - wind)``), or a dict
      ``{"linear": N s/m, "angular": N m s/rad}``.
    - ``randomize``: a relative spread for every parameter (uniform in ``1 +- spread`` per
      episode), or a dict of ``mass``, ``inertia``, ``thrust``, ``drag``, ``arm``.
    - ``motor_tau``: first-order rotor lag time constant, s.
    - ``obs_noise``: a dict of Gaussian standard deviations ``position`` (m), ``velocity`` (m/s),
      ``attitude`` (rad), ``rates`` (rad/s), ``lidar`` (fraction of the range) and the
      ``lidar_dropout`` probability.
    """
    out: dict[str, Any] = {}
    if wind is not None:
        if isinstance(wind, dict):
            unknown = set(wind) - {"velocity", "gust", "gust_tau"}
            if unknown:
                raise ConfigError(f"unknown wind key(s) {sorted(unknown)}; allowed: velocity, gust, gust_tau")
            if "velocity" in wind:
                out["wind"] = _vec3("wind['velocity']", wind["velocity"])
            for k in ("gust", "gust_tau"):
                if k in wind:
                    out[k] = _number(f"wind[{k!r}]", wind[k])
        else:
            out["wind"] = _vec3("wind", wind)
    out |= _options("drag", drag, {"linear": "drag_linear", "angular": "drag_angular"}, ("drag_linear",))
    out |= _options("randomize", randomize, {k: f"randomize_{k}" for k in ("mass", "inertia", "thrust", "drag", "arm")},
                    tuple(f"randomize_{k}" for k in ("mass", "inertia", "thrust", "drag", "arm")))
    if motor_tau is not None:
        out["motor_tau"] = _number("motor_tau", motor_tau)
    if obs_noise is not None and not isinstance(obs_noise, dict):
        raise ConfigError("obs_noise must be a dict of position, velocity, attitude, rates, lidar, lidar_dropout")
    out |= _options("obs_noise", obs_noise, {k: f"noise_{k}" for k in ("position", "velocity", "attitude", "rates", "lidar")}
                    | {"lidar_dropout": "lidar_dropout"}, ())
    return out or None


class DroneBuildingsEnv(gym.Env[np.ndarray, np.ndarray]):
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

    | index | observation                                               | unit  | bounds      |
    |-------|-----------------------------------------------------------|-------|-------------|
    | 0-2   | position x, y, z (world, z up)                            | m     | +-1e6       |
    | 3-5   | target minus position                                     | m     | +-2e6       |
    | 6-8   | velocity                                                  | m/s   | +-1e3       |
    | 9-11  | roll, pitch, yaw, wrapped to [-pi, pi)                    | rad   | +-pi        |
    | 12-14 | roll, pitch, yaw rates                                    | rad/s | +-1e3       |
    | 15-   | range of ray k (at yaw + 2 pi k / n) / ``lidar_range``    | -     | [0, 1]      |

    Values are clipped into the bounds (only the rates and velocity can reach them, in a
    tumbling fall).

    ## Rewards

    Each step: the metres the drone came closer to the target (3-D distance), minus
    ``effort_weight`` (0.01) times the mean of ``(2 TF_i / TF_max - 1)^2`` (zero at hover with
    ``twr=2``); plus ``success_reward`` (100) on reaching the target; minus ``crash_penalty``
    (100) on a crash (building, ground after take-off, out of bounds).

    ## Starting State

    At rest on the ground at the scenario's start, level, yaw 0. The ground holds the drone
    until the vertical thrust exceeds its weight. With ``scenario="random"`` each reset builds a
    new procedural city from the reset seed (``Scenario.random(seed)``).

    ## Episode End

    Terminated: the target is reached (within ``success_radius``, 1 m; ``info["is_success"]``),
    the drone's 0.35 m ball touches a building (``info["collision"] == "building K"``, K its index
    in ``scenario.buildings``), it touches the ground after rising above 0.2 m
    (``"ground"``), or it leaves the bounds (``"out_of_bounds"``). Truncated: the time limit,
    ``max_episode_s`` or by default ``1.5 * straight line / (1 m/s) + cruise altitude / (0.5 m/s)
    + 60 s``, long enough for the paper's baseline at 1 m/s.

    ``info``: ``distance`` (m to the target), ``is_success``, ``collision`` (``None`` or what was
    hit), ``path_length`` (flown, m), ``energy`` (rotor energy, J, from the power
    ``d * sum w_i^3``), ``time`` (s).

    ## Arguments

    - ``scenario``: ``"case1"`` (default), ``"case2"``, ``"random"``, a path to a ``.toml`` file, or a
      ``Scenario``.
    - ``action_type``: ``"rotor"`` (default), ``"attitude"`` or ``"velocity"``.
    - ``lidar_rays``: 0 to 360 (default 16); ``lidar_range``: 0.1 to 1e4 m (default 30).
    - ``control_hz``: the agent's rate, must divide 100 (default 100).
    - ``max_episode_s``: time limit, s (default: see Episode End).
    - ``twr``: thrust-to-weight ratio (default 2).
    - ``success_radius`` (1 m), ``effort_weight`` (0.01), ``success_reward`` (100),
      ``crash_penalty`` (100).
    - Realism, each off by default (the default env is the paper's model exactly; see
      ``realism_options``): ``wind`` (steady vector, or ``{"velocity", "gust", "gust_tau"}``, acting
      through air drag), ``drag`` (N s/m, or ``{"linear", "angular"}``), ``randomize`` (relative
      spread of mass, inertia, thrust and drag coefficients, arm length, per episode),
      ``motor_tau`` (rotor lag, s), ``obs_noise`` (``{"position", "velocity", "attitude", "rates",
      "lidar", "lidar_dropout"}``). All random draws come from the reset seed.
    - ``render_mode``: ``"rgb_array"`` (a top-down picture) or ``"human"`` (the same in a window).

    Seeding: ``reset(seed=s)`` makes the episode a pure function of ``s`` and the actions, bit for
    bit, in any process.

    ## Version History

    - v0: initial version (realism options added, off by default).
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 25}

    def __init__(
        self,
        scenario: str | Scenario = "case1",
        action_type: str = "rotor",
        lidar_rays: int = 16,
        lidar_range: float = 30.0,
        control_hz: int = 100,
        max_episode_s: float | None = None,
        twr: float = 2.0,
        success_radius: float = 1.0,
        effort_weight: float = 0.01,
        success_reward: float = 100.0,
        crash_penalty: float = 100.0,
        wind: Any = None,
        drag: Any = None,
        randomize: Any = None,
        motor_tau: float | None = None,
        obs_noise: dict[str, float] | None = None,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(
                f"render_mode must be None, 'rgb_array' or 'human'; got {render_mode!r}"
            )
        self._init_kwargs = dict(
            scenario=scenario, action_type=action_type, lidar_rays=lidar_rays, lidar_range=lidar_range,
            control_hz=control_hz, max_episode_s=max_episode_s, twr=twr, success_radius=success_radius,
            effort_weight=effort_weight, success_reward=success_reward, crash_penalty=crash_penalty, wind=wind,
            drag=drag, randomize=randomize, motor_tau=motor_tau, obs_noise=obs_noise, render_mode=render_mode,
        )
        fixed = resolve_scenario(scenario)
        try:
            self._core = CoreEnv(
                fixed,
                random_city=fixed is None,
                action_type=action_type,
                lidar_rays=lidar_rays,
                lidar_range=lidar_range,
                control_hz=control_hz,
                max_episode_s=max_episode_s,
                twr=twr,
                success_radius=success_radius,
                effort_weight=effort_weight,
                success_reward=success_reward,
                crash_penalty=crash_penalty,
                realism=realism_options(wind, drag, randomize, motor_tau, obs_noise),
            )
        except OverflowError as e:  # an int beyond 64 bits: out of range like any other
            raise ConfigError("; ".join([str(e), *getattr(e, "__notes__", []), "see the allowed ranges in help(DroneBuildingsEnv)"])) from None
        self.render_mode = render_mode
        self.action_space = spaces.Box(-1.0, 1.0, (self._core.action_len,), np.float32)
        low, high = self._core.observation_bounds()
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.metadata = {**self.metadata, "render_fps": min(25, self._core.control_hz)}
        self._trail: list[np.ndarray] | None = [] if render_mode is not None else None
        self._planned_path: np.ndarray | None = None
        self._renderer: Any = None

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

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self._core.reset(seed)  # validates the seed first: ConfigError, a ValueError
        super().reset(seed=seed)
        if self._trail is not None:
            self._trail = [obs[:3].astype(np.float64)]
        self._planned_path = None
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        out = self._core.step(action)
        if self._trail is not None:
            self._trail.append(out[0][:3].astype(np.float64))
            if self.render_mode == "human":
                self.render()
        return out

    def set_planned_path(self, waypoints: np.ndarray | None) -> None:
        """A planned path ((M, 2) or (M, 3) array, m) to draw in the picture."""
        self._planned_path = None if waypoints is None else np.asarray(waypoints, dtype=np.float64)

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; pass render_mode='rgb_array' or 'human'"
            )
            return None
        from drone_buildings.render import TopDownRenderer

        if self._renderer is None or self._renderer.scenario != self._core.scenario:
            self._renderer = TopDownRenderer(self._core.scenario)
        state = self._core.state()
        frame = self._renderer.draw(
            position=state[:3],
            yaw=float(state[8]),
            trail=np.array(self._trail) if self._trail else None,
            planned=self._planned_path,
        )
        if self.render_mode == "human":
            self._renderer.show(frame, 1.0 / self.metadata["render_fps"])
            return None
        return frame

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # Copies. ``copy.deepcopy`` and ``pickle`` both give an exact copy: the same configuration
    # and the same point of the same episode, so the copy steps bit for bit as the original
    # would (what SubprocVecEnv, multiprocessing and checkpoints need). pickle carries the Rust
    # env as its snapshot bytes (``CoreEnv.snapshot``, versioned and checked when read back);
    # deepcopy clones it and shares the collision world. The window of render_mode="human" is
    # not copied: a copy opens its own when it first renders.

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    def __deepcopy__(self, memo: dict[int, Any]) -> DroneBuildingsEnv:
        import copy

        new = self.__class__.__new__(self.__class__)
        memo[id(self)] = new
        for k, v in self.__dict__.items():
            if k == "_core":
                new._core = v.clone()
            elif k == "_renderer":
                new._renderer = None
            else:
                new.__dict__[k] = copy.deepcopy(v, memo)
        return new

