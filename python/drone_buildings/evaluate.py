"""Scripted evaluation: every policy on every scenario, one record per episode.

``evaluate(policies, scenarios, episodes=1, seed=0, workers=None, out="results")`` (and the
``drone-buildings evaluate`` command) flies each policy on each scenario in worker processes
(``spawn``, so it behaves the same on every platform and never forks the Rust thread pool) and
appends one JSON line per finished episode to ``out/results.jsonl`` (flushed and fsynced, so
an interrupted run loses no finished episode). A rerun into the same folder skips the
episodes already there. ``results.csv`` and ``summary.md`` are derived from the JSON lines;
``drone-buildings report`` draws the pictures.

Policies (spec strings):

- ``random``: uniform actions, drawn from the env's seeded ``np_random``.
- ``hover``: zero actions (hover thrust for ``rotor`` actions, zero velocity for ``velocity``).
- ``sb3:<algo>:<path.zip>``: a stable-baselines3 model (``ppo``, ``sac``, ``td3``, ``a2c``),
  acting deterministically. A sidecar ``<path>.env.json`` (written by ``examples/train_sb3.py``)
  gives the env kwargs the model was trained with.
- ``planner-pid:<algorithm>[:key=value,...]``: ``drone_buildings.baselines.PlannerPidPolicy``
  (the paper's planner with the PID controller), seeded with the episode seed.
- any object with SB3's ``predict(obs, state=None, episode_start=None, deterministic=True)``;
  ``reset(env)`` is called after each ``env.reset()`` if it exists, ``tracking_error()`` after the
  episode, and an ``env_kwargs`` attribute is merged over the run's env kwargs.

Scenarios (spec strings): ``case1``, ``case2`` (any built-in name), ``random:N`` (the procedural
cities of seeds 0..N-1, named ``random/<k>``, one episode each), ``random:A-B`` (seeds A..B-1), a
path to a ``.toml`` file; or ``Scenario`` objects.

Every record (``EpisodeRecord``): policy, scenario, family, seed, success, collision (``None`` or
what was hit), time to target (s, successes only), flown length (m), the exact optimal length
with 2 m clearance (visibility) and the ratio flown/optimal (successes only), energy (J),
return, steps, episode time (s), final distance (m), max tracking error (m, where the policy
follows a reference, else ``None``), the env kwargs and the trajectory file.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import csv
import dataclasses
import hashlib
import json
import math
import multiprocessing
import os
import pickle
import re
import sys
import time
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from drone_buildings._core import ConfigError, DroneBuildingsError, Scenario

RESULTS_JSONL = "results.jsonl"
RESULTS_CSV = "results.csv"
SUMMARY_MD = "summary.md"
TRAJECTORY_DIR = "trajectories"
SCENARIO_DIR = "scenarios"
#: Trajectory samples are kept every this many seconds of flight (plus the last position).
TRAJECTORY_DT_S = 0.1
#: The clearance of the reference optimum (m), as in DESIGN.md section 3.
OPTIMAL_CLEARANCE_M = 2.0

SB3_ALGOS = ("ppo", "sac", "td3", "a2c")
SIMPLE_POLICIES = ("random", "hover")


# --------------------------------------------------------------------------------------------
# Records
# --------------------------------------------------------------------------------------------


@dataclasses.dataclass
class EpisodeRecord:
    """One finished episode. Lengths in m, times in s, energy in J."""

    policy: str
    scenario: str
    family: str
    seed: int
    success: bool
    collision: str | None
    time_to_target_s: float | None
    flown_length_m: float
    optimal_length_m: float | None
    length_ratio: float | None
    energy_j: float
    episode_return: float
    steps: int
    episode_time_s: float
    final_distance_m: float
    truncated: bool
    max_tracking_error_m: float | None
    env_kwargs: str
    trajectory: str
    wall_s: float

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


FIELDS = [f.name for f in dataclasses.fields(EpisodeRecord)]


def episode_key(policy: str, scenario: str, seed: int) -> str:
    return f"{policy}|{scenario}|{seed}"


def read_records(out: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The records in ``out/results.jsonl`` (a torn last line, from a kill mid-write, is ignored)."""
    path = Path(out) / RESULTS_JSONL
    if not path.exists():
        return []
    records = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            try:
                records.append(json.loads(line))
            except json.JSONDecodeError:
                continue
    return records


def write_csv(records: Sequence[Mapping[str, Any]], path: str | os.PathLike[str]) -> None:
    tmp = Path(str(path) + ".tmp")
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in records:
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in FIELDS})
    os.replace(tmp, path)


# --------------------------------------------------------------------------------------------
# Statistics
# --------------------------------------------------------------------------------------------


_T975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145,
         2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048,
         2.045, 2.042)


def _t_quantile(n: int) -> float:
    """The two-sided 95% Student t quantile for n samples (n - 1 degrees of freedom): the table
    to 30 degrees of freedom, then the Cornish-Fisher expansion (error below 1e-4), so that
    no scipy is needed."""
    df = n - 1
    if df < 1:
        return math.nan
    if df <= len(_T975):
        return _T975[df - 1]
    z = 1.959963984540054
    return (z + (z**3 + z) / (4 * df) + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * df**2)
            + (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / (384 * df**3))


def mean_ci(values: Iterable[float | None]) -> tuple[float, float, int]:
    """Mean and the half-width of its 95% confidence interval (Student t) over the non-None
    values, and their count. ``(nan, nan, 0)`` with no values; half-width ``nan`` with one."""
    v = np.array([x for x in values if x is not None and not (isinstance(x, float) and math.isnan(x))], float)
    if len(v) == 0:
        return math.nan, math.nan, 0
    if len(v) == 1:
        return float(v[0]), math.nan, 1
    return float(v.mean()), _t_quantile(len(v)) * float(v.std(ddof=1)) / math.sqrt(len(v)), len(v)


def wilson_ci(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The 95% Wilson score interval of a proportion (sensible at 0% and 100% too)."""
    if n == 0:
        return math.nan, math.nan
    p = successes / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, centre - half), min(1.0, centre + half)


SUMMARY_METRICS = (
    ("length_ratio", "flown / optimal", "{:.3f}"),
    ("flown_length_m", "flown length (m)", "{:.1f}"),
    ("time_to_target_s", "time to target (s)", "{:.1f}"),
    ("energy_j", "energy (J)", "{:.0f}"),
    ("episode_return", "return", "{:.1f}"),
    ("max_tracking_error_m", "max tracking error (m)", "{:.3f}"),
)


def summarize(records: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One row per (policy, family): episodes, success rate and its Wilson 95% interval,
    collision counts, and mean / 95% half-width / count of each metric in ``SUMMARY_METRICS``
    (length ratio and time to target over successful episodes only)."""
    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for r in records:
        groups.setdefault((r["policy"], r["family"]), []).append(r)
    rows = []
    for (policy, family), rs in groups.items():
        n = len(rs)
        k = sum(bool(r["success"]) for r in rs)
        lo, hi = wilson_ci(k, n)
        collisions: dict[str, int] = {}
        for r in rs:
            if r["collision"]:
                kind = "building" if str(r["collision"]).startswith("building") else str(r["collision"])
                collisions[kind] = collisions.get(kind, 0) + 1
        row: dict[str, Any] = {
            "policy": policy, "family": family, "episodes": n, "successes": k,
            "success_rate": k / n, "success_lo": lo, "success_hi": hi,
            "timeouts": sum(bool(r["truncated"]) and not r["success"] for r in rs),
            "collisions": collisions,
        }
        for key, _, _ in SUMMARY_METRICS:
            row[key] = mean_ci(r.get(key) for r in rs)
        rows.append(row)
    rows.sort(key=lambda r: (_family_order(r["family"]), r["family"], r["policy"]))
    return rows


def _family_order(family: str) -> int:
    return {"case1": 0, "case2": 1, "random": 3}.get(family, 2)


def _fmt_ci(m: tuple[float, float, int], fmt: str) -> str:
    mean, half, n = m
    if n == 0:
        return "-"
    if n == 1 or math.isnan(half):
        return fmt.format(mean)
    return f"{fmt.format(mean)} ± {fmt.format(half)}"


def summary_markdown(records: Sequence[Mapping[str, Any]]) -> str:
    """The summary table (markdown): each policy on each scenario family, mean ± 95% CI."""
    rows = summarize(records)
    head = ["family", "policy", "episodes", "success (95% CI)", "collisions", "timeouts"] + [
        label for _, label, _ in SUMMARY_METRICS
    ]
    lines = [
        "# Evaluation summary",
        "",
        f"{len(records)} episodes. Values are mean ± half-width of the 95% confidence interval "
        "(Student t; success rate: Wilson score interval). Flown / optimal and time to target "
        f"are over successful episodes; optimal = exact shortest path with {OPTIMAL_CLEARANCE_M:g} m "
        "clearance (visibility graph).",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "|".join("---" for _ in head) + "|",
    ]
    for r in rows:
        coll = ", ".join(f"{k} {v}" for k, v in sorted(r["collisions"].items())) or "0"
        cells = [
            r["family"], f"`{r['policy']}`", str(r["episodes"]),
            f"{100 * r['success_rate']:.0f}% ({100 * r['success_lo']:.0f}-{100 * r['success_hi']:.0f}%)",
            coll, str(r["timeouts"]),
        ] + [_fmt_ci(r[key], fmt) for key, _, fmt in SUMMARY_METRICS]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------
# Scenarios
# --------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class ScenarioItem:
    """One scenario to fly: its record name, its family and how many episodes (reset seeds)."""

    name: str
    family: str
    scenario: Scenario
    episodes: int


_RANDOM_RE = re.compile(r"^random:(\d+)(?:-(\d+))?$")


def parse_scenarios(specs: str | Scenario | Sequence[str | Scenario], episodes: int = 1) -> list[ScenarioItem]:
    """Scenario specs (see the module docstring) to items; ``ConfigError`` on a bad spec.

    A comma-separated string is split. Fixed scenarios get ``episodes`` episodes each; every
    procedural city of ``random:N`` gets one."""
    if isinstance(specs, (str, Scenario)):
        specs = [specs]
    flat: list[str | Scenario] = []
    for s in specs:
        if isinstance(s, str):
            flat.extend(p.strip() for p in s.split(",") if p.strip())
        else:
            flat.append(s)
    if not flat:
        raise ConfigError("no scenarios given")
    if episodes < 1:
        raise ConfigError(f"episodes must be >= 1; got {episodes}")
    builtins = Scenario.builtin_names()
    items: list[ScenarioItem] = []
    for s in flat:
        if isinstance(s, Scenario):
            items.append(ScenarioItem(s.name, s.name, s, episodes))
        elif not isinstance(s, str):
            raise ConfigError(f"a scenario must be a spec string or a Scenario; got {s!r}")
        elif s in builtins:
            items.append(ScenarioItem(s, s, Scenario.builtin(s), episodes))
        elif s.endswith(".toml"):
            if not Path(s).is_file():
                raise ConfigError(f"scenario file {s!r} does not exist")
            try:
                sc = Scenario.from_toml(s)
            except DroneBuildingsError as e:
                raise ConfigError(f"scenario file {s!r}: {e}") from e
            items.append(ScenarioItem(sc.name, sc.name, sc, episodes))
        elif m := _RANDOM_RE.match(s):
            a, b = (0, int(m.group(1))) if m.group(2) is None else (int(m.group(1)), int(m.group(2)))
            if b <= a:
                raise ConfigError(f"scenario spec {s!r} holds no cities")
            items.extend(ScenarioItem(f"random/{k}", "random", Scenario.random(seed=k), 1) for k in range(a, b))
        else:
            raise ConfigError(
                f"unknown scenario spec {s!r}; allowed: {', '.join(builtins)}, random:N (cities 0..N-1), "
                "random:A-B (cities A..B-1), or a path to a .toml file"
            )
    names = [it.name for it in items]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ConfigError(f"scenario given twice: {', '.join(dup)}")
    return items


# --------------------------------------------------------------------------------------------
# Policies
# --------------------------------------------------------------------------------------------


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
    """A stable-baselines3 model from a ``.zip`` file, loaded lazily (once per process)."""

    def __init__(self, algo: str, path: str) -> None:
        self.algo = algo.lower()
        self.path = path
        self.env_kwargs: dict[str, Any] = {}
        side = Path(path).with_suffix(".env.json")
        if side.is_file():
            self.env_kwargs = json.loads(side.read_text())
        self._model: Any = None

    def load(self) -> Any:
        if self._model is None:
            try:
                import stable_baselines3 as sb3
            except ImportError as e:
                raise ConfigError("sb3 policies need stable-baselines3: pip install 'drone-buildings[sb3]'") from e
            cls = getattr(sb3, self.algo.upper())
            self._model = cls.load(self.path, device="cpu")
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
            raise ConfigError(f"policy spec {spec!r}: unknown algorithm {algorithm!r}; allowed: {', '.join(ALGORITHMS)}")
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
            out.append(PolicySpec(str(label), None, obj=p, env_kwargs=dict(getattr(p, "env_kwargs", {}) or {}),
                                  picklable=picklable))
        else:
            raise ConfigError(f"a policy must be a spec string or an object with predict(); got {p!r}")
    names = [p.name for p in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ConfigError(f"policy given twice: {', '.join(dup)} (pass a dict name -> policy to name them)")
    return out


def _space_mismatch(model_space: Any, env_space: Any) -> str | None:
    from gymnasium import spaces

    if type(model_space).__name__ != type(env_space).__name__:
        return f"{model_space} vs the env's {env_space}"
    if isinstance(env_space, spaces.Box):
        if model_space.shape != env_space.shape:
            return f"shape {model_space.shape} vs the env's {env_space.shape}"
        if not (np.allclose(model_space.low, env_space.low) and np.allclose(model_space.high, env_space.high)):
            return f"bounds differ from the env's ({model_space} vs {env_space})"
    return None


def _check_compatible(p: PolicySpec, env_kwargs: dict[str, Any], scenario: Scenario) -> None:
    """Builds the env for policy ``p`` once; loads an SB3 model and compares its spaces."""
    import gymnasium as gym

    try:
        env = gym.make("DroneBuildings-v0", scenario=scenario, **env_kwargs)
    except (TypeError, DroneBuildingsError, ValueError) as e:
        raise ConfigError(f"policy {p.name!r}: the env rejects env kwargs {env_kwargs}: {e}") from e
    try:
        if p.spec and p.spec.startswith("sb3:"):
            _, algo, path = p.spec.split(":", 2)
            try:
                model = SB3Policy(algo, path).load()
            except ConfigError:
                raise
            except Exception as e:
                raise ConfigError(f"policy {p.name!r}: cannot load {path!r} as {algo.upper()}: {e}") from e
            for what, ms, es in (("observation", model.observation_space, env.observation_space),
                                 ("action", model.action_space, env.action_space)):
                why = _space_mismatch(ms, es)
                if why:
                    raise ConfigError(
                        f"policy {p.name!r}: the model's {what} space does not match the env "
                        f"(env kwargs {env_kwargs}): {why}"
                    )
    finally:
        env.close()


# --------------------------------------------------------------------------------------------
# Running episodes
# --------------------------------------------------------------------------------------------


@dataclasses.dataclass
class Task:
    policy: PolicySpec
    item: ScenarioItem
    seed: int
    env_kwargs: dict[str, Any]
    trajectory: str  # path relative to the results folder
    out: str


_WORKER_POLICIES: dict[str, Any] = {}
_WORKER_OPTIMA: dict[str, float | None] = {}


def _worker_init() -> None:
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:
        pass


def _policy_for(task: Task) -> Any:
    p = task.policy
    if p.obj is not None:
        return p.obj
    assert p.spec is not None
    if p.spec.startswith(("planner-pid:", "planner-pid-sensed:")):
        return build_policy(p.spec, seed=task.seed)  # a fresh planner per episode, seeded by it
    if p.spec not in _WORKER_POLICIES:
        _WORKER_POLICIES[p.spec] = build_policy(p.spec)
    return _WORKER_POLICIES[p.spec]


def _optimal_length(item: ScenarioItem) -> float | None:
    if item.name not in _WORKER_OPTIMA:
        try:
            _WORKER_OPTIMA[item.name] = float(item.scenario.optimal_length(OPTIMAL_CLEARANCE_M))
        except DroneBuildingsError:
            _WORKER_OPTIMA[item.name] = None
    return _WORKER_OPTIMA[item.name]


def run_episode(task: Task) -> dict[str, Any]:
    """Flies one episode and writes its trajectory file; returns the record as a dict."""
    import gymnasium as gym

    import drone_buildings  # noqa: F401  (registers the env in a spawned worker)

    t0 = time.perf_counter()
    policy = _policy_for(task)
    env = gym.make("DroneBuildings-v0", scenario=task.item.scenario, **task.env_kwargs)
    try:
        obs, info = env.reset(seed=task.seed)
        if callable(getattr(policy, "reset", None)):
            policy.reset(env)
        every = max(1, round(TRAJECTORY_DT_S / env.unwrapped.dt))
        traj = [np.asarray(obs[:3], np.float32)]
        state, start = None, np.ones((1,), bool)
        total, steps, info_err = 0.0, 0, None
        while True:
            action, state = policy.predict(obs, state=state, episode_start=start, deterministic=True)
            start = np.zeros((1,), bool)
            obs, reward, terminated, truncated, info = env.step(np.asarray(action, np.float32).reshape(env.action_space.shape))
            total += float(reward)
            steps += 1
            if info.get("tracking_error") is not None:
                info_err = max(info_err or 0.0, float(info["tracking_error"]))
            if steps % every == 0:
                traj.append(np.asarray(obs[:3], np.float32))
            if terminated or truncated:
                break
        if steps % every:
            traj.append(np.asarray(obs[:3], np.float32))
    finally:
        env.close()
    track = getattr(policy, "tracking_error", None)
    err = float(track()) if callable(track) else info_err
    if err is not None and not math.isfinite(err):
        err = None
    optimal = _optimal_length(task.item)
    success = bool(info["is_success"])
    flown = float(info["path_length"])
    out_path = Path(task.out) / task.trajectory
    out_path.parent.mkdir(parents=True, exist_ok=True)
    with open(out_path, "wb") as f:
        np.savez_compressed(f, xyz=np.stack(traj), dt=np.float32(every * env.unwrapped.dt))
    rec = EpisodeRecord(
        policy=task.policy.name, scenario=task.item.name, family=task.item.family, seed=task.seed,
        success=success, collision=info["collision"],
        time_to_target_s=float(info["time"]) if success else None,
        flown_length_m=flown, optimal_length_m=optimal,
        length_ratio=flown / optimal if success and optimal else None,
        energy_j=float(info["energy"]), episode_return=total, steps=steps,
        episode_time_s=float(info["time"]), final_distance_m=float(info["distance"]),
        truncated=bool(truncated and not terminated), max_tracking_error_m=err,
        env_kwargs=json.dumps(task.env_kwargs, sort_keys=True), trajectory=task.trajectory,
        wall_s=time.perf_counter() - t0,
    )
    return rec.to_dict()


def _safe(name: str) -> str:
    s = re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("_")[:60]
    return f"{s}-{hashlib.sha1(name.encode()).hexdigest()[:8]}"


def _check_writable(out: Path) -> None:
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write-test"
        probe.write_text("ok")
        probe.unlink()
    except OSError as e:
        raise ConfigError(f"output folder {str(out)!r} is not writable: {e}") from e


class _Writer:
    """Appends records to results.jsonl, one fsynced line each."""

    def __init__(self, out: Path) -> None:
        path = out / RESULTS_JSONL
        if path.exists():  # drop a torn last line (a kill mid-write) so that appends start clean
            data = path.read_bytes()
            if data and not data.endswith(b"\n"):
                with open(path, "r+b") as f:
                    f.truncate(data.rfind(b"\n") + 1)
        self._f = open(path, "a", encoding="utf-8")

    def write(self, rec: Mapping[str, Any]) -> None:
        self._f.write(json.dumps(rec) + "\n")
        self._f.flush()
        os.fsync(self._f.fileno())

    def close(self) -> None:
        self._f.close()


def evaluate(
    policies: Any,
    scenarios: str | Scenario | Sequence[str | Scenario],
    episodes: int = 1,
    seed: int = 0,
    workers: int | None = None,
    out: str | os.PathLike[str] = "results",
    env_kwargs: Mapping[str, Any] | None = None,
    progress: bool = True,
    backend: str = "local",
    address: str | None = None,
) -> list[dict[str, Any]]:
    """Flies every policy on every scenario and returns all records in ``out`` (old and new).

    Args:
        policies: spec strings or objects with ``predict`` (a list, or a dict name -> policy).
        scenarios: scenario specs (``"case1,case2,random:100"``) or ``Scenario`` objects.
        episodes: episodes per fixed scenario (reset seeds ``seed .. seed + episodes - 1``);
            each procedural city gets one (seed ``seed``).
        seed: the first reset seed (also the planner's seed for ``planner-pid``).
        workers: worker processes (default: the CPU count; 1 runs in this process).
        out: the results folder; episodes already in ``out/results.jsonl`` are skipped.
        env_kwargs: ``gym.make`` kwargs for every policy (e.g. ``lidar_rays``,
            ``max_episode_s``); a policy's own ``env_kwargs`` override them.
        progress: show tqdm progress bars (one per policy).
        backend: ``"local"`` (spawned worker processes) or ``"ray"`` (one Ray task per episode,
            the same records; see ``docs/ray.md``). With ``"ray"``, ``workers`` caps the episodes
            in flight (default: the cluster's CPUs) and sizes a local Ray instance.
        address: with ``backend="ray"``, the cluster to join (``ray.init(address=...)``, e.g.
            ``"auto"`` or ``"ray://head:10001"``); ``None`` starts a local instance
            (``ray.init(num_cpus=workers)``). If Ray is already initialised in this process,
            that instance is used and left running.

    Raises:
        ConfigError (a ``ValueError``): bad policy or scenario spec, a missing or incompatible
            model file, an unwritable folder, or a folder holding the same episodes run with
            other env kwargs, an unknown backend, or ``backend="ray"`` without Ray installed.
            Raised before any episode runs.
    """
    if backend not in BACKENDS:
        raise ConfigError(f"unknown backend {backend!r}; allowed: {', '.join(BACKENDS)}")
    if backend == "ray":
        _import_ray()
    elif address is not None:
        raise ConfigError("address is only used with backend='ray'")
    specs = parse_policies(policies)
    items = parse_scenarios(scenarios, episodes)
    base = dict(env_kwargs or {})
    if "scenario" in base or "render_mode" in base:
        raise ConfigError("env_kwargs must not set scenario or render_mode")
    out_dir = Path(out)
    _check_writable(out_dir)
    kwargs_of = {p.name: {**base, **p.env_kwargs} for p in specs}
    for p in specs:
        _check_compatible(p, kwargs_of[p.name], items[0].scenario)

    old = read_records(out_dir)
    done = {episode_key(r["policy"], r["scenario"], r["seed"]): r for r in old}
    tasks: list[Task] = []
    for p in specs:
        kw_json = json.dumps(kwargs_of[p.name], sort_keys=True)
        for it in items:
            for s in range(seed, seed + it.episodes):
                key = episode_key(p.name, it.name, s)
                if key in done:
                    if done[key].get("env_kwargs") != kw_json:
                        raise ConfigError(
                            f"{out_dir / RESULTS_JSONL} holds episode {key} run with env kwargs "
                            f"{done[key].get('env_kwargs')}, not {kw_json}; use another output folder"
                        )
                    continue
                traj = f"{TRAJECTORY_DIR}/{_safe(p.name)}/{_safe(it.name)}-s{s}.npz"
                tasks.append(Task(p, it, s, kwargs_of[p.name], traj, str(out_dir)))

    (out_dir / SCENARIO_DIR).mkdir(exist_ok=True)
    for it in items:
        path = out_dir / SCENARIO_DIR / f"{_safe(it.name)}.toml"
        if not path.exists():
            path.write_text(f"# record name: {it.name}\n" + it.scenario.to_toml())
    index = {it.name: f"{SCENARIO_DIR}/{_safe(it.name)}.toml" for it in items}
    idx_path = out_dir / SCENARIO_DIR / "index.json"
    prev = json.loads(idx_path.read_text()) if idx_path.exists() else {}
    idx_path.write_text(json.dumps({**prev, **index}, indent=1, sort_keys=True))

    _run_tasks(tasks, specs, out_dir, workers, progress, backend=backend, address=address)
    records = read_records(out_dir)
    write_csv(records, out_dir / RESULTS_CSV)
    (out_dir / SUMMARY_MD).write_text(summary_markdown(records), encoding="utf-8")
    return records


def _bars(tasks: Sequence[Task], specs: Sequence[PolicySpec], progress: bool) -> dict[str, Any]:
    if not progress:
        return {}
    try:
        from tqdm.auto import tqdm
    except ImportError:  # pragma: no cover
        return {}
    counts = {p.name: 0 for p in specs}
    for t in tasks:
        counts[t.policy.name] += 1
    width = max(len(n) for n in counts)
    return {
        name: tqdm(total=n, desc=f"{name:<{width}}", position=i, unit="ep", leave=True, dynamic_ncols=True)
        for i, (name, n) in enumerate(counts.items())
    }


def _run_tasks(tasks: list[Task], specs: Sequence[PolicySpec], out: Path, workers: int | None,
               progress: bool, backend: str = "local", address: str | None = None) -> None:
    if not tasks:
        return
    if backend == "ray":
        _run_tasks_ray(tasks, specs, out, workers, progress, address)
        return
    workers = (os.cpu_count() or 1) if workers is None else workers
    if workers < 1:
        raise ConfigError(f"workers must be >= 1; got {workers}")
    workers = min(workers, len(tasks))
    bars = _bars(tasks, specs, progress)
    writer = _Writer(out)

    def done(rec: dict[str, Any]) -> None:
        writer.write(rec)
        bar = bars.get(rec["policy"])
        if bar is not None:
            bar.set_postfix_str(f"{rec['scenario']} {'ok' if rec['success'] else rec['collision'] or 'timeout'}")
            bar.update(1)

    try:
        remote = [t for t in tasks if workers > 1 and t.policy.picklable]
        local = [t for t in tasks if not (workers > 1 and t.policy.picklable)]
        if not remote:
            for t in local:
                done(run_episode(t))
            return
        ctx = multiprocessing.get_context("spawn")
        with cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init) as pool:
            futures = {pool.submit(run_episode, t) for t in remote}
            try:
                for t in local:
                    done(run_episode(t))
                    for f in [f for f in futures if f.done()]:
                        futures.discard(f)
                        done(f.result())
                for f in cf.as_completed(futures):
                    done(f.result())
            except BaseException:
                for f in futures:
                    f.cancel()
                raise
    finally:
        writer.close()
        for bar in bars.values():
            bar.close()
        write_csv(read_records(out), out / RESULTS_CSV)


# --------------------------------------------------------------------------------------------
# The Ray backend
# --------------------------------------------------------------------------------------------

BACKENDS = ("local", "ray")
#: Ray re-runs an episode whose worker process died this many times before giving up on it.
RAY_MAX_RETRIES = 3
#: Episodes submitted per cluster CPU at a time.
RAY_TASKS_PER_CPU = 4

_RAY_WORKER_READY = False


def _import_ray() -> Any:
    try:
        import ray
    except ImportError as e:
        raise ConfigError("backend 'ray' needs Ray: pip install 'drone-buildings[ray]'") from e
    return ray


def _ray_episode(task: Task) -> tuple[dict[str, Any], bytes]:
    """A Ray task: flies one episode into a scratch folder on the worker's node and returns the
    record with the trajectory file's bytes, which the driver writes (the nodes of a cluster do not
    share the driver's results folder)."""
    import tempfile

    global _RAY_WORKER_READY
    if not _RAY_WORKER_READY:
        _worker_init()
        _RAY_WORKER_READY = True
    with tempfile.TemporaryDirectory(prefix="drone-buildings-ep-") as tmp:
        rec = run_episode(dataclasses.replace(task, out=tmp))
        data = (Path(tmp) / task.trajectory).read_bytes()
    return rec, data


def _run_tasks_ray(tasks: list[Task], specs: Sequence[PolicySpec], out: Path, workers: int | None,
                   progress: bool, address: str | None) -> None:
    """Episodes as Ray tasks (``num_cpus=1``, retried ``RAY_MAX_RETRIES`` times if their worker
    dies). The driver appends one record per finished episode, at most once per (policy,
    scenario, seed). Policy objects that cannot be pickled fly in this process meanwhile, as with
    the local backend."""
    ray = _import_ray()
    if workers is not None and workers < 1:
        raise ConfigError(f"workers must be >= 1; got {workers}")
    started = False
    if not ray.is_initialized():
        init: dict[str, Any] = {"include_dashboard": False} if address is None else {}
        if address is None:
            init["num_cpus"] = workers or os.cpu_count() or 1
        try:
            ray.init(address=address, log_to_driver=True, **init)
        except (ConnectionError, ValueError, RuntimeError) as e:
            raise ConfigError(f"cannot start or join Ray (address {address!r}): {e}") from e
        started = True
    # Episodes in flight: a few per CPU keep every worker's queue full (an episode is often
    # shorter than a scheduling round trip); ``workers`` is an exact cap unless it sized the local
    # instance we started (which then runs ``workers`` episodes at a time anyway).
    if workers is not None and not (started and address is None):
        in_flight = workers
    else:
        in_flight = RAY_TASKS_PER_CPU * max(1, int(ray.cluster_resources().get("CPU", 1)))
    remote_fn = ray.remote(num_cpus=1, max_retries=RAY_MAX_RETRIES)(_ray_episode)

    bars = _bars(tasks, specs, progress)
    writer = _Writer(out)
    written: set[str] = set()

    def done(rec: dict[str, Any], traj: bytes | None) -> None:
        key = episode_key(rec["policy"], rec["scenario"], rec["seed"])
        if key in written:  # a re-executed task: the episode is in the file already
            return
        if traj is not None:
            path = out / rec["trajectory"]
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(path.name + ".tmp")
            tmp.write_bytes(traj)
            os.replace(tmp, path)
        writer.write(rec)
        written.add(key)
        bar = bars.get(rec["policy"])
        if bar is not None:
            bar.set_postfix_str(f"{rec['scenario']} {'ok' if rec['success'] else rec['collision'] or 'timeout'}")
            bar.update(1)

    remote = [t for t in tasks if t.policy.picklable]
    local = [t for t in tasks if not t.policy.picklable]
    queue = list(reversed(remote))
    pending: list[Any] = []

    def fill() -> None:
        while queue and len(pending) < in_flight:
            pending.append(remote_fn.remote(queue.pop()))

    def collect(block: bool) -> None:
        """Records the finished tasks (waits for one if ``block``) and tops the window up."""
        if pending:
            ready, rest = ray.wait(pending, num_returns=1 if block else len(pending), timeout=None if block else 0)
            pending[:] = rest
            for ref in ready:
                rec, traj = ray.get(ref)
                done(rec, traj)
        fill()

    try:
        fill()
        for t in local:
            done(run_episode(t), None)
            collect(block=False)
        while pending:
            collect(block=True)
    except BaseException:
        for ref in pending:
            try:
                ray.cancel(ref, force=True)
            except Exception:  # pragma: no cover - already finished or gone
                pass
        raise
    finally:
        writer.close()
        for bar in bars.values():
            bar.close()
        write_csv(read_records(out), out / RESULTS_CSV)
        if started:
            ray.shutdown()


# --------------------------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------------------------


def add_evaluate_arguments(p: argparse.ArgumentParser) -> None:
    """The ``drone-buildings evaluate`` options."""
    p.add_argument("--policy", action="append", required=True, metavar="SPEC",
                   help="random, hover, sb3:<ppo|sac|td3|a2c>:<model.zip>, planner-pid:<algorithm>; repeat for more")
    p.add_argument("--scenarios", default="case1,case2",
                   help="comma-separated: case1, case2, random:N (cities 0..N-1), random:A-B, path.toml (default: case1,case2)")
    p.add_argument("--episodes", type=int, default=1, help="episodes per fixed scenario (default 1)")
    p.add_argument("--seed", type=int, default=0, help="first reset seed (default 0)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: CPU count)")
    p.add_argument("--out", default="results", help="results folder (default results/); reruns skip finished episodes")
    p.add_argument("--env-kwargs", default="{}", metavar="JSON",
                   help='gym.make kwargs for every policy, e.g. \'{"lidar_rays": 16, "max_episode_s": 60}\'')
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.add_argument("--backend", choices=BACKENDS, default="local",
                   help="local: worker processes on this machine (default); ray: one Ray task per episode (docs/ray.md)")
    p.add_argument("--address", default=None, metavar="ADDR",
                   help="with --backend ray: the cluster to join (e.g. auto, ray://head:10001); default: a local Ray instance")


def evaluate_main(args: argparse.Namespace) -> int:
    try:
        env_kwargs = json.loads(args.env_kwargs)
    except json.JSONDecodeError as e:
        raise ConfigError(f"--env-kwargs is not valid JSON: {e}") from e
    if not isinstance(env_kwargs, dict):
        raise ConfigError(f"--env-kwargs must be a JSON object; got {args.env_kwargs!r}")
    t0 = time.perf_counter()
    try:
        records = evaluate(args.policy, args.scenarios, episodes=args.episodes, seed=args.seed, workers=args.workers,
                           out=args.out, env_kwargs=env_kwargs, progress=not args.no_progress,
                           backend=getattr(args, "backend", "local"), address=getattr(args, "address", None))
    except KeyboardInterrupt:
        n = len(read_records(args.out))
        print(f"\ninterrupted: {n} finished episodes are kept in {args.out}/{RESULTS_JSONL}; "
              "run the same command again to continue", file=sys.stderr)
        return 130
    print(summary_markdown([r for r in records if r["policy"] in set(args.policy)]))
    print(f"{len(records)} episodes in {args.out}/ ({RESULTS_JSONL}, {RESULTS_CSV}, {SUMMARY_MD}); "
          f"{time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return 0


__all__ = [
    "EpisodeRecord", "HoverPolicy", "RandomPolicy", "SB3Policy", "add_evaluate_arguments", "evaluate",
    "evaluate_main", "mean_ci", "parse_policies", "parse_scenarios", "read_records", "summarize",
    "summary_markdown", "wilson_ci",
]
