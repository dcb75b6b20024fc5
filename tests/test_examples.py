"""Every script in examples/ runs to the end (a smoke test)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).parent.parent / "examples").glob("*.py"))
# Training scripts take a budget argument; everything else runs as it is.
ARGS = {"train_sb3.py": ["--smoke"], "train_depth.py": ["--smoke"], "train_fleet_sb3.py": ["--smoke"]}
#: Scripts that need stable-baselines3 (skipped without it).
NEEDS_SB3 = ("train_sb3.py", "train_depth.py", "train_fleet_sb3.py")


#: Scripts whose smoke run is a test of its own (which also checks their output).
OWN_TEST = {"train_fleet_rllib.py": "tests/test_fleet_rllib.py"}


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_runs(path, tmp_path):
    if path.name in OWN_TEST:
        pytest.skip(f"{path.name} runs in {OWN_TEST[path.name]}")
    if path.name in NEEDS_SB3:
        pytest.importorskip("stable_baselines3")
    out = subprocess.run(
        [sys.executable, str(path), *ARGS.get(path.name, [])], capture_output=True, text=True, cwd=tmp_path, timeout=600
    )
    assert out.returncode == 0, out.stdout + out.stderr
    assert out.stdout.strip()
    if path.name in NEEDS_SB3:  # torch on one thread (test_training_uses_one_torch_thread)
        assert "1 torch thread)" in out.stdout, out.stdout
    if path.name == "train_depth.py":  # the image goes through SB3's CNN
        assert "NatureCNN" in out.stdout and "uint8" in out.stdout, out.stdout


def test_random_agent_shows_episodes_ending(tmp_path):
    """The random agent's episodes end within the run, each printed with what ended it."""
    path = Path(__file__).parent.parent / "examples" / "random_agent.py"
    out = subprocess.run([sys.executable, str(path)], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
    ended = [line for line in out.stdout.splitlines() if line.startswith("episode ")]
    assert len(ended) >= 3, out.stdout
    reasons = ("reached the target", "hit ", "time limit")
    assert all(any(r in line for r in reasons) for line in ended), out.stdout
    assert "max_episode_s" in path.read_text()  # a short time limit, explained beside it


def _readme_python_blocks() -> list[str]:
    text = (Path(__file__).parent.parent / "README.md").read_text()
    return [b.split("\n", 1)[1] for b in text.split("```python")[1:]]


def test_training_uses_one_torch_thread():
    """The README's training snippet and examples/train_sb3.py run torch on one thread (several
    times faster for these small policies on few cores) and say why; test_example_runs checks
    that train_sb3.py reports one thread."""
    training = [b.split("```")[0] for b in _readme_python_blocks() if "PPO(" in b]
    assert training and all("torch.set_num_threads(1)  #" in b for b in training)
    script = (Path(__file__).parent.parent / "examples" / "train_sb3.py").read_text()
    assert "torch.set_num_threads(args.torch_threads)" in script and "default=1" in script


def test_rl_zoo3_trains_with_the_recipe_file(tmp_path):
    """examples/zoo/ppo.yml runs under rl-zoo3 (a tiny budget, 2 envs) and its validation
    callback leaves the best policy where the file says."""
    pytest.importorskip("rl_zoo3")
    conf = Path(__file__).parent.parent / "examples" / "zoo" / "ppo.yml"
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "rl_zoo3.train",
            "--algo",
            "ppo",
            "--env",
            "DroneBuildings-v0",
            "--gym-packages",
            "drone_buildings",
            "-conf",
            str(conf),
            "--num-threads",
            "1",
            "--eval-freq",
            "-1",
            "--seed",
            "0",
            "-f",
            "logs/",
            "-n",
            "256",
            "-params",
            "n_envs:2",
            "n_steps:64",
            "batch_size:64",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=600,
    )
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    assert (tmp_path / "logs" / "validation_best.zip").is_file()
    assert list((tmp_path / "logs" / "ppo").glob("DroneBuildings-v0_*/DroneBuildings-v0.zip"))
