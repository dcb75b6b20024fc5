"""The deconflicting fleet baseline from Python (drone_buildings.fleet_baseline,
_core.FleetPilot, docs/fleet-baseline.md): a head-on pair on an open map resolved by waiting
where the undelayed flight touches, the planned references apart by the separation (numpy
over every physics step), the Python-stepped pilot equal to the core's loop, the fleet's
minimum separation against the drones' sampled positions, determinism, bad input refused."""

from __future__ import annotations

import math

import drone_buildings
import numpy as np
import pytest
from drone_buildings import ActionError, ConfigError
from drone_buildings._core import CoreFleet, FleetPilot, fly_fleet_baseline
from drone_buildings.fleet_baseline import CONTACT_KINDS, fly_fleet

# two drones swapping the ends of one 60 m street
HEAD_ON = [
    {"start": [20.0, 100.0, 0.0], "target": [80.0, 100.0, 5.0]},
    {"start": [80.0, 100.0, 0.0], "target": [20.0, 100.0, 5.0]},
]
DT = 0.01


def open_map() -> drone_buildings.Scenario:
    return drone_buildings.Scenario.from_toml(
        """
name = "open"
start = [20.0, 100.0, 0.0]
target = [180.0, 100.0, 5.0]
cruise_altitude = 5.0
[bounds]
min = [0.0, 0.0, 0.0]
max = [200.0, 200.0, 12.0]
"""
    )


def test_head_on_pair_is_resolved_by_waiting() -> None:
    plain = fly_fleet(open_map(), missions=HEAD_ON, deconflict=False)
    assert plain["fleet"]["contacts"]["drone"] == 2
    assert [d["collision"] for d in plain["drones"]] == ["drone 1", "drone 0"]
    assert plain["fleet"]["min_separation"] <= 0.7
    assert plain["fleet"]["planned_conflicts"] == [[0, 1]]
    rec = fly_fleet(open_map(), missions=HEAD_ON)
    f = rec["fleet"]
    assert f["success"] and f["reached"] == 2
    assert f["contacts"] == {k: 0 for k in CONTACT_KINDS}
    assert f["min_separation"] >= 2.0
    d0, d1 = rec["drones"]
    assert d0["delay"] == 0.0 and d1["delay"] > 60.0  # it waits for drone 0 to clear the street
    assert d1["delay"] % 0.25 == 0.0
    assert f["makespan"] == d1["time"] > d0["time"]
    # the optimum of a street with no buildings is the straight line; flown adds the 5 m climb
    for d in rec["drones"]:
        assert d["optimal_length"] == pytest.approx(60.0, abs=1e-9)
        assert 1.0 < d["flown_over_optimal"] < (60.0 + 5.0 + 1.0) / 60.0


def _pairwise_min(points: np.ndarray, mask: np.ndarray) -> float:
    """The smallest distance between two rows of ``points`` (n, 3) whose ``mask`` pair is set."""
    diff = points[:, None, :] - points[None, :, :]
    d = np.linalg.norm(diff, axis=-1)
    d[~mask] = np.inf
    np.fill_diagonal(d, np.inf)
    return float(d.min())


def test_planned_references_keep_the_separation() -> None:
    fleet = CoreFleet(scenario="random", n_drones=6, neighbours=0, max_episode_s=3600.0)
    fleet.reset(seed=11)
    pilot = FleetPilot.build(fleet, separation=3.0)
    delays = np.array(pilot.delays)
    assert (delays > 0).any(), "no conflict to resolve on this city"
    best = math.inf
    t, end = 0.0, pilot.planned_makespan
    k = 0
    while t <= end:
        p = pilot.reference_positions(t)
        present = ~np.isnan(p[:, 0])
        resting = delays >= t - 1e-9
        mask = present[:, None] & present[None, :] & ~(resting[:, None] & resting[None, :])
        best = min(best, _pairwise_min(np.nan_to_num(p, nan=1e9), mask))
        k += 1
        t = k * DT
    assert best >= 3.0
    assert best == pytest.approx(pilot.planned_min_separation, abs=1e-12)
    assert pilot.conflicts() == []
    # undelayed, the same city has conflicting pairs
    fleet.reset(seed=11)
    assert FleetPilot.build(fleet, separation=3.0, deconflict=False).conflicts() != []


def test_python_loop_is_the_core_loop_and_separation_is_measured() -> None:
    kwargs = dict(scenario="random", n_drones=4, neighbours=2, max_episode_s=3600.0)
    core = fly_fleet_baseline(CoreFleet(**kwargs), 3, speed=3.0)
    fleet = CoreFleet(**kwargs)
    obs, _ = fleet.reset(seed=3)
    pilot = FleetPilot.build(fleet, speed=3.0)
    n = fleet.n_drones
    ends: list[float | None] = [None] * n
    sampled = math.inf
    steps = 0
    while any(fleet.live):
        live = fleet.live
        actions = pilot.act(obs, live)
        assert actions.shape == (n, 4) and actions.dtype == np.float32
        obs, _, term, trunc, infos = fleet.step(actions)
        steps += 1
        state = fleet.state()
        flying = np.array(live) & np.array([not (a or b) for a, b in zip(term, trunc)])
        mask = flying[:, None] & flying[None, :]
        sampled = min(sampled, _pairwise_min(state[:, 1:4], mask))
        for i in range(n):
            if live[i] and not fleet.live[i]:
                ends[i] = infos[i]["time"]
    assert ends == [d["time"] for d in core["drones"]]
    assert pilot.delays == [d["delay"] for d in core["drones"]]
    assert core["success"]
    # the fleet's separation is swept within each step: never above the end-of-step sampling
    assert core["min_separation"] <= sampled + 1e-12
    assert core["min_separation"] > 0.7
    assert steps == round(core["makespan"] / DT)


def test_same_seed_same_flight() -> None:
    a = fly_fleet("case1", n_drones=4, seed=2, speed=2.0)
    b = fly_fleet("case1", n_drones=4, seed=2, speed=2.0)
    assert a == b
    assert a["fleet"]["success"]


@pytest.mark.parametrize(
    "kwargs, text",
    [
        (dict(separation=0.0), "separation"),
        (dict(separation=-1.0), "separation"),
        (dict(separation=float("nan")), "separation"),
        (dict(separation=1000.0), "separation"),
        (dict(delay_step=0.013), "delay_step"),
        (dict(delay_step=0.0), "delay_step"),
        (dict(speed=0.0), "speed"),
        (dict(speed=25.0), "speed"),
        (dict(clearance=-1.0), "clearance"),
    ],
)
def test_bad_settings_are_refused(kwargs: dict, text: str) -> None:
    with pytest.raises(ConfigError, match=text) as e:
        fly_fleet(open_map(), missions=HEAD_ON, **kwargs)
    assert "allowed" in str(e.value)
    assert isinstance(e.value, ValueError)


def test_bad_fleets_are_refused() -> None:
    fleet = CoreFleet(scenario=open_map(), missions=HEAD_ON, action_type="velocity", max_episode_s=3600.0)
    fleet.reset(seed=0)
    with pytest.raises(ConfigError, match='action_type="rotor"'):
        FleetPilot.build(fleet)
    with pytest.raises(ConfigError, match="max_episode_s"):
        fly_fleet(open_map(), missions=HEAD_ON, max_episode_s=100.0)
    fleet = CoreFleet(scenario=open_map(), missions=HEAD_ON, max_episode_s=3600.0)
    obs, _ = fleet.reset(seed=0)
    pilot = FleetPilot.build(fleet)
    with pytest.raises(ActionError, match="shape"):
        pilot.act(obs[:1], fleet.live)
    with pytest.raises(ActionError):
        pilot.act(obs, [True])
