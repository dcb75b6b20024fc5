"""The sensed variant of the fleet baseline (ORCA on each drone's own exact path,
``drone_buildings.fleet_orca``) beside the same followers without the buildings in the
avoidance and without any avoidance, measured on procedural cities, the paper's map and
Helsinki's usable tiles with 4 and 8 drones (missions drawn from the seed); writes
``docs/eval/fleet/fleet_orca.json`` and prints the table of docs/fleet-baseline.md, section 4.

    python docs/fleet_orca_study.py --cities 10 --case-seeds 10 --tiles 21 --workers 2
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import time
from pathlib import Path

import numpy as np
from drone_buildings.fleet_orca import fly_fleet_orca

OUT = Path(__file__).resolve().parent / "eval" / "fleet" / "fleet_orca.json"

#: The variants flown, by their table name: (orca, buildings).
MODES = {"ORCA + buildings": (True, True), "ORCA": (True, False), "no avoidance": (False, False)}


def _scenario(group: str, key: int):
    if group == "helsinki":
        from drone_buildings.benchmark import tiles

        r, c = tiles.usable_tiles()[key]
        return tiles.tile(r, c), 0
    return ("random" if group == "cities" else group), key


def _fly(job: tuple) -> dict:
    group, key, n, mode, speed = job
    scenario, seed = _scenario(group, key)
    orca, buildings = MODES[mode]
    r = fly_fleet_orca(scenario, n_drones=n, seed=seed, orca=orca, buildings=buildings, speed=speed)
    return dict(maps=group, n_drones=n, flown=mode, seed=seed, key=key, **r)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--cities", type=int, default=10)
    p.add_argument("--case-seeds", type=int, default=10)
    p.add_argument("--tiles", type=int, default=21, help="Helsinki's usable tiles, the first this many")
    p.add_argument("--speed", type=float, default=2.0)
    p.add_argument("--workers", type=int, default=1)
    args = p.parse_args(argv)
    groups = [("cities", range(args.cities))]
    groups += [(c, range(args.case_seeds)) for c in ("case1", "case2")]
    groups += [("helsinki", range(args.tiles))]
    jobs = [(g, k, n, m, args.speed) for g, keys in groups for n in (4, 8) for m in MODES for k in keys]
    t0 = time.perf_counter()
    if args.workers > 1:
        with mp.get_context("spawn").Pool(args.workers) as pool:
            records = pool.map(_fly, jobs, chunksize=1)
    else:
        records = [_fly(j) for j in jobs]
    rows = []
    print(
        "| maps | drones | flown | episodes | fleet success | drones reached | contacts drone / building / ground / bounds | min separation, least (median) | makespan (s) | flown / optimum |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, _ in groups:
        for n in (4, 8):
            for mode in MODES:
                fl = [r["fleet"] for r in records if (r["maps"], r["n_drones"], r["flown"]) == (name, n, mode)]
                c = {k: sum(f["contacts"][k] for f in fl) for k in ("drone", "building", "ground", "out_of_bounds")}
                seps = [f["min_separation"] for f in fl]
                spans = [f["makespan"] for f in fl if f["makespan"] is not None]
                ratios = [f["flown_over_optimal"] for f in fl if f["flown_over_optimal"] is not None]
                row = dict(
                    maps=name,
                    drones=n,
                    flown=mode,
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
