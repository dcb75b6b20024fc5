"""Polygon buildings and maps from outside (docs/scenarios.md, docs/real-cities.md): the
Python forms, the GeoJSON and OpenStreetMap readers, and the core's exact answers checked
against shapely (an independent f64 geometry library, in the [test] extra): lidar ranges to
1 mm, the exact shortest path to 1e-6 m on random polygon maps."""

from __future__ import annotations

import heapq
import json
import math

import drone_buildings as db
import gymnasium as gym
import numpy as np
import pytest
from drone_buildings import Scenario
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

shapely = pytest.importorskip("shapely")
from shapely.geometry import LineString, Point, Polygon  # noqa: E402
from shapely.ops import unary_union  # noqa: E402

BOUNDS = (-40.0, -40.0, 0.0, 240.0, 240.0, 12.0)


def rot(v, a, c):
    v = np.asarray(v, dtype=float) - c
    r = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    return v @ r.T + c


def rectilinear_city(seed: int) -> Scenario:
    """Rotated L, T and U shapes and rotated rectangles: every convex corner turns by 90
    degrees, so the growth is mitred everywhere and equals shapely's mitre buffer."""
    rng = np.random.default_rng(seed)
    shapes = {
        "L": [[0, 0], [20, 0], [20, 6], [6, 6], [6, 20], [0, 20]],
        "T": [[0, 0], [24, 0], [24, 6], [15, 6], [15, 20], [9, 20], [9, 6], [0, 6]],
        "U": [[0, 0], [22, 0], [22, 18], [16, 18], [16, 7], [6, 7], [6, 18], [0, 18]],
        "R": [[0, 0], [16, 0], [16, 9], [0, 9]],
    }
    buildings = []
    for i in range(4):
        for j in range(4):
            c = np.array([30.0 + 50 * i, 30.0 + 50 * j]) + rng.uniform(-4, 4, 2)
            v = np.array(shapes[rng.choice(list(shapes))], dtype=float)
            v = v - v.mean(axis=0) + c
            v = rot(v, rng.uniform(0, 2 * math.pi), c)
            buildings.append({"footprint": v.tolist(), "height": float(rng.uniform(8, 40))})
    return Scenario(buildings=buildings, start=(-30, -30, 0), target=(230, 230, 5), bounds=BOUNDS)


def test_polygon_buildings_in_python():
    s = rectilinear_city(0)
    assert len(s) == 16 and s.is_polygon.all()
    assert [len(f) for f in s.footprints][:1] and s.bases.tolist() == [0.0] * 16
    back = Scenario.from_toml(s.to_toml())
    assert back == s
    for f, b in zip(s.footprints, s.buildings):
        assert Polygon(f).is_valid and Polygon(f).exterior.is_ccw
        np.testing.assert_allclose(Polygon(f).bounds, b[:4])
    mixed = Scenario(
        buildings=[(50, 50, 60, 60, 20), {"footprint": [[0, 30], [10, 30], [5, 40]], "height": 9, "base": 3}],
        start=(0, 0, 0),
        target=(100, 100, 5),
        bounds=(0, 0, 0, 120, 120, 12),
    )
    assert mixed.is_polygon.tolist() == [False, True] and mixed.bases.tolist() == [0.0, 3.0]
    np.testing.assert_array_equal(mixed.footprints[0], [[50, 50], [60, 50], [60, 60], [50, 60]])


@pytest.mark.parametrize(
    ("footprint", "message"),
    [
        ([[0, 0], [1, 1]], "building[1].footprint has 2 distinct vertices"),
        ([[0, 0], [1, 1], [2, 2]], "building[1].footprint has zero area"),
        ([[0, 0], [10, 10], [10, 0], [0, 10]], "building[1].footprint is self-intersecting"),
        ([[0, 0], [float("nan"), 1], [2, 0]], "building[1].footprint vertex 1"),
        ([[0, 0], [2e6, 0], [0, 1]], "building[1].footprint vertex 1"),
        ([[0, 0], [1, 0]] * 3000, "at most 4096"),
    ],
)
def test_bad_footprints_name_the_building_and_the_fault(footprint, message):
    with pytest.raises(db.ScenarioError, match=message.replace("[", r"\[").replace("]", r"\]")):
        Scenario(
            buildings=[(50, 50, 60, 60, 20), {"footprint": footprint, "height": 9}],
            start=(0, 0, 0),
            target=(100, 100, 5),
            bounds=(0, 0, 0, 120, 120, 12),
        )
    with pytest.raises(db.ScenarioError, match="unknown key"):
        Scenario(
            buildings=[{"footprint": [[0, 0], [1, 0], [0, 1]], "height": 9, "roof": 1}],
            start=(50, 50, 0),
            target=(100, 100, 5),
            bounds=(0, 0, 0, 120, 120, 12),
        )


def ranges_at(s: Scenario, rays: int, rng_m: float) -> np.ndarray:
    env = gym.make("DroneBuildings-v0", scenario=s, lidar_rays=rays, lidar_range=rng_m)
    obs, _ = env.reset(seed=0)
    lay = env.unwrapped.core.observation_layout()["ranges"]
    env.close()
    return obs[lay["start"] : lay["stop"]].astype(np.float64) * rng_m


def test_lidar_matches_shapely_to_a_millimetre():
    rng = np.random.default_rng(1)
    checked = 0
    for seed in range(3):
        base = rectilinear_city(seed)
        union = unary_union([Polygon(f) for f in base.footprints])
        for _ in range(12):
            while True:
                p = rng.uniform(-30, 230, 2)
                if union.distance(Point(p)) > 0.5:
                    break
            s = Scenario(
                buildings=[
                    {"footprint": f.tolist(), "height": float(b[4])} for f, b in zip(base.footprints, base.buildings)
                ],
                start=(p[0], p[1], 0.0),
                target=(230, 230, 5),
                bounds=BOUNDS,
            )
            rays, r = 48, 40.0
            got = ranges_at(s, rays, r)
            for k in range(rays):
                a = 2 * math.pi * k / rays
                end = p + r * np.array([math.cos(a), math.sin(a)])
                hit = LineString([p, end]).intersection(union.boundary)
                want = r if hit.is_empty else min(Point(p).distance(g) for g in getattr(hit, "geoms", [hit]))
                assert abs(got[k] - want) < 1e-3, (seed, p, k, got[k], want)
                checked += 1
    assert checked == 3 * 12 * 48


def shapely_optimum(s: Scenario, clearance: float) -> float:
    """The shortest path among the footprints grown by shapely's mitre buffer: a visibility
    graph over the union's vertices, edges tested with shapely's DE-9IM predicates, Dijkstra."""
    grown = unary_union([Polygon(f).buffer(clearance, join_style="mitre", mitre_limit=2.0) for f in s.footprints])
    polys = getattr(grown, "geoms", [grown])
    nodes = [tuple(s.start[:2]), tuple(s.target[:2])]
    b = s.bounds
    for g in polys:
        for ring in [g.exterior, *g.interiors]:
            for q in list(ring.coords)[:-1]:
                if b[0] <= q[0] <= b[3] and b[1] <= q[1] <= b[4]:
                    nodes.append(q)
    n = len(nodes)
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    lines = shapely.linestrings([[nodes[i], nodes[j]] for i, j in pairs])
    blocked = shapely.relate_pattern(lines, grown, "T********")
    adj: list[list[tuple[int, float]]] = [[] for _ in range(n)]
    for (i, j), bl in zip(pairs, blocked):
        if not bl:
            d = math.dist(nodes[i], nodes[j])
            adj[i].append((j, d))
            adj[j].append((i, d))
    dist = [math.inf] * n
    dist[0] = 0.0
    heap = [(0.0, 0)]
    while heap:
        d, u = heapq.heappop(heap)
        if d > dist[u]:
            continue
        for v, w in adj[u]:
            if d + w < dist[v]:
                dist[v] = d + w
                heapq.heappush(heap, (d + w, v))
    return dist[1]


@pytest.mark.parametrize("seed", range(4))
def test_exact_shortest_path_matches_shapely(seed):
    s = rectilinear_city(seed)
    for c in (0.0, 2.0):
        ours = s.optimal_length(c)
        want = shapely_optimum(s, c)
        assert abs(ours - want) < 1e-6, (seed, c, ours, want)
        # the path keeps the clearance from every footprint (shapely's exact distance)
        path = LineString(s.optimal_path(c))
        assert min(path.distance(Polygon(f)) for f in s.footprints) > c - 1e-6


def test_planners_on_polygons():
    s = rectilinear_city(1)
    opt = s.optimal_length(2.0)
    for alg in ("cpso", "firefly", "bees", "hybrid"):
        r = db.plan(s, algorithm=alg, seed=0)
        assert r.collision_free, alg
        assert r.length >= opt - 1e-6 and r.gap < 0.05, (alg, r.length, opt)


def feature(ring, **props):
    return {"type": "Feature", "properties": props, "geometry": {"type": "Polygon", "coordinates": ring}}


def test_geojson_lonlat_metres_heights_and_courtyards():
    lat0 = 60.17
    k = 6_371_008.8 * math.pi / 180  # the core's sphere (docs/real-cities.md)
    dlon = 20 / (k * math.cos(math.radians(lat0)))  # 20 m east
    dlat = 20 / k
    outer = [[24.94, lat0], [24.94 + dlon, lat0], [24.94 + dlon, lat0 + dlat], [24.94, lat0 + dlat], [24.94, lat0]]
    hole = [
        [24.94 + dlon / 4, lat0 + dlat / 4],
        [24.94 + dlon / 2, lat0 + dlat / 4],
        [24.94 + dlon / 2, lat0 + dlat / 2],
        [24.94 + dlon / 4, lat0 + dlat / 4],
    ]
    far = [[x + 4 * dlon, y + 3 * dlat] for x, y in outer]
    fc = {
        "type": "FeatureCollection",
        "features": [
            feature([outer, hole], height="21.5 m"),
            feature([far], **{"building:levels": "4"}),
            {
                "type": "Feature",
                "properties": {},
                "geometry": {"type": "MultiPolygon", "coordinates": [[[[x - 3 * dlon, y] for x, y in outer]]]},
            },
            {"type": "Feature", "properties": {}, "geometry": {"type": "Point", "coordinates": [24.9, 60.1]}},
        ],
    }
    s = Scenario.from_geojson(fc, origin=(24.94, lat0), default_height=7.0, seed=3)
    assert len(s) == 3
    assert s.buildings[:, 4].tolist() == [21.5, 12.0, 7.0]
    # 20 m squares, the courtyard filled
    np.testing.assert_allclose(s.footprints[0], [[0, 0], [20, 0], [20, 20], [0, 20]], atol=1e-6)
    assert abs(Polygon(s.footprints[0]).area - 400) < 1e-3
    # start and target: on the ground, clear, connected
    assert s.start[2] == 0 and s.optimal_length(2.0) > 0
    for f in s.footprints:
        assert Polygon(f).distance(Point(s.start[:2])) >= 3 - 1e-9
    # the same from text and from a file; metres
    assert Scenario.from_geojson(json.dumps(fc), origin=(24.94, lat0), default_height=7.0, seed=3) == s
    m = {"type": "FeatureCollection", "features": [feature([[[0, 0], [30, 0], [30, 10], [0, 10]]], height=15)]}
    sm = Scenario.from_geojson(m, lonlat=False, start=(-10, -10, 0), target=(40, 20, 5))
    np.testing.assert_array_equal(sm.footprints[0], [[0, 0], [30, 0], [30, 10], [0, 10]])
    assert sm.bounds.tolist() == [-20, -20, 0, 50, 30, 12]


@pytest.mark.parametrize(
    ("doc", "message"),
    [
        ("{", "not valid GeoJSON"),
        ({"type": "Topology"}, "FeatureCollection"),
        (
            {"type": "FeatureCollection", "features": [feature([[[0, 0], [1, 1], [1, 0], [0, 1]]])]},
            "feature\\[0\\].footprint is self-intersecting",
        ),
        (
            {"type": "FeatureCollection", "features": [feature([[[0, 0], [500, 0], [0, 1]]])]},
            "not a longitude/latitude",
        ),
        ({"type": "FeatureCollection", "features": []}, "no buildings"),
    ],
)
def test_bad_geojson_is_refused(doc, message):
    with pytest.raises(db.ScenarioError, match=message):
        Scenario.from_geojson(doc)


OSM_XML = """<?xml version='1.0' encoding='UTF-8'?>
<osm version="0.6" generator="test">
  <node id="1" lat="60.1700" lon="24.9400" version="1"/>
  <node id="2" lat="60.1700" lon="24.9405" version="1"/>
  <node id="3" lat="60.1703" lon="24.9405" version="1"/>
  <node id="4" lat="60.1703" lon="24.9400" version="1"/>
  <node id="5" lat="60.1710" lon="24.9420" version="1"/>
  <node id="6" lat="60.1710" lon="24.9425" version="1"/>
  <node id="7" lat="60.1712" lon="24.9422" version="1"/>
  <way id="10" version="1"><nd ref="1"/><nd ref="2"/><nd ref="3"/><nd ref="4"/><nd ref="1"/>
    <tag k="building" v="yes"/><tag k="height" v="18"/></way>
  <way id="11" version="1"><nd ref="5"/><nd ref="6"/><nd ref="7"/><nd ref="5"/>
    <tag k="building" v="yes"/><tag k="building:levels" v="2"/></way>
  <way id="12" version="1"><nd ref="1"/><nd ref="5"/><tag k="highway" v="residential"/></way>
</osm>
"""


def test_from_osm(tmp_path):
    pytest.importorskip("osmium")
    p = tmp_path / "tiny.osm"
    p.write_text(OSM_XML)
    s = Scenario.from_osm(p, seed=1)
    assert len(s) == 2 and sorted(s.buildings[:, 4].tolist()) == [6.0, 18.0]
    assert s.name == "tiny"
    only = Scenario.from_osm(str(p), bbox=(24.939, 60.169, 24.941, 60.1705), start=(-30, -30, 0), target=(30, 30, 5))
    assert len(only) == 1
    out = tmp_path / "city.toml"
    from drone_buildings.cli import main

    assert main(["import", str(p), "--out", str(out), "--seed", "1"]) == 0
    assert Scenario.from_toml(out) == s


SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
coord = st.floats(-50, 150) | st.floats(allow_nan=True, allow_infinity=True)


@SETTINGS
@given(
    st.lists(st.lists(st.tuples(coord, coord), max_size=12), max_size=4),
    st.floats(-5, 50) | st.floats(),
    st.floats(-5, 50),
)
def test_polygon_toml_any_footprints(footprints, height, base):
    body = (
        "".join(
            f"[[building]]\nfootprint = {json.dumps([list(p) for p in fp])}\nheight = {json.dumps(height)}\nbase = {json.dumps(base)}\n"
            for fp in footprints
        )
        .replace("NaN", "nan")
        .replace("Infinity", "inf")
    )
    text = (
        "bounds = { min = [-100, -100, 0], max = [300, 300, 12] }\nstart = [-90, -90, 0]\ntarget = [290, 290, 5]\n"
        + body
    )
    try:
        s = Scenario.from_toml(text)
    except db.ScenarioError:
        return
    assert Scenario.from_toml(s.to_toml()) == s
    for f in s.footprints:
        assert Polygon(f).is_valid and Polygon(f).exterior.is_ccw


json_value = st.recursive(
    st.none() | st.booleans() | st.floats() | st.integers(-1000, 1000) | st.text(max_size=5),
    lambda kids: (
        st.lists(kids, max_size=4)
        | st.dictionaries(
            st.sampled_from(["type", "features", "geometry", "coordinates", "properties", "height"]), kids, max_size=4
        )
    ),
    max_leaves=30,
)


@SETTINGS
@given(json_value)
def test_geojson_any_document(doc):
    try:
        Scenario.from_geojson(
            {"type": "FeatureCollection", "features": [doc]} if isinstance(doc, dict) else {"x": doc}, seed=0
        )
    except (db.ScenarioError, db.ConfigError):
        pass
