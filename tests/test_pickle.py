"""pickle and copy.deepcopy of envs mid-episode: the copy steps bit for bit as the original,
in this process and in another one (what SubprocVecEnv, multiprocessing and checkpoints do),
for the single env through gymnasium.make, the batched VectorEnv and the SB3 VecEnv."""

from __future__ import annotations

import copy
import multiprocessing as mp
import pickle

import drone_buildings  # noqa: F401
import gymnasium as gym
import numpy as np
import pytest
from drone_buildings._core import ConfigError, CoreEnv
from drone_buildings.vector import DroneBuildingsVectorEnv

CONFIGS = [
    dict(scenario="case2"),
    dict(scenario="random", lidar_rays=8),
    dict(scenario="case1", action_type="attitude", control_hz=20),
    dict(
        scenario="random",
        action_type="velocity",
        wind={"velocity": [2.0, 0.0, 0.0], "gust": 1.0},
        randomize=0.1,
        motor_tau=0.03,
        obs_noise={"position": 0.05, "lidar_dropout": 0.1},
    ),
]


def actions(n: int, dim: int, seed: int, lean: float = 0.0) -> np.ndarray:
    """Rotor commands a little above hover; with ``lean``, velocity set-points leaning on x
    and y (set-points around zero would keep the drone near its start)."""
    rng = np.random.default_rng(seed)
    a = 0.15 + 0.3 * rng.standard_normal((n, dim))
    a[:, :2] += lean
    return np.clip(a, -1, 1).astype(np.float32)


def play(env: gym.Env, acts: np.ndarray) -> list[tuple]:
    """Steps through ``acts``, resetting without a seed when an episode ends."""
    out = []
    for a in acts:
        obs, r, term, trunc, info = env.step(a)
        out.append((obs.tobytes(), r, term, trunc, info["distance"], info["energy"]))
        if term or trunc:
            obs, _ = env.reset()
            out.append((obs.tobytes(),))
    return out


@pytest.mark.parametrize("kwargs", CONFIGS, ids=lambda k: "-".join(str(v) for v in list(k.values())[:2]))
def test_pickled_env_goes_on_bit_for_bit(kwargs):
    env = gym.make("DroneBuildings-v0", **kwargs)
    env.reset(seed=4)
    dim = env.action_space.shape[0]
    lean = 0.5 if kwargs.get("action_type") == "velocity" else 0.0
    play(env, actions(57, dim, 0, lean))  # mid-episode, after the take-off
    data = pickle.dumps(env)
    twin = pickle.loads(data)
    deep = copy.deepcopy(env)
    later = actions(1500, dim, 1, lean)
    expected = play(env, later)
    assert any(len(x) == 1 for x in expected), "the run must cross an episode end"
    assert play(twin, later) == expected
    assert play(deep, later) == expected
    # the wrappers' state travels too: the unpickled env is past its reset
    assert twin.unwrapped.core.steps == env.unwrapped.core.steps


def _play_in_child(data: bytes, acts: np.ndarray) -> list[tuple]:
    return play(pickle.loads(data), acts)


def test_pickled_env_goes_on_bit_for_bit_in_another_process():
    env = gym.make("DroneBuildings-v0", **CONFIGS[3])
    env.reset(seed=9)
    play(env, actions(80, 4, 2, 0.7))
    data = pickle.dumps(env)
    later = actions(3000, 4, 3, 0.7)
    with mp.get_context("spawn").Pool(1) as pool:
        theirs = pool.apply(_play_in_child, (data, later))
    ours = play(env, later)
    assert any(len(x) == 1 for x in ours), "the run must cross an episode end"
    assert theirs == ours


def test_pickled_vector_env_goes_on_bit_for_bit():
    v = gym.make_vec(
        "DroneBuildings-v0", num_envs=6, vectorization_mode="vector_entry_point", scenario="random", lidar_rays=8
    )
    v.reset(seed=1)
    for a in actions(60 * 6, 4, 4).reshape(60, 6, 4):
        v.step(a)
    twin = pickle.loads(pickle.dumps(v))
    deep = copy.deepcopy(v)
    assert isinstance(twin, DroneBuildingsVectorEnv)
    assert not twin.step(v.action_space.sample())[4]["_distance"].flags.writeable  # the shared mask
    twin = pickle.loads(pickle.dumps(v))
    resets = 0
    for a in actions(400 * 6, 4, 5).reshape(400, 6, 4):
        ref = v.step(a)
        resets += int(v.core.infos()["was_reset"].sum())
        for other in (twin, deep):
            got = other.step(a)
            for x, y in zip(ref[:4], got[:4]):
                np.testing.assert_array_equal(x, y)
            np.testing.assert_array_equal(ref[4]["energy"], got[4]["energy"])
    assert resets > 0


@pytest.mark.parametrize("scenario", ["case1", ["random", ["case1", "case2", "random"]]], ids=["case1", "pool"])
def test_pickled_sb3_vec_env_goes_on_bit_for_bit(scenario):
    pytest.importorskip("stable_baselines3")
    from drone_buildings.sb3 import make_vec_env

    venv = make_vec_env(n_envs=4, scenario=scenario, lidar_rays=8)
    venv.seed(3)
    venv.reset()
    for a in actions(50 * 4, 4, 6).reshape(50, 4, 4):
        venv.step(a)
    twin = pickle.loads(pickle.dumps(venv))
    for a in actions(300 * 4, 4, 7).reshape(300, 4, 4):
        o1, r1, d1, i1 = venv.step(a)
        o2, r2, d2, i2 = twin.step(a)
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
        np.testing.assert_array_equal(d1, d2)
        for x, y in zip(i1, i2):
            if "terminal_observation" in x:
                np.testing.assert_array_equal(x["terminal_observation"], y["terminal_observation"])
        # a pool env's scenario, drawn at its autoresets, is the same too
        assert [s.name for s in venv.get_attr("scenario")] == [s.name for s in twin.get_attr("scenario")]


def test_bad_snapshots_raise_config_error_and_say_why():
    core = gym.make("DroneBuildings-v0").unwrapped.core
    data = core.snapshot()
    with pytest.raises(ConfigError, match="tag"):
        CoreEnv.from_snapshot(b"not a snapshot")
    with pytest.raises(ConfigError, match="left over"):
        CoreEnv.from_snapshot(data + b"\0")
    with pytest.raises(ConfigError, match="snapshot"):
        CoreEnv.from_snapshot(data[:-3])
    with pytest.raises(TypeError):
        CoreEnv.from_snapshot(3)  # type: ignore[arg-type]
