"""The Ray backend of the evaluation harness (``evaluate(..., backend="ray")``, docs/ray.md).

Skipped cleanly when Ray is not installed (``pip install 'drone-buildings[ray]'``); CI installs it.
The tests share one local Ray instance with 2 CPUs, which the harness uses as it finds it."""

from __future__ import annotations

import argparse
import collections
import json
import os
import sys
from pathlib import Path

import numpy as np
import pytest
from drone_buildings import ConfigError
from drone_buildings.evaluate import RESULTS_JSONL, add_evaluate_arguments, evaluate, evaluate_main, read_records

SHORT = {"max_episode_s": 3.0, "lidar_rays": 16}
HERE = Path(__file__).resolve().parent


@pytest.fixture(scope="module")
def ray_2cpu():
    ray = pytest.importorskip("ray")
    if ray.is_initialized():  # pragma: no cover
        ray.shutdown()
    # the workers import this module (KillOnce, by reference) from the tests folder
    path = os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    ray.init(num_cpus=2, include_dashboard=False, runtime_env={"env_vars": {"PYTHONPATH": path}})
    yield ray
    ray.shutdown()


def _strip(records):
    key = lambda r: (r["policy"], r["scenario"], r["seed"])  # noqa: E731
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in sorted(records, key=key)]


def _policies() -> list[str]:
    pols = ["hover", "random"]
    try:
        import drone_buildings.baselines  # noqa: F401

        pols.append("planner-pid:hybrid")
    except ImportError:  # pragma: no cover
        pass
    return pols


def test_ray_records_equal_local_records(tmp_path, ray_2cpu):
    kw = dict(episodes=2, seed=3, env_kwargs=SHORT, progress=False)
    local = evaluate(_policies(), "case1,case2,random:2", workers=1, out=tmp_path / "local", **kw)
    remote = evaluate(_policies(), "case1,case2,random:2", backend="ray", out=tmp_path / "ray", **kw)
    assert len(remote) == len(local) == len(_policies()) * (2 + 2 + 2)
    assert _strip(remote) == _strip(local)
    for r in remote:  # the driver wrote the trajectory the worker flew
        a, b = np.load(tmp_path / "local" / r["trajectory"]), np.load(tmp_path / "ray" / r["trajectory"])
        np.testing.assert_array_equal(a["xyz"], b["xyz"])
    assert (tmp_path / "ray" / "results.csv").read_text().count("\n") == 1 + len(remote)
    assert ray_2cpu.is_initialized()  # an instance it did not start is left running
    # a rerun into the same folder flies nothing
    lines = (tmp_path / "ray" / RESULTS_JSONL).read_text()
    evaluate(_policies(), "case1,case2,random:2", backend="ray", out=tmp_path / "ray", **kw)
    assert (tmp_path / "ray" / RESULTS_JSONL).read_text() == lines


class KillOnce:
    """Hover, except that the first time it flies an episode with an odd seed it kills its own
    process mid-episode (a marker file per episode, so the retry flies it to the end)."""

    def __init__(self, marker_dir: str) -> None:
        self.marker_dir = marker_dir
        self._marker: str | None = None
        self._steps = 0

    def reset(self, env) -> None:
        u = env.unwrapped
        self._marker = None
        self._steps = 0
        if u.np_random_seed % 2:
            self._marker = os.path.join(self.marker_dir, f"{u.scenario.name.replace('/', '_')}-{u.np_random_seed}")

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        self._steps += 1
        if self._marker is not None and self._steps == 50:
            try:
                fd = os.open(self._marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                pass
            else:
                os.close(fd)
                os._exit(1)  # the worker dies mid-episode, once per marked episode
        return np.zeros(4, np.float32), state


def test_dead_worker_costs_one_episode_which_is_retried(tmp_path, ray_2cpu):
    marks = tmp_path / "marks"
    marks.mkdir()
    pol = {"killonce": KillOnce(str(marks))}
    recs = evaluate(
        pol, "case1,case2", episodes=4, backend="ray", out=tmp_path / "out", env_kwargs=SHORT, progress=False
    )
    assert sorted(os.listdir(marks)) == [
        f"paper-city_{c}-{k}" for c in ("case1", "case2") for k in (1, 3)
    ]  # 4 workers died
    lines = [json.loads(line) for line in (tmp_path / "out" / RESULTS_JSONL).read_text().splitlines()]
    keys = collections.Counter((r["scenario"], r["seed"]) for r in lines)
    assert keys == {(s, k): 1 for s in ("case1", "case2") for k in range(4)}  # each exactly once
    assert len(recs) == 8 and all(r["steps"] == 300 for r in recs)  # 3 s at 100 Hz, flown to the end
    hover = evaluate(
        ["hover"], "case1,case2", episodes=4, workers=1, out=tmp_path / "hover", env_kwargs=SHORT, progress=False
    )
    assert [{k: v for k, v in r.items() if k not in ("policy", "trajectory", "env_kwargs")} for r in _strip(recs)] == [
        {k: v for k, v in r.items() if k not in ("policy", "trajectory", "env_kwargs")} for r in _strip(hover)
    ]


class Unpicklable:
    def __init__(self) -> None:
        self._f = lambda: None  # noqa: E731  (pickle refuses it: flies in the driver)
        self.resets = 0

    def reset(self, env) -> None:
        self.resets += 1

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.zeros(4, np.float32), state


def test_unpicklable_policy_flies_in_the_driver_beside_ray_tasks(tmp_path, ray_2cpu):
    pol = Unpicklable()
    recs = evaluate(
        {"mine": pol, "hover": "hover"},
        "case1",
        episodes=3,
        backend="ray",
        out=tmp_path,
        env_kwargs=SHORT,
        progress=False,
    )
    assert pol.resets == 3
    assert sorted((r["policy"], r["seed"]) for r in recs) == [(p, s) for p in ("hover", "mine") for s in range(3)]


def test_cli_backend_ray(tmp_path, ray_2cpu, capsys):
    p = argparse.ArgumentParser()
    add_evaluate_arguments(p)
    args = p.parse_args(
        [
            "--policy",
            "hover",
            "--scenarios",
            "case2",
            "--episodes",
            "2",
            "--backend",
            "ray",
            "--out",
            str(tmp_path),
            "--no-progress",
            "--env-kwargs",
            json.dumps(SHORT),
        ]
    )
    assert args.backend == "ray" and args.address is None
    assert evaluate_main(args) == 0
    assert "| case2 | `hover` | 2 |" in capsys.readouterr().out
    assert len(read_records(tmp_path)) == 2


def test_backend_errors_are_config_errors(tmp_path, monkeypatch):
    with pytest.raises(ConfigError, match="unknown backend"):
        evaluate(["hover"], "case1", backend="dask", out=tmp_path / "a", progress=False)
    with pytest.raises(ConfigError, match="only used with backend='ray'"):
        evaluate(["hover"], "case1", address="auto", out=tmp_path / "b", progress=False)
    monkeypatch.setitem(sys.modules, "ray", None)  # as if Ray were not installed
    with pytest.raises(ConfigError, match=r"drone-buildings\[ray\]"):
        evaluate(["hover"], "case1", backend="ray", out=tmp_path / "c", progress=False)
    assert not any((tmp_path / d / RESULTS_JSONL).exists() for d in "abc")


def test_rllib_example_smoke(tmp_path):
    """docs/rllib_train.py: one PPO iteration on DroneBuildings-v0. The [ray] extra brings RLlib
    and what it imports (ray[rllib], which pins gymnasium==1.2.2); skipped only without it."""
    pytest.importorskip("ray")
    try:
        import ray.rllib.algorithms.ppo  # noqa: F401
    except ImportError as e:
        pytest.skip(
            f"RLlib does not import ({e}): install the [ray] extra, pip install -e '.[ray]' "
            "(it carries ray[rllib], which pins gymnasium==1.2.2)"
        )
    import subprocess

    script = HERE.parent / "docs" / "rllib_train.py"
    proc = subprocess.run(
        [sys.executable, str(script), "--out", str(tmp_path / "ckpt")], capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "iteration 1: 400" in proc.stdout and "mean episode return" in proc.stdout
    assert (tmp_path / "ckpt").is_dir()


def test_the_ray_extra_carries_rllib():
    """README's test install (`.[test,sb3,ray]`) gets what the RLlib smoke test needs."""
    import tomllib

    extras = tomllib.loads((HERE.parent / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    assert any(r.startswith("ray[") and "rllib" in r.split("]")[0] for r in extras["ray"]), extras["ray"]
