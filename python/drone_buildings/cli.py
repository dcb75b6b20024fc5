"""The ``drone-buildings`` command line.

Subcommands:

- ``fly SCENARIO``: fly one episode and write its picture.
- ``bench``: env-steps per second (see ``drone_buildings.bench``).
- ``scenario NAME``: print a scenario as TOML, with its straight-line and optimal lengths.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import drone_buildings
from drone_buildings import DroneBuildingsError, bench
from drone_buildings.env import resolve_scenario

POLICIES = ("random", "hover")


def _policy(name: str, env: gym.Env, seed: int):
    if name == "random":
        env.action_space.seed(seed)
        return lambda obs: env.action_space.sample()
    if name == "hover":
        return lambda obs: np.zeros(env.action_space.shape, np.float32)
    raise DroneBuildingsError(f"unknown policy {name!r}; allowed: {', '.join(POLICIES)}")


def cmd_fly(args: argparse.Namespace) -> int:
    env = gym.make("DroneBuildings-v0", scenario=args.scenario, render_mode="rgb_array",
                   lidar_rays=args.lidar_rays)
    policy = _policy(args.policy, env, args.seed)
    obs, info = env.reset(seed=args.seed)
    scenario = env.unwrapped.scenario
    try:
        env.unwrapped.set_planned_path(scenario.optimal_path(2.0))
    except DroneBuildingsError:
        pass
    total, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total += float(reward)
        steps += 1
        if terminated or truncated:
            break
    result = {
        "scenario": scenario.name,
        "policy": args.policy,
        "seed": args.seed,
        "steps": steps,
        "return": total,
        "terminated": terminated,
        "truncated": truncated,
        **{k: info[k] for k in ("is_success", "collision", "distance", "path_length", "energy", "time")},
    }
    if args.out:
        _save_png(env.render(), Path(args.out))
        result["picture"] = str(args.out)
    if args.json:
        print(json.dumps(result))
    else:
        for k, v in result.items():
            print(f"{k:>12}: {v:.3f}" if isinstance(v, float) else f"{k:>12}: {v}")
    env.close()
    return 0


def _save_png(frame: np.ndarray, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    plt.imsave(path, frame)


def cmd_scenario(args: argparse.Namespace) -> int:
    s = resolve_scenario(args.name) if args.name != "random" else drone_buildings.Scenario.random(seed=args.seed)
    assert s is not None
    print(s.to_toml(), end="")
    print(f"# straight line: {s.straight_line:.2f} m")
    for c in (0.0, 1.0, 2.0, 3.0):
        print(f"# exact optimum with {c:g} m clearance: {s.optimal_length(c):.2f} m")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="drone-buildings", description="DroneBuildings-v0: a quadrotor flying between buildings.")
    p.add_argument("--version", action="version", version=drone_buildings.__version__)
    sub = p.add_subparsers(dest="command", required=True)

    fly = sub.add_parser("fly", help="fly one episode and write its picture")
    fly.add_argument("scenario", nargs="?", default="case1", help="case1, case2, random or a .toml path")
    fly.add_argument("--policy", default="hover", choices=POLICIES)
    fly.add_argument("--seed", type=int, default=0)
    fly.add_argument("--lidar-rays", type=int, default=16)
    fly.add_argument("--out", default=None, help="write the episode's picture here (PNG)")
    fly.add_argument("--json", action="store_true", help="print one JSON object")
    fly.set_defaults(func=cmd_fly)

    b = sub.add_parser("bench", help="env-steps per second")
    bench.add_arguments(b)
    b.set_defaults(func=bench.main_from_args)

    sc = sub.add_parser("scenario", help="print a scenario as TOML with its optimal lengths")
    sc.add_argument("name", help="case1, case2, random or a .toml path")
    sc.add_argument("--seed", type=int, default=0, help="seed for 'random'")
    sc.set_defaults(func=cmd_scenario)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except DroneBuildingsError as e:
        print(f"drone-buildings: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
