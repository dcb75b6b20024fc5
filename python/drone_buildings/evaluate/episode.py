"""One episode of the harness: its task around the one loop (``Task`` in, the trajectory file
written and the record returned as a dict: ``run_episode``).

``fly_episode`` (``drone_buildings.loop``, named here too) is the one episode loop of the package: the ``fly`` and ``paper`` commands, the
harness and the docs' scripts fly through it (all but docs/robustness_table.py, which also runs
on builds older than this loop), so a policy meets the same calls in the same order wherever it
flies (``reset(env)`` after ``env.reset``, then ``predict`` with
stable-baselines3's arguments, step by step). What a caller measures on the way (the harness's
true path and tracking error, the ``fly`` command's video and progress bar) it passes in as
``on_step``, which keeps the loop itself free of measurements nobody else wants.

Everything here travels to worker processes (``spawn``) and Ray tasks by pickle, so it lives at
an importable module path: ``Task`` (with its ``PolicySpec`` and ``ScenarioItem``),
``run_episode`` and ``worker_init``. Each process keeps the policies built from spec strings
and the scenarios' optimal lengths, so a worker builds them once.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from drone_buildings._core import DroneBuildingsError
from drone_buildings.evaluate.policies import ParsedSpec, PolicySpec, parse_spec
from drone_buildings.evaluate.records import OPTIMAL_CLEARANCE_M, TRAJECTORY_DT_S, EpisodeRecord
from drone_buildings.evaluate.scenarios import ScenarioItem
from drone_buildings.loop import fly_episode


@dataclasses.dataclass
class Task:
    """One episode to fly: ``policy`` on ``item`` reset with ``seed``, its trajectory file written
    under the results folder ``out``."""

    policy: PolicySpec
    item: ScenarioItem
    seed: int
    env_kwargs: dict[str, Any]
    trajectory: str  # path relative to the results folder
    out: str


_WORKER_SPECS: dict[str, ParsedSpec] = {}
_WORKER_POLICIES: dict[str, Any] = {}
_WORKER_OPTIMA: dict[tuple[str, int], float | None] = {}


def worker_init() -> None:
    """Run once in each worker process: one torch thread per process (the processes are the
    parallelism)."""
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
    if p.spec not in _WORKER_SPECS:
        _WORKER_SPECS[p.spec] = parse_spec(p.spec)
    parsed = _WORKER_SPECS[p.spec]
    if parsed.kind.per_episode:
        return parsed.build(seed=task.seed)  # a fresh planner per episode, seeded by it
    if p.spec not in _WORKER_POLICIES:
        _WORKER_POLICIES[p.spec] = parsed.build()
    return _WORKER_POLICIES[p.spec]


def _optimal_length(item: ScenarioItem) -> float | None:
    # keyed by the map too: two runs in one process may fly other maps under one name (the
    # benchmark's "random/5" of two city generators)
    key = (item.name, hash(item.scenario))
    if key not in _WORKER_OPTIMA:
        try:
            _WORKER_OPTIMA[key] = float(item.scenario.optimal_length(OPTIMAL_CLEARANCE_M))
        except DroneBuildingsError:
            _WORKER_OPTIMA[key] = None
    return _WORKER_OPTIMA[key]


#: What ``fly_episode`` calls after the reset and after every step: ``(steps, info, done)``, with
#: the steps taken so far (0 after the reset), that reset's or step's ``info``, and whether the
#: step ended the episode.
class _TruePath:
    """The harness's measurements of a flight, taken in ``fly_episode``'s ``on_step``: the env's
    true positions (``info["true_position"]``, which the policy never sees: its observation may
    be noisy, docs/evaluation.md) and the largest distance between the true position at an
    observation and the reference the policy aimed at for it (its ``reference()``, if any)."""

    def __init__(self, policy: Any) -> None:
        reference = getattr(policy, "reference", None)
        self._reference = reference if callable(reference) else None
        self.path: list[np.ndarray] = []
        self.max_error: float | None = None

    def __call__(self, steps: int, info: dict[str, Any], done: bool) -> None:
        if steps and self._reference is not None:
            # the reference of the predict that chose this step's action, against the true
            # position at the observation it answered (the last one recorded)
            ref = self._reference()
            if ref is not None:
                e = float(np.linalg.norm(self.path[-1] - np.asarray(ref, np.float64)))
                self.max_error = e if self.max_error is None else max(self.max_error, e)
        self.path.append(np.asarray(info["true_position"], np.float64))


def run_episode(task: Task) -> dict[str, Any]:
    """Flies one episode (``fly_episode``) and writes its trajectory file; returns the record as a
    dict."""
    import gymnasium as gym

    import drone_buildings  # noqa: F401  (registers the env in a spawned worker)

    t0 = time.perf_counter()
    policy = _policy_for(task)
    env = gym.make("DroneBuildings-v0", scenario=task.item.scenario, **task.env_kwargs)
    try:
        dt = env.unwrapped.dt
        # Every metric below is on the env's true state, which the policy never sees.
        truth = _TruePath(policy)
        flight = fly_episode(env, policy, seed=task.seed, on_step=truth, finish=False)
        scenario = env.unwrapped.scenario
    finally:
        env.close()
    info, err = flight["info"], truth.max_error
    terminated, truncated = flight["terminated"], flight["truncated"]
    every = max(1, round(TRAJECTORY_DT_S / dt))
    path = np.stack(truth.path)
    clear = scenario.clearance(path) if len(scenario) else np.full(len(path), np.inf)
    # the clearance over the flight, from the lift-off on (at rest on the ground before it)
    airborne = path[:, 2] > 0.05
    min_clear = float(clear[airborne].min()) if airborne.any() else None
    if min_clear is not None and not math.isfinite(min_clear):
        min_clear = None
    if err is not None and not math.isfinite(err):
        err = None
    optimal = _optimal_length(task.item)
    success = bool(info["is_success"])
    flown = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
    idx = np.unique(np.r_[np.arange(0, len(path), every), len(path) - 1])
    traj = path[idx].astype(np.float32)
    out_path = Path(task.out) / task.trajectory
    out_path.parent.mkdir(parents=True, exist_ok=True)
    with open(out_path, "wb") as f:
        np.savez_compressed(f, xyz=traj, dt=np.float32(every * dt))
    rec = EpisodeRecord(
        policy=task.policy.name,
        scenario=task.item.name,
        family=task.item.family,
        seed=task.seed,
        success=success,
        collision=info["collision"],
        time_to_target_s=float(info["time"]) if success else None,
        flown_length_m=flown,
        optimal_length_m=optimal,
        length_ratio=flown / optimal if success and optimal else None,
        energy_j=float(info["energy"]),
        episode_return=flight["return"],
        steps=flight["steps"],
        episode_time_s=float(info["time"]),
        final_distance_m=float(info["distance"]),
        truncated=bool(truncated and not terminated),
        max_tracking_error_m=err,
        min_clearance_m=min_clear,
        env_kwargs=json.dumps(task.env_kwargs, sort_keys=True),
        trajectory=task.trajectory,
        wall_s=time.perf_counter() - t0,
    )
    return rec.to_dict()
