"""The shipped type stubs match the built module (mypy.stubtest), and py.typed ships."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import drone_buildings
import pytest


def test_py_typed_and_stub_ship():
    pkg = Path(drone_buildings.__file__).parent
    assert (pkg / "py.typed").exists()
    assert (pkg / "_core.pyi").exists()


def test_stubtest_against_built_module(tmp_path):
    pytest.importorskip("mypy")
    out = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "drone_buildings._core", "--ignore-disjoint-bases"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert out.returncode == 0, out.stdout + out.stderr
