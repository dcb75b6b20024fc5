"""Quick held-out evaluation of a trained agent, for docs/learning.md: a model and its env
sidecar (``<model>.env.json``) on procedural cities 0..N-1 (reset seeds the training never
drew: examples/train_sb3.py trains from seed 1,000,000 up) and on the paper's case1 and case2
over reset seeds 0..9 with ``randomize`` (each seed draws other drone parameters, so each is
another episode). All episodes of a family run in one Rust batch, the policy deterministic.

    python docs/learning_eval.py runs/ppo/model.zip [--cities 100] [--case-seeds 10] [--json] [--out F]

Prints, per family: success rate, crashes, stalls, timeouts, and over the successes the flown
length over the exact optimum (2 m clearance) and the time to target. The full comparison with
the baselines, with confidence intervals, is ``drone-buildings evaluate`` (docs/evaluation.md).
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from drone_buildings.validation import evaluate_families


def load(path: str):
    """The model (PPO, or RecurrentPPO when the zip says so) and its env kwargs (its sidecar)."""
    from drone_buildings.checkpoints import load_sb3, read_sidecar

    return load_sb3(path), read_sidecar(path)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("model")
    p.add_argument("--cities", type=int, default=100)
    p.add_argument("--case-seeds", type=int, default=10)
    p.add_argument("--randomize", type=float, default=0.05, help="spread of the paper cases' episodes (0.05)")
    p.add_argument(
        "--env-kwargs",
        default=None,
        metavar="JSON",
        help="gym.make arguments over the sidecar's for every family, e.g. '{\"wind\": [2, 0]}'",
    )
    p.add_argument("--json", action="store_true")
    p.add_argument(
        "--out",
        default=None,
        metavar="JSONL",
        help="append one line (the model, the arguments and the result) to this file, as "
        "docs/eval/learned/conditions.jsonl holds them for docs/learning.md's table (docs/tables.py)",
    )
    args = p.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    model, kw = load(args.model)
    kw = {k: v for k, v in kw.items() if k != "max_episode_s"}
    if args.env_kwargs:
        kw.update(json.loads(args.env_kwargs))
    t0 = time.perf_counter()
    # the held-out test: cities 0..N-1 and case seeds 0..9 (validation uses others)
    res = evaluate_families(model, kw, args.cities, args.case_seeds, city_seed=0, case_seed=0, randomize=args.randomize)
    res["wall_s"] = round(time.perf_counter() - t0, 1)
    if args.out:
        line = {
            "model": args.model,
            "env_kwargs": json.loads(args.env_kwargs) if args.env_kwargs else {},
            "randomize": args.randomize,
            "cities": args.cities,
            "case_seeds": args.case_seeds,
            "result": res,
        }
        with open(args.out, "a", encoding="utf-8") as f:
            f.write(json.dumps(line) + "\n")
    if args.json:
        print(json.dumps(res))
    else:
        for fam, s in res.items():
            if fam == "wall_s":
                continue
            fo = (
                "-"
                if s["flown_over_optimal"] is None
                else f"{s['flown_over_optimal']:.3f} (max {s['flown_over_optimal_max']:.3f})"
            )
            print(
                f"{fam:7s} success {s['success']:.0%} of {s['episodes']}  crashes {s['crashes']}  stalls {s['stalls']}  "
                f"timeouts {s['timeouts']}  flown/optimal {fo}"
            )
        print(f"({res['wall_s']} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
