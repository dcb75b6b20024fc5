"""The sensed variant of the fleet baseline (ORCA on each drone's own exact path,
``drone_buildings.fleet_orca``) beside the same followers without the avoidance, measured on
procedural cities and the paper's map with 4 and 8 drones (missions drawn from the seed); writes
``docs/eval/fleet/fleet_orca.json`` and prints the table of docs/fleet-baseline.md, section 5.

    python docs/fleet_orca_study.py --cities 10 --case-seeds 5
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from drone_buildings.fleet_orca import fly_fleet_orca

OUT = Path(__file__).resolve().parent / "eval" / "fleet" / "fleet_orca.json"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--cities", type=int, default=10)
    p.add_argument("--case-seeds", type=int, default=5)
    p.add_argument("--speed", type=float, default=2.0)
    args = p.parse_args(argv)
    groups = [("cities", "random", range(args.cities))]
    groups += [(c, c, range(args.case_seeds)) for c in ("case1", "case2")]
    t0 = time.perf_counter()
    rows, records = [], []
    print(
        "| maps | drones | flown | episodes | fleet success | drones reached | contacts drone / building / ground / bounds | min separation, least (median) | makespan (s) | flown / optimum |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, scenario, seeds in groups:
        for n in (4, 8):
            for orca in (True, False):
                fl = []
                for s in seeds:
                    r = fly_fleet_orca(scenario, n_drones=n, seed=s, orca=orca, speed=args.speed)
                    records.append(dict(maps=name, n_drones=n, orca=orca, seed=s, **r))
                    fl.append(r["fleet"])
                c = {k: sum(f["contacts"][k] for f in fl) for k in ("drone", "building", "ground", "out_of_bounds")}
                seps = [f["min_separation"] for f in fl]
                spans = [f["makespan"] for f in fl if f["makespan"] is not None]
                ratios = [f["flown_over_optimal"] for f in fl if f["flown_over_optimal"] is not None]
                row = dict(
                    maps=name,
                    drones=n,
                    flown="ORCA" if orca else "no avoidance",
                    episodes=len(fl),
                    fleet_success=float(np.mean([f["success"] for f in fl])),
                    reached=sum(f["reached"] for f in fl) / (n * len(fl)),
                    contacts=c,
                    least_separation=min(seps),
                    median_separation=float(np.median(seps)),
                    makespan=float(np.mean(spans)) if spans else None,
                    flown_over_optimum=float(np.mean(ratios)) if ratios else None,
                )
                rows.append(row)
                span = "-" if row["makespan"] is None else f"{row['makespan']:.0f}"
                ratio = "-" if row["flown_over_optimum"] is None else f"{row['flown_over_optimum']:.3f}"
                print(
                    f"| {name} | {n} | {row['flown']} | {len(fl)} | {100 * row['fleet_success']:.0f}% | "
                    f"{100 * row['reached']:.1f}% | {c['drone']} / {c['building']} / {c['ground']} / {c['out_of_bounds']} | "
                    f"{row['least_separation']:.3f} ({row['median_separation']:.2f}) m | {span} | {ratio} |",
                    flush=True,
                )
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(dict(args=vars(args), rows=rows, records=records), indent=1) + "\n")
    print(f"wrote {OUT} ({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
