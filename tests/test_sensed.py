"""The sensed-knowledge baseline: the seen map, replan continuity, flying without
access to the scenario, and success on both paper cases."""

from __future__ import annotations

import math
import types

import drone_buildings  # noqa: F401
import gymnasium as gym
import numpy as np
import pytest
from drone_buildings._core import SeenMap, SensedPilot
from drone_buildings.baselines import PlannerPidPolicy, fly_episode


def _box_ranges(pos, box, rays=16, rng=30.0):
    """Exact horizontal ray ranges from pos to an axis-aligned box (x0, y0, x1, y1), over rng."""
    x0, y0, x1, y1 = box
    out = np.ones(rays, np.float32)
    for k in range(rays):
        a = 2 * math.pi * k / rays
        d = (math.cos(a), math.sin(a))
        tmin, tmax = 0.0, rng
        for i, (lo, hi) in enumerate(((x0, x1), (y0, y1))):
            if abs(d[i]) < 1e-12:
                if not lo <= pos[i] <= hi:
                    tmin, tmax = 1.0, 0.0
                continue
            t1, t2 = (lo - pos[i]) / d[i], (hi - pos[i]) / d[i]
            tmin, tmax = max(tmin, min(t1, t2)), min(tmax, max(t1, t2))
        if tmin <= tmax and tmin < rng:
            out[k] = tmin / rng
    return out


def test_seen_map_marks_exactly_the_hit_cells_and_is_deterministic():
    box = (60.0, 38.0, 70.0, 62.0)
    pos = (50.0, 50.0, 5.0)
    ranges = _box_ranges(pos, box)
    assert (ranges < 1).sum() == 5  # rays at 0, +-22.5, +-45 degrees hit the face x = 60
    maps = [SeenMap((0, 0, 0), (100, 100, 12), 16, 30.0, 1.0) for _ in range(2)]
    for m in maps:
        assert m.observe(list(pos), 0.0, ranges) == 5
    cell = maps[0].cell
    ox, oy = maps[0].origin
    assert (ox, oy) == (-0.5, -0.5)
    expected = set()
    for k in np.flatnonzero(ranges < 1):
        a = 2 * math.pi * k / 16
        d = ranges[k] * 30.0
        p = (pos[0] + d * math.cos(a), pos[1] + d * math.sin(a))
        assert abs(p[0] - 60.0) < 1e-4
        expected.add((int((p[0] - ox) // cell), int((p[1] - oy) // cell)))
    got = {tuple(c) for c in maps[0].occupied_cells().tolist()}
    assert got == expected
    assert np.array_equal(maps[0].occupied_cells(), maps[1].occupied_cells())
    assert np.array_equal(maps[0].rects(), maps[1].rects())
    # Every rectangle lies on the seen face.
    r = maps[0].rects()
    assert np.all(np.abs(r[:, 0] - 60.0) < 0.02) and np.all(np.abs(r[:, 2] - 60.0) < 0.02)
    # A scan that sees nothing changes nothing.
    assert maps[0].observe(list(pos), 0.0, np.ones(16, np.float32)) == 0


def test_seen_map_matches_the_env_lidar():
    env = gym.make("DroneBuildings-v0", scenario="case1")
    obs, _ = env.reset(seed=0)
    m = SeenMap((0, 0, 0), (360, 200, 12), 16, 30.0)
    m.observe_obs(obs)
    pts = m.hit_points(obs[:3].astype(float).tolist(), float(obs[11]), obs[15:])
    sc = env.unwrapped.scenario
    for p in pts:  # every hit lies on a building's boundary
        d = min(max(b[0] - p[0], 0, p[0] - b[2]) + max(b[1] - p[1], 0, p[1] - b[3]) for b in sc.buildings)
        assert d < 1e-3


class _BlindEnv(gym.Wrapper):
    """Hides the scenario: only the sensor / action settings of the core can be read."""

    # the sensors and the env's realism settings (noise levels, wind), not the map
    ALLOWED = ("action_type", "control_hz", "lidar_rays", "lidar_range", "tf_max", "tf_hover", "realism")

    def __init__(self, env):
        super().__init__(env)
        core = env.unwrapped.core
        self._view = types.SimpleNamespace(core=types.SimpleNamespace(**{k: getattr(core, k) for k in self.ALLOWED}))

    @property
    def unwrapped(self):
        return self._view

    @property
    def scenario(self):
        raise AttributeError("the scenario is hidden")


def _fly(scenario, blind=False, seed=0):
    env = gym.make("DroneBuildings-v0", scenario=scenario, **PlannerPidPolicy.env_kwargs)
    if blind:
        env = _BlindEnv(env)
    policy = PlannerPidPolicy("hybrid", knowledge="sensed", seed=seed)
    return policy, fly_episode(env, policy, seed=seed)


@pytest.mark.parametrize("case", ["case1", "case2"])
def test_sensed_reaches_both_paper_cases_without_contact(case):
    policy, out = _fly(case)
    assert out["info"]["collision"] is None
    assert out["metrics"]["reached_target"], out["metrics"]
    assert len(policy.replans()) >= 2  # it had to replan around what it saw
    assert policy.name == "planner-pid-sensed:hybrid"


def test_sensed_flies_without_reading_the_scenario():
    _, out = _fly("case2", blind=True)
    assert out["info"]["collision"] is None and out["metrics"]["reached_target"]


def test_replans_keep_the_reference_continuous():
    env = gym.make("DroneBuildings-v0", scenario="case2")
    obs, _ = env.reset(seed=0)
    p = SensedPilot(obs, "hybrid")
    jumps = 0
    prev = None
    for _ in range(40000):
        before = p.reference()  # what the next act tracks unless it replans
        n = len(p.replans())
        a = p.act(obs)
        after = p.last_reference()  # what it tracked
        if len(p.replans()) != n:
            jumps += 1
            assert np.allclose(before[0], after[0], atol=1e-6) and np.allclose(before[1], after[1], atol=1e-6)
        if prev is not None:  # the reference moves by at most a step's worth
            assert np.linalg.norm(after[0] - prev[0]) < 0.1
            assert np.linalg.norm(after[1] - prev[1]) < 0.05
        prev = after
        obs, _, term, trunc, info = env.step(a)
        if term or trunc:
            break
    assert jumps >= 1


def test_sensed_rejects_tuning_and_unknown_knowledge():
    from drone_buildings._core import ConfigError

    with pytest.raises(ConfigError):
        PlannerPidPolicy(knowledge="psychic")
    with pytest.raises(ConfigError):
        PlannerPidPolicy(knowledge="sensed", tune=True)


@pytest.mark.parametrize("k", [6, 15, 29, 34, 63])  # cities that used to get stuck or thrash
def test_sensed_reaches_procedural_cities(k):
    scenario = drone_buildings.Scenario.random(seed=k)
    policy, out = _fly(scenario)
    assert out["info"]["collision"] is None
    assert out["metrics"]["reached_target"], out["metrics"]
    reps = policy.replans()
    assert len(reps) < 200, f"{len(reps)} replans: thrashing"
    assert all(r["cpu_s"] >= 0 and r["wall_s"] >= 0 for r in reps)


def _fly_checking_stopping_path(scenario, speed, **env_kwargs):
    """Flies the sensed pilot through the env; at every step checks that the stopping path of
    the reference lies in cells the lidar has seen free. Returns (info, steps, worst)."""
    env = gym.make("DroneBuildings-v0", scenario=scenario, lidar_rays=16, **PlannerPidPolicy.env_kwargs, **env_kwargs)
    obs, _ = env.reset(seed=0)
    p = SensedPilot(obs, "hybrid", speed=speed, record=False)
    outside = 0
    steps = 0
    while True:
        a = p.act(obs)
        stop = p.stopping_path()
        outside += sum(not p.seen_free(float(x), float(y)) for x, y in stop)
        obs, _, term, trunc, info = env.step(a)
        steps += 1
        if term or trunc:
            return info, steps, outside


@pytest.mark.parametrize("case", ["case1", "case2"])
def test_sensed_at_5_mps_keeps_its_stopping_path_in_seen_free_space(case):
    info, steps, outside = _fly_checking_stopping_path(case, 5.0)
    assert outside == 0, f"{outside} stopping-path points outside seen-free space"
    assert info["collision"] is None and info["is_success"], info


def test_sensed_time_to_target_falls_with_speed():
    times = []
    for speed in (1.0, 2.0, 5.0):
        info, _, _ = _fly_checking_stopping_path("case2", speed)
        assert info["is_success"] and info["collision"] is None
        times.append(info["time"])
    assert times[0] > times[1] > times[2], times


def test_governor_stops_short_of_unseen_space():
    # a pilot that has seen nothing past its first scan: a wall 12 m ahead, seen by its rays,
    # and its stopping path never reaches the wall's cells
    box = (62.0, 30.0, 70.0, 70.0)
    scen = drone_buildings.Scenario(
        buildings=[(*box, 30.0)],
        start=(50.0, 50.0, 0.0),
        target=(100.0, 50.0, 5.0),
        bounds=(0.0, 0.0, 0.0, 120.0, 100.0, 12.0),
        name="wall",
    )
    info, steps, outside = _fly_checking_stopping_path(scen, 5.0)
    assert outside == 0
    assert info["collision"] is None and info["is_success"], info


def test_seen_map_free_cells_are_never_behind_a_hit():
    box = (60.0, 38.0, 70.0, 62.0)
    m = SeenMap((0.0, 0.0, 0.0), (100.0, 100.0, 12.0), 16, 30.0, 1.0)
    assert m.free_count == 0
    for x in np.linspace(20.0, 55.0, 36):
        m.observe((float(x), 50.0, 5.0), 0.0, _box_ranges((float(x), 50.0), box))
    assert m.free_count > 500
    assert m.is_free((50.0, 50.0)) and m.is_free((30.0, 40.0))
    for x in np.arange(60.5, 70.0, 1.0):
        for y in np.arange(38.5, 62.0, 1.0):
            assert not m.is_free((float(x), float(y))), (x, y)


def test_sensed_leaves_a_wall_it_starts_closer_to_than_half_the_check_step():
    # The start 0.38 m from a wall: closer than the drone's radius plus half the trajectory
    # check's sample step (0.35 + 0.05 m), so no trajectory from there passed the check with its
    # usual step, every plan failed and the drone stayed on the ground (on a district this is
    # the drone braked to rest beside a wall seen late: it hovered there for good). The replan
    # now checks with a finer step, and the drone flies out first.
    from drone_buildings import Scenario

    sc = Scenario(
        buildings=[(10.0, 10.0, 30.0, 30.0, 20.0)],
        start=(20.0, 9.62, 0.0),
        target=(20.0, -40.0, 5.0),
        bounds=(-20.0, -60.0, 0.0, 60.0, 60.0, 12.0),
        name="beside a wall",
    )
    env = gym.make("DroneBuildings-v0", scenario=sc, lidar_rays=16, max_episode_s=120.0, **PlannerPidPolicy.env_kwargs)
    policy = PlannerPidPolicy("visibility", knowledge="sensed")
    out = fly_episode(env, policy, seed=0)
    assert out["info"]["collision"] is None
    assert out["metrics"]["reached_target"], out["metrics"]
    first = next(r for r in policy.replans() if r["ok"])
    assert first["t"] < 5.0  # planned at once, not after minutes of failed replans
