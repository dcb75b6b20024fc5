"""Quick held-out evaluation of a trained agent, for docs/learning.md: a model and its env
sidecar (``<model>.env.json``) on procedural cities 0..N-1 (reset seeds the training never
drew: examples/train_sb3.py trains from seed 1,000,000 up) and on the paper's case1 and case2
over reset seeds 0..9 with ``randomize`` (each seed draws other drone parameters, so each is
another episode). All episodes of a family run in one Rust batch, the policy deterministic.

    python docs/learning_eval.py runs/ppo/model.zip [--cities 100] [--case-seeds 10] [--json]

Prints, per family: success rate, crashes, stalls, timeouts, and over the successes the flown
length over the exact optimum (2 m clearance) and the time to target. The full comparison with
the baselines, with confidence intervals, is ``drone-buildings evaluate`` (docs/evaluation.md).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np


def load(path: str):
    """The model (PPO, or RecurrentPPO when the zip says so) and its env kwargs."""
    import stable_baselines3 as sb3

    side = Path(path).with_suffix(".env.json")
    kw = json.loads(side.read_text()) if side.is_file() else {}
    try:
        return sb3.PPO.load(path, device="cpu"), kw, False
    except Exception:  # noqa: BLE001 - a recurrent policy's zip
        import sb3_contrib

        return sb3_contrib.RecurrentPPO.load(path, device="cpu"), kw, True


def run_family(model, recurrent: bool, n: int, scenario: str, kw: dict, extra: dict) -> list[dict]:
    """One episode for each of the `n` envs of a batch reset with seed 0 (env i: seed i)."""
    from drone_buildings.sb3 import make_vec_env

    venv = make_vec_env(n, scenario=scenario, **{**kw, **extra})
    venv.seed(0)
    obs = venv.reset()
    scen = [venv.core.scenario(i) for i in range(n)]
    optimal = [s.optimal_length(2.0) for s in scen]
    out: list[dict | None] = [None] * n
    state, starts = None, np.ones(n, dtype=bool)
    while any(o is None for o in out):
        if recurrent:
            act, state = model.predict(obs, state=state, episode_start=starts, deterministic=True)
        else:
            act, _ = model.predict(obs, deterministic=True)
        obs, _, dones, infos = venv.step(act)
        starts = dones
        for i in np.flatnonzero(dones):
            if out[i] is None:
                inf = infos[i]
                out[i] = dict(seed=int(i), success=bool(inf["is_success"]), collision=inf["collision"],
                              stalled=bool(inf.get("stalled", False)),
                              timeout=bool(inf["TimeLimit.truncated"]), path_length=inf["path_length"],
                              optimal=optimal[i], time=inf["time"])
    venv.close()
    return out  # type: ignore[return-value]


def summary(rows: list[dict]) -> dict:
    ok = [r for r in rows if r["success"]]
    ratio = [r["path_length"] / r["optimal"] for r in ok]
    return dict(episodes=len(rows), success=len(ok) / len(rows),
                crashes=sum(r["collision"] is not None for r in rows), stalls=sum(r["stalled"] for r in rows),
                timeouts=sum(r["timeout"] for r in rows),
                flown_over_optimal=float(np.mean(ratio)) if ratio else None,
                flown_over_optimal_max=float(np.max(ratio)) if ratio else None,
                time_to_target=float(np.mean([r["time"] for r in ok])) if ok else None)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("model")
    p.add_argument("--cities", type=int, default=100)
    p.add_argument("--case-seeds", type=int, default=10)
    p.add_argument("--randomize", type=float, default=0.05, help="spread of the paper cases' episodes (0.05)")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    model, kw, recurrent = load(args.model)
    kw = {k: v for k, v in kw.items() if k not in ("target_distance", "max_episode_s", "city")}
    t0 = time.perf_counter()
    res = {}
    if args.cities:
        res["random"] = summary(run_family(model, recurrent, args.cities, "random", kw, {}))
    for case in ("case1", "case2"):
        if args.case_seeds:
            res[case] = summary(run_family(model, recurrent, args.case_seeds, case, kw, {"randomize": args.randomize}))
    res["wall_s"] = round(time.perf_counter() - t0, 1)
    if args.json:
        print(json.dumps(res))
    else:
        for fam, s in res.items():
            if fam == "wall_s":
                continue
            fo = "-" if s["flown_over_optimal"] is None else f"{s['flown_over_optimal']:.3f} (max {s['flown_over_optimal_max']:.3f})"
            print(f"{fam:7s} success {s['success']:.0%} of {s['episodes']}  crashes {s['crashes']}  stalls {s['stalls']}  "
                  f"timeouts {s['timeouts']}  flown/optimal {fo}")
        print(f"({res['wall_s']} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
