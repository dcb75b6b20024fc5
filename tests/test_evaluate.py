"""The evaluation harness (drone_buildings.evaluate) and the report (drone_buildings.report)."""

from __future__ import annotations

import argparse
import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import drone_buildings
import gymnasium as gym
import numpy as np
import pytest
from drone_buildings import ConfigError
from drone_buildings.evaluate import (
    FIELDS,
    RESULTS_JSONL,
    add_evaluate_arguments,
    evaluate,
    evaluate_main,
    mean_ci,
    parse_scenarios,
    read_records,
    summary_markdown,
    wilson_ci,
)

SHORT = {"max_episode_s": 3.0, "lidar_rays": 16}


def _lines(out: Path) -> list[str]:
    return (out / RESULTS_JSONL).read_text().splitlines()


def test_records_csv_summary_and_trajectories(tmp_path):
    recs = evaluate(
        ["random", "hover"], "case1,random:2", episodes=2, workers=1, out=tmp_path, env_kwargs=SHORT, progress=False
    )
    assert len(recs) == 2 * (2 + 2)
    assert {r["scenario"] for r in recs} == {"case1", "random/0", "random/1"}
    assert {r["family"] for r in recs} == {"case1", "random"}
    for r in recs:
        assert set(r) == set(FIELDS)
        assert r["optimal_length_m"] > 0
        assert r["episode_time_s"] == pytest.approx(3.0)
        assert r["truncated"] and not r["success"] and r["length_ratio"] is None
        assert r["max_tracking_error_m"] is None
        xyz = np.load(tmp_path / r["trajectory"])["xyz"]
        assert xyz.shape[1] == 3 and len(xyz) >= 30
    case1 = [r for r in recs if r["scenario"] == "case1"]
    assert sorted(r["seed"] for r in case1) == [0, 0, 1, 1]
    assert case1[0]["optimal_length_m"] == pytest.approx(309.80, abs=0.01)
    csv = (tmp_path / "results.csv").read_text().splitlines()
    assert csv[0].split(",")[:3] == ["policy", "scenario", "family"] and len(csv) == 1 + len(recs)
    summary = (tmp_path / "summary.md").read_text()
    assert "| case1 | `hover` | 2 |" in summary and "| random | `random` | 2 |" in summary


def test_rerun_skips_finished_episodes(tmp_path):
    evaluate(["hover"], "case1,case2", episodes=2, workers=1, out=tmp_path, env_kwargs=SHORT, progress=False)
    lines = _lines(tmp_path)
    assert len(lines) == 4
    evaluate(["hover"], "case1,case2", episodes=2, workers=1, out=tmp_path, env_kwargs=SHORT, progress=False)
    assert _lines(tmp_path) == lines
    # a lost episode and a torn last line (a kill mid-write) are flown again on the rerun
    (tmp_path / RESULTS_JSONL).write_text("\n".join(lines[:3]) + "\n" + lines[3][:20])
    recs = evaluate(["hover"], "case1,case2", episodes=2, workers=1, out=tmp_path, env_kwargs=SHORT, progress=False)
    assert len(recs) == 4
    assert sorted((r["scenario"], r["seed"]) for r in recs) == [("case1", 0), ("case1", 1), ("case2", 0), ("case2", 1)]
    # the same episodes with other env kwargs are refused, not mixed
    with pytest.raises(ConfigError, match="other output folder|another output folder"):
        evaluate(["hover"], "case1", workers=1, out=tmp_path, env_kwargs={"max_episode_s": 4.0}, progress=False)


def test_interrupted_run_loses_no_finished_episode(tmp_path):
    code = (
        "from drone_buildings.evaluate import evaluate\n"
        f"evaluate(['hover'], 'random:40', workers=1, out={str(tmp_path)!r}, env_kwargs={{'max_episode_s': 20.0}}, progress=False)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code])
    deadline = time.time() + 120
    jsonl = tmp_path / RESULTS_JSONL
    while time.time() < deadline and (not jsonl.exists() or len(jsonl.read_text().splitlines()) < 3):
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    kept = read_records(tmp_path)
    assert 3 <= len(kept) < 40
    recs = evaluate(["hover"], "random:40", workers=1, out=tmp_path, env_kwargs={"max_episode_s": 20.0}, progress=False)
    assert sorted(r["scenario"] for r in recs) == sorted(f"random/{k}" for k in range(40))
    assert _lines(tmp_path)[: len(kept)] == [json.dumps(r) for r in kept]


def test_parallel_workers_match_serial(tmp_path):
    kw = dict(env_kwargs=SHORT, progress=False, episodes=2)
    serial = evaluate(["random"], "case1,case2", workers=1, out=tmp_path / "a", **kw)
    parallel = evaluate(["random"], "case1,case2", workers=2, out=tmp_path / "b", **kw)
    key = lambda r: (r["scenario"], r["seed"])  # noqa: E731
    drop = ("wall_s",)
    assert [{k: v for k, v in r.items() if k not in drop} for r in sorted(serial, key=key)] == [
        {k: v for k, v in r.items() if k not in drop} for r in sorted(parallel, key=key)
    ]


class Tracker:
    """A policy object: climbs, follows nothing, reports a made-up tracking error."""

    env_kwargs = {"control_hz": 20}

    def __init__(self):
        self.resets = 0
        self._unpicklable = lambda: None  # forces the in-process path with workers > 1

    def reset(self, env):
        self.resets += 1
        assert env.unwrapped.core.control_hz == 20

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.full(4, 0.2, np.float32), state

    def reference(self):
        # aims at the start, on the ground: the tracking error is the distance flown from it
        return np.array([10.0, 15.0, 0.0])


def test_policy_object_with_reset_env_kwargs_and_tracking_error(tmp_path):
    pol = Tracker()
    recs = evaluate(
        {"tracker": pol, "hover": "hover"},
        "case1",
        episodes=2,
        workers=2,
        out=tmp_path,
        env_kwargs=SHORT,
        progress=False,
    )
    mine = [r for r in recs if r["policy"] == "tracker"]
    assert pol.resets == 2 and len(mine) == 2
    for r in mine:
        # measured on the env's true state: the drone climbs straight up, so the largest error
        # is the height of the last state the policy was asked about, below the final one
        xyz = np.load(tmp_path / r["trajectory"])["xyz"]
        assert np.allclose(xyz[0], [10.0, 15.0, 0.0])
        assert 0.0 < r["max_tracking_error_m"] <= float(xyz[-1][2]) + 1e-4
        assert r["max_tracking_error_m"] > float(xyz[-2][2])
        # the clearance, against the boxes' distance computed here from the start column
        b = drone_buildings.Scenario.builtin("case1").buildings
        gap = np.hypot(
            np.maximum(np.maximum(b[:, 0] - 10.0, 10.0 - b[:, 2]), 0),
            np.maximum(np.maximum(b[:, 1] - 15.0, 15.0 - b[:, 3]), 0),
        )
        assert r["min_clearance_m"] == pytest.approx(float(gap.min()), abs=1e-6)
    assert all(r["steps"] == 60 for r in mine)  # 3 s at 20 Hz
    assert json.loads(mine[0]["env_kwargs"])["control_hz"] == 20
    assert all(r["flown_length_m"] > 1.0 for r in mine)  # it climbed


@pytest.mark.parametrize(
    "policies, scenarios, match",
    [
        (["nonsense"], "case1", "unknown policy spec"),
        (["sb3:ppo:/no/such/model.zip"], "case1", "does not exist"),
        (["sb3:dqn:model.zip"], "case1", "expected sb3:<algo>"),
        (["planner-pid:magic"], "case1", "unknown algorithm"),
        (["hover"], "case9", "unknown scenario spec"),
        (["hover"], "random", "unknown scenario spec"),
        (["hover"], "random:0", "holds no cities"),
        (["hover"], "nothere.toml", "does not exist"),
        (["hover", "hover"], "case1", "policy given twice"),
        ([object()], "case1", "predict"),
    ],
)
def test_bad_input_is_a_config_error_before_any_episode(tmp_path, policies, scenarios, match):
    with pytest.raises(ConfigError, match=match):
        evaluate(policies, scenarios, workers=1, out=tmp_path / "out", env_kwargs=SHORT, progress=False)
    assert not (tmp_path / "out" / RESULTS_JSONL).exists()
    assert issubclass(ConfigError, ValueError)


def test_unwritable_output_folder(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(ConfigError, match="not writable"):
        evaluate(["hover"], "case1", out=blocker / "sub", progress=False)


def test_env_rejecting_kwargs_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="env rejects"):
        evaluate(["hover"], "case1", out=tmp_path, env_kwargs={"control_hz": 7}, progress=False)
    with pytest.raises(ConfigError, match="env rejects"):
        evaluate(["hover"], "case1", out=tmp_path, env_kwargs={"no_such_kwarg": 1}, progress=False)


# --- the policy registry and the episode loop ---------------------------------------------------


def test_every_policy_kind_is_one_registry_row():
    """A spec string is read by its kind's one parser, for the main process's check and for the
    workers' build alike; the message for an unknown spec lists every kind of the registry."""
    from drone_buildings.evaluate import POLICY_KINDS, SIMPLE_POLICIES, build_policy, check_spec, parse_spec

    assert [k.name for k in POLICY_KINDS] == ["random", "hover", "sb3", "planner-pid", "planner-pid-sensed", "baseline"]
    assert SIMPLE_POLICIES == ("random", "hover")
    with pytest.raises(ConfigError, match="unknown policy spec") as e:
        parse_spec("nonsense")
    assert all(k.form in str(e.value) for k in POLICY_KINDS)
    for spec in ("random", "hover", "planner-pid:visibility:speed=4", "planner-pid-sensed:hybrid", "baseline:sensed"):
        policy = build_policy(spec, seed=7)
        assert type(policy) is type(parse_spec(spec).build(seed=7))
        assert check_spec(spec) == dict(getattr(policy, "env_kwargs", {}) or {})
    p = build_policy("planner-pid-sensed:hybrid:speed=4", seed=7)
    assert (p.knowledge, p.speed, p.seed) == ("sensed", 4.0, 7)
    assert build_policy("planner-pid:hybrid:seed=3", seed=7).seed == 3  # a seed in the spec wins
    assert [k.per_episode for k in POLICY_KINDS] == [False, False, False, True, True, True]
    # the build reads a spec as the check does: what the check refuses, a worker refuses too
    for bad, match in (
        ("planner-pid:hybrid:nokw=1", "unexpected keyword"),
        ("sb3:dqn:m.zip", "expected sb3:<algo>"),
        ("baseline:pid:nokw=1", "unknown option 'nokw' of baseline 'pid'"),
    ):
        with pytest.raises(ConfigError, match=match):
            build_policy(bad)


def test_fly_episode_is_the_one_loop():
    """The loop the fly and paper commands, the harness and the docs' scripts share: on_step after
    the reset and after every step; the baseline's metrics and log unless the caller (the
    harness) asks for neither."""
    from drone_buildings.baselines import PlannerPidPolicy
    from drone_buildings.baselines import fly_episode as from_baselines
    from drone_buildings.evaluate import build_policy, fly_episode

    assert from_baselines is fly_episode
    env = gym.make("DroneBuildings-v0", scenario="case1", **SHORT)
    calls = []
    r = fly_episode(env, build_policy("hover"), seed=0, on_step=lambda k, info, done: calls.append((k, done)))
    assert calls == [(k, k == r["steps"]) for k in range(r["steps"] + 1)]
    assert r["truncated"] and not r["terminated"] and "metrics" not in r and "log" not in r
    env = gym.make("DroneBuildings-v0", scenario="case1", **{**SHORT, **PlannerPidPolicy.env_kwargs})
    r = fly_episode(env, PlannerPidPolicy("visibility", speed=3.0), seed=0)
    assert r["steps"] == 300 and len(r["log"]["t"]) == r["steps"] and r["metrics"]["contact"] is False
    r = fly_episode(env, PlannerPidPolicy("visibility", speed=3.0), seed=0, finish=False)
    assert r["steps"] == 300 and "metrics" not in r and "log" not in r


# --- stable-baselines3 -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def tiny_models(tmp_path_factory):
    sb3 = pytest.importorskip("stable_baselines3")
    from drone_buildings.sb3 import make_vec_env

    d = tmp_path_factory.mktemp("models")
    venv = make_vec_env(n_envs=2, scenario="case1", lidar_rays=16, control_hz=10, max_episode_s=2.0)
    model = sb3.PPO("MlpPolicy", venv, n_steps=32, batch_size=64, device="cpu", seed=0)
    model.learn(64)
    model.save(d / "ppo.zip")
    (d / "ppo.env.json").write_text(json.dumps({"lidar_rays": 16, "control_hz": 10}))
    other = make_vec_env(n_envs=2, scenario="case1", lidar_rays=8, max_episode_s=2.0)
    sb3.PPO("MlpPolicy", other, n_steps=32, batch_size=64, device="cpu").save(d / "lidar8.zip")
    (d / "broken.zip").write_bytes(b"not a zip")
    return d


def test_sb3_model_through_the_harness(tmp_path, tiny_models):
    spec = f"sb3:ppo:{tiny_models / 'ppo.zip'}"
    recs = evaluate([spec, "hover"], "case1,random:1", workers=2, out=tmp_path, env_kwargs=SHORT, progress=False)
    ppo = [r for r in recs if r["policy"] == spec]
    assert len(ppo) == 2
    assert all(r["steps"] <= 30 for r in ppo)  # 3 s at the sidecar's 10 Hz
    assert json.loads(ppo[0]["env_kwargs"]) == {"control_hz": 10, "lidar_rays": 16, "max_episode_s": 3.0}


def test_sb3_model_object_through_the_harness(tmp_path, tiny_models):
    import stable_baselines3 as sb3

    model = sb3.PPO.load(tiny_models / "ppo.zip", device="cpu")
    recs = evaluate(
        {"ppo-object": model}, "case1", workers=1, out=tmp_path, env_kwargs={**SHORT, "control_hz": 10}, progress=False
    )
    assert len(recs) == 1 and recs[0]["steps"] == 30


def test_incompatible_or_broken_model_file(tmp_path, tiny_models):
    with pytest.raises(ConfigError, match="observation space does not match"):
        evaluate([f"sb3:ppo:{tiny_models / 'lidar8.zip'}"], "case1", out=tmp_path, env_kwargs=SHORT, progress=False)
    with pytest.raises(ConfigError, match="cannot load"):
        evaluate([f"sb3:ppo:{tiny_models / 'broken.zip'}"], "case1", out=tmp_path, env_kwargs=SHORT, progress=False)
    assert not (tmp_path / RESULTS_JSONL).exists()


def test_cli_entry_points(tmp_path, tiny_models, capsys):
    p = argparse.ArgumentParser()
    add_evaluate_arguments(p)
    args = p.parse_args(
        [
            "--policy",
            "hover",
            "--policy",
            f"sb3:ppo:{tiny_models / 'ppo.zip'}",
            "--scenarios",
            "case2",
            "--workers",
            "1",
            "--out",
            str(tmp_path),
            "--no-progress",
            "--env-kwargs",
            json.dumps(SHORT),
        ]
    )
    assert evaluate_main(args) == 0
    assert "| case2 | `hover` | 1 |" in capsys.readouterr().out
    bad = p.parse_args(["--policy", "hover", "--out", str(tmp_path), "--env-kwargs", "{oops"])
    with pytest.raises(ConfigError, match="JSON"):
        evaluate_main(bad)


# --- the baseline (planner + PID) ---------------------------------------------------------------


def test_planner_pid_policy(tmp_path):
    try:
        import drone_buildings.baselines  # noqa: F401
    except ImportError as e:  # not landed yet, or the extension is older than it
        pytest.skip(f"drone_buildings.baselines: {e}")
    recs = evaluate(
        ["planner-pid:hybrid"], "case1", workers=1, out=tmp_path, env_kwargs={"max_episode_s": 20.0}, progress=False
    )
    (r,) = recs
    assert json.loads(r["env_kwargs"])["action_type"] == "rotor"
    assert r["max_tracking_error_m"] is not None and r["max_tracking_error_m"] >= 0
    assert r["collision"] is None
    assert r["flown_length_m"] > 5.0  # it took off and followed the path for 20 s


# --- statistics ---------------------------------------------------------------------------------


def test_statistics():
    m, h, n = mean_ci([1.0, 2.0, 3.0, None])
    assert (m, n) == (2.0, 3) and h == pytest.approx(4.303 * 1.0 / math.sqrt(3), rel=1e-3)
    assert mean_ci([None])[2] == 0 and math.isnan(mean_ci([5.0])[1])
    lo, hi = wilson_ci(0, 10)
    assert lo == 0.0 and 0.25 < hi < 0.35
    lo, hi = wilson_ci(10, 10)
    assert hi == 1.0 and 0.65 < lo < 0.75
    recs = [
        dict(policy="p", family="case1", success=s, collision=c, truncated=False, length_ratio=x)
        for s, c, x in [(True, None, 1.1), (True, None, 1.3), (False, "building 3", None)]
    ]
    md = summary_markdown(recs)
    assert "67% (21-94%)" in md and "building 1" in md and "1.200 ± " in md


def test_parse_scenarios():
    items = parse_scenarios(["case1", "random:3-5"], episodes=4)
    assert [(i.name, i.family, i.episodes) for i in items] == [
        ("case1", "case1", 4),
        ("random/3", "random", 1),
        ("random/4", "random", 1),
    ]
    assert items[1].scenario == drone_buildings.Scenario.random(seed=3)


def test_evaluate_is_the_package_and_its_function_is_evaluate_evaluate():
    """``drone_buildings.evaluate`` is the package (not rebound to the function), so the documented
    ``drone_buildings.evaluate.evaluate(...)`` and ``from drone_buildings.evaluate import evaluate``
    both reach the function, and the package's modules import on their own (as spawned workers do)."""
    import importlib
    import types

    import drone_buildings.evaluate as ev

    assert isinstance(drone_buildings.evaluate, types.ModuleType) and drone_buildings.evaluate is ev
    assert drone_buildings.evaluate.evaluate is evaluate and callable(evaluate)
    for name in ("records", "stats", "scenarios", "policies", "episode", "runners", "harness", "cli"):
        mod = importlib.import_module(f"drone_buildings.evaluate.{name}")
        assert mod.__doc__
    assert set(ev.__all__) <= set(dir(ev))


# --- the report ---------------------------------------------------------------------------------


def test_report_writes_summary_pictures_and_html(tmp_path):
    from drone_buildings.report import add_report_arguments, report, report_main

    res = tmp_path / "results"
    evaluate(["random", "hover"], "case1,case2,random:2", workers=1, out=res, env_kwargs=SHORT, progress=False)
    # a successful record, so that the ratio plot has data
    recs = read_records(res)
    ok = dict(recs[0], policy="oracle", success=True, length_ratio=1.05, time_to_target_s=300.0, truncated=False)
    with open(res / RESULTS_JSONL, "a") as f:
        f.write(json.dumps(ok) + "\n")
    files = report(res, tmp_path / "report")
    names = {f.name for f in files}
    for n in ("summary.md", "results.csv", "index.html", "success_rate.png", "length_ratio.png"):
        assert n in names
    pngs = [f for f in files if f.suffix == ".png"]
    # per scenario: the top and 3-D trajectory plots and the chase and orbit stills
    assert sum("case1" in f.name for f in pngs) == 4 and sum("case2" in f.name for f in pngs) == 4
    assert sum("random_0" in f.name for f in pngs) == 4
    import matplotlib.image

    stills = sorted(f for f in pngs if f.name.startswith("view_"))
    assert len(stills) == 6 and sum(f.name.endswith("_orbit.png") for f in stills) == 3
    assert matplotlib.image.imread(stills[0]).shape[:2] == (480, 640)
    for f in pngs:
        assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    page = (tmp_path / "report" / "index.html").read_text()
    assert all(f.name in page for f in pngs) and "<table>" in page and "oracle" in page

    p = argparse.ArgumentParser()
    add_report_arguments(p)
    assert report_main(p.parse_args([str(res), "--out", str(tmp_path / "r2")])) == 0
    with pytest.raises(ConfigError, match="not a results folder"):
        report(tmp_path / "nothing", tmp_path / "r3")


def test_harness_measures_the_true_tracking_error_under_noise(tmp_path):
    from drone_buildings.baselines import PlannerPidPolicy

    noise = {"position": 0.5, "velocity": 0.2, "attitude": 0.02, "rates": 0.05}
    kw = {"max_episode_s": 25.0, "obs_noise": noise}
    (r,) = evaluate(["planner-pid:hybrid"], "case1", workers=1, out=tmp_path, env_kwargs=kw, progress=False)
    # the same episode flown here: the error on the truth, and on what the policy was told
    env = gym.make("DroneBuildings-v0", scenario="case1", **PlannerPidPolicy.env_kwargs, **kw)
    policy = PlannerPidPolicy("hybrid", seed=0, record=False)
    obs, info = env.reset(seed=0)
    policy.reset(env)
    from drone_buildings.env import observation_slice

    pos = observation_slice("position")
    true_err, seen_err = 0.0, 0.0
    while True:
        true = info["true_position"]
        seen = obs[pos].astype(np.float64)
        action, _ = policy.predict(obs)
        ref = policy.reference()
        true_err = max(true_err, float(np.linalg.norm(true - ref)))
        seen_err = max(seen_err, float(np.linalg.norm(seen - ref)))
        obs, _, term, trunc, info = env.step(action)
        if term or trunc:
            break
    assert r["max_tracking_error_m"] == pytest.approx(true_err, rel=1e-9)
    assert r["max_tracking_error_m"] < 0.5 < seen_err  # the noise is not the drone's error
    assert r["flown_length_m"] == pytest.approx(info["path_length"], rel=1e-9)
