"""The planners measured: every planner against the exact optimum over many runs (the table of
``drone-buildings bench --planners``, beside mealpy's PSO on the same cost when the ``[bench]``
extra is installed), and each planner before and after the polish step as the paper compares
them (``drone-buildings paper``).

The plan API is in :mod:`drone_buildings.planning`; these measure it. They live apart so that
the module a user plans with holds only planning; ``drone_buildings.planning`` still re-exports
every name here, so imports from there keep working.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from drone_buildings import _core
from drone_buildings._core import Scenario
from drone_buildings.planning import METAHEURISTICS, PLAN_DEFAULTS, _scenario, plan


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
    iterations: int = PLAN_DEFAULTS["iterations"],
    population: int = PLAN_DEFAULTS["population"],
    clearance: float = PLAN_DEFAULTS["clearance"],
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


def compare_planners(
    cases: Sequence[str] = ("case1", "case2"),
    algorithms: Sequence[str] = METAHEURISTICS,
    seeds: int = 10,
    iterations: int = PLAN_DEFAULTS["iterations"],
    population: int = PLAN_DEFAULTS["population"],
    clearance: float = PLAN_DEFAULTS["clearance"],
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
