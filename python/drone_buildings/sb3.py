"""stable-baselines3 on the Rust batch: ``make_vec_env(n_envs=N, **env_kwargs)`` returns a
``stable_baselines3.common.vec_env.VecEnv`` whose transitions equal SB3's ``DummyVecEnv`` over
N single ``DroneBuildings-v0`` envs: same-step reset, ``info["terminal_observation"]`` and
``info["TimeLimit.truncated"]`` on the step an episode ends, ``seed(s)`` seeding env ``i``
with ``s + i`` at the next reset.

Keyword arguments are those of ``DroneBuildings-v0`` (the core's one table,
``drone_buildings.config``), ``max_episode_steps`` included; an unknown one raises
``ConfigError``. With ``render_mode="rgb_array"`` (or ``"human"``) it draws env 0's picture
(in its ``render_view``), as ``make_vec``'s VectorEnv does: ``get_images()`` gives that one picture (so
``render()`` and SB3's ``VecVideoRecorder`` show env 0), and ``metadata["render_fps"]`` is the
control rate, so a recorded video plays in real time.

Needs the ``[sb3]`` extra (``pip install "drone-buildings[sb3]"``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

try:
    from stable_baselines3.common.vec_env import VecEnv
    from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvObs, VecEnvStepReturn
except ImportError as e:  # pragma: no cover - exercised without the extra
    raise ImportError("drone_buildings.sb3 needs stable-baselines3: pip install 'drone-buildings[sb3]'") from e

import inspect

import gymnasium as gym
from gymnasium import spaces

from drone_buildings import config
from drone_buildings._core import ConfigError
from drone_buildings.env import observation_space
from drone_buildings.vector import Env0Picture, collision_names, make_core


class DroneBuildingsVecEnv(VecEnv):
    """N DroneBuildings envs in one Rust batch, as a stable-baselines3 ``VecEnv``."""

    def __init__(self, n_envs: int, *args: Any, num_threads: int = 0, **env_kwargs: Any):
        env_kwargs = config.bind(args, env_kwargs)
        self._core = make_core(n_envs, "same_step", num_threads, **env_kwargs)
        self.render_mode = self._core.render_mode
        self._picture = None if self.render_mode is None else Env0Picture(self._core, self.render_mode)
        low, high = self._core.observation_bounds()
        obs_space = observation_space(spaces.Box(low, high, dtype=np.float32), self._core.depth_shape)
        self._depth = self._core.depth_shape is not None
        act_space = spaces.Box(-1.0, 1.0, (self._core.action_len,), np.float32)
        super().__init__(self._core.num_envs, obs_space, act_space)
        self.metadata = {"render_modes": ["human", "rgb_array"], "render_fps": self._core.control_hz}
        self._actions: np.ndarray | None = None
        self._seed: int | None = None
        self._env_kwargs = env_kwargs

    @property
    def core(self):
        return self._core

    def seed(self, seed: int | None = None) -> Sequence[None | int]:
        self._seed = seed
        return [None if seed is None else seed + i for i in range(self.num_envs)]

    def reset(self) -> VecEnvObs:
        obs = self._core.reset(self._seed)
        self._seed = None
        if self._picture is not None:
            self._picture.record(obs, restarted=True)
        self.reset_infos = [{} for _ in range(self.num_envs)]
        if self._core.draws_realism:
            # each env's realism drawn for this episode, as a single env's reset info has it
            self.reset_infos = [{"realism": r} for r in self._core.realism()]
        if self._depth:
            return {"state": obs, "depth": self._core.depth_images()}
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise ConfigError("step_wait() called without step_async(actions)")
        obs, rewards, terminated, truncated = self._core.step(self._actions)
        self._actions = None
        dones = terminated | truncated
        if self._picture is not None:
            self._picture.record(obs, restarted=bool(dones[0]))
        raw = self._core.infos()
        distance, success = raw["distance"], raw["is_success"]
        infos: list[dict[str, Any]] = [{"distance": float(d)} for d in distance]
        ended = np.flatnonzero(dones)
        if len(ended):
            final = self._core.final_observations()
            final_depth = self._core.final_depth_images() if self._depth else None
            names = collision_names(raw["collision_kind"], raw["collision_building"])
            for i in ended:
                info = infos[i]
                info.update(
                    is_success=bool(success[i]),
                    collision=names[i],
                    path_length=float(raw["path_length"][i]),
                    energy=float(raw["energy"][i]),
                    time=float(raw["time"][i]),
                )
                if "stalled" in raw:
                    info["stalled"] = bool(raw["stalled"][i])
                info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
                info["terminal_observation"] = (
                    final[i].copy()
                    if final_depth is None
                    else {"state": final[i].copy(), "depth": final_depth[i].copy()}
                )
        if self._depth:
            return {"state": obs, "depth": self._core.depth_images()}, rewards.astype(np.float32), dones, infos
        return obs, rewards.astype(np.float32), dones, infos

    def set_task(self, **task: Any) -> None:
        """Sets ``start`` and / or ``target_distance`` for every env's later episodes
        (autoresets included; what ``drone_buildings.curriculum`` turns); a bad value raises
        ``ConfigError`` and changes nothing."""
        self._core.set_task(**task)

    def close(self) -> None:
        if self._picture is not None:
            self._picture.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        idx = self._get_indices(indices)
        if attr_name == "render_mode":
            return [self.render_mode for _ in idx]
        if attr_name == "scenario":
            return [self._core.scenario(i) for i in idx]
        raise AttributeError(f"DroneBuildingsVecEnv has no per-env attribute {attr_name!r}")

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        raise AttributeError("the Rust batch has no settable per-env attributes")

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
    ) -> list[Any]:
        if method_name == "render" and self._picture is not None:  # SB3's render() in "human" mode
            return [self._picture.render()]
        if method_name == "set_task":  # one task for the whole batch
            self.set_task(*method_args, **method_kwargs)
            return [None for _ in self._get_indices(indices)]
        raise AttributeError(f"the Rust batch has no per-env method {method_name!r}")

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        """Env 0's picture (one image: SB3 tiles what it gets), or ``[None]`` without a
        ``render_mode``."""
        return [None if self._picture is None else self._picture.render()]


def make_vec_env(n_envs: int = 1, *args: Any, num_threads: int = 0, **env_kwargs: Any) -> DroneBuildingsVecEnv:
    """A stable-baselines3 ``VecEnv`` of ``n_envs`` DroneBuildings envs batched in Rust; the
    keyword arguments are ``DroneBuildings-v0``'s (see the module's docstring)."""
    return DroneBuildingsVecEnv(n_envs, *args, num_threads=num_threads, **env_kwargs)


_SELF = inspect.Parameter("self", inspect.Parameter.POSITIONAL_OR_KEYWORD)
_THREADS = inspect.Parameter("num_threads", inspect.Parameter.KEYWORD_ONLY, default=0, annotation="int")
DroneBuildingsVecEnv.__init__.__signature__ = config.signature(  # type: ignore[attr-defined]
    _SELF,
    inspect.Parameter("n_envs", inspect.Parameter.POSITIONAL_OR_KEYWORD, annotation="int"),
    _THREADS,
    kind=inspect.Parameter.KEYWORD_ONLY,
)
make_vec_env.__signature__ = config.signature(  # type: ignore[attr-defined]
    inspect.Parameter("n_envs", inspect.Parameter.POSITIONAL_OR_KEYWORD, default=1, annotation="int"),
    _THREADS,
    kind=inspect.Parameter.KEYWORD_ONLY,
)
