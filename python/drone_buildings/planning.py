"""Path planners of the paper's section 3.1, with the exact optimum beside them.

``plan(scenario, algorithm="hybrid", seed=0, ...)`` runs one of ``cpso`` (Eqs. 13-17),
``firefly`` (Eqs. 18-20), ``bees`` (Eq. 21, Table 4), ``hybrid`` (B-CPSO-FF, Eqs. 22-24) or
``visibility`` (the exact shortest path under the clearance) in Rust and returns a
:class:`PlanResult`; ``plot_plan`` draws it like the paper's Figs. 5-7; ``bench_planners``
measures every planner against the exact optimum (the ``bench --planners`` table).

The cost is the path length (Eq. 12) plus 100 x the length inside the footprints grown by
the clearance. Defaults are the paper's Table 5 (50 agents, 50 iterations). Design choices
where the paper is ambiguous are documented in the Rust modules ``src/plan/*.rs``.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from drone_buildings import _core
from drone_buildings._core import Scenario

ALGORITHMS: tuple[str, ...] = ("cpso", "firefly", "bees", "hybrid", "visibility")
METAHEURISTICS: tuple[str, ...] = ("cpso", "firefly", "bees", "hybrid")


@dataclass(frozen=True)
class PlanResult:
    """A planned path in the plane of flight (m), checked against the grown footprints.

    ``waypoints`` is an (M, 2) float64 array from start to target; ``history`` the best cost
    after each iteration (empty for ``visibility``); ``evaluations`` every cost evaluation
    spent (post-processing included); ``collision_free`` the exact segment-against-box check;
    ``gap`` is ``length / optimal_length - 1`` (``None`` when the target is unreachable).
    """

    algorithm: str
    waypoints: np.ndarray
    length: float
    history: np.ndarray
    history_evaluations: np.ndarray
    evaluations: int
    polish_evaluations: int
    evaluations_to_1pct: int
    raw_length: float
    raw_collision_free: bool
    collision_free: bool
    seconds: float
    optimal_length: float | None
    gap: float | None
    cost: float


def _scenario(scenario: Scenario | str) -> Scenario:
    if isinstance(scenario, str):
        return Scenario.builtin(scenario)
    if isinstance(scenario, Scenario):
        return scenario
    raise TypeError(f"scenario must be a Scenario or a built-in name such as 'case1', got {scenario!r}")


def _frozen(a: Any) -> np.ndarray:
    a = np.asarray(a)
    a.setflags(write=False)
    return a


def _check_int(name: str, v: Any) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise _core.ConfigError(f"{name} must be a positive integer (>= 1), got {v!r}")
    return int(v)


def plan(
    scenario: Scenario | str,
    algorithm: str = "hybrid",
    seed: int = 0,
    iterations: int = 50,
    population: int = 50,
    clearance: float = 2.0,
    *,
    waypoints: int = 3,
    spread: float = 0.3,
    penalty: float = 100.0,
    repair: bool = True,
    polish: bool = True,
) -> PlanResult:
    """Plans a path through ``scenario`` (a ``Scenario`` or a built-in name like ``"case1"``).

    Args:
        algorithm: one of ``"cpso"``, ``"firefly"``, ``"bees"``, ``"hybrid"``, ``"visibility"``.
        seed: seed of the planner's random stream; the same seed gives the same plan.
        iterations: iterations including the initial population (Table 5: 50), >= 1.
        population: agents per iteration (Table 5: 50; the recruited bees for ``bees``), >= 1.
        clearance: metres kept from every footprint, >= 0.
        waypoints: guide waypoints optimised (2 weights each), 1..64.
        spread: largest waypoint offset from the start-target line, as a fraction of its length.
        penalty: cost per metre inside a grown footprint or outside the area, > 1.
        repair: decode waypoints with the repair (push out of footprints, detour legs).
        polish: apply the shortcut + pattern-search post-processing.

    Raises:
        ConfigError (a ``ValueError``): unknown algorithm, non-positive budget, negative
            clearance, ... (the message says what is allowed).
        PlanningError: the start or target is blocked, or (``visibility``) unreachable.
    """
    sc = _scenario(scenario)
    d = _core.plan_path(
        sc,
        algorithm,
        seed=seed,
        iterations=_check_int("iterations", iterations),
        population=_check_int("population", population),
        clearance=float(clearance),
        waypoints=_check_int("waypoints", waypoints),
        spread=float(spread),
        penalty=float(penalty),
        repair=bool(repair),
        polish=bool(polish),
    )
    return PlanResult(
        algorithm=d["algorithm"],
        waypoints=_frozen(d["waypoints"]),
        length=float(d["length"]),
        history=_frozen(d["history"]),
        history_evaluations=_frozen(d["history_evaluations"]),
        evaluations=int(d["evaluations"]),
        polish_evaluations=int(d["polish_evaluations"]),
        evaluations_to_1pct=int(d["evaluations_to_1pct"]),
        raw_length=float(d["raw_length"]),
        raw_collision_free=bool(d["raw_collision_free"]),
        collision_free=bool(d["collision_free"]),
        seconds=float(d["seconds"]),
        optimal_length=d["optimal_length"],
        gap=d["gap"],
        cost=float(d["cost"]),
    )


def plot_plan(
    scenario: Scenario | str,
    result: PlanResult | Sequence[PlanResult],
    path: Any = None,
    *,
    clearance: float = 2.0,
    title: str | None = None,
) -> Any:
    """Draws the map (buildings shaded by height, footprints grown by ``clearance`` dashed,
    start, target) with the planned path(s) on the left and the cost per iteration on the
    right, like the paper's Figs. 5-7. Saves to ``path`` when given; returns the figure."""
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon, Rectangle

    sc = _scenario(scenario)
    results = [result] if isinstance(result, PlanResult) else list(result)
    fig, (ax, axc) = plt.subplots(1, 2, figsize=(13, 5), gridspec_kw={"width_ratios": [1.6, 1]})
    b = np.asarray(sc.bounds)
    buildings = np.asarray(sc.buildings)
    hmax = float(buildings[:, 4].max()) if len(buildings) else 1.0
    cmap = plt.get_cmap("Greys")
    polygon = sc.is_polygon
    footprints = sc.footprints if polygon.any() else None
    for k, (x0, y0, x1, y1, h) in enumerate(buildings):
        if footprints is not None and polygon[k]:
            # a polygon footprint; its growth (docs/scenarios.md's corner rule) is not drawn
            ax.add_patch(Polygon(footprints[k], closed=True, color=cmap(0.3 + 0.6 * h / hmax), zorder=1))
            continue
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color=cmap(0.3 + 0.6 * h / hmax), zorder=1))
        if h + clearance > sc.cruise_altitude:
            c = clearance
            ax.add_patch(
                Rectangle(
                    (x0 - c, y0 - c),
                    x1 - x0 + 2 * c,
                    y1 - y0 + 2 * c,
                    fill=False,
                    ls="--",
                    lw=0.7,
                    ec="tab:red",
                    zorder=2,
                )
            )
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, r in enumerate(results):
        w = np.asarray(r.waypoints)
        label = f"{r.algorithm}: {r.length:.2f} m"
        if r.gap is not None:
            label += f" (gap {100 * r.gap:.2f}%)"
        if not r.collision_free:
            label += " COLLIDES"
        ax.plot(w[:, 0], w[:, 1], "-o", ms=3, lw=1.6, color=colors[k % len(colors)], label=label, zorder=3)
        if len(r.history):
            axc.plot(np.arange(1, len(r.history) + 1), r.history, color=colors[k % len(colors)], label=r.algorithm)
    ax.plot(*sc.start[:2], "g^", ms=9, label="start", zorder=4)
    ax.plot(*sc.target[:2], "r*", ms=12, label="target", zorder=4)
    ax.set_xlim(b[0], b[3])
    ax.set_ylim(b[1], b[4])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or f"{sc.name}: flight path at {sc.cruise_altitude:g} m, clearance {clearance:g} m")
    ax.legend(fontsize=7, loc="best")
    opt = next((r.optimal_length for r in results if r.optimal_length is not None), None)
    if opt is not None:
        axc.axhline(opt, color="k", ls=":", lw=1, label=f"exact optimum {opt:.2f} m")
    axc.set_xlabel("iteration")
    axc.set_ylabel("best cost (m)")
    axc.set_title("cost per iteration")
    if any(len(r.history) for r in results):
        finite = np.concatenate([np.asarray(r.history) for r in results if len(r.history)])
        lo = min(finite.min(), opt or finite.min())
        axc.set_ylim(lo * 0.98, min(finite.max(), 3 * lo))
    axc.legend(fontsize=7)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig


def _q(v: Sequence[float], p: float) -> float:
    return float(np.quantile(np.asarray(v, dtype=float), p)) if len(v) else float("nan")


def _summary(name: str, suite: str, d: dict[str, np.ndarray]) -> dict[str, Any]:
    return {
        "suite": suite,
        "algorithm": name,
        "runs": int(len(d["gap"])),
        "gap_median": _q(d["gap"], 0.5),
        "gap_p90": _q(d["gap"], 0.9),
        "raw_gap_median": _q(d["raw_gap"], 0.5),
        "collision_free": float(np.mean(d["collision_free"])),
        "evals_to_1pct_median": _q(d["evaluations_to_1pct"], 0.5),
        "evals_to_1pct_mean": float(np.mean(d["evaluations_to_1pct"])),
        "reach_1pct_of_optimum": float(np.mean(d["evaluations_to_1pct_of_optimum"] >= 0)),
        "evals_to_1pct_of_optimum_median": _q(
            d["evaluations_to_1pct_of_optimum"][d["evaluations_to_1pct_of_optimum"] >= 0], 0.5
        ),
        "evaluations_median": _q(d["evaluations"], 0.5),
        "ms_median": 1e3 * _q(d["seconds"], 0.5),
    }


#: What the planner bench says when mealpy is missing (its rows and the ``x hybrid`` column stay empty).
MEALPY_MISSING = "mealpy not installed: no mealpy-pso rows to compare with; pip install 'drone-buildings[bench]'"


def mealpy_available() -> bool:
    """Whether mealpy (the ``[bench]`` extra) can be imported."""
    import importlib.util

    return importlib.util.find_spec("mealpy") is not None


def _mealpy_pso(
    scs: list[Scenario],
    seeds: Iterable[int],
    iterations: int,
    population: int,
    clearance: float,
    repair: bool,
    polish: bool,
) -> dict[str, np.ndarray] | None:
    """mealpy's OriginalPSO on the same cost (``PathCost``), budget (initial population +
    ``iterations - 1`` epochs) and post-processing; ``None`` when mealpy is missing."""
    try:
        from mealpy import PSO, FloatVar  # type: ignore[import-not-found]
    except ImportError:
        return None
    keys = (
        "gap",
        "raw_gap",
        "collision_free",
        "evaluations",
        "evaluations_to_1pct",
        "evaluations_to_1pct_of_optimum",
        "seconds",
    )
    cols: dict[str, list[Any]] = {k: [] for k in keys}
    for sc in scs:
        cost = _core.PathCost(sc, clearance=clearance, repair=repair)
        opt = plan(sc, "visibility", clearance=clearance).length
        for seed in seeds:
            evals = [0]
            best = [float("inf")]
            trace: list[tuple[int, float]] = []  # (evaluations so far, new best)

            def f(x: np.ndarray, cost=cost, evals=evals, best=best, trace=trace) -> float:
                c = cost(np.asarray(x, dtype=float))
                evals[0] += 1
                if c < best[0]:
                    best[0] = c
                    trace.append((evals[0], c))
                return c

            problem = {
                "obj_func": f,
                "bounds": FloatVar(lb=cost.lower.tolist(), ub=cost.upper.tolist()),
                "minmax": "min",
                "log_to": None,
            }
            model = PSO.OriginalPSO(epoch=max(iterations - 1, 1), pop_size=population)
            t0 = time.perf_counter()
            g = model.solve(problem, seed=int(seed))
            fin = cost.finish(np.asarray(g.solution, dtype=float), polish)
            secs = time.perf_counter() - t0
            final = best[0]
            e1 = next((e for e, c in trace if c <= final * 1.01), evals[0])
            eo = next((e for e, c in trace if c <= opt * 1.01), -1)
            cols["gap"].append(fin["length"] / opt - 1)
            cols["raw_gap"].append(fin["raw_length"] / opt - 1)
            cols["collision_free"].append(bool(fin["collision_free"]))
            cols["evaluations"].append(evals[0] + int(fin["polish_evaluations"]))
            cols["evaluations_to_1pct"].append(e1)
            cols["evaluations_to_1pct_of_optimum"].append(eo)
            cols["seconds"].append(secs)
    return {k: np.asarray(v) for k, v in cols.items()}


def bench_planners(
    seeds: int = 30,
    cities: int = 100,
    algorithms: Sequence[str] = METAHEURISTICS,
    *,
    iterations: int = 50,
    population: int = 50,
    clearance: float = 2.0,
    mealpy: bool = True,
    mealpy_seeds: int | None = None,
    repair: bool = True,
    polish: bool = True,
    progress: Any = None,
) -> list[dict[str, Any]]:
    """The planner benchmark: every algorithm on ``case1`` and ``case2`` over
    ``seeds`` seeds and on ``cities`` procedural cities (``Scenario.random(seed=i)``, planner
    seed 0), at the Table 5 budget; and, when ``mealpy`` is installed, mealpy's ``OriginalPSO``
    on the same cost function, budget and post-processing (``mealpy_seeds`` runs per paper
    case, default ``seeds``, and all cities).

    Returns one row (a dict) per suite and algorithm: ``gap_median``, ``gap_p90``,
    ``collision_free`` (rate), ``evals_to_1pct_median`` (evaluations until the best cost of
    the optimizer was within 1% of its final value), ``reach_1pct_of_optimum`` (share of runs
    whose optimizer got within 1% of the exact optimum before the post-processing) and
    ``evals_to_1pct_of_optimum_median`` (evaluations it took them), ``ms_median`` (wall time
    per plan), ... ``repair`` / ``polish`` switch the decoder repair and the post-processing
    off for every algorithm alike (the plain penalty method of the paper).
    Format it with :func:`format_bench_table`. The loops over runs are in Rust, GIL released.
    ``progress``, a tqdm bar (or anything with ``total`` and ``update(n)``), counts
    the plans as they finish, one suite and algorithm at a time.
    """
    for name, v in (("seeds", seeds), ("cities", cities)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise _core.ConfigError(f"{name} must be an integer >= 0, got {v!r}")
    suites: list[tuple[str, list[Scenario], list[int]]] = []
    if seeds > 0:
        suites += [
            ("case1", [Scenario.builtin("case1")], list(range(seeds))),
            ("case2", [Scenario.builtin("case2")], list(range(seeds))),
        ]
    if cities > 0:
        suites.append(
            (f"{cities} {'city' if cities == 1 else 'cities'}", [Scenario.random(seed=i) for i in range(cities)], [0])
        )
    use_mealpy = mealpy and mealpy_available()

    def mealpy_seeds_of(scs: list[Scenario], sd: list[int]) -> list[int]:
        return sd if mealpy_seeds is None or len(scs) > 1 else list(range(mealpy_seeds))

    if progress is not None:
        progress.total = sum(
            len(scs) * (len(sd) * len(algorithms) + (len(mealpy_seeds_of(scs, sd)) if use_mealpy else 0))
            for _, scs, sd in suites
        )
    rows: list[dict[str, Any]] = []
    for suite, scs, sd in suites:
        hybrid_ms = None
        for alg in algorithms:
            d = _core.bench_plans(
                scs,
                alg,
                sd,
                iterations=iterations,
                population=population,
                clearance=clearance,
                repair=repair,
                polish=polish,
            )
            row = _summary(alg, suite, d)
            if alg == "hybrid":
                hybrid_ms = row["ms_median"]
            rows.append(row)
            if progress is not None:
                progress.update(len(scs) * len(sd))
        if use_mealpy:
            ms = mealpy_seeds_of(scs, sd)
            d = _mealpy_pso(scs, ms, iterations, population, clearance, repair, polish)
            if d is not None:
                row = _summary("mealpy-pso", suite, d)
                if hybrid_ms:
                    row["time_ratio_vs_hybrid"] = row["ms_median"] / hybrid_ms
                rows.append(row)
            if progress is not None:
                progress.update(len(scs) * len(ms))
    return rows


def format_bench_table(rows: list[dict[str, Any]]) -> str:
    """The rows of :func:`bench_planners` as a fixed-width text table."""
    head = (
        f"{'suite':<11} {'algorithm':<11} {'runs':>4} {'gap med':>8} {'gap p90':>8} {'free':>6} {'ev->1% med':>10} "
        f"{'ev->1% mean':>11} {'1%opt':>6} {'ev->1%opt':>9} {'evals':>6} {'ms/plan':>8} {'x hybrid':>8}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        ratio = r.get("time_ratio_vs_hybrid")
        lines.append(
            f"{r['suite']:<11} {r['algorithm']:<11} {r['runs']:>4} {100 * r['gap_median']:>7.2f}% {100 * r['gap_p90']:>7.2f}% "
            f"{100 * r['collision_free']:>5.1f}% {r['evals_to_1pct_median']:>10.0f} {r['evals_to_1pct_mean']:>11.0f} "
            f"{100 * r['reach_1pct_of_optimum']:>5.0f}% {r['evals_to_1pct_of_optimum_median']:>9.0f} "
            f"{r['evaluations_median']:>6.0f} {r['ms_median']:>8.2f} {('' if ratio is None else f'{ratio:.1f}'):>8}"
        )
    lines.append("x hybrid: mealpy-pso's time per plan over hybrid's, in the same suite")
    if not any(r["algorithm"] == "mealpy-pso" for r in rows):
        lines.append(MEALPY_MISSING if not mealpy_available() else "mealpy-pso was not run (mealpy=False)")
    return "\n".join(lines)


__all__ = ["ALGORITHMS", "METAHEURISTICS", "PlanResult", "bench_planners", "format_bench_table", "plan", "plot_plan"]


def compare_planners(
    cases: Sequence[str] = ("case1", "case2"),
    algorithms: Sequence[str] = METAHEURISTICS,
    seeds: int = 10,
    iterations: int = 50,
    population: int = 50,
    clearance: float = 2.0,
    progress: Any = None,
) -> list[dict[str, Any]]:
    """Each planner as the paper compares them, over ``seeds`` seeds per case: its own result
    before the polish step (the metaheuristic's best path, ``plan(..., polish=False)``: length,
    gap to the exact optimum, collision-free rate, evaluations until its best cost was within
    1% of its final best, planning time) beside the polished result (the same run followed by
    the polish step, shortcut + pattern search, docs/architecture.md). One dict per (case,
    algorithm) with each quantity's mean and standard deviation over the seeds."""
    if not isinstance(seeds, int) or seeds < 1:
        raise _core.ConfigError(f"seeds must be an integer >= 1, got {seeds!r}")
    rows = []
    for case in cases:
        sc = _scenario(case)
        for alg in algorithms:
            raw: dict[str, list[float]] = {k: [] for k in ("length", "gap", "free", "evals_1pct", "ms")}
            pol: dict[str, list[float]] = {k: [] for k in ("length", "gap", "free", "ms", "polish_evals")}
            for seed in range(seeds):
                r = plan(
                    sc, alg, seed=seed, iterations=iterations, population=population, clearance=clearance, polish=False
                )
                p = plan(sc, alg, seed=seed, iterations=iterations, population=population, clearance=clearance)
                opt = p.optimal_length if p.optimal_length else float("nan")
                raw["length"].append(r.length)
                raw["gap"].append(r.length / opt - 1)
                raw["free"].append(float(r.collision_free))
                raw["evals_1pct"].append(r.evaluations_to_1pct)
                raw["ms"].append(1e3 * r.seconds)
                pol["length"].append(p.length)
                pol["gap"].append(p.length / opt - 1)
                pol["free"].append(float(p.collision_free))
                pol["ms"].append(1e3 * p.seconds)
                pol["polish_evals"].append(p.polish_evaluations)
                if progress is not None:
                    progress.update()
            stat = lambda v: (float(np.mean(v)), float(np.std(v)))  # noqa: E731
            rows.append(
                {
                    "case": case,
                    "algorithm": alg,
                    "seeds": seeds,
                    "optimal": opt,
                    "raw": {k: stat(v) for k, v in raw.items()},
                    "polished": {k: stat(v) for k, v in pol.items()},
                }
            )
    return rows


def format_compare_table(rows: list[dict[str, Any]]) -> str:
    """The table of ``compare_planners`` (Markdown): per case and planner, its own result before
    the polish step, then after it, mean +- standard deviation over the seeds."""
    pm = lambda s, f: f"{s[0]:{f}} +- {s[1]:{f}}"  # noqa: E731
    head = (
        "| case | planner | seeds | own length (m) | own gap (%) | own collision-free | own evals to 1% "
        "| own time (ms) | + polish: length (m) | + polish: gap (%) | + polish: time (ms) |"
    )
    out = [head, "|" + "---|" * 11]
    for r in rows:
        a, b = r["raw"], r["polished"]
        out.append(
            f"| {r['case']} | {r['algorithm']} | {r['seeds']} | {pm(a['length'], '.2f')} | "
            f"{pm((100 * a['gap'][0], 100 * a['gap'][1]), '.2f')} | {100 * a['free'][0]:.0f}% | "
            f"{pm(a['evals_1pct'], '.0f')} | {pm(a['ms'], '.2f')} | {pm(b['length'], '.2f')} | "
            f"{pm((100 * b['gap'][0], 100 * b['gap'][1]), '.3f')} | {pm(b['ms'], '.2f')} |"
        )
    return "\n".join(out)
