"""Learning curves for docs/learning.md: success rate and mean return of the training episodes
against steps, from the ``progress.csv`` files examples/train_sb3.py writes (stable-baselines3's
CSV logger: ``rollout/success_rate`` and ``rollout/ep_rew_mean`` over the last 100 episodes,
``curriculum/level``).

    python docs/learning_curves.py --out docs/eval/learning_curves.png label1=run1/progress.csv label2=...
"""

from __future__ import annotations

import argparse
import csv
import sys


def read(path: str) -> dict[str, list[float]]:
    cols: dict[str, list[float]] = {"steps": [], "success": [], "return": [], "level": []}
    with open(path) as f:
        for row in csv.DictReader(f):
            if not row.get("rollout/success_rate"):
                continue
            cols["steps"].append(float(row["time/total_timesteps"]))
            cols["success"].append(float(row["rollout/success_rate"]))
            cols["return"].append(float(row["rollout/ep_rew_mean"]))
            cols["level"].append(float(row.get("curriculum/level") or 0))
    return cols


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("runs", nargs="+", help="label=path/to/progress.csv")
    p.add_argument("--out", required=True)
    args = p.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for spec in args.runs:
        label, path = spec.split("=", 1)
        c = read(path)
        ax[0].plot(c["steps"], c["success"], label=label)
        ax[1].plot(c["steps"], c["return"], label=label)
    ax[0].set(xlabel="training steps", ylabel="success (last 100 training episodes)", ylim=(0, 1))
    ax[1].set(xlabel="training steps", ylabel="mean return (last 100 training episodes)")
    for a in ax:
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=7)
    fig.suptitle("training episodes: the target distance follows the curriculum, so success dips at each level")
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
