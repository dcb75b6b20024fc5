"""Realism options from Python: off by default and then bit-identical, checked by
Gymnasium's and SB3's checkers when on, in the batch too, and accepted by the baseline and the
evaluation harness."""

from __future__ import annotations

import warnings

import drone_buildings as db
import gymnasium as gym
import numpy as np
import pytest
from drone_buildings.baselines import PlannerPidPolicy, fly_episode
from drone_buildings.config import DEFAULTS

OPTIONS = {
    "wind": dict(wind={"velocity": (3.0, -1.0, 0.0), "gust": 1.0}),
    "drag": dict(drag={"linear": 0.3, "angular": 0.001}),
    "randomize": dict(randomize=0.1),
    "motor_tau": dict(motor_tau=0.03),
    "obs_noise": dict(
        obs_noise={
            "position": 0.05,
            "velocity": 0.02,
            "attitude": 0.01,
            "rates": 0.01,
            "lidar": 0.02,
            "lidar_dropout": 0.1,
        }
    ),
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
    v = gym.make_vec(
        "DroneBuildings-v0", num_envs=n, vectorization_mode="vector_entry_point", scenario="case2", control_hz=50, **kw
    )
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


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        (dict(wind=(1.0,)), "wind"),
        (dict(wind={"sped": 3}), "velocity"),
        (dict(drag=-1.0), "drag"),
        (dict(randomize=2.0), "randomize"),
        (dict(randomize={"colour": 0.1}), "mass"),
        (dict(motor_tau=float("nan")), "motor_tau"),
        (dict(obs_noise={"position": -0.1}), "position"),
        (dict(obs_noise=0.1), "obs_noise"),
    ],
)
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


# ---- realism drawn per episode (docs/robustness.md, "Realism drawn per episode") ----

RANGES = dict(
    motor_tau=(0.0, 0.05),
    wind={"gust": (0.0, 1.5), "speed": (0.0, 4.0)},
    drag={"linear": (0.1, 0.4)},
    obs_noise={"position": (0.0, 0.5), "lidar": (0.0, 0.03)},
    randomize={"mass": (0.0, 0.1)},
)


def drawn(info):
    r = info["realism"]
    return dict(
        motor_tau=r["motor_tau"],
        gust=r["gust"],
        speed=float(np.hypot(*r["wind"][:2])),
        drag=r["drag_linear"],
        position=r["obs_noise"]["position"],
        lidar=r["obs_noise"]["lidar"],
        mass=r["randomize"]["mass"],
    )


BOUNDS = dict(
    motor_tau=(0.0, 0.05),
    gust=(0.0, 1.5),
    speed=(0.0, 4.0),
    drag=(0.1, 0.4),
    position=(0.0, 0.5),
    lidar=(0.0, 0.03),
    mass=(0.0, 0.1),
)


def test_draws_lie_in_their_ranges_with_the_uniform_mean():
    env = gym.make("DroneBuildings-v0", scenario="case1", **RANGES)
    n = 800
    rows = [drawn(env.reset(seed=s)[1]) for s in range(n)]
    for k, (lo, hi) in BOUNDS.items():
        x = np.array([r[k] for r in rows])
        assert x.min() >= lo and x.max() <= hi, k
        # the mean of n uniform draws: (lo + hi) / 2 within 4 standard errors (hi - lo) / sqrt(12 n)
        assert abs(x.mean() - (lo + hi) / 2) < 4 * (hi - lo) / np.sqrt(12 * n), (k, x.mean())
    # the info's values are the ones in force: CoreEnv.realism, and the wind is horizontal
    obs, info = env.reset(seed=5)
    assert info["realism"] == env.unwrapped.core.realism
    assert info["realism"]["wind"][2] == 0.0 and info["realism"]["gust_tau"] in (0.0, 2.0)


def test_no_range_no_info_key_and_the_same_seed_the_same_draws():
    assert "realism" not in gym.make("DroneBuildings-v0", motor_tau=0.02).reset(seed=0)[1]
    a, b = (gym.make("DroneBuildings-v0", **RANGES) for _ in range(2))
    for seed in (0, 1, 2):
        assert a.reset(seed=seed)[1]["realism"] == b.reset(seed=seed)[1]["realism"]
    assert a.reset()[1]["realism"] == b.reset()[1]["realism"]  # reset(None) goes on alike
    assert a.reset(seed=0)[1]["realism"] != a.reset(seed=1)[1]["realism"]
    np.testing.assert_array_equal(trace(**RANGES), trace(**RANGES))


@pytest.mark.parametrize("action_type", ["rotor", "attitude", "velocity"])
@pytest.mark.parametrize(
    ("ranged", "fixed"),
    [
        (dict(motor_tau=(0.03, 0.03)), dict(motor_tau=0.03)),
        (dict(motor_tau=(0.0, 0.0)), {}),
        (
            dict(obs_noise={"position": (0.2, 0.2), "velocity": (0.1, 0.1)}),
            dict(obs_noise={"position": 0.2, "velocity": 0.1}),
        ),
        (
            dict(wind={"velocity": (3.0, -1.0), "gust": (1.0, 1.0)}, drag={"linear": (0.3, 0.3)}),
            dict(wind={"velocity": (3.0, -1.0), "gust": 1.0}, drag=0.3),
        ),
        (dict(randomize=(0.1, 0.1)), dict(randomize=0.1)),
    ],
)
def test_a_range_of_one_value_is_the_fixed_episode(ranged, fixed, action_type):
    np.testing.assert_array_equal(trace(action_type=action_type, **ranged), trace(action_type=action_type, **fixed))
    r, f = gym.make("DroneBuildings-v0", **ranged), gym.make("DroneBuildings-v0", **fixed)
    ir, if_ = r.reset(seed=4)[1], f.reset(seed=4)[1]
    assert ir.pop("realism") == f.unwrapped.core.realism
    assert ir.keys() == if_.keys()


def test_pickle_and_deepcopy_keep_the_draws():
    import copy
    import pickle

    env = gym.make("DroneBuildings-v0", scenario="case1", action_type="velocity", **RANGES)
    _, info = env.reset(seed=21)
    for _ in range(30):
        env.step(np.full(4, 0.2, np.float32))
    for other in (pickle.loads(pickle.dumps(env)), copy.deepcopy(env)):
        assert other.unwrapped.core.realism == info["realism"]
        ref = copy.deepcopy(env)
        for t in range(60):
            a = np.full(4, 0.1 * np.sin(t), np.float32)
            np.testing.assert_array_equal(ref.step(a)[0], other.step(a)[0])
        # the next episodes' draws go on from the same stream
        assert other.reset()[1]["realism"] == ref.reset()[1]["realism"]


def test_the_batch_draws_as_single_envs():
    from drone_buildings.sb3 import make_vec_env

    n = 3
    kw = dict(scenario="case2", control_hz=50, action_type="attitude", **RANGES)
    singles = [gym.make("DroneBuildings-v0", **kw) for _ in range(n)]
    want = [e.reset(seed=7 + i)[1]["realism"] for i, e in enumerate(singles)]
    v = gym.make_vec("DroneBuildings-v0", num_envs=n, vectorization_mode="vector_entry_point", num_threads=2, **kw)
    v.reset(seed=7)
    assert v.unwrapped._core.realism() == want
    s = make_vec_env(n_envs=n, **kw)
    s.seed(7)
    s.reset()
    assert s._core.realism() == want
    assert [i["realism"] for i in s.reset_infos] == want
    assert len({str(w) for w in want}) == n  # each env its own draw


@pytest.mark.parametrize(
    ("kwargs", "needles"),
    [
        (dict(motor_tau=(0.05, 0.01)), ["motor_tau = (0.05, 0.01)", "low <= high"]),
        (dict(motor_tau=(0.0, 0.01, 0.02)), ["motor_tau", "range (low, high)"]),
        (dict(motor_tau=(float("nan"), 0.01)), ["motor_tau = (nan, 0.01)"]),
        (dict(obs_noise={"lidar": (0.0, 20.0)}), ['obs_noise["lidar"] = (0.0, 20.0)', "<= 10"]),
        (dict(randomize={"mass": (0.5, 0.95)}), ['randomize["mass"]', "<= 0.9"]),
        (dict(drag=(0.1,)), ["drag = (0.1)", "range (low, high)"]),
        (dict(wind={"speed": (0, 200)}), ['wind["speed"] = (0.0, 200.0)', "<= 100"]),
        (dict(wind={"speed": 2, "velocity": (1, 0)}), ["speed", "velocity", "not both"]),
    ],
)
def test_bad_ranges_raise_config_errors_and_harm_no_other_env(kwargs, needles):
    other = gym.make("DroneBuildings-v0", **RANGES)
    before = other.reset(seed=2)[1]["realism"]
    with pytest.raises(db.ConfigError) as e:
        gym.make("DroneBuildings-v0", **kwargs)
    assert isinstance(e.value, ValueError)
    for w in needles:
        assert w in str(e.value), (w, str(e.value))
    assert other.reset(seed=2)[1]["realism"] == before
