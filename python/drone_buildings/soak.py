"""A soak run: many batched env steps with random actions and autoresets, checking that every
observation and reward stays finite and inside the space and that resident memory stays flat
after warm-up.

``python -m drone_buildings.soak --steps 10000000`` prints one JSON object (the counts, the
rate, the memory samples in MiB and their growth after warm-up); exit code 1 if any step gave
a bad value."""

from __future__ import annotations

import argparse
import json
import os
import time
from typing import Any

import numpy as np

from drone_buildings._console import add_output_arguments, progress, status
from drone_buildings.vector import DroneBuildingsVectorEnv


def rss_mib() -> float:
    """Resident memory of this process, MiB (Linux /proc; nan elsewhere)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    except OSError:
        return float("nan")


def soak(
    steps: int = 10_000_000,
    num_envs: int = 256,
    scenario: str = "random",
    seed: int = 0,
    samples: int = 10,
    progress: Any = None,
    **env_kwargs,
) -> dict:
    """Runs ``steps`` env-steps; returns the counts and the memory samples (MiB). ``progress``
    (a tqdm bar) counts the env-steps and shows the resident memory."""
    v = DroneBuildingsVectorEnv(num_envs, scenario=scenario, **env_kwargs)
    low, high = v.single_observation_space.low, v.single_observation_space.high
    rng = np.random.default_rng(seed)
    obs, _ = v.reset(seed=seed)
    batches = max(steps // num_envs, 1)
    every = max(batches // samples, 1)
    memory, episodes, bad = [], 0, 0
    if progress is not None:
        progress.total = batches * num_envs
    t0 = time.perf_counter()
    # a pool of pre-drawn actions (uniform, and around hover so that drones fly), reused
    pool = np.concatenate(
        [rng.uniform(-1, 1, (64, num_envs, 4)), np.clip(0.1 + 0.15 * rng.standard_normal((64, num_envs, 4)), -1, 1)]
    ).astype(np.float32)
    for k in range(batches):
        obs, rew, term, trunc, _ = v.step(pool[k % len(pool)])
        episodes += int(term.sum() + trunc.sum())
        if not (np.isfinite(obs).all() and np.isfinite(rew).all() and (obs >= low).all() and (obs <= high).all()):
            bad += 1
        if k % every == 0:
            memory.append(round(rss_mib(), 1))
            if progress is not None:
                status(progress, f"{memory[-1]:.0f} MiB resident, episodes {episodes}, bad steps {bad}")
        if progress is not None and (k + 1) % 64 == 0:
            progress.update(64 * num_envs)
    if progress is not None:
        progress.update(batches * num_envs - progress.n)
    memory.append(round(rss_mib(), 1))
    seconds = time.perf_counter() - t0
    return {
        "env_steps": batches * num_envs,
        "num_envs": num_envs,
        "episodes": episodes,
        "bad_steps": bad,
        "seconds": seconds,
        "env_steps_per_s": batches * num_envs / seconds,
        "rss_mib": memory,
        "rss_growth_after_warmup_mib": memory[-1] - memory[1] if len(memory) > 2 else 0.0,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m drone_buildings.soak",
        description=" ".join(__doc__.split("\n\n")[0].split()),
        epilog=" ".join(__doc__.split("\n\n")[1].split()).replace("``", "'"),
    )
    p.add_argument("--steps", type=int, default=10_000_000, help="env-steps in all (default 10000000)")
    p.add_argument("--envs", type=int, default=256, help="envs in the batch (default 256)")
    p.add_argument(
        "--scenario",
        default="random",
        help="case1, case2, random (default: a new procedural city per reset) or a .toml path",
    )
    p.add_argument("--seed", type=int, default=0, help="reset seed and action seed (default 0)")
    p.add_argument(
        "--max-episode-s", type=float, default=20.0, help="episode time limit, s (default 20: many autoresets)"
    )
    add_output_arguments(p, top_level=True)
    args = p.parse_args(argv)
    if args.steps <= 0 or args.envs <= 0:
        raise SystemExit("--steps and --envs must be positive integers")
    with progress(
        args, total=max(args.steps // args.envs, 1) * args.envs, desc="soak", unit="env-step", unit_scale=True
    ) as bar:
        r = soak(args.steps, args.envs, args.scenario, args.seed, progress=bar, max_episode_s=args.max_episode_s)
    print(json.dumps(r))
    return 0 if r["bad_steps"] == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
