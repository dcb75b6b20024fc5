"""The ``drone-buildings benchmark`` command: its options and its main."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from drone_buildings._console import plural, verbosity, wrote
from drone_buildings.benchmark.protocol import VERSION, VERSIONS
from drone_buildings.benchmark.run import describe, run, table, table_markdown
from drone_buildings.evaluate.policies import spec_forms
from drone_buildings.evaluate.runners import BACKENDS

TABLE_MD = "benchmark.md"


def add_benchmark_arguments(p: argparse.ArgumentParser) -> None:
    """The ``drone-buildings benchmark`` options."""
    p.add_argument(
        "--policy",
        action="append",
        default=None,
        metavar="SPEC",
        help=f"what `drone-buildings evaluate --policy` takes: {spec_forms()}; repeat for more",
    )
    p.add_argument(
        "--splits",
        default=None,
        metavar="NAMES",
        help="comma-separated split names (default: every test split; --list shows them)",
    )
    p.add_argument(
        "--benchmark-version",
        default=VERSION,
        choices=None,
        metavar="V",
        help=f"the benchmark version ({', '.join(VERSIONS)}; default {VERSION})",
    )
    p.add_argument(
        "--out", default="benchmark", help="results folder (default benchmark/); reruns skip finished episodes"
    )
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: CPU count)")
    p.add_argument(
        "--limit",
        type=int,
        default=None,
        metavar="N",
        help="at most N cities, tiles and cases of each split (a smoke run, not the benchmark's figure)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bars (--quiet also turns them off)")
    p.add_argument(
        "--backend",
        choices=BACKENDS,
        default="local",
        help="local: worker processes on this machine (default); ray: one Ray task per episode (docs/ray.md)",
    )
    p.add_argument("--address", default=None, metavar="ADDR", help="with --backend ray: the cluster to join")
    p.add_argument("--list", action="store_true", help="print the splits (JSON lines) and exit")
    p.add_argument("--json", action="store_true", help="print the table's rows as JSON instead of markdown")


def benchmark_main(args: argparse.Namespace) -> int:
    """``drone-buildings benchmark``: flies the policies on the splits and prints the table; 130 on
    Ctrl-C (the finished episodes are kept)."""
    from drone_buildings._core import ConfigError

    if args.list:
        print(describe(args.benchmark_version))
        return 0
    if not args.policy:
        raise ConfigError("give at least one --policy (or --list to see the splits)")
    t0 = time.perf_counter()
    out = Path(args.out)
    try:
        results = run(
            args.policy,
            args.splits,
            version=args.benchmark_version,
            out=out,
            workers=args.workers,
            backend=args.backend,
            address=args.address,
            limit=args.limit,
            progress=not args.no_progress and verbosity(args) >= 0,
        )
    except KeyboardInterrupt:
        print(
            f"\ninterrupted: the finished episodes are kept under {out}; run the same command again to continue",
            file=sys.stderr,
        )
        return 130
    rows = table(results)
    md = table_markdown(rows)
    if args.json:
        print(json.dumps(rows))
    else:
        print(md)
    path = out / args.benchmark_version / TABLE_MD
    path.write_text(md, encoding="utf-8")
    n = sum(len(v) for v in results.values())
    wrote(
        args,
        f"{plural(n, 'record')} under {out / args.benchmark_version} and the table to {path} "
        f"in {time.perf_counter() - t0:.1f} s",
        [path],
    )
    return 0
