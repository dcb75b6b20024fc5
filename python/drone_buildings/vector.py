"""``DroneBuildings-v0`` batched in Rust: a ``gymnasium.vector.VectorEnv`` over the core's
``CoreVecEnv``. ``gymnasium.make_vec("DroneBuildings-v0", num_envs=N,
vectorization_mode="vector_entry_point", **env_kwargs)`` returns it.

Environment ``i`` reset with seed ``s`` is bit-identical, step for step, to a single
``DroneBuildings-v0`` reset with seed ``s + i``, across autoresets (next-step autoreset, as
Gymnasium's own vector envs do: the step after an episode ends resets that env, ignores its
action, and reports reward 0, not terminated, not truncated).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from drone_buildings._core import ConfigError, CoreVecEnv
from drone_buildings.env import REALISM_KEYS, realism_options, resolve_scenario

_COLLISION = np.array([None, "building", "ground", "out_of_bounds"], dtype=object)


def make_core(num_envs: int, scenario: Any = "case1", autoreset: str = "next_step", num_threads: int = 0,
              render_mode: str | None = None, **env_kwargs: Any) -> CoreVecEnv:
    """A ``CoreVecEnv`` from the same keyword arguments as ``DroneBuildings-v0``."""
    if render_mode is not None:
        raise ConfigError("the batched env does not render; use gymnasium.make for render_mode")
    if not isinstance(num_envs, (int, np.integer)) or isinstance(num_envs, bool):
        raise ConfigError(f"num_envs must be an int >= 1, got {num_envs!r}")
    fixed = resolve_scenario(scenario)
    realism = realism_options(**{k: env_kwargs.pop(k) for k in REALISM_KEYS if k in env_kwargs})
    try:
        return CoreVecEnv(int(num_envs), fixed, random_city=fixed is None, autoreset=autoreset,
                          num_threads=num_threads, realism=realism, **env_kwargs)
    except OverflowError as e:  # an int beyond 64 bits: out of range like any other
        raise ConfigError("; ".join([str(e), *getattr(e, "__notes__", []), "see the allowed ranges in help(DroneBuildingsEnv)"])) from None


def collision_names(kind: np.ndarray, building: np.ndarray) -> np.ndarray:
    """Object array of ``None`` / ``"building K"`` / ``"ground"`` / ``"out_of_bounds"``."""
    hit = np.flatnonzero(kind)
    names = np.full(len(kind), None, dtype=object)
    for i in hit:
        names[i] = f"building {building[i]}" if kind[i] == 1 else _COLLISION[kind[i]]
    return names


class DroneBuildingsVectorEnv(VectorEnv):
    """``num_envs`` DroneBuildings environments stepped together in Rust, without the GIL,
    over ``num_threads`` threads (0: one per core). Keyword arguments are those of
    ``DroneBuildings-v0``. ``infos`` holds, per env, ``distance``, ``is_success``, ``collision``,
    ``path_length``, ``energy`` and ``time``, each with its ``_key`` mask."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int, scenario: Any = "case1", num_threads: int = 0, **env_kwargs: Any):
        self._core = make_core(num_envs, scenario, "next_step", num_threads, **env_kwargs)
        self.num_envs = self._core.num_envs
        low, high = self._core.observation_bounds()
        self.single_observation_space = spaces.Box(low, high, dtype=np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, (self._core.action_len,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None
        self.metadata = {**self.metadata, "render_fps": self._core.control_hz}
        self._mask = np.ones(self.num_envs, dtype=bool)
        self._mask.setflags(write=False)  # shared by every info key of every step
        self._no_collision = np.full(self.num_envs, None, dtype=object)
        self._no_collision.setflags(write=False)  # shared by the steps where nothing was hit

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
        obs = self._core.reset(seed)
        return obs, self._infos(reset=True)

    def step(self, actions: Any):
        # one call: the step and its infos (those of _infos), built in Rust
        return self._core.step_vector(actions, self._mask, self._no_collision)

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
        pass
