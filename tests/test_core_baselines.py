"""The baselines of the core's table (``_core.baseline_kinds()``, ``BaselineKind`` in
src/baseline/): each is built by the one binding (``Pilot.build``), flown by ``CoreBaseline`` and
taken by the harness as ``baseline:<kind>``, with no code of its own in the bindings or the
harness. Checked against an independent route to the same baseline: the policy classes that
build the pilots step by step in Python (plan, trajectory, ``PidPilot`` / ``SensedPilot``) fly
exactly the same actions, and both reach the target."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from drone_buildings import _core
from drone_buildings.baselines import BASELINE_KINDS, CoreBaseline, PlannerPidPolicy
from drone_buildings.evaluate.policies import POLICY_KINDS, build_policy, parse_spec, spec_forms

KNOWLEDGE = {"pid": "full", "sensed": "sensed"}


def actions(policy, seed: int = 3, **env_kwargs):
    """Every action of one episode, and the last info."""
    env = gym.make("DroneBuildings-v0", **env_kwargs)
    obs, info = env.reset(seed=seed)
    policy.reset(env)
    out = []
    while True:
        a, _ = policy.predict(obs)
        out.append(a)
        obs, _, terminated, truncated, info = env.step(a)
        if terminated or truncated:
            return np.array(out), info


@pytest.mark.parametrize(
    ("kind", "env_kwargs"),
    [
        ("pid", {"scenario": "case1"}),
        ("pid", {"scenario": "case2", "wind": (2.0, 0.0), "obs_noise": {"position": 0.1, "velocity": 0.1}}),
        ("sensed", {"scenario": "case2"}),
        ("sensed", {"scenario": "case1", "obs_noise": {"position": 0.1}}),
        ("sensed", {"scenario": "random", "drag": 0.3}),
    ],
)
def test_each_kind_flies_as_the_policy_class_builds_it(kind, env_kwargs):
    a, info = actions(CoreBaseline(kind, algorithm="hybrid", speed=5.0, seed=7), **env_kwargs)
    b, info_b = actions(PlannerPidPolicy("hybrid", 5.0, seed=7, knowledge=KNOWLEDGE[kind]), **env_kwargs)
    assert info["is_success"] and info["collision"] is None
    assert a.shape == b.shape and np.array_equal(a, b)
    assert info["path_length"] == info_b["path_length"]


def test_the_table_is_what_python_and_the_harness_read():
    kinds = _core.baseline_kinds()
    assert [k["name"] for k in kinds] == list(BASELINE_KINDS) == ["pid", "sensed"]
    for k in kinds:
        assert k["help"] and all(o["name"] and o["help"] for o in k["options"])
        assert f"baseline:<{'|'.join(BASELINE_KINDS)}>" in spec_forms()
        parsed = parse_spec(f"baseline:{k['name']}:speed=3")
        assert parsed.kind in POLICY_KINDS and parsed.kind.per_episode
        p = build_policy(f"baseline:{k['name']}:speed=3", seed=11)
        # the harness seeds it with the episode seed unless the spec gives one
        assert isinstance(p, CoreBaseline) and p.options == {"speed": 3, "seed": 11}
        assert build_policy(f"baseline:{k['name']}:seed=2", seed=11).options == {"seed": 2}


def test_defaults_are_the_tables():
    for k in _core.baseline_kinds():
        d = {o["name"]: o["default"] for o in k["options"]}
        assert d["algorithm"] == "hybrid" and d["speed"] == 1.0 and d["seed"] == 0
        assert d["clearance"] == _core.PLAN_DEFAULTS["clearance"]
        assert d["iterations"] == _core.PLAN_DEFAULTS["iterations"]


@pytest.mark.parametrize(
    ("kind", "options", "match"),
    [
        ("apf", {}, r"unknown baseline 'apf'; allowed: pid, sensed"),
        ("pid", {"sped": 5}, r"unknown option 'sped' of baseline 'pid'; allowed: algorithm, speed"),
        ("sensed", {"tune": True}, r"unknown option 'tune' of baseline 'sensed'; allowed: algorithm"),
    ],
)
def test_unknown_kinds_and_options_are_named_before_any_flight(kind, options, match):
    with pytest.raises(_core.ConfigError, match=match):
        CoreBaseline(kind, **options)
    with pytest.raises(_core.ConfigError, match=match):
        parse_spec(f"baseline:{kind}:" + ",".join(f"{k}={v}" for k, v in options.items()))


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"speed": 0.0}, r"speed = 0 must be in \(0, 20\] m/s"),
        ({"speed": "fast"}, r"option speed = \"fast\" of baseline \"pid\" must be a finite number"),
        ({"seed": -1}, r"option seed = -1 of baseline \"pid\" must be an integer from 0"),
        ({"algorithm": "astar"}, r"astar"),
        ({"record": 1}, r"must be True or False"),
    ],
)
def test_bad_option_values_raise_config_errors_and_leave_the_env(options, match):
    env = gym.make("DroneBuildings-v0", scenario="case1")
    obs, _ = env.reset(seed=0)
    before = env.unwrapped.core.state().copy()
    with pytest.raises(_core.ConfigError, match=match):
        _core.Pilot.build("pid", env.unwrapped.core, **options)
    assert np.array_equal(env.unwrapped.core.state(), before)
    # the env flies on unharmed
    policy = CoreBaseline("pid", speed=5.0)
    policy.reset(env)
    assert policy.predict(obs)[0].shape == (4,)


def test_an_env_the_baselines_cannot_fly_is_refused():
    env = gym.make("DroneBuildings-v0", scenario="case1", action_type="velocity")
    env.reset(seed=0)
    with pytest.raises(_core.ConfigError, match=r'a baseline flies action_type="rotor" at control_hz=100'):
        _core.Pilot.build("sensed", env.unwrapped.core)


def test_core_baselines_pickle_to_workers():
    import pickle

    p = pickle.loads(pickle.dumps(CoreBaseline("sensed", speed=2.0, lookahead=10.0)))
    assert p.kind == "sensed" and p.options == {"speed": 2.0, "lookahead": 10.0} and p.pilot is None
