"""The sensed variant of the fleet baseline (drone_buildings.fleet_orca): its linear program
against a brute-force search of the velocity disk, a head-on pair resolved without contact
where the same followers without avoidance touch, the same pair beside a wall that ORCA alone
pushes a drone into and the buildings' half-planes keep it from, and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

import drone_buildings  # noqa: E402
from drone_buildings import ConfigError  # noqa: E402
from drone_buildings.fleet_orca import fly_fleet_orca, lidar_points, orca_lines, orca_velocity  # noqa: E402


def open_map() -> drone_buildings.Scenario:
    return drone_buildings.Scenario.from_toml(
        'name = "open"\nstart = [20.0, 100.0, 0.0]\ntarget = [180.0, 100.0, 5.0]\ncruise_altitude = 5.0\n'
        "[bounds]\nmin = [0.0, 0.0, 0.0]\nmax = [200.0, 200.0, 12.0]\n"
    )


def test_linear_program_is_the_nearest_permitted_velocity() -> None:
    """On random feasible sets of half-planes, the result keeps every one, no velocity of a
    grid over the speed disk that keeps them all is nearer the preferred one, and none of a fine
    grid around the result is either."""
    rng = np.random.default_rng(0)
    g = np.linspace(-2.0, 2.0, 161)
    grid = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    grid = grid[np.linalg.norm(grid, axis=1) <= 2.0]
    tested = 0
    for _ in range(300):
        lines = []
        for _ in range(rng.integers(1, 5)):
            a = rng.uniform(0, 2 * math.pi)
            d = np.array([math.cos(a), math.sin(a)])
            lines.append((rng.uniform(-1.5, 1.5, 2), d))
        pref = rng.uniform(-2.5, 2.5, 2)
        ok = np.ones(len(grid), bool)
        for p, d in lines:
            ok &= (d[0] * (grid[:, 1] - p[1]) - d[1] * (grid[:, 0] - p[0])) >= 0.0  # left of the line
        if not ok.any():
            continue  # infeasible: the fallback's case
        tested += 1
        v = orca_velocity(pref, lines, 2.0)
        assert np.linalg.norm(v) <= 2.0 + 1e-9
        for p, d in lines:
            assert d[0] * (v[1] - p[1]) - d[1] * (v[0] - p[0]) >= -1e-9
        best = np.min(np.linalg.norm(grid[ok] - pref, axis=1))
        assert np.linalg.norm(v - pref) <= best + 1e-9
        # and locally optimal (so optimal: the permitted set is convex): no permitted velocity of
        # a fine grid around it is nearer the preferred one
        h = np.linspace(-0.05, 0.05, 101)
        near = v + np.stack(np.meshgrid(h, h), axis=-1).reshape(-1, 2)
        keep = np.linalg.norm(near, axis=1) <= 2.0
        for p, d in lines:
            keep &= (d[0] * (near[:, 1] - p[1]) - d[1] * (near[:, 0] - p[0])) >= 0.0
        assert np.linalg.norm(near[keep] - pref, axis=1).min() >= np.linalg.norm(v - pref) - 1e-9
    assert tested > 100


def test_orca_lines_of_two_drones_head_on_leave_both_room() -> None:
    # 10 m apart, closing at 4 m/s: each must turn away by its half; the current velocity is
    # forbidden and a sideways one permitted
    lines = orca_lines(np.array([2.0, 0.0]), np.array([[10.0, 0.0]]), np.array([[-4.0, 0.0]]), 2.0, 5.0, 0.1)
    (p, d) = lines[0]
    side = lambda v: d[0] * (v[1] - p[1]) - d[1] * (v[0] - p[0])  # noqa: E731
    assert side(np.array([2.0, 0.0])) < 0
    assert side(np.array([0.0, 2.0])) > 0 or side(np.array([0.0, -2.0])) > 0


def test_head_on_pair_is_resolved_without_contact() -> None:
    missions = [
        {"start": [60.0, 100.0, 0.0], "target": [140.0, 100.0, 5.0]},
        {"start": [140.0, 100.3, 0.0], "target": [60.0, 100.3, 5.0]},
    ]
    r = fly_fleet_orca(open_map(), missions=missions, seed=0)
    assert r["fleet"]["success"] and r["fleet"]["contacts"]["drone"] == 0
    assert r["fleet"]["min_separation"] >= 1.9
    plain = fly_fleet_orca(open_map(), missions=missions, seed=0, orca=False)
    assert plain["fleet"]["contacts"]["drone"] == 2 and not plain["fleet"]["success"]
    again = fly_fleet_orca(open_map(), missions=missions, seed=0)
    assert again == r  # deterministic


def test_lidar_points_are_the_hits_in_reach() -> None:
    # four rays, yaw 90 degrees: ray 0 points +y, ray 1 -x, ray 2 -y, ray 3 +x; 30 m range
    pts = lidar_points(np.array([0.1, 1.0, 0.5, 0.2]), math.pi / 2, 30.0, 10.0)
    np.testing.assert_allclose(pts, [[0.0, 3.0], [6.0, 0.0]], atol=1e-12)  # 15 m is out of reach
    assert lidar_points(np.ones(8), 0.0, 30.0, 100.0).shape == (0, 2)  # nothing hit


def test_the_buildings_keep_orca_from_pushing_a_drone_into_a_wall() -> None:
    # the head-on pair of the test above along a wall whose face is 1.2 m from the second
    # drone's path (planned with 0.5 m clearance): avoiding each other, ORCA alone pushes it
    # into the wall; with the lidar's hits as still obstacles both pass
    walled = drone_buildings.Scenario(
        buildings=[(40.0, 101.5, 160.0, 109.5, 10.0)],
        start=(20.0, 90.0, 0.0),
        target=(180.0, 90.0, 5.0),
        bounds=(0.0, 0.0, 0.0, 200.0, 200.0, 12.0),
        name="walled street",
    )
    missions = [
        {"start": [60.0, 100.0, 0.0], "target": [140.0, 100.0, 5.0]},
        {"start": [140.0, 100.3, 0.0], "target": [60.0, 100.3, 5.0]},
    ]
    blind = fly_fleet_orca(walled, missions=missions, seed=0, clearance=0.5, buildings=False)
    assert blind["fleet"]["contacts"]["building"] == 1 and not blind["fleet"]["success"]
    r = fly_fleet_orca(walled, missions=missions, seed=0, clearance=0.5)
    assert r["fleet"]["success"] and r["fleet"]["contacts"] == dict(drone=0, building=0, ground=0, out_of_bounds=0)
    assert r["fleet"]["min_separation"] >= 1.95


@pytest.mark.parametrize(
    "kw",
    [
        dict(speed=0.0),
        dict(separation=math.nan),
        dict(horizon=-1.0),
        dict(speed=9.0),
        dict(building_radius=0.0),
        dict(building_horizon=math.inf),
    ],
)
def test_bad_options_are_refused(kw: dict) -> None:
    with pytest.raises(ConfigError, match="allowed"):
        fly_fleet_orca("case1", n_drones=2, **kw)
