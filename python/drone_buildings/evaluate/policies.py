"""The policies the harness knows, as spec strings or objects:

- ``random``: uniform actions, drawn from the env's seeded ``np_random``.
- ``hover``: zero actions (hover thrust for ``rotor`` actions, zero velocity for ``velocity``).
- ``sb3:<algo>:<path.zip>``: a stable-baselines3 model (``ppo``, ``sac``, ``td3``, ``a2c``, or
  sb3-contrib's ``recurrentppo``),
  acting deterministically. A sidecar ``<path>.env.json`` (written by ``examples/train_sb3.py``)
  gives the env kwargs the model was trained with.
- ``planner-pid:<algorithm>[:key=value,...]``: ``drone_buildings.baselines.PlannerPidPolicy``
  (the paper's planner with the PID controller), seeded with the episode seed.
- ``planner-pid-sensed:<algorithm>[:key=value,...]``: the same with ``knowledge="sensed"``: it
  starts knowing no building and replans on what its lidar has seen (docs/sensed.md).
- any object with SB3's ``predict(obs, state=None, episode_start=None, deterministic=True)``;
  ``reset(env)`` is called after each ``env.reset()`` if it exists, ``tracking_error()`` after the
  episode, and an ``env_kwargs`` attribute is merged over the run's env kwargs.

Spec strings are checked in the main process (``parse_policies``) and rebuilt in each worker
(``build_policy``); objects are pickled to the workers, or fly in the main process if they do not
pickle.
"""

from __future__ import annotations

import dataclasses
import json
import pickle
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from drone_buildings._core import ConfigError, DroneBuildingsError, Scenario

SB3_ALGOS = ("ppo", "sac", "td3", "a2c", "recurrentppo")
SIMPLE_POLICIES = ("random", "hover")


class RandomPolicy:
    """Uniform random actions, drawn from the env's ``np_random`` (seeded by ``reset(seed)``)."""

    def __init__(self) -> None:
        self._env: Any = None

    def reset(self, env: Any) -> None:
        self._env = env.unwrapped

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        space = self._env.action_space
        a = self._env.np_random.uniform(space.low, space.high).astype(space.dtype)
        return a, state


class HoverPolicy:
    """Zero actions: hover thrust for ``rotor`` actions (TWR 2), zero velocity for ``velocity``."""

    def __init__(self) -> None:
        self._shape: tuple[int, ...] = (4,)

    def reset(self, env: Any) -> None:
        self._shape = env.action_space.shape

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.zeros(self._shape, np.float32), state


class SB3Policy:
    """A stable-baselines3 model from a ``.zip`` file, loaded lazily (once per process) by
    ``drone_buildings.checkpoints.load_sb3``: the spaces from the env its sidecar makes, nothing
    unpickled (so a checkpoint saved under numpy 2 loads under numpy 1.x)."""

    def __init__(self, algo: str, path: str) -> None:
        from drone_buildings.checkpoints import read_sidecar

        self.algo = algo.lower()
        self.path = path
        self.env_kwargs: dict[str, Any] = read_sidecar(path)
        self._model: Any = None

    def load(self, env: Any = None) -> Any:
        """The model (``env``: one whose spaces to use; by default the sidecar's env)."""
        if self._model is None:
            from drone_buildings.checkpoints import load_sb3

            self._model = load_sb3(self.path, algo=self.algo, env_kwargs=self.env_kwargs, env=env)
        return self._model

    def __getstate__(self) -> dict[str, Any]:
        return {**self.__dict__, "_model": None}

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return self.load().predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)


@dataclasses.dataclass
class PolicySpec:
    """A policy as the harness holds it: a name, env kwargs it needs, and how to build it
    (a spec string, rebuilt in each worker, or a pickled / in-process object)."""

    name: str
    spec: str | None
    obj: Any = None
    env_kwargs: dict[str, Any] = dataclasses.field(default_factory=dict)
    picklable: bool = True


def _parse_kv(text: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for part in filter(None, text.split(",")):
        if "=" not in part:
            raise ConfigError(f"expected key=value in policy options; got {part!r}")
        k, v = part.split("=", 1)
        try:
            out[k.strip()] = json.loads(v.lower() if v.lower() in ("true", "false") else v)
        except json.JSONDecodeError:
            out[k.strip()] = v
    return out


def _planner_pid_parts(spec: str) -> tuple[str, dict[str, Any]]:
    parts = spec.split(":", 2)
    if len(parts) < 2 or not parts[1]:
        raise ConfigError(f"policy spec {spec!r}: expected planner-pid:<algorithm>[:key=value,...]")
    return parts[1], _parse_kv(parts[2]) if len(parts) == 3 else {}


def build_policy(spec: str, seed: int = 0) -> Any:
    """The policy object for a spec string (the planner is seeded with ``seed``)."""
    if spec == "random":
        return RandomPolicy()
    if spec == "hover":
        return HoverPolicy()
    if spec.startswith("sb3:"):
        _, algo, path = spec.split(":", 2)
        return SB3Policy(algo, path)
    if spec.startswith(("planner-pid:", "planner-pid-sensed:")):
        from drone_buildings.baselines import PlannerPidPolicy

        algorithm, kw = _planner_pid_parts(spec)
        kw.setdefault("seed", seed)
        if spec.startswith("planner-pid-sensed:"):
            kw["knowledge"] = "sensed"
        return PlannerPidPolicy(algorithm=algorithm, **kw)
    raise ConfigError(f"unknown policy spec {spec!r}")


def _check_spec(spec: str) -> dict[str, Any]:
    """Validates a spec string in the main process; returns the env kwargs it needs."""
    if spec in SIMPLE_POLICIES:
        return {}
    if spec.startswith("sb3:"):
        parts = spec.split(":", 2)
        if len(parts) != 3 or parts[1].lower() not in SB3_ALGOS or not parts[2]:
            raise ConfigError(
                f"policy spec {spec!r}: expected sb3:<algo>:<path.zip> with algo one of {', '.join(SB3_ALGOS)}"
            )
        if not Path(parts[2]).is_file():
            raise ConfigError(f"policy spec {spec!r}: model file {parts[2]!r} does not exist")
        return SB3Policy(parts[1], parts[2]).env_kwargs
    if spec.startswith(("planner-pid:", "planner-pid-sensed:")):
        algorithm, kw = _planner_pid_parts(spec)
        if spec.startswith("planner-pid-sensed:"):
            kw["knowledge"] = "sensed"
        from drone_buildings.planning import ALGORITHMS

        if algorithm not in ALGORITHMS:
            raise ConfigError(
                f"policy spec {spec!r}: unknown algorithm {algorithm!r}; allowed: {', '.join(ALGORITHMS)}"
            )
        try:
            from drone_buildings.baselines import PlannerPidPolicy
        except ImportError as e:
            raise ConfigError(f"policy spec {spec!r}: drone_buildings.baselines is not available ({e})") from e
        try:
            p = PlannerPidPolicy(algorithm=algorithm, **kw)
        except TypeError as e:
            raise ConfigError(f"policy spec {spec!r}: {e}") from e
        return dict(getattr(p, "env_kwargs", {}) or {})
    raise ConfigError(
        f"unknown policy spec {spec!r}; allowed: random, hover, sb3:<{'|'.join(SB3_ALGOS)}>:<path.zip>, "
        "planner-pid:<algorithm>, or an object with predict(obs, state, episode_start, deterministic)"
    )


def parse_policies(policies: Any) -> list[PolicySpec]:
    """Policy specs / objects (a list, or a dict name -> spec or object) to ``PolicySpec`` s."""
    if isinstance(policies, (str, bytes)) or not isinstance(policies, (Mapping, Sequence)):
        policies = [policies]
    pairs: list[tuple[str | None, Any]] = (
        list(policies.items()) if isinstance(policies, Mapping) else [(None, p) for p in policies]
    )
    if not pairs:
        raise ConfigError("no policies given")
    out: list[PolicySpec] = []
    for name, p in pairs:
        if isinstance(p, str):
            out.append(PolicySpec(name or p, p, env_kwargs=_check_spec(p)))
        elif callable(getattr(p, "predict", None)):
            label = name or getattr(p, "name", None) or type(p).__name__
            try:
                pickle.dumps(p)
                picklable = True
            except Exception:
                picklable = False
            out.append(
                PolicySpec(
                    str(label), None, obj=p, env_kwargs=dict(getattr(p, "env_kwargs", {}) or {}), picklable=picklable
                )
            )
        else:
            raise ConfigError(f"a policy must be a spec string or an object with predict(); got {p!r}")
    names = [p.name for p in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ConfigError(f"policy given twice: {', '.join(dup)} (pass a dict name -> policy to name them)")
    return out


def check_compatible(p: PolicySpec, env_kwargs: dict[str, Any], scenario: Scenario) -> None:
    """Builds the env for policy ``p`` once; loads an SB3 model and compares its spaces."""
    import gymnasium as gym

    try:
        env = gym.make("DroneBuildings-v0", scenario=scenario, **env_kwargs)
    except (TypeError, DroneBuildingsError, ValueError) as e:
        raise ConfigError(f"policy {p.name!r}: the env rejects env kwargs {env_kwargs}: {e}") from e
    try:
        if p.spec and p.spec.startswith("sb3:"):
            from drone_buildings.checkpoints import CheckpointMismatch

            _, algo, path = p.spec.split(":", 2)
            try:  # the spaces the zip records and the weights' sizes against this env's
                SB3Policy(algo, path).load(env=env)
            except CheckpointMismatch as e:
                raise ConfigError(f"policy {p.name!r}: {e} (env kwargs {env_kwargs})") from e
            except Exception as e:  # not a checkpoint, a missing package, ...
                raise ConfigError(f"policy {p.name!r}: cannot load {path!r} as {algo.upper()}: {e}") from e
    finally:
        env.close()
