"""Property tests (hypothesis): the Python API with arbitrary arguments raises only its
documented exceptions (``ValueError`` subclasses such as ``ConfigError``, ``ScenarioError``,
``ActionError``; ``TypeError`` for a wrong type; ``PlanningError`` when no path exists), and
every observation stays finite and inside its space."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import drone_buildings as db
from drone_buildings import ActionError, PlanningError, Scenario

DOCUMENTED = (ValueError, TypeError, PlanningError)
SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

any_float = st.floats(allow_nan=True, allow_infinity=True)
any_number = st.one_of(any_float, st.integers(min_value=-(2**70), max_value=2**70))
anything = st.one_of(any_number, st.none(), st.text(max_size=8), st.booleans(), st.lists(any_float, max_size=6))

ENV = gym.make("DroneBuildings-v0", scenario="case1", lidar_rays=8)


@SETTINGS
@given(st.one_of(st.lists(any_float, max_size=6), st.lists(st.lists(any_float, max_size=5), max_size=3), anything))
def test_step_with_any_action(action):
    obs, _ = ENV.reset(seed=0)
    try:
        obs, r, term, trunc, info = ENV.step(action)
    except ActionError:
        return
    assert np.isfinite(obs).all() and obs in ENV.observation_space and np.isfinite(r)


@SETTINGS
@given(st.lists(st.floats(-1e6, 1e6, width=32), min_size=4, max_size=4), st.integers(0, 2**63), st.integers(1, 300))
def test_observations_stay_finite_and_in_space(action, seed, steps):
    obs, _ = ENV.reset(seed=seed)
    a = np.array(action, np.float32)
    for _ in range(steps):
        obs, r, term, trunc, _ = ENV.step(a)
        assert np.isfinite(obs).all() and obs in ENV.observation_space and np.isfinite(r)
        if term or trunc:
            break


@SETTINGS
@given(st.one_of(st.integers(-(2**70), 2**70), st.none(), st.text(max_size=4), any_float))
def test_reset_with_any_seed(seed):
    try:
        obs, info = ENV.reset(seed=seed)
    except DOCUMENTED:
        return
    assert obs in ENV.observation_space


@SETTINGS
@given(st.lists(st.lists(any_number, min_size=0, max_size=6), max_size=4), anything, anything, anything, anything)
def test_scenario_constructor(buildings, start, target, bounds, cruise):
    try:
        Scenario(buildings=buildings, start=start, target=target, bounds=bounds, cruise_altitude=cruise)
    except DOCUMENTED:
        pass


@SETTINGS
@given(st.lists(st.tuples(*[st.floats(-50, 450) for _ in range(4)], st.floats(-5, 80)), max_size=6),
       st.tuples(st.floats(-10, 410), st.floats(-10, 210), st.floats(-1, 13)),
       st.tuples(st.floats(-10, 410), st.floats(-10, 210), st.floats(-1, 13)))
def test_scenario_constructor_plausible_values(buildings, start, target):
    try:
        s = Scenario(buildings=buildings, start=start, target=target, bounds=(0, 0, 0, 400, 200, 12))
    except ValueError:
        return
    assert Scenario.from_toml(s.to_toml()) == s
    env = gym.make("DroneBuildings-v0", scenario=s, lidar_rays=4)
    obs, _ = env.reset(seed=0)
    assert obs in env.observation_space


@SETTINGS
@given(st.text(max_size=300))
def test_from_toml_any_text(text):
    try:
        Scenario.from_toml(text)
    except db.ScenarioError:
        pass


@SETTINGS
@given(anything, st.floats(0, 1) | any_float, st.floats(5, 30) | any_float)
def test_random_cities(seed, density, height):
    try:
        s = Scenario.random(seed=seed, density=density, height_min=height, height_max=max(height, 60.0))
    except DOCUMENTED:
        return
    assert s.optimal_length(2.0) >= s.straight_line


@SETTINGS
@given(st.sampled_from(["cpso", "firefly", "bees", "hybrid", "visibility", "CPSO", "anneal", ""]),
       st.one_of(st.integers(-5, 2**64 + 5), st.none()), st.integers(-3, 60), st.integers(-3, 60),
       st.one_of(st.floats(-2, 8), any_float))
def test_plan_any_arguments(algorithm, seed, iterations, population, clearance):
    try:
        r = db.plan("case2", algorithm, seed=seed, iterations=iterations, population=population, clearance=clearance)
    except DOCUMENTED:
        return
    assert r.collision_free == (r.length < float("inf"))
    assert r.waypoints.shape[1] == 2 and r.length >= Scenario.builtin("case2").straight_line - 1e-6


@settings(max_examples=25, deadline=None)
@given(st.one_of(st.floats(-5, 25), any_float), st.sampled_from(["hybrid", "visibility", "bees", "nope"]))
def test_fly_any_speed(speed, algorithm):
    env = gym.make("DroneBuildings-v0", scenario="case1", max_episode_s=5.0)
    try:
        policy = db.PlannerPidPolicy(algorithm, speed=speed)
        obs, _ = env.reset(seed=0)
        policy.reset(env)
    except DOCUMENTED:
        return
    for _ in range(200):
        action, _ = policy.predict(obs)
        assert action in env.action_space
        obs, _, term, trunc, _ = env.step(action)
        assert np.isfinite(obs).all()
        if term or trunc:
            break


def test_limits_refuse_before_allocating():
    with pytest.raises(db.ScenarioError, match="at most 100000"):
        Scenario(buildings=[(0, 0, 1, 1, 1)] * 100_001, start=(5, 5, 0), target=(9, 9, 5), bounds=(0, 0, 0, 10, 10, 12))
    with pytest.raises(db.ScenarioError, match="1e6"):
        Scenario(buildings=[], start=(5, 5, 0), target=(9, 9, 5), bounds=(0, 0, 0, 2e6, 10, 12))
    with pytest.raises(db.ScenarioError, match="at most"):
        Scenario.from_toml("x = 1\n" + " " * (17 << 20))
    with pytest.raises(db.ConfigError, match="largest budget"):
        db.plan("case1", "hybrid", iterations=100_000, population=1_000)
