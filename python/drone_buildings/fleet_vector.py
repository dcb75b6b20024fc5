"""Batches of fleets for training one shared policy: E fleets of N drones in one Rust batch, one
slot per drone (slot ``e * N + i`` is drone ``i`` of fleet ``e``), as a Gymnasium ``VectorEnv``
(``FleetVectorEnv``; stable-baselines3's ``VecEnv`` is ``drone_buildings.fleet_sb3``).

Parameter sharing the way SuperSuit's ``pettingzoo_env_to_vec_env_v1`` does it, without its
per-step copies: every drone's transition is a row. A drone that ends reports it in its row;
until its fleet resets, its slot is idle (``infos["active"]`` false): observation zero, reward
0, never done, its actions not read (SuperSuit's "black death"). A fleet resets when all its
drones have ended, here at the next step (Gymnasium's next-step autoreset: that step's actions
are not read, ``infos["was_reset"]``). Keyword arguments: ``drone_buildings.fleet``'s
(``n_drones`` or ``missions``, ``neighbours``, ``separation_weight``, ``separation_distance``)
and every ``DroneBuildings-v0`` argument but the depth camera (the PettingZoo env has it) and
``target_distance``
(docs/fleets.md).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from drone_buildings._core import ConfigError, CoreFleetVecEnv
from drone_buildings.vector import collision_names


class FleetVectorEnv(VectorEnv):
    """``num_envs`` fleets stepped in Rust without the GIL, one slot per drone (see the
    module's doc): ``num_envs`` of the VectorEnv is the number of slots."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int, *, num_threads: int = 0, **kwargs: Any) -> None:
        self._core = CoreFleetVecEnv(num_envs, autoreset="next_step", num_threads=num_threads, **kwargs)
        self.num_fleets = self._core.num_envs
        self.n_drones = self._core.n_drones
        self.num_envs = self._core.num_slots
        low, high = self._core.observation_bounds()
        self.single_observation_space = spaces.Box(low, high, dtype=np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, (self._core.action_len,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None
        self.metadata = {**self.metadata, "render_fps": self._core.control_hz}
        self._mask = np.ones(self.num_envs, dtype=bool)

    @property
    def core(self) -> CoreFleetVecEnv:
        return self._core

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Resets every fleet (fleet ``e`` with ``seed + e``). ``options`` must be ``None``."""
        if options is not None:
            raise ConfigError(f"options = {options!r}; a fleet batch takes no reset options (allowed: None)")
        if seed is not None:
            self._np_random_seed = seed
        obs = self._core.reset(seed)
        return obs, self._infos()

    def step(self, actions: Any):
        obs, rewards, terminated, truncated = self._core.step(actions)
        return obs, rewards, terminated, truncated, self._infos()

    def _infos(self) -> dict[str, Any]:
        raw = self._core.infos()
        out: dict[str, Any] = {}
        for k in ("distance", "is_success", "path_length", "energy", "time", "was_reset", "active"):
            out[k] = raw[k]
            out[f"_{k}"] = self._mask
        out["collision"] = collision_names(raw["collision_kind"], raw["collision_index"])
        out["_collision"] = self._mask
        return out
