"""The planners' Python API: results, determinism, errors, the cost object, plots, bench."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from drone_buildings import Scenario, _core
from drone_buildings.planning import PlanResult, plan, plot_plan
from drone_buildings.planning_bench import bench_planners, format_bench_table

OPTIMA = {"case1": 309.80, "case2": 336.47}


@pytest.mark.parametrize("case", ["case1", "case2"])
@pytest.mark.parametrize("algorithm", ["cpso", "firefly", "bees", "hybrid"])
def test_plan_result_is_checked_and_near_the_optimum(case: str, algorithm: str) -> None:
    r = plan(case, algorithm, seed=0)
    sc = Scenario.builtin(case)
    assert isinstance(r, PlanResult) and r.algorithm == algorithm
    assert r.waypoints.dtype == np.float64 and r.waypoints.ndim == 2 and r.waypoints.shape[1] == 2
    np.testing.assert_array_equal(r.waypoints[0], sc.start[:2])
    np.testing.assert_array_equal(r.waypoints[-1], sc.target[:2])
    assert r.length == pytest.approx(float(np.sum(np.hypot(*np.diff(r.waypoints, axis=0).T))))
    assert r.optimal_length == pytest.approx(OPTIMA[case], abs=0.01)
    assert r.gap == pytest.approx(r.length / r.optimal_length - 1)
    assert r.collision_free
    assert r.gap < 0.07
    assert r.history.shape == (50,) and np.all(np.diff(r.history) <= 0)
    assert r.evaluations >= r.history_evaluations[-1] >= 2500
    assert r.seconds > 0


def test_same_seed_same_plan() -> None:
    a = plan("case1", "hybrid", seed=3)
    b = plan(Scenario.builtin("case1"), "hybrid", seed=3)
    np.testing.assert_array_equal(a.waypoints, b.waypoints)
    np.testing.assert_array_equal(a.history, b.history)
    assert a.evaluations == b.evaluations


def test_result_is_frozen() -> None:
    r = plan("case2", "cpso", iterations=5, population=10)
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.length = 0.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        r.waypoints[0, 0] = 1.0


def test_visibility_is_the_reference() -> None:
    r = plan("case2", "visibility")
    assert r.length == pytest.approx(336.47, abs=0.01) and r.gap == 0.0 and r.collision_free
    assert r.evaluations == 0 and r.history.shape == (0,)


def test_random_city() -> None:
    r = plan(Scenario.random(seed=4), "hybrid")
    assert r.collision_free and r.gap is not None and r.gap < 0.05


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"algorithm": "pso"}, ["cpso", "firefly", "bees", "hybrid", "visibility"]),
        ({"iterations": 0}, ["iterations", ">= 1"]),
        ({"population": -3}, ["population", ">= 1"]),
        ({"iterations": 2.5}, ["iterations"]),
        ({"clearance": -1.0}, ["clearance", ">= 0"]),
        ({"clearance": float("nan")}, ["clearance"]),
        ({"seed": -1}, ["seed"]),
    ],
)
def test_bad_arguments_raise_value_error(kwargs: dict, words: list[str]) -> None:
    with pytest.raises(ValueError) as e:
        plan("case1", **kwargs)
    assert isinstance(e.value, _core.ConfigError)
    for w in words:
        assert w in str(e.value)


def test_bad_scenarios() -> None:
    with pytest.raises(ValueError):
        plan("case9")
    with pytest.raises(TypeError):
        plan(42)  # type: ignore[arg-type]


def test_path_cost_object() -> None:
    c = _core.PathCost("case1")
    assert c.dim == 6 and c.lower.shape == (6,) and np.all(c.lower < c.upper)
    x = 0.5 * (c.lower + c.upper)
    assert np.isfinite(c(x)) and c(x) >= Scenario.builtin("case1").straight_line
    pts = c.decode(x)
    assert pts.shape[1] == 2 and pts.shape[0] >= 5
    fin = c.finish(x)
    assert fin["polish_evaluations"] > 0 and fin["waypoints"].shape[1] == 2
    if fin["raw_collision_free"]:
        assert fin["length"] <= fin["raw_length"] + 1e-9
    with pytest.raises(ValueError):
        c(np.zeros(5))


def test_plot_plan(tmp_path) -> None:
    r = [plan("case1", a, iterations=10) for a in ("cpso", "hybrid")]
    out = tmp_path / "plan.png"
    plot_plan("case1", r, out)
    assert out.stat().st_size > 10_000


def test_bench_small() -> None:
    rows = bench_planners(seeds=2, cities=2, mealpy=False)
    assert len(rows) == 3 * 4
    for row in rows:
        assert 0.0 <= row["collision_free"] <= 1.0 and row["ms_median"] > 0
    table = format_bench_table(rows)
    assert "hybrid" in table and "cities" in table
