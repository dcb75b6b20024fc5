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
- ``baseline:<kind>[:key=value,...]``: any baseline of the core's table
  (``drone_buildings.baselines.BASELINE_KINDS``: ``pid``, ``sensed``, and any added in Rust),
  flown by ``drone_buildings.baselines.CoreBaseline`` with the kind's options, seeded with the
  episode seed.
- any object with SB3's ``predict(obs, state=None, episode_start=None, deterministic=True)``;
  ``reset(env)`` is called after each ``env.reset()`` if it exists, ``reference()`` (where the
  last ``predict`` aimed the drone) after each ``predict`` if it exists, and an ``env_kwargs``
  attribute is merged over the run's env kwargs. ``drone_buildings.evaluate.episode.fly_episode``
  is the loop that flies them.

Each kind of spec string is one row of ``POLICY_KINDS``: its form, the parser that reads and
checks its arguments, and the builder. A spec is checked in the main process (``parse_policies``,
through ``check_spec``) and rebuilt in each worker (``build_policy``), both through the same
``parse_spec``, so the check and the build cannot read a spec differently. Objects are pickled to
the workers, or fly in the main process if they do not pickle.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import pickle
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from drone_buildings._core import ConfigError, DroneBuildingsError, Scenario, baseline_kinds

SB3_ALGOS = ("ppo", "sac", "td3", "a2c", "recurrentppo")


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


# --- the registry of spec strings -----------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class PolicyKind:
    """One kind of policy spec string, one row of ``POLICY_KINDS``.

    A kind without ``parse`` is its bare ``name`` (``random``); a kind with one is written
    ``name:<arguments>``, and ``parse(spec, arguments)`` reads and checks the arguments into a
    dict, raising ``ConfigError`` that names what is allowed. ``build(args, seed)`` makes the
    policy object from that dict; the env kwargs the policy needs are read from the object's
    ``env_kwargs`` attribute, as for a policy passed as an object. ``check(spec, args)`` runs in
    the main process only, before any episode, for what a worker need not repeat (a model file
    exists); ``compatible(args, env, name, env_kwargs)`` compares the policy with the env it will
    fly in (an SB3 model's spaces). ``per_episode`` builds a fresh policy for every episode,
    seeded with the episode's seed, rather than one per worker process.
    """

    name: str
    form: str  # how the spec is written, for the messages that say what is allowed
    build: Callable[[Mapping[str, Any], int], Any]
    parse: Callable[[str, str], dict[str, Any]] | None = None
    check: Callable[[str, Mapping[str, Any]], None] | None = None
    compatible: Callable[[Mapping[str, Any], Any, str, Mapping[str, Any]], None] | None = None
    per_episode: bool = False


@dataclasses.dataclass(frozen=True)
class ParsedSpec:
    """A spec string read by its kind's parser: what ``check_spec`` and ``build_policy`` share."""

    spec: str
    kind: PolicyKind
    args: Mapping[str, Any]

    def build(self, seed: int = 0) -> Any:
        """A new policy object for this spec (a planner seeded with ``seed``)."""
        return self.kind.build(self.args, seed)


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


def _build_random(args: Mapping[str, Any], seed: int) -> RandomPolicy:
    return RandomPolicy()


def _build_hover(args: Mapping[str, Any], seed: int) -> HoverPolicy:
    return HoverPolicy()


def _parse_sb3(spec: str, rest: str) -> dict[str, Any]:
    algo, _, path = rest.partition(":")
    if algo.lower() not in SB3_ALGOS or not path:
        raise ConfigError(
            f"policy spec {spec!r}: expected sb3:<algo>:<path.zip> with algo one of {', '.join(SB3_ALGOS)}"
        )
    return {"algo": algo, "path": path}


def _check_sb3(spec: str, args: Mapping[str, Any]) -> None:
    if not Path(args["path"]).is_file():
        raise ConfigError(f"policy spec {spec!r}: model file {args['path']!r} does not exist")


def _build_sb3(args: Mapping[str, Any], seed: int) -> SB3Policy:
    return SB3Policy(args["algo"], args["path"])


def _sb3_compatible(args: Mapping[str, Any], env: Any, name: str, env_kwargs: Mapping[str, Any]) -> None:
    from drone_buildings.checkpoints import CheckpointMismatch

    algo, path = args["algo"], args["path"]
    try:  # the spaces the zip records and the weights' sizes against this env's
        SB3Policy(algo, path).load(env=env)
    except CheckpointMismatch as e:
        raise ConfigError(f"policy {name!r}: {e} (env kwargs {dict(env_kwargs)})") from e
    except Exception as e:  # not a checkpoint, a missing package, ...
        raise ConfigError(f"policy {name!r}: cannot load {path!r} as {algo.upper()}: {e}") from e


def _parse_planner_pid(spec: str, rest: str, form: str) -> dict[str, Any]:
    algorithm, _, options = rest.partition(":")
    if not algorithm:
        raise ConfigError(f"policy spec {spec!r}: expected {form}")
    kw = _parse_kv(options)
    from drone_buildings.planning import ALGORITHMS

    if algorithm not in ALGORITHMS:
        raise ConfigError(f"policy spec {spec!r}: unknown algorithm {algorithm!r}; allowed: {', '.join(ALGORITHMS)}")
    return {"spec": spec, "algorithm": algorithm, "options": kw}


def _build_planner_pid(args: Mapping[str, Any], seed: int, knowledge: str | None = None) -> Any:
    spec = args["spec"]
    try:
        from drone_buildings.baselines import PlannerPidPolicy
    except ImportError as e:
        raise ConfigError(f"policy spec {spec!r}: drone_buildings.baselines is not available ({e})") from e
    kw = dict(args["options"])  # a copy: the parsed spec builds one policy per episode
    kw.setdefault("seed", seed)
    if knowledge is not None:
        kw["knowledge"] = knowledge
    try:
        return PlannerPidPolicy(algorithm=args["algorithm"], **kw)
    except TypeError as e:  # an option PlannerPidPolicy does not take
        raise ConfigError(f"policy spec {spec!r}: {e}") from e


def _parse_baseline(spec: str, rest: str) -> dict[str, Any]:
    from drone_buildings.baselines import check_baseline

    kind, _, options = rest.partition(":")
    kw = _parse_kv(options)
    try:
        check_baseline(kind, kw)
    except ConfigError as e:
        raise ConfigError(f"policy spec {spec!r}: {e}") from e
    return {"spec": spec, "kind": kind, "options": kw}


def _build_baseline(args: Mapping[str, Any], seed: int) -> Any:
    from drone_buildings.baselines import BASELINE_KINDS, CoreBaseline

    kw = dict(args["options"])
    if any(o["name"] == "seed" for o in BASELINE_KINDS[args["kind"]]["options"]):
        kw.setdefault("seed", seed)
    return CoreBaseline(args["kind"], **kw)


_PLANNER_PID_FORM = "planner-pid:<algorithm>[:key=value,...]"
_PLANNER_PID_SENSED_FORM = "planner-pid-sensed:<algorithm>[:key=value,...]"

#: Every kind of policy spec string, in the order the messages list them. A new kind is its
#: policy class, one row here, and its tests; a new baseline of the core's table
#: (``BaselineKind`` in src/baseline/) needs no row: ``baseline:<name>`` flies every one.
POLICY_KINDS: tuple[PolicyKind, ...] = (
    PolicyKind("random", "random", _build_random),
    PolicyKind("hover", "hover", _build_hover),
    PolicyKind(
        "sb3",
        f"sb3:<{'|'.join(SB3_ALGOS)}>:<path.zip>",
        _build_sb3,
        parse=_parse_sb3,
        check=_check_sb3,
        compatible=_sb3_compatible,
    ),
    PolicyKind(
        "planner-pid",
        _PLANNER_PID_FORM,
        _build_planner_pid,
        parse=functools.partial(_parse_planner_pid, form=_PLANNER_PID_FORM),
        per_episode=True,
    ),
    PolicyKind(
        "planner-pid-sensed",
        _PLANNER_PID_SENSED_FORM,
        functools.partial(_build_planner_pid, knowledge="sensed"),
        parse=functools.partial(_parse_planner_pid, form=_PLANNER_PID_SENSED_FORM),
        per_episode=True,
    ),
    PolicyKind(
        "baseline",
        f"baseline:<{'|'.join(k['name'] for k in baseline_kinds())}>[:key=value,...]",
        _build_baseline,
        parse=_parse_baseline,
        per_episode=True,
    ),
)


def spec_forms() -> str:
    """Every form a spec string takes, from ``POLICY_KINDS``, for the command-line help."""
    return ", ".join(k.form for k in POLICY_KINDS)


#: The kinds written as a bare name, with no arguments.
SIMPLE_POLICIES = tuple(k.name for k in POLICY_KINDS if k.parse is None)


def parse_spec(spec: str) -> ParsedSpec:
    """Reads a spec string with its kind's parser; ``ConfigError`` if no kind takes it."""
    for kind in POLICY_KINDS:
        if kind.parse is None:
            if spec == kind.name:
                return ParsedSpec(spec, kind, {})
        elif spec.startswith(kind.name + ":"):
            return ParsedSpec(spec, kind, kind.parse(spec, spec[len(kind.name) + 1 :]))
    raise ConfigError(
        f"unknown policy spec {spec!r}; allowed: {', '.join(k.form for k in POLICY_KINDS)}, "
        "or an object with predict(obs, state, episode_start, deterministic)"
    )


def build_policy(spec: str, seed: int = 0) -> Any:
    """The policy object for a spec string (the planner is seeded with ``seed``)."""
    return parse_spec(spec).build(seed)


def check_spec(spec: str) -> dict[str, Any]:
    """Checks a spec string in the main process, before any episode; returns the env kwargs its
    policy needs. It builds the policy once, as a worker will, so what the policy's constructor
    refuses (an option it does not take) is refused here."""
    parsed = parse_spec(spec)
    if parsed.kind.check is not None:
        parsed.kind.check(spec, parsed.args)
    return dict(getattr(parsed.build(), "env_kwargs", {}) or {})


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
            out.append(PolicySpec(name or p, p, env_kwargs=check_spec(p)))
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
    """Builds the env for policy ``p`` once and runs its kind's ``compatible`` check on it (an SB3
    model is loaded and its spaces compared with the env's)."""
    import gymnasium as gym

    try:
        env = gym.make("DroneBuildings-v0", scenario=scenario, **env_kwargs)
    except (TypeError, DroneBuildingsError, ValueError) as e:
        raise ConfigError(f"policy {p.name!r}: the env rejects env kwargs {env_kwargs}: {e}") from e
    try:
        parsed = parse_spec(p.spec) if p.spec else None
        if parsed is not None and parsed.kind.compatible is not None:
            parsed.kind.compatible(parsed.args, env, p.name, env_kwargs)
    finally:
        env.close()
