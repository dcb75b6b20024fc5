"""How cost grows with the map (docs/scale.md): ``drone-buildings bench --scale``.

For each building count it builds two maps and measures, on this machine, in one run:

- **tiled town**: the shipped Helsinki town (446 real footprints, 1.05 km x 1.69 km) tiled
  side by side as GeoJSON in metres until the count is reached; *load* is
  ``Scenario.from_geojson`` on the mapping, the pick of start and target included;
- **procedural**: ``Scenario.random`` with the size that gives about as many buildings (at most
  the largest city allowed, 10 km x 10 km: about 36,000 buildings); *load* is the generation,
  its reachability check included.

Then, on each map: *optimum*, the exact shortest path between the scenario's own ends (at least
half the diagonal apart for the tiled town) under a 2 m clearance, the obstacles and the
search's index built from scratch; *env-steps/s* of one env (16 rays, the bench's random rotor
actions) beside the paper city's in the same run; and the process's resident memory after the
map is loaded (*RSS*, MiB; a coarse figure, it includes the interpreter). Each time is the
least of ``repeats`` runs. The slope of each time against the building count is a least-squares
fit on log-log axes over the rows of one kind.
"""

from __future__ import annotations

import math
import resource
import tempfile
import time
from dataclasses import asdict, dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from drone_buildings._core import Scenario

#: Half-width of the hybrid planner's corridor search in ``bench --scale``'s pairs, m.
HYBRID_CORRIDOR_M = 500.0

#: The hybrid planner's iterations and population in ``bench --scale``'s pairs: the paper's
#: 50 x 50 (docs/scale.md, section 2).
HYBRID_BUDGET = 50

#: Building counts of ``bench --scale`` (docs/scale.md).
DEFAULT_SCALE_SIZES: tuple[int, ...] = (1_000, 5_000, 20_000, 100_000)

#: Buildings per square metre of ``Scenario.random`` at its defaults, measured (docs/scale.md):
#: the procedural city of about ``n`` buildings is a square of side ``sqrt(n / density)``.
PROCEDURAL_DENSITY_PER_M2 = 3.6e-4

#: The side of the largest square procedural city at the default block and street sizes (357
#: blocks of at least 20 m and streets of at least 8 m: 131,072 blocks at most), m.
PROCEDURAL_MAX_SIDE_M = 357 * 28.0


@dataclass(frozen=True)
class ScaleRow:
    kind: str
    buildings: int
    extent_km: tuple[float, float]
    load_s: float
    optimum_s: float
    optimum_m: float
    straight_m: float
    steps_per_s: float
    paper_steps_per_s: float
    rss_mib: float

    @property
    def steps_ratio(self) -> float:
        return self.steps_per_s / self.paper_steps_per_s


def _town() -> tuple[list[np.ndarray], np.ndarray, tuple[float, float, float, float]]:
    path = resources.files("drone_buildings") / "data" / "helsinki.toml"
    town = Scenario.from_toml(str(path))
    b = town.bounds
    heights = np.asarray(town.buildings)[:, 4]
    return [np.asarray(v) for v in town.footprints], heights, (b[0], b[1], b[3], b[4])


def tiled_town(n: int) -> dict[str, Any]:
    """A GeoJSON FeatureCollection (metres, ``lonlat=False``) of ``n`` buildings: the shipped
    town tiled row by row on a near-square grid of tiles, 5 m apart, the last tile cut short."""
    if n < 1:
        raise ValueError(f"n = {n} must be at least 1")
    fps, heights, (x0, y0, x1, y1) = _town()
    w, h = x1 - x0 + 5.0, y1 - y0 + 5.0
    tiles = math.ceil(n / len(fps))
    cols = math.ceil(math.sqrt(tiles * h / w))
    feats: list[dict[str, Any]] = []
    k = 0
    while len(feats) < n:
        i, j = k % cols, k // cols
        for v, z in zip(fps, heights, strict=True):
            if len(feats) == n:
                break
            ring = (v + [i * w, j * h]).tolist()
            feats.append(
                {
                    "type": "Feature",
                    "properties": {"height": float(z)},
                    "geometry": {"type": "Polygon", "coordinates": [[*ring, ring[0]]]},
                }
            )
        k += 1
    return {"type": "FeatureCollection", "features": feats}


def _rss_mib() -> float:
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * resource.getpagesize() / 2**20
    except OSError:
        return float("nan")


def _least(f: Any, repeats: int) -> tuple[float, Any]:
    best, out = math.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _steps(scenario: Scenario, paper: str, steps: int, seed: int) -> tuple[float, float]:
    from drone_buildings import bench

    actions = bench.bench_actions(steps, seed=seed)
    with tempfile.TemporaryDirectory() as tmp:
        path = str(Path(tmp) / "map.toml")
        Path(path).write_text(scenario.to_toml())
        # the map and the paper city in turn, the best of each: the machine's swings fall on
        # both alike
        rate = ref = 0.0
        for _ in range(STEP_ROUNDS):
            rate = max(rate, bench.bench_gym(path, 16, actions, seed=seed).steps_per_s)
            ref = max(ref, bench.bench_gym(paper, 16, actions, seed=seed).steps_per_s)
    return rate, ref


#: Rounds of ``measure``'s env-steps/s, the map and the paper city in turn.
STEP_ROUNDS = 3


def measure(
    kind: str, n: int, *, repeats: int = 2, steps: int = 20_000, seed: int = 0, clearance: float = 2.0
) -> ScaleRow:
    """One row of the table: ``kind`` is ``"tiled"`` or ``"procedural"``."""
    if kind == "tiled":
        fc = tiled_town(n)
        load, sc = _least(lambda: Scenario.from_geojson(fc, lonlat=False, seed=seed, name=f"tiled-{n}"), repeats)
    elif kind == "procedural":
        side = min(math.sqrt(n / PROCEDURAL_DENSITY_PER_M2), PROCEDURAL_MAX_SIDE_M)
        load, sc = _least(lambda: Scenario.random(seed, size_x=side, size_y=side), repeats)
    else:
        raise ValueError(f"kind = {kind!r}; allowed: 'tiled', 'procedural'")
    rss = _rss_mib()
    # once: a second query would find the map's obstacles kept (shared_obstacles), and so
    # not time their building
    opt_s, opt_m = _least(lambda: sc.optimal_length(clearance), 1)
    rate, paper = _steps(sc, "case1", steps, seed) if steps > 0 else (math.nan, math.nan)
    b = sc.bounds
    return ScaleRow(
        kind=kind,
        buildings=len(sc),
        extent_km=((b[3] - b[0]) / 1000.0, (b[4] - b[1]) / 1000.0),
        load_s=load,
        optimum_s=opt_s,
        optimum_m=float(opt_m),
        straight_m=float(sc.straight_line),
        steps_per_s=rate,
        paper_steps_per_s=paper,
        rss_mib=rss,
    )


@dataclass(frozen=True)
class PairRow:
    buildings: int
    straight_m: float
    optimum_m: float
    first_s: float
    again_s: float
    #: The hybrid planner between the same ends, its corridor search on (``HYBRID_CORRIDOR_M``):
    #: its ``seconds`` (the metaheuristic, the polish and the corridor search), its gap to the
    #: optimum and whether its path is collision-free.
    hybrid_s: float = math.nan
    hybrid_gap: float = math.nan
    hybrid_free: bool = False


def _ends(rng: np.random.Generator, b: Any, lo: float, hi: float) -> tuple[list[float], list[float]]:
    """Two points of the plane ``lo``..``hi`` m apart, the first in the bounds ``b``."""
    p = [rng.uniform(b[0], b[3]), rng.uniform(b[1], b[4])]
    a, d = rng.uniform(0.0, 2.0 * math.pi), rng.uniform(lo, hi)
    return p, [p[0] + d * math.cos(a), p[1] + d * math.sin(a)]


def district_pairs(
    scenario: Scenario,
    pairs: int = 10,
    *,
    seed: int = 0,
    clearance: float = 2.0,
    lo: float = 2000.0,
    hi: float = 5000.0,
) -> list[Scenario]:
    """``pairs`` copies of ``scenario`` with new ends ``lo``..``hi`` m apart: the start on the
    ground, the target at cruise altitude, both in the bounds, outside every building and
    joined by an exact path under ``clearance`` (drawn from ``seed`` until ``pairs`` are valid,
    at most 200 draws per pair; the ends of ``pair_times``). Copy ``k`` is named
    ``<name>-pair<k>``. docs/scale.md's section 5 flies these on ``tiled_town(20000)``."""
    rng = np.random.default_rng(seed)
    out: list[Scenario] = []
    for _ in range(200 * pairs):
        if len(out) == pairs:
            break
        p, q = _ends(rng, scenario.bounds, lo, hi)
        try:
            x = scenario.with_ends([*p, 0.0], [*q, scenario.cruise_altitude], name=f"{scenario.name}-pair{len(out)}")
            x.optimal_length(clearance)
        except Exception:  # an end in a building or off the map, or no path: draw again
            continue
        out.append(x)
    return out


def pair_times(
    n: int, pairs: int = 5, *, seed: int = 0, clearance: float = 2.0, lo: float = 2000.0, hi: float = 5000.0
) -> list[PairRow]:
    """Exact optima between random ends ``lo``..``hi`` m apart on the tiled town of ``n``
    buildings (the ends of ``district_pairs``): each one's first query (after the map's first
    optimum, whose cost of building the obstacles is the table's *optimum*) and the same query
    again; then the hybrid planner between them with its corridor search and a budget of
    ``HYBRID_BUDGET`` x ``HYBRID_BUDGET``."""
    from drone_buildings.planning import plan

    sc = Scenario.from_geojson(tiled_town(n), lonlat=False, seed=seed)
    sc.optimal_length(clearance)  # the map's obstacles, built and kept
    rng = np.random.default_rng(seed)
    rows: list[PairRow] = []
    for _ in range(200 * pairs):
        if len(rows) == pairs:
            break
        p, q = _ends(rng, sc.bounds, lo, hi)
        try:
            x = sc.with_ends([*p, 0.0], [*q, sc.cruise_altitude])
            t0 = time.perf_counter()
            length = x.optimal_length(clearance)
            t1 = time.perf_counter()
            x.optimal_length(clearance)
            t2 = time.perf_counter()
        except Exception:  # an end in a building or off the map, or no path: draw again
            continue
        h = plan(
            x,
            "hybrid",
            seed=seed,
            clearance=clearance,
            corridor=HYBRID_CORRIDOR_M,
            iterations=HYBRID_BUDGET,
            population=HYBRID_BUDGET,
        )
        rows.append(
            PairRow(
                len(sc),
                float(x.straight_line),
                float(length),
                t1 - t0,
                t2 - t1,
                float(h.seconds),
                float(h.gap) if h.gap is not None else math.nan,
                bool(h.collision_free),
            )
        )
    return rows


def format_pair_table(rows: list[PairRow]) -> str:
    out = [
        "| buildings | straight (m) | optimum (m) | first query (s) | again (s) | hybrid (s) | hybrid gap | hybrid free |",
        "|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for r in rows:
        out.append(
            f"| {r.buildings:,} | {r.straight_m:,.0f} | {r.optimum_m:,.0f} | {r.first_s:.3f} | {r.again_s:.3f} "
            f"| {r.hybrid_s:.3f} | {100 * r.hybrid_gap:.2f}% | {'yes' if r.hybrid_free else 'no'} |"
        )
    sizes = sorted({r.buildings for r in rows})
    if len(sizes) >= 2:
        med = {
            f: [float(np.median([getattr(r, f) for r in rows if r.buildings == n])) for n in sizes]
            for f in ("again_s", "hybrid_s")
        }
        xs = [math.log(n) for n in sizes]
        fit = {f: float(np.polyfit(xs, [math.log(v) for v in vs], 1)[0]) for f, vs in med.items()}
        out.append("")
        out.append("| pairs | slope of the optimum (median) | slope of the hybrid plan (median) |")
        out.append("|---|---:|---:|")
        out.append(f"| 2-5 km | {fit['again_s']:.2f} | {fit['hybrid_s']:.2f} |")
    return "\n".join(out)


def slope(rows: list[ScaleRow], field: str) -> float:
    """The least-squares slope of ``field`` against the building count on log-log axes."""
    xs = [math.log(r.buildings) for r in rows]
    ys = [math.log(getattr(r, field)) for r in rows]
    if len(xs) < 2:
        return math.nan
    return float(np.polyfit(xs, ys, 1)[0])


def _let_go_of_obstacles() -> None:
    """Two optima on two small maps, so that the obstacles the process keeps (those of the last
    two maps asked, ``shared_obstacles``) are theirs: the next map's first optimum then does
    not pay for freeing a large map's (0.27 s after the 100,000-building town)."""
    for seed in (1, 2):
        Scenario.random(seed, size_x=200.0, size_y=200.0).optimal_length()


def bench_scale(
    sizes: tuple[int, ...] = DEFAULT_SCALE_SIZES,
    kinds: tuple[str, ...] = ("tiled", "procedural"),
    *,
    repeats: int = 2,
    steps: int = 20_000,
    seed: int = 0,
    progress: Any = None,
) -> list[ScaleRow]:
    rows = []
    for kind in kinds:
        for n in sizes:
            rows.append(measure(kind, n, repeats=repeats, steps=steps, seed=seed))
            _let_go_of_obstacles()
            if progress is not None:
                progress.update(1)
    return rows


def format_scale_table(rows: list[ScaleRow]) -> str:
    out = [
        "| map | buildings | extent (km) | load (s) | optimum (s) | optimum / straight (m) "
        "| env-steps/s (/ paper city) | RSS (MiB) |",
        "|---|---:|---|---:|---:|---|---|---:|",
    ]
    for r in rows:
        out.append(
            f"| {r.kind} | {r.buildings:,} | {r.extent_km[0]:.1f} x {r.extent_km[1]:.1f} | {r.load_s:.3f} "
            f"| {r.optimum_s:.3f} | {r.optimum_m:,.0f} / {r.straight_m:,.0f} "
            f"| {r.steps_per_s:,.0f} ({r.steps_ratio:.2f}) | {r.rss_mib:,.0f} |"
        )
    out.append("")
    out.append("| map | slope of load | slope of optimum | slope of env-steps/s |")
    out.append("|---|---:|---:|---:|")
    for kind in dict.fromkeys(r.kind for r in rows):
        sub = [r for r in rows if r.kind == kind]
        steps = slope(sub, "steps_per_s") if all(r.steps_per_s > 0 for r in sub) else math.nan
        out.append(f"| {kind} | {slope(sub, 'load_s'):.2f} | {slope(sub, 'optimum_s'):.2f} | {steps:.2f} |")
    return "\n".join(out)


def rows_json(rows: list[ScaleRow]) -> list[dict[str, Any]]:
    return [dict(asdict(r), steps_ratio=r.steps_ratio) for r in rows]
