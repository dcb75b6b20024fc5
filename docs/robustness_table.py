"""Both baselines (``PlannerPidPolicy("hybrid")`` with full knowledge, and with
``knowledge="sensed"``: 16 rays, 30 m) over speed x wind x observation noise, on case1, case2
and procedural cities: success (the target reached without contact) and the true maximum
tracking error (the env's true position, ``info["true_position"]``, against the reference the
policy aimed at, over the whole flight including the take-off), as the evaluation harness
measures them.

Each flight goes through the package's one episode loop, ``fly_episode``, with the harness's
measurement (``drone_buildings.evaluate.episode``). ``--json F`` writes the rows; ``--markdown
OLD.json NEW.json`` prints the table of docs/robustness.md with two runs side by side (the
"before" column of that table came from an older build of this script, which read the
reference itself where that build's policy had no ``reference()``).

    python docs/robustness_table.py --json new.json
    python docs/robustness_table.py --markdown old.json new.json
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp

import drone_buildings  # noqa: F401  (registers the env)
import gymnasium as gym
import numpy as np
from drone_buildings import PlanningError, Scenario
from drone_buildings.baselines import PlannerPidPolicy
from drone_buildings.evaluate.episode import _TruePath
from drone_buildings.loop import fly_episode

NOISE = {
    "none": None,
    "tenth": {"position": 0.05, "velocity": 0.02, "attitude": 0.002, "rates": 0.005},
    "full": {"position": 0.5, "velocity": 0.2, "attitude": 0.02, "rates": 0.05},
}
WIND = {"none": None, "3 m/s": (3.0, 0.0, 0.0), "6 m/s + gusts 1.5": {"velocity": (6.0, 0.0, 0.0), "gust": 1.5}}
SPEEDS = (1.0, 3.0, 5.0)
SCENARIOS = ("case1", "case2", 0, 1, 2, 3)


def fly(cell: tuple) -> dict:
    """One flight through the package's one loop (``fly_episode``), the true maximum tracking
    error measured as the harness measures it (``_TruePath``: the true position at each
    observation against the reference the policy aimed at for it)."""
    knowledge, speed, wind, noise, sc = cell
    kw = {"lidar_rays": 16, **PlannerPidPolicy.env_kwargs}
    if WIND[wind] is not None:
        kw["wind"] = WIND[wind]
    if NOISE[noise] is not None:
        kw["obs_noise"] = NOISE[noise]
    env = gym.make("DroneBuildings-v0", scenario=sc if isinstance(sc, str) else Scenario.random(seed=sc), **kw)
    policy = PlannerPidPolicy("hybrid", speed=speed, knowledge=knowledge, record=False)
    measured = _TruePath(policy)
    try:
        r = fly_episode(env, policy, seed=0, on_step=measured, finish=False)
    except PlanningError as e:  # a plan that fails is a failed flight
        return {"ok": False, "err": None, "why": type(e).__name__}
    info = r["info"]
    ok = bool(info["is_success"]) and info["collision"] is None
    return {
        "ok": ok,
        "err": measured.max_error or 0.0,
        "why": info["collision"] or ("time limit" if r["truncated"] else None),
        "t": float(info["time"]),
    }


def cells() -> list[tuple]:
    return [
        (k, v, w, n, sc) for k in ("full", "sensed") for v in SPEEDS for w in WIND for n in NOISE for sc in SCENARIOS
    ]


def rows(results: list[tuple[tuple, dict]]) -> list[dict]:
    groups: dict[tuple, list[dict]] = {}
    for (k, v, w, n, _sc), r in results:
        groups.setdefault((k, v, w, n), []).append(r)
    out = []
    for (k, v, w, n), rs in groups.items():
        errs = [r["err"] for r in rs if r["err"] is not None]
        out.append(
            {
                "baseline": k,
                "speed": v,
                "wind": w,
                "noise": n,
                "ok": sum(r["ok"] for r in rs),
                "n": len(rs),
                "median_err": float(np.median(errs)) if errs else None,
                "worst_err": max(errs) if errs else None,
                "fails": sorted({str(r["why"]) for r in rs if not r["ok"]}),
            }
        )
    return out


def markdown(old: list[dict], new: list[dict]) -> str:
    key = lambda r: (r["baseline"], r["speed"], r["wind"], r["noise"])  # noqa: E731
    before = {key(r): r for r in old}
    cm = lambda v: "-" if v is None else f"{100 * v:.1f}"  # noqa: E731
    lines = [
        "| baseline | speed m/s | wind | noise | success | max err cm, median / worst | before: success | before: worst cm |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in new:
        b = before.get(key(r))
        lines.append(
            f"| {r['baseline']} | {r['speed']:g} | {r['wind']} | {r['noise']} | {r['ok']}/{r['n']} | "
            f"{cm(r['median_err'])} / {cm(r['worst_err'])} | "
            + (f"{b['ok']}/{b['n']} | {cm(b['worst_err'])} |" if b else "- | - |")
        )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="write the rows here")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--markdown", nargs=2, metavar=("OLD", "NEW"), help="print the table from two --json files")
    a = ap.parse_args()
    if a.markdown:
        old, new = (json.load(open(p)) for p in a.markdown)
        print(markdown(old, new))
        return
    todo = cells()
    with mp.Pool(a.workers) as pool:
        results = list(zip(todo, pool.map(fly, todo, chunksize=1)))
    out = rows(results)
    for r in out:
        print(r)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
