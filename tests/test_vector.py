"""The Rust batch through Gymnasium's and stable-baselines3's vector APIs."""

from __future__ import annotations

import pickle

import drone_buildings as db
import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, VectorEnv


def actions(t: int, n: int) -> np.ndarray:
    rng = np.random.default_rng(1000 + t)
    return np.clip(0.12 + 0.15 * rng.standard_normal((n, 4)), -1, 1).astype(np.float32)


def test_make_vec_returns_the_rust_vector_env():
    v = gym.make_vec("DroneBuildings-v0", num_envs=3, vectorization_mode="vector_entry_point", lidar_rays=8)
    assert isinstance(v, VectorEnv) and isinstance(v.unwrapped, db.vector.DroneBuildingsVectorEnv)
    assert v.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, infos = v.reset(seed=0)
    assert obs.shape == (3, 23) and obs.dtype == np.float32 and obs in v.observation_space
    assert v.action_space.shape == (3, 4)
    obs, r, te, tr, infos = v.step(v.action_space.sample())
    assert r.shape == (3,) and te.dtype == bool and infos["_distance"].all()


@pytest.mark.parametrize("scenario", ["case1", "random"])
def test_env_i_equals_single_env_seeded_s_plus_i_across_autoresets(scenario):
    n, seed, steps = 4, 20, 900
    v = gym.make_vec(
        "DroneBuildings-v0", num_envs=n, vectorization_mode="vector_entry_point", scenario=scenario, control_hz=50
    )
    singles = [gym.make("DroneBuildings-v0", scenario=scenario, control_hz=50) for _ in range(n)]
    obs, _ = v.reset(seed=seed)
    single_obs = [e.reset(seed=seed + i)[0] for i, e in enumerate(singles)]
    for i, o in enumerate(single_obs):
        np.testing.assert_array_equal(o, obs[i])
    done = [False] * n
    resets = 0
    for t in range(steps):
        a = actions(t, n)
        obs, r, te, tr, infos = v.step(a)
        for i, e in enumerate(singles):
            if done[i]:
                o, _ = e.reset()
                resets += 1
                assert r[i] == 0.0 and not te[i] and not tr[i]
                done[i] = False
            else:
                o, ri, tei, tri, info = e.step(a[i])
                assert ri == r[i] and (tei, tri) == (te[i], tr[i])
                assert info["collision"] == infos["collision"][i]
                assert info["distance"] == infos["distance"][i]
                done[i] = tei or tri
            np.testing.assert_array_equal(o, obs[i])
    assert resets >= 2, "the test must cross autoresets"


def test_thread_count_does_not_change_results():
    def run(threads):
        # 600 envs: batches of 512 or more go through the thread pool
        v = db.vector.DroneBuildingsVectorEnv(600, scenario="random", num_threads=threads)
        out = [v.reset(seed=3)[0]]
        for t in range(100):
            out.append(v.step(actions(t, 600))[0])
        return np.stack(out)

    np.testing.assert_array_equal(run(1), run(2))


@pytest.mark.parametrize(
    "bad",
    [
        np.zeros((3, 4), np.float32),
        np.zeros((4, 3), np.float32),
        np.zeros(16, np.float32),
        "x",
        np.full((4, 4), np.nan, np.float32),
    ],
)
def test_bad_batches_raise_and_step_nothing(bad):
    v = db.vector.DroneBuildingsVectorEnv(4)
    v.reset(seed=0)
    before = v.step(actions(0, 4))[0]
    with pytest.raises(ValueError):
        v.step(bad)
    twin = db.vector.DroneBuildingsVectorEnv(4)
    twin.reset(seed=0)
    twin.step(actions(0, 4))
    np.testing.assert_array_equal(v.step(actions(1, 4))[0], twin.step(actions(1, 4))[0])
    assert before.shape == (4, 31)
    # other dtypes are converted
    v.step(actions(2, 4).astype(np.float64))


def test_memory_per_env_is_small():
    v = db.vector.DroneBuildingsVectorEnv(64, lidar_rays=16)
    assert v.core.bytes_per_env <= 2048


# ---------------------------------------------------------------- stable-baselines3


@pytest.mark.sb3
def test_sb3_vec_env_equals_dummy_vec_env():
    pytest.importorskip("stable_baselines3")
    from drone_buildings.sb3 import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv

    n = 3
    ours = make_vec_env(n_envs=n, scenario="case2", control_hz=50)
    ref = DummyVecEnv([lambda: gym.make("DroneBuildings-v0", scenario="case2", control_hz=50) for _ in range(n)])
    ours.seed(7)
    ref.seed(7)
    np.testing.assert_array_equal(ours.reset(), ref.reset())
    ends = 0
    for t in range(800):
        a = actions(t, n)
        o1, r1, d1, i1 = ours.step(a)
        o2, r2, d2, i2 = ref.step(a)
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
        np.testing.assert_array_equal(d1, d2)
        assert r1.dtype == r2.dtype
        for k in range(n):
            if d2[k]:
                ends += 1
                np.testing.assert_array_equal(i1[k]["terminal_observation"], i2[k]["terminal_observation"])
                assert i1[k]["TimeLimit.truncated"] == i2[k]["TimeLimit.truncated"]
                assert i1[k]["collision"] == i2[k]["collision"]
                assert i1[k]["is_success"] == i2[k]["is_success"]
    assert ends >= 2


@pytest.mark.sb3
def test_ppo_learns_on_the_rust_batch():
    pytest.importorskip("stable_baselines3")
    from drone_buildings.sb3 import make_vec_env
    from stable_baselines3 import PPO

    venv = make_vec_env(n_envs=4, scenario="random", control_hz=20)
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=256)
    obs = venv.reset()
    act, _ = model.predict(obs, deterministic=True)
    assert act.shape == (4, 4)


def test_a_pool_in_the_scenario_list_draws_its_scenario_per_reset():
    """An entry of the batch's scenario list that is itself a list is a pool: its envs draw one
    of its scenarios at each reset, from the reset seed (env i's seed + i), and fly the episode
    a single env on that scenario flies from that seed; pickle keeps the draws; bad pools raise
    ConfigError and build nothing."""
    pool = ["case1", "case2", "random"]
    kw = dict(vectorization_mode="vector_entry_point", scenario=["case2", pool])
    v = gym.make_vec("DroneBuildings-v0", num_envs=4, **kw)
    core = v.unwrapped.core
    names: dict[int, set[str]] = {i: set() for i in range(4)}
    for seed in range(0, 120, 4):
        v.reset(seed=seed)
        for i in range(4):
            name = core.scenario(i).name
            names[i].add("random" if name.startswith("random/") else name)
    assert names[0] == names[2] == {"paper-city/case2"}
    assert names[1] == names[3] == {"paper-city/case1", "paper-city/case2", "random"}
    # env 1 flies what a single env on its drawn scenario flies from seed s + 1, step for step
    obs, _ = v.reset(seed=40)
    drawn = core.scenario(1)
    entry = "random" if drawn.name.startswith("random") else drawn.name.split("/")[1]
    single = gym.make("DroneBuildings-v0", scenario=entry)
    o, _ = single.reset(seed=41)
    assert np.array_equal(obs[1], o)
    acts = np.random.default_rng(5).uniform(-1, 1, (20, 4, 4)).astype(np.float32)
    for t in range(20):
        obs, rew, *_ = v.step(acts[t])
        o, r, *_ = single.step(acts[t, 1])
        assert np.array_equal(obs[1], o) and rew[1] == r
    # the same seeds, the same draws, in a fresh batch; a pickled batch goes on as the original
    w = gym.make_vec("DroneBuildings-v0", num_envs=4, **kw)
    for seed in (3, 17, 3):
        a, _ = v.reset(seed=seed)
        b, _ = w.reset(seed=seed)
        assert [core.scenario(i).name for i in range(4)] == [w.unwrapped.core.scenario(i).name for i in range(4)]
        np.testing.assert_array_equal(a, b)
    twin = pickle.loads(pickle.dumps(v.unwrapped))
    hard = np.full((4, 4), 0.9, dtype=np.float32)  # climbs out of the bounds: episodes end
    ends = 0
    for t in range(400):
        a = v.step(hard if t % 50 < 25 else acts[t % 20])
        b = twin.step(hard if t % 50 < 25 else acts[t % 20])
        for x, y in zip(a[:4], b[:4]):
            np.testing.assert_array_equal(x, y)
        ends += int(np.sum(a[2] | a[3]))
        assert [core.scenario(i).name for i in range(4)] == [twin.core.scenario(i).name for i in range(4)]
    assert ends > 4, "the test must cross autoresets"
    # bad pools
    for bad, match in (
        ([[]], "a pool of 0 scenarios"),
        ([["case1", ["case2"]]], r"scenario\[0\]\[1\] is a list: a pool in a pool"),
        (["case1", ["random"] * 4097], "allowed: 1 to 4096"),
    ):
        with pytest.raises(db.ConfigError, match=match):
            gym.make_vec("DroneBuildings-v0", num_envs=2, vectorization_mode="vector_entry_point", scenario=bad)
    with pytest.raises(db.ConfigError, match=r"scenario\[1\] is a list"):
        gym.make("DroneBuildings-v0", scenario=["case1", ["case2"]])
