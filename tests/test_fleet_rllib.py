"""examples/train_fleet_rllib.py: RLlib's PPO on the fleet (PettingZoo, ParallelPettingZooEnv), one
policy shared by every drone. Skipped only without RLlib (the [ray] extra) or PettingZoo (the
[fleet] extra)."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
pytest.importorskip("ray.rllib")

SCRIPT = Path(__file__).resolve().parent.parent / "examples" / "train_fleet_rllib.py"


def _example():
    spec = importlib.util.spec_from_file_location("train_fleet_rllib", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_fleet_rllib_example_smoke(tmp_path):
    """The smoke defaults (1 iteration of 400 env steps, 4 drones, 2 s episodes, no env runner):
    it exits 0, prints the iteration's line and writes a checkpoint holding the one shared module."""
    out = tmp_path / "ckpt"
    proc = subprocess.run([sys.executable, str(SCRIPT), "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "new API stack" in proc.stdout, proc.stdout
    assert "iteration 1: 400 env steps" in proc.stdout and "mean episode return" in proc.stdout, proc.stdout
    assert (out / "rllib_checkpoint.json").is_file()
    modules = out / "learner_group" / "learner" / "rl_module"
    assert sorted(p.name for p in modules.iterdir() if p.is_dir()) == ["shared"]


def test_every_drone_maps_to_the_shared_policy():
    example = _example()
    assert {example.shared_policy(f"drone_{i}", None) for i in range(8)} == {example.SHARED}


def _fly(env):
    """drone_0 climbs until it leaves the bounds, the others wait on the ground, until the episode
    ends or no drone is left; returns the step drone_0 ended, the steps flown and the last dicts."""
    env.reset(seed=0)
    n, ended = 0, None
    while True:
        actions = {a: np.array([0, 0, 1 if a == "drone_0" else 0, 0], np.float32) for a in env.par_env.agents}
        _, _, term, trunc, _ = env.step(actions)
        n += 1
        if ended is None and (term.get("drone_0") or trunc.get("drone_0")):
            ended = n
        if term["__all__"] or trunc["__all__"] or not env.par_env.agents:
            return ended, n, term, trunc


def test_the_episode_ends_when_the_last_drones_end_in_mixed_ways():
    """One drone terminates at the very step where the others are truncated by the time limit:
    ray's ParallelPettingZooEnv sets neither "__all__" (no drone is left, the next step fails);
    FleetPettingZooEnv ends the episode, truncated, the drones' own flags kept."""
    from drone_buildings.fleet import parallel_env
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

    example = _example()
    config = {"n_drones": 3, "scenario": "case1", "action_type": "velocity"}
    k, n, term, trunc = _fly(example.make_env({**config, "max_episode_s": 60.0}))
    assert k is not None and k < n, (k, n)  # drone_0 left the bounds at step k, alone
    assert trunc == {"drone_1": True, "drone_2": True, "__all__": True}

    config["max_episode_steps"] = k  # the others' time limit falls at that very step
    assert _fly(example.make_env(config)) == (
        k,
        k,
        {"drone_0": True, "drone_1": False, "drone_2": False, "__all__": False},
        {"drone_0": False, "drone_1": True, "drone_2": True, "__all__": True},
    )
    _, n, term, trunc = _fly(ParallelPettingZooEnv(parallel_env(**config)))
    assert n == k and not term["__all__"] and not trunc["__all__"]
