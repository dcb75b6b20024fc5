"""City scale (docs/scale.md): the tiled town and the procedural city of ``bench --scale``, the
lazy exact planner on them against the straight line, and the refusals of bad large inputs."""

from __future__ import annotations

import json
import math

import drone_buildings as db
import gymnasium as gym
import numpy as np
import pytest
from drone_buildings import Scenario, scale
from drone_buildings.cli import main


def test_tiled_town_holds_as_many_buildings_as_asked_side_by_side():
    fc = scale.tiled_town(1000)
    assert len(fc["features"]) == 1000
    s = Scenario.from_geojson(fc, lonlat=False, seed=0)
    assert len(s) == 1000
    town = Scenario.from_toml(str(db.__path__[0] + "/data/helsinki.toml"))
    # three tiles: the first 446 footprints are the town's own
    np.testing.assert_allclose(np.asarray(s.footprints[0]), np.asarray(town.footprints[0]), atol=1e-9)
    b, t = s.bounds, town.bounds
    assert b[3] - b[0] > 1.5 * (t[3] - t[0]) or b[4] - b[1] > 1.5 * (t[4] - t[1])
    with pytest.raises(ValueError, match="at least 1"):
        scale.tiled_town(0)


def test_the_optimum_on_a_tiled_town_is_free_and_no_shorter_than_the_line():
    s = Scenario.from_geojson(scale.tiled_town(3000), lonlat=False, seed=4)
    path = s.optimal_path(2.0)
    length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
    assert length == pytest.approx(s.optimal_length(2.0), abs=1e-6)
    assert length >= s.straight_line - 1e-9
    # the pick puts the ends at least half the diagonal apart
    b = s.bounds
    assert s.straight_line >= 0.5 * math.hypot(b[3] - b[0], b[4] - b[1]) - 1e-6
    # the hybrid planner flies the same map with a path no shorter than the optimum
    r = db.plan(s, algorithm="hybrid", seed=0)
    assert r.collision_free and r.length >= length - 1e-6


def test_the_corridor_search_makes_the_hybrid_s_district_path_collision_free():
    # on the tiled town of 5,000 buildings the hybrid's few waypoints cannot follow the route:
    # its polished path crosses footprints; the corridor search around it finds a free one
    s = Scenario.from_geojson(scale.tiled_town(5000), lonlat=False, seed=0)
    plain = db.plan(s, algorithm="hybrid", seed=0)
    assert not plain.collision_free
    r = db.plan(s, algorithm="hybrid", seed=0, corridor=100.0)
    assert r.collision_free
    assert r.length >= r.optimal_length - 1e-6 and r.gap == pytest.approx(r.length / r.optimal_length - 1)
    assert r.raw_length == plain.raw_length  # the same metaheuristic run, refined after it
    assert r.polish_evaluations > plain.polish_evaluations
    path = np.asarray(r.waypoints)
    assert float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) == pytest.approx(r.length, abs=1e-6)
    again = db.plan(s, algorithm="hybrid", seed=0, corridor=100.0)
    assert np.array_equal(np.asarray(again.waypoints), path)  # bit for bit
    # on the paper city the corridor keeps the shorter of the two paths
    case = db.plan("case1", algorithm="hybrid", seed=0)
    near = db.plan("case1", algorithm="hybrid", seed=0, corridor=20.0)
    assert near.collision_free and near.length <= case.length + 1e-9
    assert near.length >= near.optimal_length - 1e-6
    zero = db.plan("case1", algorithm="hybrid", seed=0, corridor=0.0)
    assert np.array_equal(np.asarray(zero.waypoints), np.asarray(case.waypoints))
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(db.ConfigError, match="corridor must be a finite number >= 0"):
            db.plan("case1", algorithm="hybrid", corridor=bad)


def test_the_corridor_rounds_reach_the_optimum_on_a_district_pair():
    # pair 1 of docs/scale.md's district: a single search in a 100 m corridor around the
    # polished path ended 13.3% above the optimum (docs/scale.md, section 2); with the rounds,
    # each around the last path found, a 300 m corridor reaches the exact optimum
    s = Scenario.from_geojson(scale.tiled_town(20000), lonlat=False, seed=0, name="tiled-20000")
    pair = scale.district_pairs(s, 2, seed=0)[1]
    r = db.plan(pair, algorithm="hybrid", seed=0, corridor=300.0)
    assert r.collision_free
    assert r.length == pytest.approx(pair.optimal_length(2.0), abs=1e-6)
    narrow = db.plan(pair, algorithm="hybrid", seed=0, corridor=100.0)
    assert narrow.collision_free and narrow.length >= r.length - 1e-6
    assert narrow.raw_length == r.raw_length  # the same metaheuristic run, refined after it


def test_district_pairs_are_named_apart_connected_and_the_same_from_the_same_seed():
    s = Scenario.from_geojson(scale.tiled_town(1000), lonlat=False, seed=0, name="t1000")
    pairs = scale.district_pairs(s, 3, seed=5, lo=800.0, hi=1500.0)
    assert [x.name for x in pairs] == ["t1000-pair0", "t1000-pair1", "t1000-pair2"]
    for x in pairs:
        assert len(x) == len(s) and np.array_equal(x.bounds, s.bounds)
        assert x.start[2] == 0.0 and x.target[2] == s.cruise_altitude
        assert 800.0 - 1e-6 <= math.hypot(x.target[0] - x.start[0], x.target[1] - x.start[1]) <= 1500.0 + 1e-6
        assert x.optimal_length(2.0) >= x.straight_line - 1e-9
    again = scale.district_pairs(s, 3, seed=5, lo=800.0, hi=1500.0)

    def ends(ps: list[Scenario]) -> list[tuple[float, ...]]:
        return [(*x.start, *x.target) for x in ps]

    assert ends(again) == ends(pairs)  # bit for bit
    other = scale.district_pairs(s, 3, seed=6, lo=800.0, hi=1500.0)
    assert ends(other) != ends(pairs)
    # a copy keeps the map's name unless it is given one; a bad end is refused as before
    assert s.with_ends(list(s.start), list(s.target)).name == "t1000"
    with pytest.raises(db.ScenarioError):
        s.with_ends([-1e6, 0.0, 0.0], list(s.target), name="off the map")


def test_measure_and_the_table():
    row = scale.measure("tiled", 600, repeats=1, steps=200)
    assert row.buildings == 600 and row.load_s > 0 and row.optimum_s > 0
    assert row.optimum_m >= row.straight_m - 1e-9 and row.steps_per_s > 0 and row.paper_steps_per_s > 0
    city = scale.measure("procedural", 600, repeats=1, steps=0)
    assert 300 <= city.buildings <= 1200, city.buildings
    table = scale.format_scale_table([row, city])
    assert "| tiled | 600 |" in table and "slope of load" in table
    rows = [row, row.__class__(**{**row.__dict__, "buildings": 6000, "load_s": row.load_s * 10})]
    assert scale.slope(rows, "load_s") == pytest.approx(1.0)
    with pytest.raises(ValueError, match="allowed"):
        scale.measure("moon", 10)


def test_bench_scale_cli(capsys):
    argv = ["bench", "--scale", "--scale-sizes", "1000", "--scale-pairs", "2", "--steps", "100", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    rows = out["maps"]
    assert [r["kind"] for r in rows] == ["tiled", "procedural"]
    assert rows[0]["buildings"] == 1000
    assert len(out["pairs"]) == 2
    for p in out["pairs"]:
        assert 2000 <= p["straight_m"] <= 5000 and p["optimum_m"] >= p["straight_m"] - 1e-9
    with pytest.raises(SystemExit, match="at least 1"):
        main(["bench", "--scale", "--scale-sizes", "0"])


def test_procedural_cities_reach_kilometres():
    # beyond the old limit of 4,096 blocks (these sizes allow up to 8,000): 2.5 km x 2.5 km
    s = Scenario.random(3, size_x=2500.0, size_y=2500.0)
    assert len(s) > 1500
    assert s.optimal_length(2.0) >= s.straight_line
    with pytest.raises(db.ConfigError, match="at most 131072"):
        Scenario.random(0, size_x=20_000.0, size_y=20_000.0)


def test_a_start_within_the_success_radius_is_refused():
    s = Scenario.builtin("case1")
    near = s.with_ends([250.0, 150.0, 4.5], [250.0, 150.0, 5.0])
    with pytest.raises(db.ScenarioError, match="within the success radius"):
        gym.make("DroneBuildings-v0", scenario=near)
    # just outside it is accepted
    far = s.with_ends([250.0, 147.0, 5.0], [250.0, 150.0, 5.0])
    env = gym.make("DroneBuildings-v0", scenario=far, success_radius=2.0)
    env.reset(seed=0)
    env.close()


OSM_XML = """<?xml version='1.0' encoding='UTF-8'?>
<osm version="0.6" generator="test">
  <bounds minlat="60.1690" minlon="24.9390" maxlat="60.1720" maxlon="24.9430"/>
  <node id="1" lat="60.1700" lon="24.9400" version="1"/>
  <node id="2" lat="60.1700" lon="24.9405" version="1"/>
  <node id="3" lat="60.1703" lon="24.9405" version="1"/>
  <node id="4" lat="60.1703" lon="24.9400" version="1"/>
  <way id="10" version="1"><nd ref="1"/><nd ref="2"/><nd ref="3"/><nd ref="4"/><nd ref="1"/>
    <tag k="building" v="yes"/><tag k="height" v="18"/></way>
</osm>
"""


def test_osm_boxes_outside_the_extract_or_without_buildings_are_refused(tmp_path):
    pytest.importorskip("osmium")
    p = tmp_path / "box.osm"
    p.write_text(OSM_XML)
    with pytest.raises(db.ConfigError, match="lies outside the extract"):
        Scenario.from_osm(p, bbox=(10.0, 10.0, 11.0, 11.0))
    with pytest.raises(db.ScenarioError, match="no building"):
        Scenario.from_osm(p, bbox=(24.9410, 60.1705, 24.9420, 60.1710))
    assert main(["import", str(p), "--bbox", "10", "10", "11", "11", "--out", str(tmp_path / "x.toml")]) != 0
    s = Scenario.from_osm(p, bbox=(24.939, 60.169, 24.943, 60.172), start=(-30, -30, 0), target=(30, 30, 5))
    assert len(s) == 1


def test_the_plot_of_docs_scale_md_is_drawn_from_its_tables_and_they_agree(tmp_path):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "docs" / "scale_plot.py"
    spec = importlib.util.spec_from_file_location("scale_plot", path)
    assert spec is not None and spec.loader is not None
    plot = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(plot)
    text = plot.DOC.read_text()
    table = plot.rows(text)
    assert {r["kind"] for r in table} == {"tiled", "procedural"} and len(table) == 8
    given = plot.slopes(text)
    assert len(given) == 6
    for (kind, col), slope in given.items():
        # the bench fitted unrounded times; the table holds them to a millisecond (the
        # procedural loads of 2-38 ms move by 0.07 so)
        assert plot.fit(table, kind, col) == pytest.approx(slope, abs=0.1), (kind, col)
    out = tmp_path / "scale.png"
    plot.main(out)
    assert out.stat().st_size > 10_000


def test_the_district_sweep_script_plans_a_turned_town_to_the_optimum():
    # scripts/district_sweep.py --quick: the tiled town turned by 30 degrees (not the direction
    # HYBRID_CORRIDOR_M and HYBRID_BUDGET were chosen on), two pairs 2-5 km apart
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "scripts" / "district_sweep.py"
    out = subprocess.run([sys.executable, str(script), "--quick"], capture_output=True, text=True, check=True).stdout
    cells = [c.strip() for c in out.strip().splitlines()[-1].strip("|").split("|")]
    assert cells[0] == "tiled-2k-turned30" and cells[2] == "2,000"
    # both hybrid plans collision-free and within 1% of the exact optimum
    assert cells[5] == "2 of 2" and cells[7] == "2 of 2", out
    assert float(cells[6].rstrip("%")) <= 1.0
