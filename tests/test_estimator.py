"""The baseline's state estimator through DroneBuildings-v0: what the policy is told (the
noise it is given, else the env's; the disturbance observer on with wind, gusts or drag), the
pass-through of a noiseless windless env, and flights under observation noise and gusts judged
on the env's true state (src/baseline/estimator.rs; docs/robustness_study.py has the whole
table)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from drone_buildings.baselines import PlannerPidPolicy

NOISE = {"position": 0.5, "velocity": 0.2, "attitude": 0.02, "rates": 0.05}
ZERO = {"position": 0.0, "velocity": 0.0, "attitude": 0.0, "rates": 0.0}


def true_flight(speed: float = 1.0, scenario: str = "case1", seed: int = 0, policy_kw=None, **env_kw):
    """Flies one episode; returns the final info and the true max tracking error after take-off."""
    env = gym.make("DroneBuildings-v0", scenario=scenario, **env_kw)
    policy = PlannerPidPolicy("hybrid", speed=speed, record=False, **(policy_kw or {}))
    obs, info = env.reset(seed=seed)
    policy.reset(env)
    core, traj = env.unwrapped.core, policy.trajectory
    k, worst = 0, 0.0
    while True:
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        k += 1
        if k * core.dt >= traj.takeoff_duration:
            p, _, _ = traj.sample(k * core.dt)
            worst = max(worst, float(np.linalg.norm(core.state()[:3] - p)))
        if terminated or truncated:
            return policy, info, worst


def reset_policy(policy_kw=None, **env_kw) -> PlannerPidPolicy:
    env = gym.make("DroneBuildings-v0", scenario="case2", **env_kw)
    env.reset(seed=0)
    policy = PlannerPidPolicy("visibility", **(policy_kw or {}))
    policy.reset(env)
    return policy


def test_noiseless_windless_env_gets_no_estimator():
    p = reset_policy()
    assert p.estimator == {"obs_noise": ZERO, "disturbance_observer": False, "drag": 0.0}
    assert not p.pilot.filtered and p.pilot.disturbance() is None


def test_policy_reads_the_env_noise_unless_told():
    p = reset_policy(obs_noise=NOISE | {"lidar": 0.01})
    assert p.estimator["obs_noise"] == NOISE and not p.estimator["disturbance_observer"]
    assert p.pilot.filtered
    told = {"position": 0.1, "velocity": 0.0, "attitude": 0.0, "rates": 0.0}
    p = reset_policy({"obs_noise": told}, obs_noise=NOISE)
    assert p.estimator["obs_noise"] == told


@pytest.mark.parametrize(
    ("env_kw", "dob", "drag"),
    [
        ({"wind": (3.0, 0.0, 0.0)}, True, 0.25),
        ({"wind": {"velocity": (0.0, 0.0, 0.0), "gust": 1.0}}, True, 0.25),
        ({"drag": 0.1}, True, 0.1),
        ({"motor_tau": 0.02}, False, 0.0),
    ],
)
def test_disturbance_observer_on_with_wind_gusts_or_drag(env_kw, dob, drag):
    p = reset_policy(**env_kw)
    assert p.estimator["disturbance_observer"] is dob and p.estimator["drag"] == drag
    assert p.pilot.filtered is dob
    off = reset_policy({"disturbance_observer": False}, **env_kw)
    assert not off.estimator["disturbance_observer"] and not off.pilot.filtered


def test_realism_getter_reports_validated_options():
    env = gym.make(
        "DroneBuildings-v0", scenario="case1", wind={"velocity": (1.0, 2.0, 0.0), "gust": 0.5}, obs_noise=NOISE
    )
    r = env.unwrapped.core.realism
    assert r["wind"] == [1.0, 2.0, 0.0] and r["gust"] == 0.5 and r["gust_tau"] == 2.0 and r["drag_linear"] == 0.25
    assert {k: r["obs_noise"][k] for k in NOISE} == NOISE


def test_noisy_flight_reaches_the_target_within_half_a_metre():
    # without the filter this noise puts the drone on the ground 1.5-1.8 s into the take-off
    policy, info, worst = true_flight(obs_noise=NOISE)
    assert info["is_success"] and info["collision"] is None
    assert worst <= 0.5, worst
    assert policy.pilot.filtered


def test_gusty_flight_tracks_within_twenty_centimetres():
    policy, info, worst = true_flight(speed=3.0, wind={"velocity": (6.0, 0.0, 0.0), "gust": 1.5})
    assert info["is_success"] and info["collision"] is None
    assert worst <= 0.2, worst
    d = policy.pilot.disturbance()
    # the wind pushes along +x: k wind / M = 0.25 * 6 / 0.65 m/s^2, minus the drag of the flight
    assert d is not None and d[0] > 0.5
