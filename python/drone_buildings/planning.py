"""Path planners of the paper's section 3.1, with the exact optimum beside them.

``plan(scenario, algorithm="hybrid", seed=0, ...)`` runs one of ``cpso`` (Eqs. 13-17),
``firefly`` (Eqs. 18-20), ``bees`` (Eq. 21, Table 4), ``hybrid`` (B-CPSO-FF, Eqs. 22-24) or
``visibility`` (the exact shortest path under the clearance) in Rust and returns a
:class:`PlanResult`; ``plot_plan`` draws it like the paper's Figs. 5-7. The planners'
benchmarks (``bench_planners``, the ``bench --planners`` table, and ``compare_planners``) are
in :mod:`drone_buildings.planning_bench` (which imports this module, not the other way round;
``bench_planners`` is also ``drone_buildings.bench_planners``).

The cost is the path length (Eq. 12) plus 100 x the length inside the footprints grown by
the clearance. Defaults are the paper's Table 5 (50 agents, 50 iterations). Design choices
where the paper is ambiguous are documented in the Rust modules ``src/baseline/plan/*.rs``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from drone_buildings import _core
from drone_buildings._core import Scenario

#: The planners, as the core names them (``visibility`` is the exact shortest path).
ALGORITHMS: tuple[str, ...] = tuple(_core.PLANNER_NAMES)
METAHEURISTICS: tuple[str, ...] = tuple(a for a in ALGORITHMS if a != "visibility")
#: The planner's settings' defaults (the paper's Table 5 budget), declared once in the core.
PLAN_DEFAULTS: dict[str, Any] = dict(_core.PLAN_DEFAULTS)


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
    seed: int = PLAN_DEFAULTS["seed"],
    iterations: int = PLAN_DEFAULTS["iterations"],
    population: int = PLAN_DEFAULTS["population"],
    clearance: float = PLAN_DEFAULTS["clearance"],
    *,
    waypoints: int = PLAN_DEFAULTS["waypoints"],
    spread: float = PLAN_DEFAULTS["spread"],
    penalty: float = PLAN_DEFAULTS["penalty"],
    repair: bool = PLAN_DEFAULTS["repair"],
    polish: bool = PLAN_DEFAULTS["polish"],
    corridor: float = PLAN_DEFAULTS["corridor"],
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
        corridor: half-width, m, of the corridor search after the polish (0: none, the
            default): the shortest path that bends only at corners within this distance of the
            polished path, the corridor doubled until its corners join the ends; the shorter
            collision-free path is kept, and while the search improves it, up to 8 more
            rounds search the same width around the last path found. For districts
            (docs/scale.md), >= 0.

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
        corridor=float(corridor),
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
    clearance: float = PLAN_DEFAULTS["clearance"],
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


__all__ = ["ALGORITHMS", "METAHEURISTICS", "PLAN_DEFAULTS", "PlanResult", "plan", "plot_plan"]
