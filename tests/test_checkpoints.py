"""Checkpoints that load anywhere (drone_buildings.checkpoints.load_sb3): nothing in the zip is
unpickled, the spaces come from the env the sidecar makes."""

from __future__ import annotations

import base64
import json
import pickle
import sys
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from drone_buildings import ConfigError
from drone_buildings.evaluate import RESULTS_JSONL, evaluate

sb3 = pytest.importorskip("stable_baselines3")
from drone_buildings.checkpoints import CheckpointMismatch, detect_algo, load_sb3, read_data, read_sidecar  # noqa: E402

pytestmark = pytest.mark.sb3

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "docs" / "eval" / "learned" / "model.zip"
KW = {
    "lidar_rays": 8,
    "control_hz": 10,
    "observation": "egocentric",
    "action_type": "velocity",
    "velocity_frame": "yaw_hold",
}
SHORT = {"max_episode_s": 3.0}


def _unloadable_pickle() -> str:
    """A pickle of a global in a module that does not exist: what numpy 1.x sees of ``numpy._core``."""
    blob = b"cno_such_mod._core\nndarray\n."  # GLOBAL no_such_mod._core.ndarray, STOP
    with pytest.raises(ModuleNotFoundError):
        pickle.loads(blob)
    return base64.b64encode(blob).decode()


def corrupt(src: Path, dst: Path) -> list[str]:
    """``src`` rewritten to ``dst`` with every ``":serialized:"`` entry of its data a pickle that
    cannot be unpickled; returns those keys."""
    keys = []
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            raw = zin.read(item)
            if item.filename == "data":
                data = json.loads(raw)
                for k, v in data.items():
                    if isinstance(v, dict) and ":serialized:" in v:
                        v[":serialized:"] = _unloadable_pickle()
                        keys.append(k)
                raw = json.dumps(data, indent=4).encode()
            zout.writestr(item, raw)
    return keys


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    import torch

    torch.set_num_threads(1)
    from drone_buildings.sb3 import make_vec_env

    d = tmp_path_factory.mktemp("ckpt")
    venv = make_vec_env(n_envs=2, scenario="case1", max_episode_s=2.0, **KW)
    model = sb3.PPO(
        "MlpPolicy",
        venv,
        n_steps=32,
        batch_size=64,
        n_epochs=1,
        device="cpu",
        seed=0,
        policy_kwargs=dict(net_arch=[16, 16]),
    )
    model.learn(64)  # one update: the weights move away from the initial ones
    model.save(d / "ppo.zip")
    venv.close()
    (d / "ppo.env.json").write_text(json.dumps(KW))
    keys = corrupt(d / "ppo.zip", d / "bad.zip")
    (d / "bad.env.json").write_text(json.dumps(KW))
    return d, keys


def _observations(env_kwargs: dict, n: int = 64) -> np.ndarray:
    env = gym.make("DroneBuildings-v0", **env_kwargs)
    space = env.observation_space
    env.close()
    rng = np.random.default_rng(0)
    low, high = np.maximum(space.low, -3.0), np.minimum(space.high, 3.0)
    return rng.uniform(low, high, size=(n, *space.shape)).astype(space.dtype)


def test_unpicklable_checkpoint_loads_and_acts_as_the_original(models):
    d, keys = models
    assert {
        "observation_space",
        "action_space",
        "policy_class",
        "lr_schedule",
        "clip_range",
        "_last_obs",
        "_last_episode_starts",
    } <= set(keys)
    with pytest.raises(ModuleNotFoundError, match="no_such_mod"):
        sb3.PPO.load(d / "bad.zip", device="cpu")
    original = sb3.PPO.load(d / "ppo.zip", device="cpu")
    model = load_sb3(d / "bad.zip")
    assert type(model) is sb3.PPO and type(model.policy) is type(original.policy)
    env = gym.make("DroneBuildings-v0", **KW)
    assert model.observation_space == env.observation_space and model.action_space == env.action_space
    env.close()
    obs = _observations(KW)
    a0, _ = original.predict(obs, deterministic=True)
    a1, _ = model.predict(obs, deterministic=True)
    np.testing.assert_array_equal(a0, a1)
    for k, v in original.policy.state_dict().items():
        assert np.array_equal(v.numpy(), model.policy.state_dict()[k].numpy()), k
    assert model.clip_range(1.0) == pytest.approx(0.2) and model.lr_schedule(1.0) == pytest.approx(3e-4)


def test_detects_the_algorithm_and_reads_the_sidecar(models, tmp_path):
    d, _ = models
    assert detect_algo(read_data(d / "bad.zip")) == "ppo"
    assert read_sidecar(d / "bad.zip") == KW
    (tmp_path / "model.env.json").write_text(json.dumps(KW))  # final.zip shares model.zip's sidecar
    (tmp_path / "final.zip").write_bytes((d / "bad.zip").read_bytes())
    assert read_sidecar(tmp_path / "final.zip") == KW
    assert read_sidecar(d / "none.zip") == {}
    with pytest.raises(ConfigError, match="not a stable-baselines3 checkpoint"):
        load_sb3(tmp_path / "model.env.json")


def test_recurrent_checkpoint_unpicklable_loads(tmp_path):
    sb3_contrib = pytest.importorskip("sb3_contrib")
    env = gym.make("DroneBuildings-v0", **KW)
    model = sb3_contrib.RecurrentPPO(
        "MlpLstmPolicy",
        env,
        n_steps=8,
        batch_size=8,
        device="cpu",
        seed=0,
        policy_kwargs=dict(lstm_hidden_size=8, net_arch=[8]),
    )
    model.save(tmp_path / "rp.zip")
    corrupt(tmp_path / "rp.zip", tmp_path / "bad.zip")
    assert detect_algo(read_data(tmp_path / "bad.zip")) == "recurrentppo"
    loaded = load_sb3(tmp_path / "bad.zip", env_kwargs=KW)
    assert type(loaded) is sb3_contrib.RecurrentPPO
    obs = _observations(KW, 4)
    starts = np.ones(4, dtype=bool)
    a0, s0 = model.predict(obs, state=None, episode_start=starts, deterministic=True)
    a1, s1 = loaded.predict(obs, state=None, episode_start=starts, deterministic=True)
    np.testing.assert_array_equal(a0, a1)
    np.testing.assert_array_equal(s0[0], s1[0])
    env.close()


def test_the_shipped_agent_loads_with_the_envs_spaces():
    model = load_sb3(SHIPPED)
    side = read_sidecar(SHIPPED)
    assert side["observation"] == "egocentric"
    env = gym.make("DroneBuildings-v0", **side)
    assert model.observation_space == env.observation_space
    assert model.action_space == env.action_space
    obs, _ = env.reset(seed=0)
    a, _ = model.predict(obs, deterministic=True)
    assert a.shape == env.action_space.shape and env.action_space.contains(a)
    env.close()


def test_harness_flies_an_unpicklable_checkpoint(models, tmp_path):
    d, _ = models
    spec = f"sb3:ppo:{d / 'bad.zip'}"
    recs = evaluate([spec], "case1", workers=1, out=tmp_path, env_kwargs=SHORT, progress=False)
    (r,) = recs
    assert r["policy"] == spec and 0 < r["steps"] <= 30  # 3 s at the sidecar's 10 Hz
    assert json.loads(r["env_kwargs"]) == {**KW, **SHORT}
    assert (tmp_path / RESULTS_JSONL).is_file()


def test_observation_size_mismatch_is_a_config_error_before_any_record(models, tmp_path):
    d, _ = models
    other = tmp_path / "m"
    other.mkdir()
    (other / "bad.zip").write_bytes((d / "bad.zip").read_bytes())
    (other / "bad.env.json").write_text(json.dumps({**KW, "lidar_rays": 16}))  # 8 more values
    out = tmp_path / "out"
    with pytest.raises(
        ConfigError, match=r"observation space does not match the env: shape \(27,\) vs the env's \(35,\)"
    ):
        evaluate([f"sb3:ppo:{other / 'bad.zip'}"], "case1", out=out, env_kwargs=SHORT, progress=False)
    assert not (out / RESULTS_JSONL).exists()
    with pytest.raises(CheckpointMismatch, match="observation space"):
        load_sb3(other / "bad.zip")


def test_weights_that_do_not_fit_are_a_mismatch(models, tmp_path):
    """Where the JSON holds no shape (removed here), the weights' sizes still give the mismatch."""
    d, _ = models
    with zipfile.ZipFile(d / "bad.zip") as zin, zipfile.ZipFile(tmp_path / "noshape.zip", "w") as zout:
        for item in zin.infolist():
            raw = zin.read(item)
            if item.filename == "data":
                data = json.loads(raw)
                data["observation_space"] = {
                    k: v for k, v in data["observation_space"].items() if k in (":type:", ":serialized:")
                }
                raw = json.dumps(data).encode()
            zout.writestr(item, raw)
    with pytest.raises(CheckpointMismatch, match="weights do not fit"):
        load_sb3(tmp_path / "noshape.zip", env_kwargs={**KW, "lidar_rays": 16})


def test_learning_eval_loads_with_the_loader(models):
    sys.path.insert(0, str(ROOT / "docs"))
    try:
        import learning_eval
    finally:
        sys.path.remove(str(ROOT / "docs"))
    d, _ = models
    model, kw = learning_eval.load(str(d / "bad.zip"))
    assert kw == KW and type(model) is sb3.PPO


@pytest.mark.parametrize("algo", ["ppo", "a2c", "sac", "td3"])
def test_other_algorithms_and_policy_kwargs_with_classes(algo, tmp_path):
    """policy_kwargs holding classes (an activation; A2C's RMSprop) are rebuilt from the JSON by name."""
    import torch

    env = gym.make("DroneBuildings-v0", **KW)
    cls = getattr(sb3, algo.upper())
    extra = dict(buffer_size=100) if algo in ("sac", "td3") else {}
    model = cls(
        "MlpPolicy", env, device="cpu", seed=0, policy_kwargs=dict(net_arch=[8], activation_fn=torch.nn.ReLU), **extra
    )
    model.save(tmp_path / "m.zip")
    keys = corrupt(tmp_path / "m.zip", tmp_path / "bad.zip")
    assert "policy_kwargs" in keys
    loaded = load_sb3(tmp_path / "bad.zip", env_kwargs=KW)
    assert type(loaded) is cls and loaded.policy_kwargs["activation_fn"] is torch.nn.ReLU
    obs = _observations(KW, 16)
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0])
    env.close()
