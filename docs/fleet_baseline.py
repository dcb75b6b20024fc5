"""The deconflicting fleet baseline measured (docs/fleet-baseline.md): 4 and 8 drones on
procedural cities, case1 and case2 (missions drawn from the seed, drone 0 on the case's own)
and Helsinki's tiles (missions drawn, and missions from the tile's own picks), each episode flown deconflicted and undelayed (the same missions and
plans, every delay zero). Writes every episode's record and the summary as JSON
(``--json``, default docs/eval/fleet/fleet_baseline.json) and the table between the markers of
``--doc`` (default docs/fleet-baseline.md).

    nice python3 docs/fleet_baseline.py --cities 20 --case-seeds 20 --tiles 21
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import statistics
import sys
import time
from pathlib import Path

from drone_buildings import DroneBuildingsError
from drone_buildings.benchmark import tiles
from drone_buildings.evaluate.stats import wilson_ci
from drone_buildings.fleet_baseline import CONTACT_KINDS, fly_fleet

ROOT = Path(__file__).resolve().parent.parent
BEGIN = "<!-- fleet-table:begin -->"
END = "<!-- fleet-table:end -->"
MODES = (("deconflicted", True), ("undelayed", False))


def _pairs(row: int, col: int):
    """Missions of a tile from its own mission picks: drone k flies pair k (each connected under
    the 2 m clearance by the pick), all on pair 0's map."""

    def missions(n: int) -> list[dict]:
        out = []
        for k in range(n):
            s = tiles.tile(row, col, k)
            out.append({"start": [float(v) for v in s.start], "target": [float(v) for v in s.target]})
        return out

    return missions


def episodes(cities: int, case_seeds: int, n_tiles: int):
    """(family, label, scenario, seed, missions) of every episode; ``missions(n)`` gives the
    missions of ``n`` drones, or is None for missions drawn from the seed."""
    for s in range(cities):
        yield "cities", f"random/{s}", "random", s, None
    for case in ("case1", "case2"):
        for s in range(case_seeds):
            yield case, f"{case}/{s}", case, s, None
    for row, col in tiles.usable_tiles()[:n_tiles]:
        yield "helsinki-drawn", f"helsinki/r{row}c{col}/0", tiles.tile(row, col, 0), 0, None
    for row, col in tiles.usable_tiles()[:n_tiles]:
        yield "helsinki-pairs", f"helsinki/r{row}c{col}/pairs", tiles.tile(row, col, 0), 0, _pairs(row, col)


def fly(scenario, seed: int, n: int, missions, deconflict: bool, speed: float, separation: float) -> dict:
    w0 = time.perf_counter()
    try:
        given = dict(n_drones=n) if missions is None else dict(missions=missions(n))
        rec = fly_fleet(scenario, seed=seed, deconflict=deconflict, speed=speed, separation=separation, **given)
    except DroneBuildingsError as e:  # no room for the missions, or a mission with no path
        return dict(error=f"{type(e).__name__}: {e}", wall_s=time.perf_counter() - w0)
    rec["wall_s"] = time.perf_counter() - w0
    return rec


def summary(recs: list[dict]) -> dict:
    flown = [r for r in recs if "error" not in r]
    ok = sum(r["fleet"]["success"] for r in flown)
    lo, hi = wilson_ci(ok, len(recs))
    drones = [d for r in flown for d in r["drones"]]
    contact_eps = sum(r["fleet"]["contacts"]["drone"] > 0 for r in flown)
    seps = [r["fleet"]["min_separation"] for r in flown if r["fleet"]["min_separation"] is not None]
    ratios = [d["flown_over_optimal"] for d in drones if d["flown_over_optimal"] is not None]
    makespans = [r["fleet"]["makespan"] for r in flown if r["fleet"]["success"]]
    planned = [r["fleet"]["planned_makespan"] for r in flown]
    delays = [d["delay"] for d in drones]
    return dict(
        episodes=len(recs),
        errors=len(recs) - len(flown),
        fleet_success=ok / len(recs) if recs else None,
        fleet_success_ci=[lo, hi],
        drone_success=sum(d["success"] for d in drones) / len(drones) if drones else None,
        episodes_with_drone_contact=contact_eps,
        contacts={k: sum(r["fleet"]["contacts"][k] for r in flown) for k in CONTACT_KINDS},
        truncated=sum(r["fleet"]["truncated"] for r in flown),
        min_separation=min(seps) if seps else None,
        median_min_separation=statistics.median(seps) if seps else None,
        planned_conflict_pairs=sum(len(r["fleet"]["planned_conflicts"]) for r in flown),
        makespan_mean=statistics.fmean(makespans) if makespans else None,
        planned_makespan_mean=statistics.fmean(planned) if planned else None,
        flown_over_optimal=statistics.fmean(ratios) if ratios else None,
        delayed_drones=sum(x > 0 for x in delays),
        delay_mean=statistics.fmean(delays) if delays else None,
        delay_max=max(delays) if delays else None,
    )


def _f(x, fmt: str) -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else fmt.format(x)


def table(summaries: dict) -> str:
    head = (
        "| maps | drones | flown | episodes | fleet success (95% CI) | drones reached | episodes with a "
        "drone-drone contact | contacts drone / building / ground / bounds | min separation, least "
        "(median) | makespan, fleets that reached (s) | planned makespan (s) | flown / optimum | delayed "
        "drones, mean / max delay (s) |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    )
    rows = [head]
    for key, s in summaries.items():
        fam, n, mode = key.split("|")
        c = s["contacts"]
        lo, hi = s["fleet_success_ci"]
        err = f" ({s['errors']} not flown)" if s["errors"] else ""
        rows.append(
            f"| {fam} | {n} | {mode} | {s['episodes']}{err} | {_f(s['fleet_success'], '{:.0%}')} "
            f"({lo:.0%}-{hi:.0%}) | {_f(s['drone_success'], '{:.1%}')} | {s['episodes_with_drone_contact']} | "
            f"{c['drone']} / {c['building']} / {c['ground']} / {c['out_of_bounds']} | "
            f"{_f(s['min_separation'], '{:.3f}')} ({_f(s['median_min_separation'], '{:.2f}')}) m | "
            f"{_f(s['makespan_mean'], '{:.0f}')} | {_f(s['planned_makespan_mean'], '{:.0f}')} | "
            f"{_f(s['flown_over_optimal'], '{:.3f}')} | "
            f"{s['delayed_drones']}, {_f(s['delay_mean'], '{:.1f}')} / {_f(s['delay_max'], '{:.1f}')} |"
        )
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cities", type=int, default=20, help="procedural cities, seeds 0..N-1")
    ap.add_argument("--case-seeds", type=int, default=20, help="reset seeds of case1 and case2 (missions drawn)")
    ap.add_argument("--tiles", type=int, default=21, help="Helsinki tiles (the usable ones, row by row; pair 0)")
    ap.add_argument("--drones", default="4,8")
    ap.add_argument("--speed", type=float, default=1.0, help="cruise speed, m/s")
    ap.add_argument("--separation", type=float, default=2.0, help="m")
    ap.add_argument("--json", type=Path, default=ROOT / "docs" / "eval" / "fleet" / "fleet_baseline.json")
    ap.add_argument("--doc", type=Path, default=ROOT / "docs" / "fleet-baseline.md")
    args = ap.parse_args(argv)
    sizes = [int(x) for x in args.drones.split(",")]
    t0 = time.perf_counter()
    records, groups = [], {}
    for fam, label, scenario, seed, missions in episodes(args.cities, args.case_seeds, args.tiles):
        for n in sizes:
            for mode, dc in MODES:
                r = fly(scenario, seed, n, missions, dc, args.speed, args.separation)
                r.update(family=fam, map=label, seed=seed, n_drones=n, mode=mode)
                records.append(r)
                groups.setdefault(f"{fam}|{n}|{mode}", []).append(r)
        print(f"{label}: {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    # families in episode order; in each, the sizes, then deconflicted before undelayed
    summaries = {k: summary(v) for k, v in groups.items()}
    out = dict(
        command="python3 docs/fleet_baseline.py " + " ".join(argv if argv is not None else sys.argv[1:]),
        settings=dict(
            cities=args.cities,
            case_seeds=args.case_seeds,
            tiles=args.tiles,
            drones=sizes,
            speed=args.speed,
            separation=args.separation,
        ),
        machine=platform.platform(),
        wall_s=time.perf_counter() - t0,
        summaries=summaries,
        episodes=records,
    )
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    text = table(summaries)
    print(text)
    if args.doc.exists():
        doc = args.doc.read_text(encoding="utf-8")
        if BEGIN in doc and END in doc:
            a, rest = doc.split(BEGIN, 1)
            _, b = rest.split(END, 1)
            args.doc.write_text(a + BEGIN + "\n" + text + "\n" + END + b, encoding="utf-8")
            print(f"wrote {args.doc}", file=sys.stderr)
    print(f"wrote {args.json} ({out['wall_s']:.0f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
