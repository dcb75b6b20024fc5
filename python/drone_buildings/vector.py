"""``DroneBuildings-v0`` batched in Rust: a ``gymnasium.vector.VectorEnv`` over the core's
``CoreVecEnv``. ``gymnasium.make_vec("DroneBuildings-v0", num_envs=N,
vectorization_mode="vector_entry_point", **env_kwargs)`` returns it.

Keyword arguments are those of ``DroneBuildings-v0`` (the core's one table,
``drone_buildings.config``), ``max_episode_steps`` (the time limit in agent steps; ``None``: the
env's own) and ``render_mode`` included: the batch renders env 0 (``render()`` returns env 0's
picture in its ``render_view``, as a single env's); an unknown argument raises ``ConfigError``.

Environment ``i`` reset with seed ``s`` is bit-identical, step for step, to a single
``DroneBuildings-v0`` reset with seed ``s + i``, across autoresets (next-step autoreset, as
Gymnasium's own vector envs do: the step after an episode ends resets that env, ignores its
action, and reports reward 0, not terminated, not truncated).
"""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from drone_buildings import config
from drone_buildings._core import ConfigError, CoreVecEnv
from drone_buildings.env import observation_space

_COLLISION = np.array([None, "building", "ground", "out_of_bounds"], dtype=object)


def make_core(num_envs: int, autoreset: str = "next_step", num_threads: int = 0, **env_kwargs: Any) -> CoreVecEnv:
    """A ``CoreVecEnv`` from the keyword arguments of ``DroneBuildings-v0``; the core checks
    every one."""
    if not isinstance(num_envs, (int, np.integer)) or isinstance(num_envs, bool):
        raise ConfigError(f"num_envs must be an int >= 1, got {num_envs!r}")
    if "autoreset" in env_kwargs:
        raise ConfigError(
            f"autoreset is fixed by the wrapper ({autoreset!r}); got autoreset={env_kwargs['autoreset']!r}"
        )
    return CoreVecEnv(int(num_envs), autoreset=autoreset, num_threads=num_threads, **env_kwargs)


class Env0Picture:
    """The top-down picture of env 0 of a batch, with its trail (``render_mode`` of the
    batched envs)."""

    def __init__(self, core: CoreVecEnv, mode: str) -> None:
        self._mode = mode
        self._view = core.render_view  # kept here: a batch read back from a snapshot has "top"
        layout = core.observation_layout().get("position")
        self._core = core
        # the egocentric observation has no position: no trail then
        self._position = slice(layout["start"], layout["stop"]) if layout is not None else None
        self._trail: list[np.ndarray] = []
        self._renderer: Any = None
        self._steps = 0
        ranges = core.observation_layout().get("ranges")
        self._ranges = slice(ranges["start"], ranges["stop"]) if ranges is not None else None
        self._ranges_obs: np.ndarray | None = None

    def record(self, obs: np.ndarray, restarted: bool) -> None:
        """Adds env 0's position from a batch of observations (a new trail if it restarted)."""
        self._steps = 0 if restarted else self._steps + 1
        if self._ranges is not None:
            self._ranges_obs = obs[0, self._ranges].copy()
        if self._position is None:
            return
        p = obs[0, self._position].astype(np.float64)
        self._trail = [p] if restarted else [*self._trail, p]

    def render(self) -> np.ndarray | None:
        from drone_buildings.render import Picture, ray_ends

        if self._renderer is None:
            self._renderer = Picture(self._mode, self._view)
        state = self._core.state(0)
        rays = ray_ends(state[:3], float(state[8]), self._ranges_obs, self._core.lidar_range)
        return self._renderer.render(
            self._core.scenario(0),
            state,
            self._trail,
            None,
            self._core.control_hz,
            rays=rays,
            time=self._steps * (1.0 / self._core.control_hz),
        )

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def collision_names(kind: np.ndarray, building: np.ndarray) -> np.ndarray:
    """Object array of ``None`` / ``"building K"`` / ``"ground"`` / ``"out_of_bounds"`` /
    ``"drone K"`` (a fleet's kind 4, ``building`` then the drone's index)."""
    hit = np.flatnonzero(kind)
    names = np.full(len(kind), None, dtype=object)
    for i in hit:
        if kind[i] == 1:
            names[i] = f"building {building[i]}"
        elif kind[i] == 4:
            names[i] = f"drone {building[i]}"
        else:
            names[i] = _COLLISION[kind[i]]
    return names


class DroneBuildingsVectorEnv(VectorEnv):
    """``num_envs`` DroneBuildings environments stepped together in Rust, without the GIL,
    over ``num_threads`` threads (0: one per core). Keyword arguments are those of
    ``DroneBuildings-v0``. ``infos`` holds, per env, ``distance``, ``is_success``, ``collision``,
    ``path_length``, ``energy`` and ``time``, each with its ``_key`` mask."""

    metadata = {
        "autoreset_mode": AutoresetMode.NEXT_STEP,
        "render_modes": list(config.BY_NAME["render_mode"]["choices"]),
    }

    def __init__(self, num_envs: int, *args: Any, num_threads: int = 0, **env_kwargs: Any):
        self._core = make_core(num_envs, "next_step", num_threads, **config.bind(args, env_kwargs))
        self.num_envs = self._core.num_envs
        low, high = self._core.observation_bounds()
        self.single_observation_space = observation_space(
            spaces.Box(low, high, dtype=np.float32), self._core.depth_shape
        )
        self._depth = self._core.depth_shape is not None
        self.single_action_space = spaces.Box(-1.0, 1.0, (self._core.action_len,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = self._core.render_mode
        self.metadata = {**self.metadata, "render_fps": self._core.control_hz}
        self._mask = np.ones(self.num_envs, dtype=bool)
        self._mask.setflags(write=False)  # shared by every info key of every step
        self._no_collision = np.full(self.num_envs, None, dtype=object)
        self._no_collision.setflags(write=False)  # shared by the steps where nothing was hit
        self._picture = Env0Picture(self._core, self.render_mode) if self.render_mode is not None else None

    @property
    def core(self) -> CoreVecEnv:
        return self._core

    def reset(self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None):
        if isinstance(seed, (list, tuple)):
            if len(seed) != self.num_envs or any(s != seed[0] + i for i, s in enumerate(seed)):
                raise ConfigError("a list of seeds must be [s, s + 1, ..., s + num_envs - 1]; pass an int s instead")
            seed = seed[0]
        if seed is not None:
            self._np_random_seed = seed
        if options is not None:
            # the batch's task is one for every env: options set it for this and later episodes
            self._core.set_task(**options) if isinstance(options, dict) else self._core.set_task(options=options)
        obs = self._core.reset(seed)
        if self._picture is not None:
            self._picture.record(obs, restarted=True)
        if self._depth:
            obs = {"state": obs, "depth": self._core.depth_images()}
            if self.render_mode == "human":
                self.render()
        return obs, self._infos(reset=True)

    def step(self, actions: Any):
        # one call: the step and its infos (those of _infos), built in Rust
        out = self._core.step_vector(actions, self._mask, self._no_collision)
        if self._picture is not None:
            self._picture.record(out[0], restarted=bool(self._core.infos()["was_reset"][0]))
            if self.render_mode == "human":
                self.render()
        if self._depth:
            out = ({"state": out[0], "depth": self._core.depth_images()}, *out[1:])
        return out

    def set_task(self, **task: Any) -> None:
        """Sets ``start`` and / or ``target_distance`` for every env's later episodes
        (autoresets included); a bad value raises ``ConfigError`` and changes nothing."""
        self._core.set_task(**task)

    def render(self) -> np.ndarray | None:
        """Env 0's top-down picture (``render_mode="rgb_array"``), or shown in a window
        (``"human"``); ``None`` without a ``render_mode``."""
        if self._picture is None:
            return None
        return self._picture.render()

    def _infos(self, reset: bool = False) -> dict[str, Any]:
        """``distance``, ``is_success``, ``path_length``, ``energy``, ``time`` and ``collision``
        (``None`` or what was hit, as ``collision_names``), each with the all-true ``_key`` mask."""
        return self._core.vector_infos(self._mask, self._no_collision)

    def __setstate__(self, state: dict[str, Any]) -> None:
        # pickle carries the batch as its snapshot bytes (CoreVecEnv.snapshot); numpy does not
        # keep the shared masks read-only across it
        self.__dict__.update(state)
        self._mask.setflags(write=False)
        self._no_collision.setflags(write=False)

    def close_extras(self, **kwargs: Any) -> None:
        # getattr: a constructor that raised (a bad argument) never set it, and close still runs
        picture = getattr(self, "_picture", None)
        if picture is not None:
            picture.close()


DroneBuildingsVectorEnv.__init__.__signature__ = config.signature(  # type: ignore[attr-defined]
    inspect.Parameter("self", inspect.Parameter.POSITIONAL_OR_KEYWORD),
    inspect.Parameter("num_envs", inspect.Parameter.POSITIONAL_OR_KEYWORD, annotation="int"),
    inspect.Parameter("num_threads", inspect.Parameter.KEYWORD_ONLY, default=0, annotation="int"),
    kind=inspect.Parameter.KEYWORD_ONLY,
)
