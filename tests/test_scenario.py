"""Scenarios from Python."""

from __future__ import annotations

import copy
import pickle

import drone_buildings as db
import numpy as np
import pytest
from drone_buildings import Scenario, ScenarioError

PAPER_CITY = [
    (50, 20, 90, 80, 40),
    (120, 55, 170, 118, 60),
    (185, 105, 228, 172, 35),
    (60, 126, 100, 165, 25),
    (262, 88, 300, 130, 45),
    (100, 0, 115, 40, 20),
    (238, 15, 280, 62, 30),
    (300, 142, 342, 190, 50),
    (135, 150, 175, 196, 20),
    (8, 62, 38, 108, 15),
    (195, 20, 225, 75, 28),
    (312, 18, 352, 58, 22),
]


def test_builtin_cases_are_the_design_map():
    s = Scenario.builtin("case1")
    assert s.buildings.shape == (12, 5) and s.buildings.dtype == np.float64
    np.testing.assert_array_equal(s.buildings, np.array(PAPER_CITY, dtype=float))
    np.testing.assert_array_equal(s.start, [10, 15, 0])
    np.testing.assert_array_equal(s.target, [250, 150, 5])
    np.testing.assert_array_equal(s.bounds, [0, 0, 0, 360, 200, 12])
    assert s.cruise_altitude == 5.0
    assert s.straight_line == pytest.approx(275.36, abs=0.005)
    s2 = Scenario.builtin("case2")
    np.testing.assert_array_equal(s2.start, [25, 148, 0])
    np.testing.assert_array_equal(s2.target, [340, 100, 5])
    assert s2.straight_line == pytest.approx(318.64, abs=0.005)
    assert s.optimal_length(2.0) == pytest.approx(309.80, abs=0.005)
    assert s2.optimal_length(2.0) == pytest.approx(336.47, abs=0.005)


def test_constructor_and_toml_round_trip(tmp_path):
    s = Scenario(
        buildings=[(10, 10, 20, 30, 25.5), (40, 5, 60, 15, 14)],
        start=(2, 2, 0),
        target=(70, 40, 5),
        bounds=(0, 0, 0, 80, 50, 12),
        cruise_altitude=5.0,
        name="mine",
    )
    assert s.name == "mine" and len(s) == 2
    text = s.to_toml()
    assert Scenario.from_toml(text) == s
    path = tmp_path / "mine.toml"
    path.write_text(text)
    assert Scenario.from_toml(path) == s
    assert Scenario.from_toml(str(path)) == s
    for builtin in ("case1", "case2"):
        b = Scenario.builtin(builtin)
        assert Scenario.from_toml(b.to_toml()) == b


def test_pickle_and_deepcopy():
    s = Scenario.random(seed=3)
    assert pickle.loads(pickle.dumps(s)) == s
    assert copy.deepcopy(s) == s


def test_random_cities_are_seeded_and_reachable():
    a, b = Scenario.random(seed=11), Scenario.random(seed=11)
    assert a == b
    assert a != Scenario.random(seed=12)
    for seed in range(10):
        s = Scenario.random(seed=seed)
        assert s.optimal_length(2.0) >= s.straight_line
        assert len(s) >= 5
    small = Scenario.random(seed=1, size_x=200, size_y=150, density=0.5)
    assert small.bounds[3] == 200


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        (dict(start=(float("nan"), 2, 0)), "start[0] = NaN"),
        (dict(buildings=[(10, 10, 5, 30, 25)]), "building[0].footprint"),
        (dict(buildings=[(10, 10, 20, 30, -1)]), "building[0].height = -1"),
        (dict(start=(15, 20, 0)), "start = [15.0, 20.0, 0.0] is inside building[0]"),
        (dict(target=(15, 20, 5)), "target = [15.0, 20.0, 5.0] is inside building[0]"),
        (dict(target=(90, 20, 5)), "target = [90.0, 20.0, 5.0] is outside the bounds"),
        (dict(cruise_altitude=20.0), "cruise_altitude = 20"),
        (dict(bounds=(0, 0, 0, -5, 50, 12)), "bounds: max[0]"),
        (dict(buildings=[(1, 2, 3)]), "(x0, y0, x1, y1, height)"),
    ],
)
def test_bad_scenarios_raise_value_errors_naming_the_field(kwargs, needle):
    args = dict(
        buildings=[(10, 10, 20, 30, 25)],
        start=(2, 2, 0),
        target=(70, 40, 5),
        bounds=(0, 0, 0, 80, 50, 12),
    )
    args.update(kwargs)
    with pytest.raises(ScenarioError) as e:
        Scenario(**args)
    assert isinstance(e.value, ValueError) and isinstance(e.value, db.DroneBuildingsError)
    assert needle in str(e.value)


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("start = [0, 0", "TOML"),
        (Scenario.builtin("case1").to_toml() + "\ncolour = 'red'\n", "colour"),
        ("bounds = { min = [0,0,0], max = [9,9,9] }\nstart = [1,1,0]\n", "target"),
        ("bounds = { min = [0,0,0], max = [9,9,9] }\nstart = [1,1,0]\ntarget = [1,1,'x']\n", "target"),
    ],
)
def test_malformed_toml(text, needle):
    with pytest.raises(ScenarioError, match="TOML") as e:
        Scenario.from_toml(text)
    assert needle in str(e.value)


def test_unknown_builtin_and_missing_file():
    with pytest.raises(ValueError, match="case1"):
        Scenario.builtin("case9")
    with pytest.raises(ScenarioError, match="cannot read"):
        Scenario.from_toml("/no/such/file.toml")


def test_unreadable_files_are_os_errors_with_their_errno_and_name(tmp_path):
    import errno

    from drone_buildings import FileError

    for read, path in (
        (Scenario.from_toml, "/no/such/file.toml"),
        (Scenario.from_geojson, tmp_path / "missing.geojson"),
    ):
        with pytest.raises(OSError) as e:
            read(path)
        assert isinstance(e.value, FileError) and isinstance(e.value, ScenarioError)
        assert e.value.errno == errno.ENOENT and e.value.filename == str(path)
        assert "cannot read" in str(e.value)
    # a directory is not a file: the OS's own error number
    with pytest.raises(FileError) as e:
        Scenario.from_toml(str(tmp_path))
    assert e.value.errno == errno.EISDIR
