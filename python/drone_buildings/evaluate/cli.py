"""The ``drone-buildings evaluate`` command: its options and its main."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from drone_buildings import config
from drone_buildings._console import plural, verbosity, wrote
from drone_buildings._core import PLANNER_NAMES, ConfigError
from drone_buildings.evaluate.harness import evaluate
from drone_buildings.evaluate.policies import spec_forms
from drone_buildings.evaluate.records import RESULTS_CSV, RESULTS_JSONL, SUMMARY_MD, read_records
from drone_buildings.evaluate.runners import BACKENDS
from drone_buildings.evaluate.stats import summary_markdown


def add_evaluate_arguments(p: argparse.ArgumentParser) -> None:
    """The ``drone-buildings evaluate`` options."""
    p.add_argument(
        "--policy",
        action="append",
        required=True,
        metavar="SPEC",
        help=f"a policy spec: {spec_forms()} (planner-pid: the paper's planner and PID, knowing the map; "
        "-sensed: knowing only what its lidar has seen; baseline:<kind>: a baseline of the core's table); "
        f"algorithm: {', '.join(PLANNER_NAMES)}; repeat for more",
    )
    p.add_argument(
        "--scenarios",
        default="case1,case2",
        help="comma-separated: case1, case2, random:N (cities 0..N-1), random:A-B, path.toml (default: case1,case2)",
    )
    p.add_argument("--episodes", type=int, default=1, help="episodes per fixed scenario (default 1)")
    p.add_argument("--seed", type=int, default=0, help="first reset seed (default 0)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: CPU count)")
    p.add_argument("--out", default="results", help="results folder (default results/); reruns skip finished episodes")
    p.add_argument(
        "--env-kwargs",
        default="{}",
        metavar="JSON",
        help='gym.make kwargs for every policy, e.g. \'{"lidar_rays": 16, "max_episode_s": 60}\'; '
        f"the env's arguments and defaults: {config.help_text()}",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bars (--quiet also turns them off)")
    p.add_argument(
        "--backend",
        choices=BACKENDS,
        default="local",
        help="local: worker processes on this machine (default); ray: one Ray task per episode (docs/ray.md)",
    )
    p.add_argument(
        "--address",
        default=None,
        metavar="ADDR",
        help="with --backend ray: the cluster to join (e.g. auto, ray://head:10001); default: a local Ray instance",
    )


def evaluate_main(args: argparse.Namespace) -> int:
    """``drone-buildings evaluate``: runs ``evaluate`` and prints the summary of the given policies;
    130 on Ctrl-C (the finished episodes are kept)."""
    try:
        env_kwargs = json.loads(args.env_kwargs)
    except json.JSONDecodeError as e:
        raise ConfigError(f"--env-kwargs is not valid JSON: {e}") from e
    if not isinstance(env_kwargs, dict):
        raise ConfigError(f"--env-kwargs must be a JSON object; got {args.env_kwargs!r}")
    t0 = time.perf_counter()
    out = Path(args.out)
    before = len(read_records(out))
    try:
        records = evaluate(
            args.policy,
            args.scenarios,
            episodes=args.episodes,
            seed=args.seed,
            workers=args.workers,
            out=out,
            env_kwargs=env_kwargs,
            progress=not args.no_progress and verbosity(args) >= 0,
            backend=getattr(args, "backend", "local"),
            address=getattr(args, "address", None),
        )
    except KeyboardInterrupt:
        n = len(read_records(out))
        print(
            f"\ninterrupted: {plural(n, 'finished episode')} kept in {out / RESULTS_JSONL}; "
            "run the same command again to continue",
            file=sys.stderr,
        )
        return 130
    print(summary_markdown([r for r in records if r["policy"] in set(args.policy)]))
    new = len(records) - before
    what = plural(new, "record") if new == len(records) else f"{plural(new, 'new record')} ({len(records)} in all)"
    wrote(
        args,
        f"{what} to {out / RESULTS_JSONL} (and {RESULTS_CSV}, {SUMMARY_MD} beside it) "
        f"in {time.perf_counter() - t0:.1f} s",
        [out / RESULTS_JSONL, out / RESULTS_CSV, out / SUMMARY_MD],
    )
    return 0
