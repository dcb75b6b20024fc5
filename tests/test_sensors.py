"""The 3-D sensors from Python (docs/sensors.md): off by default (the observation as before),
the rings' slice, the Dict observation with a depth camera (spaces, dtype, layout), Gymnasium's
and stable-baselines3's env checkers clean with warnings as errors, the batch and the SB3
VecEnv equal to single envs image for image, pickle, and the settings' ConfigErrors. The
exactness of every pixel and ring range against independent casts is in tests/sensors3d.rs."""

from __future__ import annotations

import pickle
import warnings

import drone_buildings  # noqa: F401
import gymnasium as gym
import numpy as np
import pytest
from drone_buildings._core import ConfigError, CoreEnv
from gymnasium import spaces

CAMERA = {"width": 40, "height": 36, "fov_deg": 90, "pitch_deg": -10}
RINGS = {"elevations": (-15, 0, 15), "rays": 8}


def test_off_by_default_and_the_observation_unchanged():
    env = gym.make("DroneBuildings-v0")
    assert isinstance(env.observation_space, spaces.Box) and env.observation_space.shape == (31,)
    assert "rings" not in env.unwrapped.core.observation_layout()
    assert env.unwrapped.core.depth_shape is None and env.unwrapped.core.depth() is None
    a, _ = env.reset(seed=3)
    b, _ = CoreEnv().reset(3)
    np.testing.assert_array_equal(a, b)


def test_rings_are_a_slice_after_the_ranges():
    env = gym.make("DroneBuildings-v0", lidar_rings=RINGS)
    layout = env.unwrapped.core.observation_layout()
    assert list(layout)[-1] == "rings"
    assert (layout["rings"]["start"], layout["rings"]["stop"]) == (31, 31 + 24)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (55,) and env.observation_space.contains(obs)
    # on the ground: the downward ring sees the ground at 0, the level one is the lidar's ring
    rings = obs[31:].reshape(3, 8)
    assert np.all(rings[0] == 0.0)
    np.testing.assert_allclose(rings[1], obs[15:31][::2], atol=1e-6)
    # a bare sequence of elevations: 32 rays each, heading-fixed
    env = gym.make("DroneBuildings-v0", lidar_rings=[-30, 30])
    assert env.observation_space.shape == (15 + 16 + 64,)


def test_depth_camera_makes_a_dict_observation():
    env = gym.make("DroneBuildings-v0", depth_camera=CAMERA)
    space = env.observation_space
    assert isinstance(space, spaces.Dict) and set(space.spaces) == {"state", "depth"}
    depth = space["depth"]
    assert depth.dtype == np.uint8 and depth.shape == (1, 36, 40)
    assert np.all(depth.low == 0) and np.all(depth.high == 255)
    obs, _ = env.reset(seed=1)
    assert space.contains(obs)
    assert obs["depth"].dtype == np.uint8 and obs["depth"].shape == (1, 36, 40)
    # the image is the exact frame quantised: 255 * distance / lidar_range
    metres = env.unwrapped.core.depth_metres()
    np.testing.assert_array_equal(obs["depth"][0], np.round(metres * 255.0 / 30.0).astype(np.uint8))
    # on the ground, looking 10 degrees down: the lower rows see the ground at 0
    assert np.all(obs["depth"][0, -1] == 0)
    o, *_ = env.step(np.full(4, 0.3, np.float32))
    assert space.contains(o)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"depth_camera": {"width": 64, "height": 48}},
        {"lidar_rings": RINGS},
        {
            "depth_camera": {},
            "lidar_rings": {"elevations": [-10, 10], "frame": "body"},
            "observation": "egocentric",
            "action_type": "velocity",
        },
    ],
)
def test_env_checkers_are_clean(kwargs):
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym.make("DroneBuildings-v0", **kwargs).unwrapped)
        sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
        sb3_checker.check_env(gym.make("DroneBuildings-v0", **kwargs).unwrapped)


def test_camera_rate_holds_frames_between_them():
    env = gym.make("DroneBuildings-v0", depth_camera={**CAMERA, "hz": 20}, control_hz=100, start="air")
    obs, _ = env.reset(seed=0)
    frames = [obs["depth"]]
    a = np.array([0.3, 0.2, 0.3, 0.2], np.float32)
    for _ in range(10):
        obs, *_ = env.step(a)
        frames.append(obs["depth"])
    for t in range(1, 11):
        if t % 5:
            np.testing.assert_array_equal(frames[t], frames[t - 1])


def test_batch_equals_single_envs_image_for_image():
    kw = dict(depth_camera=CAMERA, lidar_rings=RINGS, max_episode_steps=25)
    n = 3
    v = gym.make_vec("DroneBuildings-v0", num_envs=n, vectorization_mode="vector_entry_point", **kw)
    singles = [gym.make("DroneBuildings-v0", **kw) for _ in range(n)]
    obs, _ = v.reset(seed=7)
    assert v.single_observation_space["depth"].shape == (1, 36, 40)
    assert obs["depth"].shape == (n, 1, 36, 40) and obs["depth"].dtype == np.uint8
    one = [e.reset(seed=7 + i)[0] for i, e in enumerate(singles)]
    ended = [False] * n
    rng = np.random.default_rng(0)
    resets = 0
    for t in range(40):
        for i in range(n):
            np.testing.assert_array_equal(obs["depth"][i], one[i]["depth"], err_msg=f"step {t} env {i}")
            np.testing.assert_array_equal(obs["state"][i], one[i]["state"], err_msg=f"step {t} env {i}")
        a = np.clip(0.1 + 0.1 * rng.standard_normal((n, 4)), -1, 1).astype(np.float32)
        obs, _, te, tr, _ = v.step(a)
        assert v.observation_space.contains(obs)
        for i, e in enumerate(singles):
            if ended[i]:  # next-step autoreset: the batch resets this env and ignores its action
                one[i], ended[i] = e.reset()[0], False
                resets += 1
                continue
            o, _, tei, tri, _ = e.step(a[i])
            one[i], ended[i] = o, tei or tri
    assert resets >= n


def test_sb3_vec_env_carries_images_and_terminal_observations():
    sb3 = pytest.importorskip("drone_buildings.sb3")
    env = sb3.make_vec_env(2, depth_camera=CAMERA, max_episode_steps=5)
    obs = env.reset()
    assert obs["depth"].shape == (2, 1, 36, 40) and obs["state"].shape == (2, 31)
    a = np.full((2, 4), 0.2, np.float32)
    for _ in range(5):
        obs, _, dones, infos = env.step(a)
    assert dones.all()
    term = infos[0]["terminal_observation"]
    assert term["depth"].shape == (1, 36, 40) and term["state"].shape == (31,)


def test_pickle_carries_the_sensors():
    env = gym.make("DroneBuildings-v0", depth_camera={**CAMERA, "hz": 25}, lidar_rings=RINGS).unwrapped
    env.reset(seed=2)
    a = np.full(4, 0.25, np.float32)
    for _ in range(3):
        env.step(a)
    copy = pickle.loads(pickle.dumps(env))
    for _ in range(6):
        o1, *_ = env.step(a)
        o2, *_ = copy.step(a)
        np.testing.assert_array_equal(o1["depth"], o2["depth"])
        np.testing.assert_array_equal(o1["state"], o2["state"])
    v = gym.make_vec("DroneBuildings-v0", num_envs=2, vectorization_mode="vector_entry_point", depth_camera=CAMERA)
    v.reset(seed=0)
    w = pickle.loads(pickle.dumps(v))
    b = np.full((2, 4), 0.25, np.float32)
    np.testing.assert_array_equal(v.step(b)[0]["depth"], w.step(b)[0]["depth"])


@pytest.mark.parametrize(
    "kwargs,names",
    [
        ({"depth_camera": {"width": 0}}, ["depth_camera", "width", "1 to 1024"]),
        ({"depth_camera": {"height": 1025}}, ["depth_camera", "height", "1 to 1024"]),
        ({"depth_camera": {"width": 2.5}}, ["depth_camera", "width", "integer"]),
        ({"depth_camera": {"fov_deg": 0}}, ["depth_camera", "fov_deg", "(0, 170)"]),
        ({"depth_camera": {"fov_deg": 170}}, ["depth_camera", "fov_deg", "(0, 170)"]),
        ({"depth_camera": {"fov_deg": float("nan")}}, ["depth_camera", "fov_deg", "(0, 170)"]),
        ({"depth_camera": {"hz": 30}}, ["depth_camera", "hz", "control_hz = 100", "50"]),
        ({"depth_camera": {"hz": 20}, "control_hz": 50}, ["depth_camera", "hz", "control_hz = 50", "25"]),
        ({"depth_camera": {"pitch_deg": -120}}, ["depth_camera", "pitch_deg", "[-90, 90]"]),
        ({"depth_camera": {"zoom": 2}}, ["depth_camera", "zoom", "width, height, fov_deg, pitch_deg, hz"]),
        ({"depth_camera": 64}, ["depth_camera", "a dict of width"]),
        ({"lidar_rings": []}, ["lidar_rings", "1 to 16"]),
        ({"lidar_rings": [0, 100]}, ["lidar_rings", "[-90, 90]"]),
        ({"lidar_rings": {"elevations": [0], "rays": 0}}, ["lidar_rings", "rays", "1 to 360"]),
        ({"lidar_rings": {"elevations": [0], "frame": "world"}}, ["lidar_rings", "frame", '"heading" or "body"']),
        ({"lidar_rings": {"rays": 8}}, ["lidar_rings", "elevations"]),
        ({"lidar_rings": "up"}, ["lidar_rings", "a sequence"]),
    ],
)
def test_bad_sensor_settings_are_config_errors_naming_them(kwargs, names):
    good = gym.make("DroneBuildings-v0", depth_camera=CAMERA)
    before, _ = good.reset(seed=4)
    for make in (
        lambda: gym.make("DroneBuildings-v0", **kwargs),
        lambda: gym.make_vec("DroneBuildings-v0", num_envs=2, vectorization_mode="vector_entry_point", **kwargs),
    ):
        with pytest.raises(ConfigError) as e:
            make()
        for n in names:
            assert n in str(e.value), (n, str(e.value))
        assert "allowed" in str(e.value) or "must" in str(e.value)
    # another env is unharmed
    after, _ = good.reset(seed=4)
    np.testing.assert_array_equal(before["depth"], after["depth"])


def test_bench_sensors_rows(capsys):
    from drone_buildings import bench

    assert bench.main(["--sensors", "--sizes", "16", "--steps", "400", "--json", "-q"]) == 0
    import json

    rows = json.loads(capsys.readouterr().out)
    assert [r["sensor"] for r in rows] == [name for name, _, _ in bench.SENSOR_ROWS]
    assert all(r["num_envs"] == 16 and r["one_thread"] > 0 and r["two_threads"] > 0 for r in rows)
    assert [r["parallel_from"] for r in rows] == [512, 73, 2]
