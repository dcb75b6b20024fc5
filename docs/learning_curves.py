"""Learning curves for docs/learning.md: success rate and mean return of the training episodes
against steps, from the ``progress.csv`` files examples/train_sb3.py writes (the same figure
``drone-buildings report --training LABEL=progress.csv`` adds to a report).

    python docs/learning_curves.py --out docs/eval/learning_curves.png seed0=runs/f0/progress.csv ...
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from drone_buildings.report import plot_learning_curves


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("runs", nargs="+", help="label=path/to/progress.csv")
    p.add_argument("--out", required=True)
    args = p.parse_args(argv)
    plot_learning_curves(dict(r.split("=", 1) for r in args.runs), Path(args.out))
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
