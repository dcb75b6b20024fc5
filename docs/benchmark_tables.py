"""The benchmark's tables in README.md, docs/evaluation.md and docs/benchmark.md, generated from
the committed records of docs/eval/benchmark/ (``drone-buildings benchmark ... --out
docs/eval/benchmark``, the command in docs/benchmark.md).

    python docs/benchmark_tables.py            # prints the tables
    python docs/benchmark_tables.py --update   # rewrites the blocks between the markers

``tests/test_benchmark.py`` fails when a block and the records disagree.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from drone_buildings import benchmark

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RECORDS = HERE / "eval" / "benchmark"
#: The shipped agent and the baselines it is compared with, as the run names them.
AGENT = "sb3:ppo:docs/eval/learned/model.zip"
BASELINES = ("planner-pid:hybrid:speed=5", "planner-pid-sensed:hybrid:speed=5")
ORDER = BASELINES + (AGENT, "random", "hover")
#: file -> which table its block holds
BLOCKS = {ROOT / "README.md": "comparison", HERE / "evaluation.md": "comparison", HERE / "benchmark.md": "full"}


def rows() -> list[dict]:
    res = benchmark.read_results(RECORDS)
    out = benchmark.table(res)
    rank = {p: i for i, p in enumerate(ORDER)}
    names = benchmark.test_split_names()
    return sorted(out, key=lambda r: (names.index(r["split"]), rank.get(r["policy"], len(rank)), r["policy"]))


def render(kind: str) -> str:
    rs = rows()
    if kind == "full":
        return benchmark.table_markdown(rs)
    return benchmark.comparison_markdown(rs, agent=AGENT, baselines=BASELINES)


def block_re(kind: str) -> re.Pattern[str]:
    return re.compile(rf"(<!-- benchmark-{kind}:begin -->\n)(.*?)(<!-- benchmark-{kind}:end -->)", re.S)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--update", action="store_true", help="rewrite the blocks in the docs")
    args = p.parse_args(argv)
    if not args.update:
        print(render("full"))
        print(render("comparison"))
        return 0
    for path, kind in BLOCKS.items():
        text = path.read_text(encoding="utf-8")
        new, n = block_re(kind).subn(lambda m, kind=kind: m.group(1) + render(kind) + m.group(3), text)
        if n != 1:
            print(f"{path}: no benchmark-{kind} block", file=sys.stderr)
            return 1
        path.write_text(new, encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
