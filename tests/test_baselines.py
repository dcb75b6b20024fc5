"""The planner + six-PID baseline through DroneBuildings-v0: the paper's targets on
both cases, tuned gains against hand-set ones, online tuning's CPU cost, and the policy API."""

from __future__ import annotations

import time

import drone_buildings as db
import gymnasium as gym
import numpy as np
import pytest
from drone_buildings.baselines import PlannerPidPolicy, fly_episode, tune_pid


def flight(case: str, speed: float, **kw):
    env = gym.make("DroneBuildings-v0", scenario=case)
    return fly_episode(env, PlannerPidPolicy("hybrid", speed=speed, **kw))


@pytest.mark.parametrize("case", ["case1", "case2"])
def test_one_metre_per_second_meets_the_paper_targets(case):
    r = flight(case, 1.0)
    m, info = r["metrics"], r["info"]
    assert info["is_success"] and info["collision"] is None and r["terminated"]
    assert m["max_tracking_error"] <= 0.02  # paper: 10 cm
    assert m["altitude_overshoot"] <= 0.02  # paper: under 10 cm
    assert m["roll_oscillation"] <= 0.025
    assert m["saturated_steps"] == 0
    # the flown path is the planned one, to centimetres: the exact optimum plus the corners' rounding
    opt = db.Scenario.builtin(case).optimal_length(2.0)
    assert opt < info["path_length"] < opt + 5.0 + 10.0  # + climb, - last metre


@pytest.mark.parametrize("case", ["case1", "case2"])
@pytest.mark.parametrize(("speed", "limit"), [(3.0, 0.10), (5.0, 0.20)])
def test_faster_flights_stay_within_bounds(case, speed, limit):
    r = flight(case, speed)
    assert r["info"]["is_success"] and r["info"]["collision"] is None
    assert r["metrics"]["max_tracking_error"] <= limit


def test_online_tuning_costs_less_cpu_than_flight_time():
    env = gym.make("DroneBuildings-v0", scenario="case1")
    t0 = time.process_time()
    r = fly_episode(env, PlannerPidPolicy("hybrid", speed=3.0, online_tuning=True))
    cpu = time.process_time() - t0
    assert r["info"]["is_success"]
    assert r["metrics"]["retunes"] >= 10
    assert cpu < r["info"]["time"], f"{cpu:.2f} s of CPU for {r['info']['time']:.1f} s of flight"


def test_tuned_gains_beat_the_hand_set_ones_on_tracking_mse():
    s = db.Scenario.builtin("case1")
    traj = db.Trajectory(s, s.optimal_path(2.0), speed=1.0)
    tuned = tune_pid(s, traj, seed=0, iterations=8, population=10, window=(0.0, 30.0))
    assert len(tuned) == 18 and set(tuned) == set(db.baselines.hand_set_gains())
    assert tuned.cost < tuned.hand_set_cost
    bounds = db.baselines.gain_bounds()
    assert all(bounds[k][0] <= v <= bounds[k][1] for k, v in tuned.items())
    again = tune_pid(s, traj, seed=0, iterations=8, population=10, window=(0.0, 30.0))
    assert dict(again) == dict(tuned)


def test_same_seed_same_plan_and_flight():
    a, b = flight("case2", 2.0, seed=4), flight("case2", 2.0, seed=4)
    np.testing.assert_array_equal(a["log"]["pos"], b["log"]["pos"])
    assert a["return"] == b["return"]


def test_trajectory_takeoff_and_equations():
    s = db.Scenario.builtin("case1")
    traj = db.Trajectory(s, s.optimal_path(2.0), speed=1.0, takeoff_blend=0.0)
    for t in (1.0, 4.0, 8.0):  # Region I: z = 0.5 t
        pos, vel, _ = traj.sample(t)
        assert pos[2] == pytest.approx(0.5 * t, abs=1e-9) and vel[2] == pytest.approx(0.5)
        np.testing.assert_allclose(pos[:2], s.start[:2])
    end, vel, _ = traj.sample(traj.duration)
    np.testing.assert_allclose(end, s.target, atol=1e-6)
    assert np.linalg.norm(vel) < 1e-6
    eqs = traj.equations()
    assert eqs[0]["name"].lower().startswith("region i") or "take" in eqs[0]["name"].lower()
    assert len(eqs) >= 2 and all(e["text"] for e in eqs)
    assert traj.min_clearance >= 0.35 + 0.5 - 1e-6


def test_predict_api_and_errors():
    env = gym.make("DroneBuildings-v0", scenario="case1")
    p = PlannerPidPolicy("hybrid")
    obs, _ = env.reset(seed=0)
    with pytest.raises(db.ResetNeeded):
        p.predict(obs)
    p.reset(env)
    act, state = p.predict(obs, state=None, episode_start=np.array([True]), deterministic=True)
    assert act.shape == (4,) and act.dtype == np.float32 and state is None and act in env.action_space
    act1, _ = p.predict(obs[None, :])
    assert act1.shape == (1, 4)
    with pytest.raises(ValueError):
        PlannerPidPolicy("hybrid", speed=-1.0)
    with pytest.raises(ValueError):
        PlannerPidPolicy("annealing").reset(env)
    other = gym.make("DroneBuildings-v0", scenario="case1", action_type="velocity")
    other.reset(seed=0)
    with pytest.raises(ValueError, match="rotor"):
        PlannerPidPolicy().reset(other)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_flies_procedural_cities(seed):
    env = gym.make("DroneBuildings-v0", scenario="random")
    r = fly_episode(env, PlannerPidPolicy("hybrid", speed=2.0), seed=seed)
    assert r["info"]["is_success"], r["info"]


def test_fly_command_writes_the_figures(tmp_path):
    from drone_buildings.cli import main

    assert (
        main(["fly", "case1", "--speed", "5", "--plots", str(tmp_path / "figs"), "--out", str(tmp_path / "map.png")])
        == 0
    )
    names = sorted(p.name for p in (tmp_path / "figs").glob("*.png"))
    assert names == [
        "fig08_09_position.png",
        "fig09_path_xy.png",
        "fig10_tracking_error.png",
        "fig11_attitude.png",
        "fig12_rotor_commands.png",
        "fig13_speed.png",
    ]
    assert (tmp_path / "map.png").stat().st_size > 1000


def test_paper_command_prints_table7_and_writes_the_report(tmp_path, capsys):
    from drone_buildings.cli import main

    assert main(["paper", "--out", str(tmp_path), "--speed", "5", "--episodes", "1", "-q"]) == 0
    out, err = capsys.readouterr()
    n = len(list((tmp_path / "report").iterdir()))
    assert err.strip() == (
        f"wrote the planner table to {tmp_path / 'planners.md'} (and .json), "
        f"8 records to {tmp_path / 'results' / 'results.jsonl'} and {n} files to "
        f"{tmp_path / 'report'}/ (open {tmp_path / 'report' / 'index.html'})"
    )
    assert "paper: PID, CPSO tuning" in out and out.count("ours: case") == 8
    # the planners as the paper compares them: each one's own result before the polish step, over seeds
    table = (tmp_path / "planners.md").read_text()
    assert "own gap (%)" in table and "+ polish: gap (%)" in table and table.count("| case") == 9
    assert "before the polish step" in out
    assert (tmp_path / "report" / "index.html").exists()
    assert (tmp_path / "results" / "results.jsonl").read_text().count("\n") == 8
