"""The fleet's PettingZoo env (drone_buildings.fleet, docs/fleets.md): PettingZoo's own API and
seed tests, a fleet of one against DroneBuildings-v0 bit for bit, drones touching, the
separation term against its formula, and bad input refused with the env unharmed."""

from __future__ import annotations

import json
import warnings

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("pettingzoo")

import drone_buildings  # noqa: E402, F401
from drone_buildings import ActionError, ConfigError, ScenarioError  # noqa: E402
from drone_buildings.fleet import ENV_NAME, STATE_LEN, env, parallel_env  # noqa: E402
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test  # noqa: E402

HEAD_ON = [
    {"start": [90.0, 100.0, 0.0], "target": [180.0, 100.0, 5.0]},
    {"start": [110.0, 100.0, 0.0], "target": [20.0, 100.0, 5.0]},
]


def open_map() -> drone_buildings.Scenario:
    return drone_buildings.Scenario.from_toml(
        """
name = "open"
start = [20.0, 100.0, 0.0]
target = [180.0, 100.0, 5.0]
cruise_altitude = 5.0
[bounds]
min = [0.0, 0.0, 0.0]
max = [200.0, 200.0, 12.0]
"""
    )


def test_pettingzoo_api_and_seed_tests_pass() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the API test warns on a live agent without an entry
        parallel_api_test(
            parallel_env(scenario="random", n_drones=4, lidar_rays=16, action_type="velocity"), num_cycles=300
        )
    parallel_seed_test(lambda: parallel_env(scenario="case1", n_drones=3, lidar_rays=8, neighbours=2), num_cycles=200)
    api_test(env(scenario="case2", n_drones=2, lidar_rays=8), num_cycles=100)
    assert parallel_env(n_drones=2).metadata["name"] == ENV_NAME


def test_depth_camera_fleet_passes_the_api_tests_and_sees_the_other_drone() -> None:
    cam = {"width": 16, "height": 12, "fov_deg": 90.0}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(parallel_env(scenario="random", n_drones=3, lidar_rays=8, depth_camera=cam), num_cycles=60)
    parallel_seed_test(lambda: parallel_env(scenario="case1", n_drones=2, depth_camera=cam), num_cycles=60)
    # a fleet of one is the single env with its camera, bit for bit
    single = gym.make("DroneBuildings-v0", scenario="case1", depth_camera=cam)
    one = parallel_env(scenario="case1", n_drones=1, neighbours=0, depth_camera=cam)
    o1, _ = single.reset(seed=4)
    o2, _ = one.reset(seed=4)
    space = one.observation_space("drone_0")
    assert isinstance(space, gym.spaces.Dict) and space["depth"].shape == (1, 12, 16)
    rng = np.random.default_rng(1)
    for _ in range(50):
        np.testing.assert_array_equal(o1["state"], o2["drone_0"]["state"])
        np.testing.assert_array_equal(o1["depth"], o2["drone_0"]["depth"])
        a = rng.uniform(-1, 1, 4).astype(np.float32)
        o1, *_ = single.step(a)
        o2, *_ = one.step({"drone_0": a})
    # two drones 3 m apart in the air, both heading along +x: drone 0's image holds drone 1
    # where the same drone alone sees open sky; drone 1 sees drone 0 behind it, so not at all
    missions = [
        {"start": [100.0, 100.0, 0.0], "target": [180.0, 100.0, 5.0]},
        {"start": [103.0, 100.0, 0.0], "target": [170.0, 100.0, 5.0]},
    ]

    def first_images(ms: list[dict]) -> dict[str, np.ndarray]:
        e = parallel_env(scenario=open_map(), missions=ms, start="air", depth_camera=cam, lidar_rays=4)
        obs, _ = e.reset(seed=0)
        return {a: o["depth"] for a, o in obs.items()}

    pair = first_images(missions)
    alone0 = first_images(missions[:1])["drone_0"]
    alone1 = first_images(missions[1:])["drone_0"]
    centre = (0, slice(5, 7), slice(7, 9))
    assert (alone0[centre] == 255).all()
    assert (pair["drone_0"][centre] < 255 * 2.8 / 30.0 + 1).all()
    assert (pair["drone_0"] != alone0).sum() >= 4
    np.testing.assert_array_equal(pair["drone_1"], alone1)
    # the fleet batch holds vectors only: a camera there is refused, naming the way that has one
    from drone_buildings.fleet_vector import FleetVectorEnv

    with pytest.raises(ConfigError, match="depth_camera is not available in the fleet batch.*parallel_env"):
        FleetVectorEnv(num_envs=2, n_drones=2, scenario="case1", depth_camera=cam)


def test_fleet_of_one_is_the_single_env() -> None:
    kwargs = dict(scenario="random", lidar_rays=16, action_type="velocity", observation="egocentric")
    single = gym.make("DroneBuildings-v0", **kwargs)
    fleet = parallel_env(n_drones=1, neighbours=0, **kwargs)
    o1, _ = single.reset(seed=5)
    o2, _ = fleet.reset(seed=5)
    np.testing.assert_array_equal(o1, o2["drone_0"])
    rng = np.random.default_rng(0)
    for _ in range(300):
        a = rng.uniform(-1, 1, 4).astype(np.float32)
        o1, r1, t1, u1, i1 = single.step(a)
        o2, r2, t2, u2, i2 = fleet.step({"drone_0": a})
        np.testing.assert_array_equal(o1, o2["drone_0"])
        assert r1 == r2["drone_0"] and t1 == t2["drone_0"] and u1 == u2["drone_0"]
        assert i1["collision"] == i2["drone_0"]["collision"]
        if t1 or u1:
            assert fleet.agents == []
            break


def test_spaces_hold_every_observation_and_state() -> None:
    e = parallel_env(scenario="random", n_drones=6, lidar_rays=16, neighbours=3, observation="egocentric")
    obs, _ = e.reset(seed=3)
    space = e.observation_space("drone_0")
    assert space is e.observation_space("drone_0")
    assert space.shape == (e.core.single_observation_len + 3 * 7,)
    for _ in range(100):
        for a, o in obs.items():
            assert e.observation_space(a).contains(o), a
        assert e.state().shape == (6 * STATE_LEN,)
        if not e.agents:
            break
        obs, *_ = e.step({a: e.action_space(a).sample() for a in e.agents})


def test_drones_that_touch_end_with_each_other() -> None:
    e = parallel_env(scenario=open_map(), missions=HEAD_ON, action_type="velocity", start="air", neighbours=1)
    obs, _ = e.reset(seed=0)
    # each sees the other 20 m ahead in its neighbour slot (state layout, world frame)
    np.testing.assert_allclose(obs["drone_0"][-7:-3], [1.0, 20.0, 0.0, 0.0], atol=1e-4)
    np.testing.assert_allclose(obs["drone_1"][-7:-3], [1.0, -20.0, 0.0, 0.0], atol=1e-4)
    towards = {"drone_0": [1.0, 0, 0, 0], "drone_1": [-1.0, 0, 0, 0]}
    for _ in range(1000):
        _, _, term, _, infos = e.step(towards)
        if any(term.values()):
            break
    assert infos["drone_0"]["collision"] == "drone 1"
    assert infos["drone_1"]["collision"] == "drone 0"
    assert term == {"drone_0": True, "drone_1": True} and e.agents == []
    assert infos["drone_0"]["min_separation"] <= 0.7


def test_separation_term_is_its_formula() -> None:
    kw = dict(scenario=open_map(), missions=HEAD_ON, action_type="velocity", start="air")
    plain = parallel_env(**kw)
    sep = parallel_env(**kw, separation_weight=2.0, separation_distance=30.0)
    plain.reset(seed=1)
    sep.reset(seed=1)
    for _ in range(20):
        acts = {"drone_0": [0.5, 0, 0, 0], "drone_1": [-0.5, 0, 0, 0]}
        _, r0, *_ = plain.step(acts)
        _, r1, *_ = sep.step(acts)
        s = sep.state().reshape(2, STATE_LEN)
        d = float(np.linalg.norm(s[0, 1:4] - s[1, 1:4]))
        want = 2.0 * max(0.0, 1.0 - d / 30.0)
        for a in ("drone_0", "drone_1"):
            assert r0[a] - r1[a] == pytest.approx(want, abs=1e-12)


@pytest.mark.parametrize(
    "kwargs, error, text",
    [
        (dict(n_drones=0), ConfigError, "allowed: 1 to 64"),
        (dict(n_drones=65), ConfigError, "allowed: 1 to 64"),
        (dict(n_drones="four"), ConfigError, "n_drones must be an int"),
        (dict(n_drones=2, missions=HEAD_ON), ConfigError, "not both"),
        (dict(scenario="random", missions=HEAD_ON), ConfigError, "missions need a fixed scenario"),
        (dict(missions=[HEAD_ON[0], {"start": [90.5, 100, 0], "target": [10, 10, 5]}]), ScenarioError, "at least 1 m"),
        (
            # a start where another drone is to arrive (the same point, at cruise altitude)
            dict(missions=[HEAD_ON[0], {"start": [180.0, 100.4, 5.0], "target": [20, 100, 5]}]),
            ScenarioError,
            r"missions 0 and 1: their target \(of the first\) and start \(of the second\).*0\.400 m apart; "
            "allowed: at least 1 m",
        ),
        (
            dict(scenario="case1", missions=[{"start": [70.0, 50.0, 0.0], "target": [250, 150, 5]}]),
            ScenarioError,
            "inside building",
        ),
        (dict(missions=[{"start": [1, 2], "target": [3, 4, 5]}]), ScenarioError, "three finite numbers"),
        (dict(missions=[{"start": [1, 2, 0], "goal": [3, 4, 5]}]), ScenarioError, "unknown key"),
        (dict(n_drones=2, neighbours=64), ConfigError, "neighbours must be an int in 0..=63"),
        (dict(n_drones=2, separation_weight=-1.0), ConfigError, "separation_weight"),
        (dict(n_drones=2, target_distance=30.0), ConfigError, "target_distance is not available"),
        (dict(n_drones=2, depth_camera={"width": 0}), ConfigError, "depth_camera"),
        (dict(n_drones=2, lidar_rays=-3), ConfigError, "lidar_rays"),
    ],
)
def test_bad_arguments_are_refused(kwargs: dict, error: type, text: str) -> None:
    kwargs = {"scenario": open_map(), **kwargs}
    with pytest.raises(error, match=text):
        parallel_env(**kwargs)


def test_bad_actions_leave_the_env_unharmed() -> None:
    e = parallel_env(scenario=open_map(), n_drones=3, lidar_rays=8)
    with pytest.raises(ActionError, match="no agent flying"):
        e.step({})
    e.reset(seed=2)
    before = e.state().copy()
    good = {a: np.zeros(4, np.float32) for a in e.agents}
    for bad, text in [
        ({"drone_0": good["drone_0"], "drone_1": good["drone_1"]}, "no action for 'drone_2'"),
        ({**good, "drone_7": np.zeros(4)}, "unknown 'drone_7'"),
        ({**good, "drone_1": np.zeros(3)}, r"shape \(4,\)"),
        ({**good, "drone_2": [0.0, np.nan, 0.0, 0.0]}, "drone 2"),
        ({**good, "drone_0": "up"}, "cannot convert"),
    ]:
        with pytest.raises(ActionError, match=text):
            e.step(bad)
    np.testing.assert_array_equal(before, e.state())
    # a drone that ended takes no more actions
    e2 = parallel_env(scenario=open_map(), missions=HEAD_ON, action_type="velocity", start="air")
    e2.reset(seed=0)
    towards = {"drone_0": [1.0, 0, 0, 0], "drone_1": [-1.0, 0, 0, 0]}
    while e2.agents:
        e2.step(towards)
    with pytest.raises(ActionError, match="no agent flying"):
        e2.step(towards)
    # mid-episode: drones 0 and 1 touch head-on, drone 2 flies on; an action for an ended
    # drone is refused by name, and the fleet is unharmed
    third = [*HEAD_ON, {"start": [100.0, 40.0, 0.0], "target": [100.0, 160.0, 5.0]}]
    e3 = parallel_env(scenario=open_map(), missions=third, action_type="velocity", start="air")
    e3.reset(seed=0)
    moves = {"drone_0": [1.0, 0, 0, 0], "drone_1": [-1.0, 0, 0, 0], "drone_2": [0, 0.2, 0, 0]}
    while len(e3.agents) == 3:
        e3.step(moves)
    assert e3.agents == ["drone_2"]
    before = e3.state().copy()
    with pytest.raises(ActionError, match=r"\('drone_0' ended before\); allowed: the live agents \['drone_2'\]"):
        e3.step({"drone_0": [0, 0, 0, 0], "drone_2": [0, 0.2, 0, 0]})
    np.testing.assert_array_equal(before, e3.state())
    e3.step({"drone_2": [0, 0.2, 0, 0]})  # the live drone still flies
    assert e3.agents == ["drone_2"] and not np.array_equal(before, e3.state())


def test_fleet_vector_env_slots_and_idle_drones() -> None:
    from drone_buildings.fleet_vector import FleetVectorEnv

    v = FleetVectorEnv(3, scenario=open_map(), missions=HEAD_ON, action_type="velocity", start="air", num_threads=1)
    assert v.num_envs == 6 and v.single_observation_space.shape == (v.core.observation_len,)
    obs, infos = v.reset(seed=0)
    assert obs.shape == (6, v.core.observation_len) and infos["active"].all()
    towards = np.tile(np.array([[1.0, 0, 0, 0], [-1.0, 0, 0, 0]], np.float32), (3, 1))
    for _ in range(1000):
        obs, rew, term, trunc, infos = v.step(towards)
        if term.any():
            break
    # every fleet's pair touched in the same step: all slots done, each naming the other drone
    assert term.all()
    assert list(infos["collision"]) == ["drone 1", "drone 0"] * 3
    obs, rew, term, trunc, infos = v.step(towards)  # next-step autoreset of every fleet
    assert infos["was_reset"].all() and not term.any() and (rew == 0).all()


def test_fleet_sb3_vec_env_trains_and_reports_idle_slots() -> None:
    pytest.importorskip("stable_baselines3")
    import torch
    from drone_buildings.fleet_sb3 import make_fleet_vec_env
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    torch.set_num_threads(1)
    third = {"start": [100.0, 40.0, 0.0], "target": [100.0, 180.0, 5.0]}
    venv = make_fleet_vec_env(
        2, scenario=open_map(), missions=[*HEAD_ON, third], action_type="velocity", start="air", neighbours=2
    )
    assert venv.num_envs == 6
    venv.seed(4)
    obs = venv.reset()
    assert venv.observation_space.contains(obs[0])
    # drones 0 and 1 of each fleet meet head-on and end; drone 2 flies on, so their slots idle
    acts = np.tile(np.array([[1.0, 0, 0, 0], [-1.0, 0, 0, 0], [0, 0.2, 0, 0]], np.float32), (2, 1))
    done_seen = idle_seen = False
    for _ in range(1000):
        obs, rew, dones, infos = venv.step(acts)
        if dones[0]:
            done_seen = True
            assert not dones[2] and infos[0]["collision"] == "drone 1"
            assert infos[0]["terminal_observation"].shape == obs[0].shape
            assert (obs[0] == 0).all()  # no new episode yet: the slot is idle
            continue
        if done_seen:
            idle_seen = True
            assert not infos[0]["active"] and infos[2]["active"]
            assert rew[0] == 0.0 and not dones[0] and (obs[0] == 0).all()
            break
    assert done_seen and idle_seen
    model = PPO("MlpPolicy", VecMonitor(venv), n_steps=32, batch_size=64, n_epochs=1, seed=0)
    model.learn(384)
    assert model.num_timesteps >= 384


def test_bench_fleet_reports_rounds_and_ratios() -> None:
    import json
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-m", "drone_buildings.cli", "bench", "--fleet", "--fleet-shape", "4x3", "--steps", "600"]
        + ["--json", "--quiet"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    rows = json.loads(out.strip().splitlines()[-1])
    assert len(rows) == 3
    for r in rows:
        assert (r["fleets"], r["drones"], r["lidar_rays"]) == (4, 3, 16)
        assert r["fleet_batch"] > 0 and r["ratio"] == pytest.approx(r["fleet_batch"] / r["single_batch"])


def test_missions_from_a_scenario_file(tmp_path) -> None:
    text = open_map().to_toml() + (
        "\n[[mission]]\nstart = [20.0, 20.0, 0.0]\ntarget = [180.0, 180.0, 5.0]\n"
        "\n[[mission]]\nstart = [20.0, 180.0, 0.0]\ntarget = [180.0, 20.0, 5.0]\n"
    )
    path = tmp_path / "fleet.toml"
    path.write_text(text)
    assert drone_buildings.Scenario.from_toml(str(path)).name == "open"  # the scenario ignores them
    e = parallel_env(scenario=str(path))
    assert e.possible_agents == ["drone_0", "drone_1"]
    e.reset(seed=0)
    assert e.core.missions == [([20.0, 20.0, 0.0], [180.0, 180.0, 5.0]), ([20.0, 180.0, 0.0], [180.0, 20.0, 5.0])]
    assert parallel_env(scenario=open_map(), missions=str(path)).core.n_drones == 2
    assert parallel_env(scenario=str(path), n_drones=3).core.n_drones == 3  # n_drones draws instead
    bad = tmp_path / "bad.toml"
    bad.write_text(open_map().to_toml() + "\n[[mission]]\nstart = [20.0, 20.0, 0.0]\ngoal = [1.0, 1.0, 5.0]\n")
    with pytest.raises(ScenarioError, match="goal"):
        parallel_env(scenario=str(bad))


def test_missions_from_a_geojson_file(tmp_path) -> None:
    def box(x: float, y: float) -> dict:
        ring = [[x, y], [x + 20, y], [x + 20, y + 20], [x, y + 20], [x, y]]
        return {"type": "Feature", "properties": {"height": 20}, "geometry": {"type": "Polygon", "coordinates": [ring]}}

    doc = {
        "type": "FeatureCollection",
        "features": [box(60.0, 60.0), box(120.0, 120.0)],
        "missions": [
            {"start": [10.0, 10.0, 0.0], "target": [190.0, 190.0, 5.0]},
            {"start": [10.0, 190.0, 0.0], "target": [190.0, 10.0, 5.0]},
            {"start": [100.0, 10.0, 0.0], "target": [100.0, 190.0, 5.0]},
        ],
    }
    path = tmp_path / "fleet.geojson"
    path.write_text(json.dumps(doc))
    city = drone_buildings.Scenario.from_geojson(
        str(path), lonlat=False, margin=60.0, start=(10.0, 10.0, 0.0), target=(190.0, 190.0, 5.0)
    )
    assert len(city) == 2  # the scenario reads the features and ignores the missions
    e = parallel_env(scenario=city, missions=str(path))
    e.reset(seed=0)
    assert e.core.missions == [(m["start"], m["target"]) for m in doc["missions"]]
    for bad, match in [
        ({k: v for k, v in doc.items() if k != "missions"}, 'no "missions" member'),
        ({**doc, "missions": {"start": [0, 0, 0]}}, "must be a list"),
        ({**doc, "missions": [{"start": [10.0, 10.0, 0.0], "goal": [1.0, 1.0, 5.0]}]}, "unknown key"),
        ({**doc, "missions": [{"start": [10.0, 10.0], "target": [1.0, 1.0, 5.0]}]}, r"missions\[0\].start"),
        ({**doc, "missions": [{"start": [10.0, 10.0, 0.0], "target": [70.0, 70.0, 5.0]}]}, "building"),
    ]:
        p = tmp_path / "bad.geojson"
        p.write_text(json.dumps(bad))
        with pytest.raises(ScenarioError, match=match):
            parallel_env(scenario=city, missions=str(p))


def test_fleet_policy_from_a_single_agent_flies_as_it() -> None:
    """examples/train_fleet_sb3.py --init: the fleet's policy, its neighbour inputs at zero,
    acts as the single-drone agent it starts from, on any observation."""
    pytest.importorskip("stable_baselines3")
    import importlib.util
    from pathlib import Path

    from drone_buildings.checkpoints import load_sb3

    root = Path(__file__).resolve().parent.parent
    spec = importlib.util.spec_from_file_location("train_fleet_sb3", root / "examples" / "train_fleet_sb3.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    import stable_baselines3 as sb3
    from drone_buildings.fleet_sb3 import make_fleet_vec_env

    single_path = root / "docs" / "eval" / "train-v1" / "s0-pool" / "model.zip"
    single = load_sb3(str(single_path))
    import argparse

    args = argparse.Namespace(drones=3, neighbours=2, separation_weight=0.0, separation_distance=2.0)
    venv = make_fleet_vec_env(1, scenario="random", **mod.fleet_kwargs(args))
    model = sb3.PPO("MlpPolicy", venv, n_steps=16, batch_size=16, policy_kwargs=dict(net_arch=[64, 64]), device="cpu")
    n = single.observation_space.shape[0]
    mod.init_from(model, str(single_path), n)
    rng = np.random.default_rng(0)
    x = rng.uniform(-1, 1, (20, venv.observation_space.shape[0])).astype(np.float32)
    a_fleet, _ = model.predict(x, deterministic=True)
    a_single, _ = single.predict(x[:, :n], deterministic=True)
    np.testing.assert_allclose(a_fleet, a_single, atol=1e-6)


def test_fleet_records_per_drone_and_per_fleet() -> None:
    from drone_buildings import fleet_eval

    # a fleet that flies into each other: both records name the other drone, no makespan
    towards = {"drone_0": [1.0, 0, 0, 0], "drone_1": [-1.0, 0, 0, 0]}
    rec = fleet_eval.fly(
        lambda obs: {a: towards[a] for a in obs},
        0,
        scenario=open_map(),
        missions=HEAD_ON,
        action_type="velocity",
        start="air",
    )
    assert [d.collision for d in rec.drones] == ["drone 1", "drone 0"]
    assert rec.contacts == {"drone": 2} and not rec.fleet_success and rec.makespan_s is None
    assert rec.min_separation_m <= 0.7
    # drone 0's optimum is its mission's exact shortest path (the scenario's own here)
    s = drone_buildings.Scenario.builtin("case1")
    r = fleet_eval.evaluate("hover", seeds=[3], scenario="case1", n_drones=3)[0]
    assert r.drones[0].optimum_m == pytest.approx(s.optimal_length(2.0), abs=1e-9)
    summary = fleet_eval.summary([rec, r])
    assert summary["episodes"] == 2 and summary["fleet_success"] == 0.0 and summary["contacts"] == {"drone": 2}
    with pytest.raises(ConfigError, match="unknown fleet policy"):
        fleet_eval.evaluate("nope", seeds=[0])


def test_fleet_eval_command_records_baselines_and_resumes(tmp_path, capsys) -> None:
    import json as _json

    from drone_buildings.cli import main

    out = tmp_path / "fe"
    argv = ["fleet-eval", "--policy", "deconflict", "--policy", "hover", "--drones", "3", "--cities", "2"]
    assert main([*argv, "--scenario", "case1", "--out", str(out)]) == 0
    table = capsys.readouterr().out
    lines = (out / "fleet_results.jsonl").read_text().splitlines()
    recs = [_json.loads(x) for x in lines]
    assert [(r["policy"], r["seed"]) for r in recs] == [
        ("deconflict", 0),
        ("deconflict", 1),
        ("hover", 0),
        ("hover", 1),
    ]
    s = drone_buildings.Scenario.builtin("case1")
    for r in recs:
        assert r["n_drones"] == 3 and len(r["drones"]) == 3
        # the same missions for every policy at a seed, drone 0 on the map's own
        other = next(x for x in recs if x["seed"] == r["seed"] and x["policy"] != r["policy"])
        assert [d["start"] for d in r["drones"]] == [d["start"] for d in other["drones"]]
        assert r["drones"][0]["optimum_m"] == pytest.approx(s.optimal_length(2.0), abs=1e-6)
    for r in recs[:2]:  # the baseline: every drone there, kept apart by its separation
        assert r["fleet_success"] and r["contacts"] == {} and r["min_separation_m"] >= 2.0 - 1e-6
        assert r["makespan_s"] == max(d["time_s"] for d in r["drones"])
    assert "| deconflict | 2 | 100% | 100% | none |" in table
    # a rerun into the same folder flies nothing again and prints the same table
    assert main([*argv, "--scenario", "case1", "--out", str(out)]) == 0
    assert capsys.readouterr().out == table
    assert (out / "fleet_results.jsonl").read_text().splitlines() == lines
    # bad input: an error naming what is allowed, and no record written
    for bad, text in [
        (["--policy", "nope"], "allowed: hover, random"),
        (["--policy", "hover", "--drones", "0"], "1 to 64"),
    ]:
        assert main(["fleet-eval", *bad, "--cities", "1", "--out", str(tmp_path / "bad")]) == 2
        assert text in capsys.readouterr().err
        assert not (tmp_path / "bad").exists()


def test_top_view_draws_every_drone_in_its_colour() -> None:
    from drone_buildings.render.top import FLEET_COLOURS

    e = parallel_env(scenario="case1", n_drones=3, lidar_rays=8, render_mode="rgb_array", action_type="velocity")
    assert parallel_env(n_drones=1).render() is None
    e.reset(seed=1)
    for _ in range(30):
        e.step({a: np.array([0.5, 0.2, 0.5, 0.0], np.float32) for a in e.agents})
    img = e.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    for i in range(3):
        assert (img == FLEET_COLOURS[i]).all(axis=2).sum() > 10, f"drone {i}'s colour missing"
    with pytest.raises(ConfigError, match="render_mode"):
        parallel_env(n_drones=2, render_mode="human")


def test_3d_views_draw_every_drone_of_the_fleet() -> None:
    from drone_buildings.render.top import FLEET_COLOURS
    from drone_buildings.render.view3d import View3D

    for view in ("chase", "orbit"):
        e = parallel_env(
            scenario="case1",
            n_drones=6,
            lidar_rays=8,
            render_mode="rgb_array",
            render_view=view,
            action_type="velocity",
        )
        e.reset(seed=0)
        for k in range(40):
            e.step(
                {a: np.array([0.3 if k > 20 else 0.0, 0.0, 0.5 if k < 20 else 0.0, 0.0], np.float32) for a in e.agents}
            )
        img = e.render()
        assert img.shape == (480, 640, 3) and img.dtype == np.uint8
        s = e.core.state()
        # the same frame without the other drones: the view follows drone 0, still flying
        alone = View3D(e.core.scenario).draw(
            view, s[0, 1:10], 40 / e.core.control_hz, target=s[0, 13:16], colour=tuple(int(v) for v in FLEET_COLOURS[0])
        )
        if view == "orbit":  # the orbit camera sees the whole map: the others are in it
            assert (img != alone).any(axis=2).sum() > 200
    with pytest.raises(ConfigError, match="render_view = 'side'; allowed: 'top', 'chase', 'orbit'"):
        parallel_env(n_drones=2, render_mode="rgb_array", render_view="side")


def test_pickle_holds_every_drone() -> None:
    import pickle

    e = parallel_env(scenario="random", n_drones=4, lidar_rays=16, observation="egocentric", action_type="velocity")
    e.reset(seed=8)
    rng = np.random.default_rng(1)
    for _ in range(20):
        e.step({a: rng.uniform(-1, 1, 4).astype(np.float32) for a in e.agents})
    twin = pickle.loads(pickle.dumps(e))
    assert twin.agents == e.agents
    np.testing.assert_array_equal(twin.state(), e.state())
    for _ in range(200):
        if not e.agents:
            break
        acts = {a: rng.uniform(-1, 1, 4).astype(np.float32) for a in e.agents}
        o1, r1, t1, u1, _ = e.step(acts)
        o2, r2, t2, u2, _ = twin.step(acts)
        assert r1 == r2 and t1 == t2 and u1 == u2
        for a in o1:
            np.testing.assert_array_equal(o1[a], o2[a])
    with pytest.raises(ConfigError, match="fleet snapshot"):
        type(e.core).from_snapshot(b"nonsense bytes")
