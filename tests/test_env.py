"""DroneBuildings-v0 through Gymnasium."""

from __future__ import annotations

import hashlib
import subprocess
import sys
import warnings

import drone_buildings as db
import gymnasium as gym
import numpy as np
import pytest
from drone_buildings import ActionError, ResetNeeded, Scenario


def trace_digest(scenario: str, seed: int, steps: int = 400) -> str:
    env = gym.make("DroneBuildings-v0", scenario=scenario, lidar_rays=16)
    obs, info = env.reset(seed=seed)
    h = hashlib.sha256(obs.tobytes() + repr(sorted(info.items())).encode())
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(rng.uniform(-0.2, 0.6, 4).astype(np.float32))
        h.update(obs.tobytes() + np.float64(r).tobytes() + bytes([term, trunc]))
        h.update(repr(sorted(info.items())).encode())
        if term or trunc:
            obs, info = env.reset()
    return h.hexdigest()


def test_registered_on_import():
    assert db.ENV_ID in gym.registry
    env = gym.make("drone_buildings:DroneBuildings-v0")
    assert isinstance(env.unwrapped, db.DroneBuildingsEnv)


CHECKED = [(s, r, hz, "rotor") for s in ("case1", "case2", "random") for r in (0, 16) for hz in (100, 20)]
CHECKED += [("case1", 16, 100, "attitude"), ("random", 16, 20, "velocity"), ("case2", 0, 50, "velocity")]


@pytest.mark.parametrize(("scenario", "lidar_rays", "control_hz", "action_type"), CHECKED)
def test_gymnasium_and_sb3_checkers_pass_with_warnings_as_errors(scenario, lidar_rays, control_hz, action_type):
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(
            "DroneBuildings-v0",
            scenario=scenario,
            lidar_rays=lidar_rays,
            control_hz=control_hz,
            action_type=action_type,
        )
        check_env(env.unwrapped)
        try:
            from stable_baselines3.common.env_checker import check_env as sb3_check_env
        except ImportError:  # the [sb3] extra is not installed
            return
        sb3_check_env(env)


def test_spaces():
    env = gym.make("DroneBuildings-v0", lidar_rays=24)
    assert env.action_space == gym.spaces.Box(-1, 1, (4,), np.float32)
    assert env.observation_space.shape == (39,) and env.observation_space.dtype == np.float32
    obs, _ = env.reset(seed=0)
    np.testing.assert_array_equal(obs[:3], [10, 15, 0])
    np.testing.assert_array_equal(obs[3:6], [240, 135, 5])
    assert obs in env.observation_space
    for rays in (0, 1, 360):
        e = gym.make("DroneBuildings-v0", lidar_rays=rays)
        assert e.reset(seed=0)[0].shape == (15 + rays,)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(lidar_rays=-1),
        dict(lidar_rays=361),
        dict(control_hz=30),
        dict(control_hz=0),
        dict(action_type="joystick"),
        dict(twr=0.5),
        dict(scenario="case7"),
        dict(lidar_range=float("nan")),
        dict(lidar_range=1e-60),
        dict(lidar_range=0.0),
        dict(lidar_range=2e4),
        dict(lidar_rays=2**63),
        dict(control_hz=-(2**70)),
    ],
)
def test_bad_configuration_is_a_value_error(kwargs):
    with pytest.raises(ValueError):
        gym.make("DroneBuildings-v0", **kwargs)


def test_same_seed_same_episode_bit_for_bit_across_processes():
    here = trace_digest("random", 5)
    assert here == trace_digest("random", 5)
    assert here != trace_digest("random", 6)
    code = "from tests.test_env import trace_digest; print(trace_digest('random', 5))"
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        cwd=str(__import__("pathlib").Path(__file__).parent.parent),
    )
    assert out.stdout.strip() == here
    assert trace_digest("case1", 1) == trace_digest("case1", 1)


def test_bad_calls_raise_and_leave_the_episode_unharmed():
    env = db.DroneBuildingsEnv("case1")
    with pytest.raises(ResetNeeded, match="reset"):
        env.step(np.zeros(4, np.float32))
    twin = db.DroneBuildingsEnv("case1")
    env.reset(seed=3)
    twin.reset(seed=3)
    a = np.array([0.2, 0.1, 0.2, 0.1], np.float32)
    for _ in range(20):
        env.step(a)
        twin.step(a)
    for bad in ([np.nan, 0, 0, 0], [0, np.inf, 0, 0], [0, 0, 0], [[0, 0, 0, 0]], "fast", None):
        with pytest.raises(ActionError) as e:
            env.step(np.array(bad, dtype=object) if bad is None else bad)
        assert isinstance(e.value, ValueError)
        assert "shape" in str(e.value) or "finite" in str(e.value) or "convert" in str(e.value)
    for _ in range(20):
        x, y = env.step(a), twin.step(a)
        np.testing.assert_array_equal(x[0], y[0])
        assert x[1:4] == y[1:4] and x[4].keys() == y[4].keys()
        for k in x[4]:
            np.testing.assert_array_equal(x[4][k], y[4][k])
    # lists and float64 arrays are accepted too
    env.step([0.1, 0.1, 0.1, 0.1])
    env.step(np.full(4, 0.1))


def fly(env, action_fn, max_steps=5000):
    obs, info = env.reset(seed=0)
    for k in range(max_steps):
        obs, r, term, trunc, info = env.step(action_fn(k, obs))
        if term or trunc:
            return term, trunc, r, info
    raise AssertionError("episode did not end")


def test_collision_success_and_bounds():
    s = Scenario(
        buildings=[(53, 40, 60, 60, 30)], start=(50, 50, 0), target=(50, 50, 5), bounds=(0, 0, 0, 100, 100, 12)
    )
    env = gym.make("DroneBuildings-v0", scenario=s)
    term, trunc, r, info = fly(env, lambda k, o: np.full(4, 0.1, np.float32))
    assert term and info["is_success"] and info["collision"] is None and r > 99
    far = Scenario(
        buildings=[(53, 40, 60, 60, 30)], start=(50, 50, 0), target=(90, 90, 5), bounds=(0, 0, 0, 100, 100, 12)
    )
    env = gym.make("DroneBuildings-v0", scenario=far)
    tilt = np.array([0.05, 0.1, 0.15, 0.1], np.float32)
    term, _, r, info = fly(env, lambda k, o: np.full(4, 0.2, np.float32) if k < 100 else tilt)
    assert term and info["collision"] == "building 0" and not info["is_success"] and r < -90
    term, _, _, info = fly(env, lambda k, o: np.ones(4, np.float32))
    assert term and info["collision"] == "out_of_bounds"


def test_time_limit_truncates():
    env = gym.make("DroneBuildings-v0", max_episode_s=0.5, control_hz=10)
    term, trunc, _, info = fly(env, lambda k, o: np.zeros(4, np.float32))
    assert trunc and not term and info["time"] == pytest.approx(0.5)


def test_rgb_array_render():
    env = gym.make("DroneBuildings-v0", render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(50):
        env.step(np.full(4, 0.2, np.float32))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.shape[1] == 800 and frame.shape[0] == round(800 * 200 / 360)
    # buildings are darker than the background, the target is red
    assert (frame.reshape(-1, 3) == [214, 40, 40]).all(axis=1).any()
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) >= 8
    assert env.unwrapped.render() is not None


def test_record_video(tmp_path):
    pytest.importorskip("moviepy")
    env = gym.make("DroneBuildings-v0", render_mode="rgb_array", control_hz=25, max_episode_s=2.0)
    env = gym.wrappers.RecordVideo(env, str(tmp_path / "videos"), episode_trigger=lambda e: True, disable_logger=True)
    env.reset(seed=0)
    done = False
    while not done:
        _, _, term, trunc, _ = env.step(np.full(4, 0.1, np.float32))
        done = term or trunc
    env.close()
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert videos and videos[0].stat().st_size > 1000
