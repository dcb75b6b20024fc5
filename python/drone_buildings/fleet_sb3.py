"""stable-baselines3 on batches of fleets: ``make_fleet_vec_env(n_envs, n_drones=N, ...)`` is a
``VecEnv`` of ``n_envs * N`` slots, one per drone, for one policy shared by every drone (the
slots and idle drones as ``drone_buildings.fleet_vector`` describes them). A fleet resets in the
step its last drone ends (same-step autoreset, SB3's convention); a drone's ``done`` comes with
``info["terminal_observation"]`` and ``info["TimeLimit.truncated"]``; ``info["active"]`` says
whether the slot flew. Needs the ``[sb3]`` extra.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

try:
    from stable_baselines3.common.vec_env import VecEnv
    from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvObs, VecEnvStepReturn
except ImportError as e:  # pragma: no cover - exercised without the extra
    raise ImportError("drone_buildings.fleet_sb3 needs stable-baselines3: pip install 'drone-buildings[sb3]'") from e

import gymnasium as gym
from gymnasium import spaces

from drone_buildings._core import ConfigError, CoreFleetVecEnv
from drone_buildings.vector import collision_names


class FleetVecEnv(VecEnv):
    """``n_envs`` fleets in one Rust batch as a stable-baselines3 ``VecEnv``, one slot per drone."""

    def __init__(self, n_envs: int, *, num_threads: int = 0, **kwargs: Any) -> None:
        self._core = CoreFleetVecEnv(n_envs, autoreset="same_step", num_threads=num_threads, **kwargs)
        low, high = self._core.observation_bounds()
        obs_space = spaces.Box(low, high, dtype=np.float32)
        act_space = spaces.Box(-1.0, 1.0, (self._core.action_len,), np.float32)
        super().__init__(self._core.num_slots, obs_space, act_space)
        self.n_drones = self._core.n_drones
        self.render_mode = None
        self._actions: np.ndarray | None = None
        self._seed: int | None = None
        self._kwargs = kwargs

    @property
    def core(self) -> CoreFleetVecEnv:
        return self._core

    def seed(self, seed: int | None = None) -> Sequence[None | int]:
        """Fleet ``e`` is reset with ``seed + e`` at the next ``reset`` (its slots share it)."""
        self._seed = seed
        return [None if seed is None else seed + k // self.n_drones for k in range(self.num_envs)]

    def reset(self) -> VecEnvObs:
        obs = self._core.reset(self._seed)
        self._seed = None
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise ConfigError("step_wait() called without step_async(actions)")
        obs, rewards, terminated, truncated = self._core.step(self._actions)
        self._actions = None
        dones = terminated | truncated
        raw = self._core.infos()
        active = raw["active"]
        infos: list[dict[str, Any]] = [
            {"distance": float(d), "active": bool(a)} for d, a in zip(raw["distance"], active)
        ]
        ended = np.flatnonzero(dones)
        if len(ended):
            final = self._core.final_observations()
            names = collision_names(raw["collision_kind"], raw["collision_index"])
            for i in ended:
                infos[i].update(
                    is_success=bool(raw["is_success"][i]),
                    collision=names[i],
                    path_length=float(raw["path_length"][i]),
                    energy=float(raw["energy"][i]),
                    time=float(raw["time"][i]),
                    terminal_observation=final[i].copy(),
                )
                infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        pass

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        if attr_name == "render_mode":
            return [None for _ in self._get_indices(indices)]
        raise AttributeError(f"FleetVecEnv has no per-slot attribute {attr_name!r}")

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        raise AttributeError("the fleet batch has no settable per-slot attributes")

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
    ) -> list[Any]:
        raise AttributeError(f"the fleet batch has no per-slot method {method_name!r}")

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None]


def make_fleet_vec_env(n_envs: int = 1, *, num_threads: int = 0, **kwargs: Any) -> FleetVecEnv:
    """A stable-baselines3 ``VecEnv`` of ``n_envs`` fleets (``FleetVecEnv``)."""
    return FleetVecEnv(n_envs, num_threads=num_threads, **kwargs)
