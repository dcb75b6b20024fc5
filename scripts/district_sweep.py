"""The exact planner and the hybrid planner on districts that differ from the tiled town of
``bench --scale`` (docs/scale.md, section 2): the same town turned by 30 degrees
(``Scenario.turned``), and
procedural cities of 20,000 and 35,000 box buildings, each with two draws of ten start/target
pairs 2-5 km apart (``scale.district_pairs``). Prints one markdown row per map and draw:
the exact optimum's time (the map's obstacles already built), the hybrid plan's time at
``scale.HYBRID_BUDGET`` x ``scale.HYBRID_BUDGET`` with its corridor search at
``scale.HYBRID_CORRIDOR_M``, how many plans are within 1% of the optimum, the largest gap and
how many are collision-free.

    python scripts/district_sweep.py           # the whole sweep, a few minutes
    python scripts/district_sweep.py --quick   # one small map, two pairs (the test's run)
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

from drone_buildings import Scenario, scale
from drone_buildings.planning import plan


def row(name: str, sc: Scenario, pair_seed: int, pairs: int, clearance: float = 2.0) -> str:
    sc.optimal_length(clearance)  # the map's obstacles, built and kept
    exact, hybrid, gaps, free = [], [], [], 0
    for x in scale.district_pairs(sc, pairs, seed=pair_seed, clearance=clearance):
        t = time.perf_counter()
        x.optimal_length(clearance)
        exact.append(time.perf_counter() - t)
        h = plan(
            x,
            "hybrid",
            seed=0,
            clearance=clearance,
            corridor=scale.HYBRID_CORRIDOR_M,
            iterations=scale.HYBRID_BUDGET,
            population=scale.HYBRID_BUDGET,
        )
        hybrid.append(h.seconds)
        gaps.append(100.0 * h.gap)
        free += bool(h.collision_free)

    def spread(v: list[float], digits: int) -> str:
        return f"{statistics.median(v):.{digits}f} ({min(v):.{digits}f}-{max(v):.{digits}f})"

    n = len(gaps)
    return (
        f"| {name} | {pair_seed} | {len(sc):,} | {spread(exact, 3)} | {spread(hybrid, 2)} | "
        f"{sum(g <= 1.0 for g in gaps)} of {n} | {max(gaps):.2f}% | {free} of {n} |"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="one small map, two pairs")
    args = ap.parse_args()
    maps: dict[str, Callable[[], Scenario]]
    if args.quick:
        maps = {
            "tiled-2k-turned30": lambda: Scenario.from_geojson(scale.tiled_town(2000), lonlat=False, seed=0).turned(
                30.0
            )
        }
        draws, pairs = (0,), 2
    else:
        maps = {
            "tiled-20k": lambda: Scenario.from_geojson(scale.tiled_town(20_000), lonlat=False, seed=0),
            "tiled-20k-turned30": lambda: Scenario.from_geojson(scale.tiled_town(20_000), lonlat=False, seed=0).turned(
                30.0
            ),
            "procedural-20k": lambda: Scenario.random(0, size_x=7500.0, size_y=7500.0),
            "procedural-35k": lambda: Scenario.random(1, size_x=10_000.0, size_y=10_000.0),
        }
        draws, pairs = (0, 1), 10
    print(
        "| map | pairs' seed | buildings | exact optimum (s), median (range) | hybrid (s), median (range) | within 1% | largest gap | collision-free |"
    )
    print("|---|---:|---:|---|---|---:|---:|---:|")
    for name, make in maps.items():
        sc = make()
        for d in draws:
            print(row(name, sc, d, pairs), flush=True)


if __name__ == "__main__":
    main()
