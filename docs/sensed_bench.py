"""Figures of the sensed-knowledge baseline (docs/sensed.md): case1, case2 and procedural cities
(16 lidar rays, 30 m range). Writes a markdown table (``--out``, default docs/sensed.md).

    python docs/sensed_bench.py --cities 100 --speeds 1,2,3,5
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import statistics
import sys
import time

import drone_buildings
import gymnasium as gym
from drone_buildings.baselines import PlannerPidPolicy, fly_episode


def fly(scenario, seed=0, algorithm="hybrid", speed=1.0):
    env = gym.make("DroneBuildings-v0", scenario=scenario, lidar_rays=16, **PlannerPidPolicy.env_kwargs)
    policy = PlannerPidPolicy(algorithm, knowledge="sensed", seed=seed, speed=speed, record=False)
    w0 = time.perf_counter()
    out = fly_episode(env, policy, seed=seed)
    wall = time.perf_counter() - w0
    sc = env.unwrapped.scenario
    info = out["info"]
    reps = policy.replans()
    opt = sc.optimal_length(2.0)
    contact = info["collision"] is not None
    reached = bool(info["is_success"])
    return {
        "name": sc.name,
        "speed": speed,
        "reached": reached,
        "contact": contact,
        "ok": reached and not contact,
        "flown": float(info["path_length"]),
        "opt": float(opt),
        "time": float(info["time"]),
        "replans": len(reps) - 1,
        "failed": sum(1 for r in reps if not r["ok"]),
        "cpu": [float(r["cpu_s"]) for r in reps[1:]],
        "wall": wall,
    }


def _fly(job):
    label, sc, speed, algorithm = job
    r = fly(sc, algorithm=algorithm, speed=speed)
    r["label"] = label
    return r


def _summary(sel):
    cpu = [c for r in sel for c in r["cpu"]]
    ok = [r for r in sel if r["ok"]]
    ratios = [r["flown"] / r["opt"] for r in ok]
    return (
        f"{len(ok)}/{len(sel)} | {sum(r['contact'] for r in sel)} | "
        f"{statistics.median(ratios) if ratios else float('nan'):.3f} | "
        f"{statistics.median([r['time'] for r in ok]) if ok else float('nan'):.1f} | "
        f"{statistics.median([r['replans'] for r in sel]):g} | "
        f"{1e3 * statistics.median(cpu) if cpu else 0:.2f} / {1e3 * max(cpu, default=0):.2f} | "
        f"{sum(c > 0.010 for c in cpu)}/{len(cpu)}"
    )


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--cities", type=int, default=100)
    ap.add_argument("--first", type=int, default=0)
    ap.add_argument("--cases", default="case1,case2")
    ap.add_argument("--speeds", default="1,2,3,5", help="cruise speeds, m/s, comma-separated")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="docs/sensed.md")
    ap.add_argument("--algorithm", default="hybrid")
    a = ap.parse_args(argv)
    speeds = [float(v) for v in a.speeds.split(",") if v]
    scen = [(c, c) for c in a.cases.split(",") if c]
    scen += [(f"city{k}", drone_buildings.Scenario.random(seed=k)) for k in range(a.first, a.first + a.cities)]
    jobs = [(label, sc, v, a.algorithm) for v in speeds for label, sc in scen]
    with mp.Pool(a.workers) as pool:
        rows = pool.map(_fly, jobs, chunksize=1)
    for r in rows:
        print(
            f"{r['label']:8s} {r['speed']:g} m/s ok={r['ok']} contact={r['contact']} ratio={r['flown'] / r['opt']:.3f} "
            f"t={r['time']:.1f}s replans={r['replans']}",
            flush=True,
        )
    lines = [
        "# Sensed-knowledge baseline: figures",
        "",
        f"`python docs/sensed_bench.py --cities {a.cities} --speeds {a.speeds} --algorithm {a.algorithm}` "
        "(16 lidar rays, 30 m range, Table 5 budget; optimum = `scenario.optimal_length(2.0)`; time = time to "
        "the target, of the successful flights; CPU per replan = thread CPU time of each plan after the first). "
        "How the pilot keeps its stopping path inside seen-free space: the speed governor in "
        "`src/baseline/sensed.rs` and the seen-free cells in `src/world/seen.rs`.",
        "",
        "| speed m/s | group | success without contact | contacts | median flown / optimum | median time s | "
        "median replans | CPU per replan median / max ms | replans over 10 ms |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for v in speeds:
        for group, pre in (("paper cases", "case"), ("cities", "city")):
            sel = [r for r in rows if r["speed"] == v and r["label"].startswith(pre)]
            if sel:
                lines.append(f"| {v:g} | {group} | {_summary(sel)} |")
    top = max(speeds)
    lines += [
        "",
        f"Every flight at {top:g} m/s:",
        "",
        "| flight | success | contact | flown m | optimum m | ratio | time s | replans | failed | CPU/replan median ms | max ms |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        if r["speed"] != top:
            continue
        lines.append(
            f"| {r['label']} | {'yes' if r['ok'] else 'NO'} | {'yes' if r['contact'] else 'no'} | {r['flown']:.1f} | "
            f"{r['opt']:.1f} | {r['flown'] / r['opt']:.3f} | {r['time']:.1f} | {r['replans']} | {r['failed']} | "
            f"{1e3 * statistics.median(r['cpu']) if r['cpu'] else 0:.2f} | {1e3 * max(r['cpu'], default=0):.2f} |"
        )
    text = "\n".join(lines) + "\n"
    print(text)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text)


if __name__ == "__main__":
    main(sys.argv[1:])
