"""Golden episodes: every case of tests/golden/record.py, run on the installed drone_buildings,
must give exactly the digests and scalars recorded in tests/golden/episodes.json.

The recording was made with the build before the Rust crate's module layout was refactored;
a change that is meant to keep behaviour bit for bit must keep this passing. When a change is
meant to alter behaviour, re-record (``python tests/golden/record.py``) and say why in the
commit. A failure names the case and the field (observations, rewards, info, waypoints,
metrics, ...) whose digest moved.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

GOLDEN = Path(__file__).with_name("golden")


def _load_record():
    spec = importlib.util.spec_from_file_location("golden_record", GOLDEN / "record.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


record = _load_record()
RECORDED = json.loads((GOLDEN / "episodes.json").read_text())


def test_recorded_cases_are_the_cases_of_record_py():
    assert RECORDED["format"] == record.FORMAT
    assert sorted(RECORDED["cases"]) == sorted(record.CASES), (
        "episodes.json and record.py name different cases: re-record with python tests/golden/record.py"
    )


@pytest.mark.parametrize("name", sorted(RECORDED["cases"]))
def test_golden_case(name):
    needs = record.REQUIRES.get(name)
    if needs is not None:
        pytest.importorskip(needs)
    want = RECORDED["cases"][name]
    got = record.run_case(name)
    problems = []
    for key in sorted(set(want["scalars"]) | set(got["scalars"])):
        a, b = want["scalars"].get(key, "<missing>"), got["scalars"].get(key, "<missing>")
        if a != b or type(a) is not type(b):
            problems.append(f"scalar {key}: recorded {a!r}, now {b!r}")
    for key in sorted(set(want["fields"]) | set(got["fields"])):
        a, b = want["fields"].get(key, "<missing>"), got["fields"].get(key, "<missing>")
        if a != b:
            problems.append(f"field {key}: digest recorded {a}, now {b}")
    if not problems and want["sha256"] != got["sha256"]:
        problems.append(f"sha256 of the whole case: recorded {want['sha256']}, now {got['sha256']}")
    assert not problems, f"golden case {name} differs from episodes.json:\n  " + "\n  ".join(problems)
