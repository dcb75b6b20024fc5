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


def main_from_args(args: argparse.Namespace) -> int:
    if args.steps <= 0:
        raise SystemExit("--steps must be a positive integer")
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
