"""``drone-buildings bench``: env-steps per second, the raw Rust step beside one env through
``gymnasium.make`` with its default wrappers, actions drawn beforehand, resets included.

The actions are rotor commands around 1.1 times hover (``a = 0.1 + 0.1 N(0, 1)`` per rotor,
clipped): the drone lifts off, tumbles and ends on the ground, a building or the ceiling,
about half its steps in the air. (Uniform actions in [-1, 1] average hover thrust, so the
drone would mostly rest on the ground, where a step costs next to nothing.) The default
scenario is ``random``: a new city per reset, with buildings within the sensor's range. Run it as ``python -m drone_buildings.bench`` or ``drone-buildings bench``.

These machines are shared and noisy: compare the ratios within one run."""

from __future__ import annotations

import argparse
import json
import platform
import time
from dataclasses import asdict, dataclass

import gymnasium as gym
import numpy as np

import drone_buildings  # noqa: F401  (registers the env)
from drone_buildings.env import resolve_scenario


@dataclass
class StepRate:
    path: str
    lidar_rays: int
    steps: int
    episodes: int
    seconds: float

    @property
    def steps_per_s(self) -> float:
        return self.steps / self.seconds


def bench_raw(scenario: str, lidar_rays: int, actions: np.ndarray, seed: int = 0) -> StepRate:
    """The Rust step alone, GIL released, through ``CoreEnv.run_actions``."""
    env = gym.make("DroneBuildings-v0", scenario=scenario, lidar_rays=lidar_rays).unwrapped
    steps, episodes, seconds = env.core.run_actions(actions, seed)
    return StepRate("raw Rust step", lidar_rays, steps, episodes, seconds)


def bench_gym(scenario: str, lidar_rays: int, actions: np.ndarray, seed: int = 0) -> StepRate:
    """One env through ``gymnasium.make`` (PassiveEnvChecker and OrderEnforcing wrappers)."""
    env = gym.make("DroneBuildings-v0", scenario=scenario, lidar_rays=lidar_rays)
    env.reset(seed=seed)
    episodes = 0
    step = env.step
    t0 = time.perf_counter()
    for a in actions:
        _, _, term, trunc, _ = step(a)
        if term or trunc:
            episodes += 1
            env.reset(seed=seed + episodes)
    seconds = time.perf_counter() - t0
    return StepRate("gymnasium.make", lidar_rays, len(actions), episodes, seconds)


def bench_actions(steps: int, seed: int = 0) -> np.ndarray:
    """The (steps, 4) float32 actions of the bench (see the module docs)."""
    rng = np.random.default_rng(seed)
    return np.clip(0.1 + 0.1 * rng.standard_normal((steps, 4)), -1.0, 1.0).astype(np.float32)


def run(scenario: str = "random", steps: int = 200_000, rays: tuple[int, ...] = (0, 16), seed: int = 0) -> list[StepRate]:
    resolve_scenario(scenario)  # fail early on a bad name
    actions = bench_actions(steps, seed)
    out = []
    for r in rays:
        out.append(bench_raw(scenario, r, actions, seed))
        out.append(bench_gym(scenario, r, list(actions), seed))
    return out


@dataclass
class VectorRate:
    num_envs: int
    rust_batch: float
    vector_env: float
    sync_vector_env: float
    bytes_per_env: int

    @property
    def speedup(self) -> float:
        return self.vector_env / self.sync_vector_env


def bench_vector(scenario: str = "case1", sizes: tuple[int, ...] = (1, 16, 256, 1024), lidar_rays: int = 16,
                 env_steps: int = 500_000, num_threads: int = 0,
                 seed: int = 0) -> list[VectorRate]:
    """Env-steps per second of the Rust batch (raw, GIL released), of ``make_vec``'s VectorEnv
    stepped from Python (infos included), and of Gymnasium's ``SyncVectorEnv`` over N single
    envs, in the same run, with the same pre-drawn actions for the same number of steps."""
    from drone_buildings.vector import DroneBuildingsVectorEnv

    out = []
    for n in sizes:
        t_steps = max(env_steps // n, 20)
        actions = bench_actions(t_steps * n, seed).reshape(t_steps, n, 4)
        v = DroneBuildingsVectorEnv(n, scenario=scenario, lidar_rays=lidar_rays, num_threads=num_threads)
        v.reset(seed=seed)
        raw = t_steps * n / v.core.run_actions(actions)
        v.reset(seed=seed)
        t0 = time.perf_counter()
        for a in actions:
            v.step(a)
        vec = t_steps * n / (time.perf_counter() - t0)
        # the same actions for the same number of steps: both see the same mix of take-off,
        # flight, crashes and autoresets
        sync = gym.make_vec("DroneBuildings-v0", num_envs=n, vectorization_mode="sync",
                            scenario=scenario, lidar_rays=lidar_rays)
        sync.reset(seed=seed)
        t0 = time.perf_counter()
        for a in actions:
            sync.step(a)
        syn = t_steps * n / (time.perf_counter() - t0)
        sync.close()
        out.append(VectorRate(n, raw, vec, syn, v.core.bytes_per_env))
    return out


def format_vector_table(rates: list[VectorRate]) -> str:
    lines = [
        f"{'N':>5} {'Rust batch':>12} {'make_vec':>12} {'SyncVectorEnv':>14} {'ratio':>6} {'bytes/env':>9}",
        "-" * 63,
    ]
    for r in rates:
        lines.append(f"{r.num_envs:>5} {r.rust_batch:>12,.0f} {r.vector_env:>12,.0f} {r.sync_vector_env:>14,.0f} "
                     f"{r.speedup:>5.0f}x {r.bytes_per_env:>9}")
    return "\n".join(lines)


def format_table(rates: list[StepRate]) -> str:
    lines = [
        f"{'path':<16} {'lidar':>5} {'steps':>9} {'episodes':>8} {'env-steps/s':>13}",
        "-" * 55,
    ]
    for r in rates:
        lines.append(f"{r.path:<16} {r.lidar_rays:>5} {r.steps:>9} {r.episodes:>8} {r.steps_per_s:>13,.0f}")
    return "\n".join(lines)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenario", default="random", help="built-in name, 'random' (default: a procedural city per reset, buildings within sensor range) or a .toml path")
    p.add_argument("--steps", type=int, default=200_000, help="env steps per measurement (default 200000)")
    p.add_argument("--rays", default="0,16", help="comma-separated lidar ray counts (default 0,16)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument("--vector", action="store_true",
                   help="the batched env: N = 1, 16, 256, 1024 (16 rays) beside SyncVectorEnv")
    p.add_argument("--sizes", default="1,16,256,1024", help="batch sizes for --vector")
    p.add_argument("--threads", type=int, default=0, help="threads of the batch for --vector (0: one per core)")


def main_from_args(args: argparse.Namespace) -> int:
    if args.steps <= 0:
        raise SystemExit("--steps must be a positive integer")
    if args.vector:
        sizes = tuple(int(n) for n in str(args.sizes).split(",") if n.strip())
        vrates = bench_vector(args.scenario if args.scenario != "random" else "case1", sizes,
                              num_threads=args.threads, seed=args.seed)
        if args.json:
            print(json.dumps([dict(asdict(r), speedup=r.speedup) for r in vrates]))
        else:
            print("env-steps per second, 16 lidar rays, rotor actions 0.1 + 0.1 N(0, 1), autoresets included")
            print("Rust batch: raw, GIL released; make_vec: the VectorEnv stepped from Python with infos;")
            print("ratio: make_vec over Gymnasium's SyncVectorEnv of N single envs, in this run")
            print(format_vector_table(vrates))
        return 0
    rays = tuple(int(r) for r in str(args.rays).split(",") if r.strip())
    rates = run(args.scenario, args.steps, rays, args.seed)
    if args.json:
        print(json.dumps({"machine": platform.processor() or platform.machine(),
                          "results": [dict(asdict(r), steps_per_s=r.steps_per_s) for r in rates]}))
    else:
        print(f"env-steps per second on {args.scenario}, rotor actions 0.1 + 0.1 N(0, 1), resets included")
        print(format_table(rates))
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m drone_buildings.bench", description=__doc__.splitlines()[0])
    add_arguments(p)
    return main_from_args(p.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
