"""Realism options from Python: off by default and then bit-identical, checked by
Gymnasium's and SB3's checkers when on, in the batch too, and accepted by the baseline and the
evaluation harness."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

import drone_buildings as db
from drone_buildings.baselines import PlannerPidPolicy, fly_episode
from drone_buildings.config import DEFAULTS

OPTIONS = {
    "wind": dict(wind={"velocity": (3.0, -1.0, 0.0), "gust": 1.0}),
    "drag": dict(drag={"linear": 0.3, "angular": 0.001}),
    "randomize": dict(randomize=0.1),
    "motor_tau": dict(motor_tau=0.03),
    "obs_noise": dict(obs_noise={"position": 0.05, "velocity": 0.02, "attitude": 0.01, "rates": 0.01,
                                 "lidar": 0.02, "lidar_dropout": 0.1}),
}


def trace(seed=3, steps=300, **kw):
    env = gym.make("DroneBuildings-v0", scenario="case1", **kw)
    out = [env.reset(seed=seed)[0]]
    rng = np.random.default_rng(0)
    for _ in range(steps):
        o, r, te, tr, _ = env.step(np.clip(0.15 + 0.1 * rng.standard_normal(4), -1, 1).astype(np.float32))
        out.append(np.append(o, r))
        if te or tr:
            break
    return np.concatenate(out)


def test_all_off_is_bit_identical_to_the_default_env():
    assert all(DEFAULTS[k] is None for k in OPTIONS)  # every realism option is off by default
    base = trace()
    np.testing.assert_array_equal(base, trace(wind=None, drag=None, randomize=None, motor_tau=None, obs_noise=None))


@pytest.mark.parametrize("name", list(OPTIONS))
def test_each_option_changes_the_episode_and_stays_deterministic(name):
    a, b = trace(**OPTIONS[name]), trace(**OPTIONS[name])
    np.testing.assert_array_equal(a, b)
    base = trace()
    assert a.shape != base.shape or not np.array_equal(a, base)


@pytest.mark.parametrize("name", list(OPTIONS))
def test_checkers_pass_with_each_option(name):
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make("DroneBuildings-v0", scenario="case1", **OPTIONS[name])
        check_env(env.unwrapped)
        try:
            from stable_baselines3.common.env_checker import check_env as sb3_check_env
        except ImportError:
            return
        sb3_check_env(env)


def test_batch_alignment_holds_with_every_option_on():
    kw = {k: v for o in OPTIONS.values() for k, v in o.items()}
    n = 3
    v = gym.make_vec("DroneBuildings-v0", num_envs=n, vectorization_mode="vector_entry_point", scenario="case2",
                     control_hz=50, **kw)
    singles = [gym.make("DroneBuildings-v0", scenario="case2", control_hz=50, **kw) for _ in range(n)]
    obs, _ = v.reset(seed=11)
    for i, e in enumerate(singles):
        np.testing.assert_array_equal(e.reset(seed=11 + i)[0], obs[i])
    done = [False] * n
    for t in range(400):
        a = np.clip(0.15 + 0.1 * np.random.default_rng(t).standard_normal((n, 4)), -1, 1).astype(np.float32)
        obs, r, te, tr, _ = v.step(a)
        for i, e in enumerate(singles):
            if done[i]:
                o, _ = e.reset()
                done[i] = False
            else:
                o, ri, tei, tri, _ = e.step(a[i])
                assert ri == r[i]
                done[i] = tei or tri
            np.testing.assert_array_equal(o, obs[i])


@pytest.mark.parametrize(("kwargs", "needle"), [
    (dict(wind=(1.0,)), "wind"),
    (dict(wind={"speed": 3}), "velocity"),
    (dict(drag=-1.0), "drag"),
    (dict(randomize=2.0), "randomize"),
    (dict(randomize={"colour": 0.1}), "mass"),
    (dict(motor_tau=float("nan")), "motor_tau"),
    (dict(obs_noise={"position": -0.1}), "position"),
    (dict(obs_noise=0.1), "obs_noise"),
])
def test_invalid_values_raise_value_errors(kwargs, needle):
    with pytest.raises(ValueError, match=needle):
        gym.make("DroneBuildings-v0", **kwargs)


def test_baseline_flies_in_wind():
    env = gym.make("DroneBuildings-v0", scenario="case1", wind=(3.0, 0.0, 0.0))
    r = fly_episode(env, PlannerPidPolicy("hybrid", speed=3.0))
    assert r["info"]["is_success"], r["info"]
    assert r["metrics"]["max_tracking_error"] < 0.5


def test_info_carries_the_true_state_the_observation_does_not():
    from drone_buildings.env import observation_slice

    env = gym.make("DroneBuildings-v0", obs_noise={"position": 0.5, "velocity": 0.2})
    obs, info = env.reset(seed=3)
    core = env.unwrapped.core
    pos, vel = observation_slice("position"), observation_slice("velocity")
    assert np.array_equal(info["true_position"], core.state()[:3])
    gaps = []
    for _ in range(50):
        obs, _, term, trunc, info = env.step(np.full(4, 0.1, np.float32))
        s = core.state()
        assert np.array_equal(info["true_position"], s[:3]) and np.array_equal(info["true_velocity"], s[3:6])
        assert info["true_position"].dtype == np.float64 and info["true_position"].shape == (3,)
        gaps.append(float(np.linalg.norm(obs[pos] - s[:3])))
        assert np.linalg.norm(obs[vel] - s[3:6]) > 0
    assert np.mean(gaps) > 0.3  # the policy sees the noisy position; info the truth
