"""Property tests (hypothesis): the Python API with arbitrary arguments raises only its
documented exceptions (``ValueError`` subclasses such as ``ConfigError``, ``ScenarioError``,
``ActionError``; ``TypeError`` for a wrong type; ``PlanningError`` when no path exists), and
every observation stays finite and inside its space."""

from __future__ import annotations

import drone_buildings as db
import gymnasium as gym
import numpy as np
import pytest
from drone_buildings import ActionError, PlanningError, Scenario
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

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


small_or_any = st.one_of(st.floats(1e-300, 1e-3), st.floats(0, 100), any_float, anything)


@settings(max_examples=300, deadline=None)
@given(
    st.fixed_dictionaries(
        {},
        optional={
            "lidar_rays": st.one_of(st.integers(-2, 400), anything),
            "lidar_range": small_or_any,
            "control_hz": st.one_of(st.sampled_from([1, 3, 7, 20, 100, 101]), anything),
            "twr": small_or_any,
            "success_radius": small_or_any,
            "max_episode_s": small_or_any,
            "effort_weight": small_or_any,
            "crash_penalty": small_or_any,
            "success_reward": small_or_any,
            "action_type": st.sampled_from(["rotor", "attitude", "velocity", "x"]),
            "scenario": st.sampled_from(["case1", "case2", "random", "nope"]),
        },
    ),
    st.integers(0, 2**32),
)
def test_env_constructor_any_arguments(kwargs, seed):
    """Any constructor arguments: a documented error, or an env whose observations stay
    finite and inside its space."""
    try:
        env = gym.make("DroneBuildings-v0", **kwargs).unwrapped
    except DOCUMENTED:
        return
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(40):
        assert np.isfinite(obs).all() and obs in env.observation_space, obs
        obs, r, term, trunc, _ = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
        assert np.isfinite(r)
        if term or trunc:
            obs, _ = env.reset()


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
@given(
    st.lists(st.tuples(*[st.floats(-50, 450) for _ in range(4)], st.floats(-5, 80)), max_size=6),
    st.tuples(st.floats(-10, 410), st.floats(-10, 210), st.floats(-1, 13)),
    st.tuples(st.floats(-10, 410), st.floats(-10, 210), st.floats(-1, 13)),
)
def test_scenario_constructor_plausible_values(buildings, start, target):
    try:
        s = Scenario(buildings=buildings, start=start, target=target, bounds=(0, 0, 0, 400, 200, 12))
    except ValueError:
        return
    assert Scenario.from_toml(s.to_toml()) == s
    if np.linalg.norm(np.subtract(target, start)) <= 1.0:  # within the default success radius
        with pytest.raises(db.ScenarioError, match="within the success radius"):
            gym.make("DroneBuildings-v0", scenario=s, lidar_rays=4)
        return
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
@given(
    st.sampled_from(["cpso", "firefly", "bees", "hybrid", "visibility", "CPSO", "anneal", ""]),
    st.one_of(st.integers(-5, 2**64 + 5), st.none()),
    st.integers(-3, 60),
    st.integers(-3, 60),
    st.one_of(st.floats(-2, 8), any_float),
)
def test_plan_any_arguments(algorithm, seed, iterations, population, clearance):
    try:
        r = db.plan("case2", algorithm, seed=seed, iterations=iterations, population=population, clearance=clearance)
    except DOCUMENTED:
        return
    # a plan that reports collision_free is never shorter than the exact optimum at its clearance
    if r.collision_free and r.optimal_length is not None:
        assert r.length >= r.optimal_length - 1e-6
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
        Scenario.from_toml("x = 1\n" + " " * (257 << 20))
    with pytest.raises(db.ConfigError, match="largest budget"):
        db.plan("case1", "hybrid", iterations=100_000, population=1_000)


def test_a_short_soak_stays_finite():
    from drone_buildings.soak import soak

    r = soak(steps=300_000, num_envs=64, scenario="random", max_episode_s=5.0)
    assert r["bad_steps"] == 0 and r["episodes"] > 64


def test_envs_in_several_threads_equal_envs_one_by_one():
    import threading

    def run(seed, out):
        env = gym.make("DroneBuildings-v0", scenario="random", lidar_rays=16)
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        trace = [obs]
        for _ in range(2000):
            obs, r, term, trunc, _ = env.step(np.clip(0.1 + 0.2 * rng.standard_normal(4), -1, 1).astype(np.float32))
            trace.append(np.append(obs, r))
            if term or trunc:
                obs, _ = env.reset()
        out[seed] = np.concatenate(trace)

    alone: dict = {}
    for s in range(4):
        run(s, alone)
    together: dict = {}
    threads = [threading.Thread(target=run, args=(s, together)) for s in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for s in range(4):
        np.testing.assert_array_equal(alone[s], together[s])


def test_pickle_and_deepcopy_of_plans_and_gains():
    import copy
    import pickle

    plan = db.plan("case1", "hybrid")
    back = pickle.loads(pickle.dumps(plan))
    np.testing.assert_array_equal(back.waypoints, plan.waypoints)
    assert back.length == plan.length and copy.deepcopy(plan).gap == plan.gap
    s = Scenario.builtin("case1")
    gains = db.tune_pid(s, db.Trajectory(s, s.optimal_path(2.0)), iterations=2, population=3, window=(0.0, 5.0))
    assert dict(pickle.loads(pickle.dumps(gains))) == dict(gains) and copy.deepcopy(gains).cost == gains.cost


@SETTINGS
@given(st.one_of(st.binary(max_size=400), st.text(max_size=50), anything))
def test_snapshot_bytes_of_any_kind_raise_only_documented_errors(data):
    from drone_buildings._core import CoreEnv, CoreVecEnv

    for cls in (CoreEnv, CoreVecEnv):
        try:
            cls.from_snapshot(data)
        except DOCUMENTED:
            continue
        raise AssertionError(f"{cls.__name__}.from_snapshot accepted {data!r}")


_SNAPSHOT = ENV.unwrapped.core.snapshot()


@SETTINGS
@given(
    st.lists(st.tuples(st.integers(8, len(_SNAPSHOT) - 1), st.integers(0, 255)), min_size=1, max_size=4),
    st.integers(0, len(_SNAPSHOT)),
)
def test_damaged_snapshots_are_refused_or_step_finitely(edits, cut):
    from drone_buildings._core import CoreEnv

    data = bytearray(_SNAPSHOT)
    for i, v in edits:
        data[i] = v
    try:
        core = CoreEnv.from_snapshot(bytes(data[:cut] if cut < len(data) else data))
    except ValueError:
        return
    obs, _ = core.reset(0)
    for _ in range(20):
        obs, r, term, trunc, _ = core.step(np.full(core.action_len, 0.3, np.float32))
        assert np.isfinite(obs).all() and np.isfinite(r)
        if term or trunc:
            break
