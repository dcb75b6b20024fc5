"""Every script in examples/ runs to the end (a smoke test)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).parent.parent / "examples").glob("*.py"))
# Training scripts take a budget argument; everything else runs as it is.
ARGS = {"train_sb3.py": ["--smoke"]}


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_runs(path, tmp_path):
    if path.name == "train_sb3.py":
        pytest.importorskip("stable_baselines3")
    out = subprocess.run([sys.executable, str(path), *ARGS.get(path.name, [])], capture_output=True,
                         text=True, cwd=tmp_path, timeout=600)
    assert out.returncode == 0, out.stdout + out.stderr
    assert out.stdout.strip()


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
