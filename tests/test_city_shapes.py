"""Turned and reversed scenarios, and the cities' `turn` and `shapes` keys (docs/scenarios.md)."""

from __future__ import annotations

import hashlib
import math

import gymnasium as gym
import numpy as np
import pytest
from drone_buildings import ConfigError, Scenario, ScenarioError

# sha256 of Scenario.random(seed).to_toml() for seeds 0..20, recorded with the generator before
# `turn` and `shapes` existed (main at fa7487e)
BEFORE = {
    0: "2572f7fbea39f3f44c371ba9fb2251b79b8fd2e7130d5a782c34d9cf37e49e17",
    1: "f086626ab74966701a41c833f06010fd400580b300e255bc772120227aaa21b7",
    2: "ee2d03dace39c87a68c5a9d7d75939919395d0e0cd0f0bbb938be003c7915b64",
    3: "337e728433f9e96c1284192af6a235d81171d1508f65b45eb467d4fef6667096",
    4: "013452c50acf0b108542ece87c9b6cdcdb039e882bc8f746ce55f36786b292dc",
    5: "0acc482ca6ea40f35f7cb651a00384418b2711a0700d07c13640da7c55ccf20b",
    6: "e587d3a2b6aa21be62daf4c4b907961d128b60d830167a2d8b48c9af1051d167",
    7: "55fd117805e43c236c17e5a04ce136f3e842905161d59b2c631dea1b8f4d4afe",
    8: "4aaa08baf0dcf23cc57f8df2e42678ea39701c26a96954f81cb85849ff3f53b2",
    9: "f5a18b93802d94cb14e16b1155ce633057c7a6f75f4bf1b726636ed163cc0718",
    10: "baa32ea2af4532c65e87dcb6387b48c77fa58ee479a0f0b01d156dd361e9eb18",
    11: "92e6766eeb9fba4b628670eeb5ed12b065baf310d782201e5dfbba309e3389ce",
    12: "50e69d6c25450fb6303e3f02fc4006f716ebebc40559494c72d430657b557238",
    13: "d4e7b5b709f457ebfed3d734020c0e59622388b79736c7eeb713709cab16331c",
    14: "93394e51a6b9b02e21311865576b4ddae061405f2f5ab54c8964cc5516807c26",
    15: "2730f13f09b16de66b1e926ce4b59b460b772d6b8efd50b9c9b369ae2d747907",
    16: "0a5eec15bd9c2f8d93d5647f3514ae51fe19eae019528cdccbd1f5351a7e56ab",
    17: "6ffa3763b5c0297ff3f60b8ce9f204076fa738e9a716b1bf5caf93ef0fb7f913",
    18: "d10256e347091d8c719ed37a2ea10378dec2614a2cc95001ff67f6b42e142787",
    19: "5cd3388fe734e266944341e5362928ea96f21fc38cb90a44781754ccebdb288d",
    20: "a0504f2bb74965808f9d3c0c4cfbdc62e4054873885f5716a2a4ac054f3bbceb",
}


def test_default_cities_are_the_ones_before_turn_and_shapes():
    for seed, want in BEFORE.items():
        got = hashlib.sha256(Scenario.random(seed=seed).to_toml().encode()).hexdigest()
        assert got == want, seed
        assert Scenario.random(seed=seed, turn=0.0, shapes=0.0) == Scenario.random(seed=seed)
    assert len(BEFORE) == 21


def _segments_cross(a, b, c, d):
    def orient(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
    return (o1 * o2 < 0 and o3 * o4 < 0) or 0.0 in (o1, o2, o3, o4) and _touch(a, b, c, d)


def _touch(a, b, c, d):
    # collinear or end-point contact: the closed segments' boxes overlap and one end lies on the other
    def on(p, q, r):
        cross = (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
        return cross == 0 and min(p[0], q[0]) <= r[0] <= max(p[0], q[0]) and min(p[1], q[1]) <= r[1] <= max(p[1], q[1])

    return on(a, b, c) or on(a, b, d) or on(c, d, a) or on(c, d, b)


def _is_simple(v):
    n = len(v)
    for i in range(n):
        for j in range(i + 1, n):
            if j == i + 1 or (i == 0 and j == n - 1):
                continue
            if _segments_cross(v[i], v[(i + 1) % n], v[j], v[(j + 1) % n]):
                return False
    return True


def _kind(v):
    """The footprint kind from its geometry alone."""
    n = len(v)
    edges = [v[(i + 1) % n] - v[i] for i in range(n)]
    reflex = [edges[i - 1][0] * edges[i][1] - edges[i - 1][1] * edges[i][0] < 0 for i in range(n)]
    if n == 4:
        return "rotated"
    if n == 6 and sum(reflex) == 1:
        return "L"
    if n == 8 and sum(reflex) == 2:
        i, j = [k for k in range(n) if reflex[k]]
        return "U" if j - i in (1, n - 1) else "T"
    if n == 12 and sum(reflex) == 4:
        return "courtyard"
    return f"other {n}"


def _rows(s):
    """Boxes with a neighbour box 1.5-4 m away along one axis and overlapping on the other: houses
    of a row (blocks are at least a street, 8 m, apart)."""
    boxes = s.buildings[~s.is_polygon]
    n = 0
    for a in boxes:
        for b in boxes:
            gx, gy = b[0] - a[2], b[1] - a[3]
            overlap_y = min(a[3], b[3]) - max(a[1], b[1]) > 0
            overlap_x = min(a[2], b[2]) - max(a[0], b[0]) > 0
            n += (1.5 - 1e-9 <= gx <= 4 + 1e-9 and overlap_y) or (1.5 - 1e-9 <= gy <= 4 + 1e-9 and overlap_x)
    return n


def test_shapes_give_every_kind_inside_the_blocks_as_valid_polygons():
    kinds = {}
    rows = 0
    for seed in range(4):
        s = Scenario.random(seed=seed, shapes=1.0)
        assert s == Scenario.random(seed=seed, shapes=1.0)
        x0, y0, _, x1, y1, _ = s.bounds
        for v, poly in zip(s.footprints, s.is_polygon):
            assert np.all((v[:, 0] >= x0) & (v[:, 0] <= x1) & (v[:, 1] >= y0) & (v[:, 1] <= y1))
            if poly:
                area2 = float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))
                assert area2 > 0  # anticlockwise
                assert len({tuple(p) for p in v}) == len(v)  # no repeated vertex
                assert _is_simple(v)
                k = _kind(v)
                kinds[k] = kinds.get(k, 0) + 1
        rows += _rows(s)
        # start and target are street crossings: every footprint is in a block, at least half the
        # narrowest street (8 m) away
        assert s.clearance(np.array([s.start, s.target])).min() >= 4.0 - 1e-9
        assert s.optimal_length(2.0) >= s.straight_line - 1e-9
    assert set(kinds) == {"rotated", "L", "T", "U", "courtyard"}, kinds
    assert min(kinds.values()) >= 3 and rows >= 3, (kinds, rows)
    # a rotated rectangle is turned by up to 35 degrees
    for seed in range(2):
        for v in Scenario.random(seed=seed, shapes=1.0).footprints:
            if len(v) == 4 and not (v[0, 1] == v[1, 1]):
                e = v[1] - v[0]
                a = math.degrees(math.atan2(e[1], e[0]))
                assert min(abs(a - k * 90) for k in range(-2, 3)) <= 35 + 1e-9


def test_turn_180_points_the_start_to_target_line_anywhere():
    quadrants = set()
    for seed in range(64):
        s = Scenario.random(seed=seed, turn=180.0)
        d = s.target[:2] - s.start[:2]
        quadrants.add((bool(d[0] > 0), bool(d[1] > 0)))
        # the bounds: the bounding box of the 360 x 200 rectangle turned about (180, 100)
        w, h = s.bounds[3] - s.bounds[0], s.bounds[4] - s.bounds[1]
        assert s.bounds[0] + s.bounds[3] == pytest.approx(360.0) and s.bounds[1] + s.bounds[4] == pytest.approx(200.0)
        c, si = abs(math.cos(_turn_of(s))), abs(math.sin(_turn_of(s)))
        assert w == pytest.approx(360 * c + 200 * si) and h == pytest.approx(360 * si + 200 * c)
    assert quadrants == {(False, False), (False, True), (True, False), (True, True)}
    # 0 < turn < 180: the bearing stays within turn of due east (the cities' start is west)
    for seed in range(16):
        s = Scenario.random(seed=seed, turn=20.0)
        assert abs(_turn_of(s)) <= math.radians(20.0) + 1e-12


def _turn_of(s):
    """A city's turn, from its first building's first edge (a box's edge along +x before)."""
    e = s.footprints[0][1] - s.footprints[0][0]
    return math.atan2(e[1], e[0])


def test_turned_and_reversed_from_python():
    s = Scenario.builtin("case1")
    t = s
    for _ in range(4):
        t = t.turned(90)
    assert t == s and t.to_toml() == s.to_toml()
    q = s.turned(90)
    assert q.name == "paper-city/case1@turn90" and not q.is_polygon.any()
    np.testing.assert_array_equal(q.bounds, [80, -80, 0, 280, 280, 12])
    np.testing.assert_array_equal(q.start, [265, -70, 0])
    assert s.turned(0) == s and s.turned(360) == s
    assert abs(q.optimal_length(2.0) - s.optimal_length(2.0)) < 1e-9
    g = s.turned(30)
    assert g.name == "paper-city/case1@turn30" and g.is_polygon.all()
    assert g.optimal_length(2.0) == pytest.approx(s.optimal_length(2.0), rel=1e-6)
    assert g.straight_line == pytest.approx(s.straight_line, rel=1e-12)
    r = s.reversed()
    assert r.name == "paper-city/case1@reversed" and r.reversed() == s
    np.testing.assert_array_equal(r.start, [250, 150, 0])
    np.testing.assert_array_equal(r.target, [10, 15, 5])
    assert abs(r.optimal_length(2.0) - s.optimal_length(2.0)) < 1e-9
    low = Scenario(
        buildings=[(140, 140, 160, 160, 3)], start=(10, 10, 0), target=(150, 150, 5), bounds=(0, 0, 0, 200, 200, 12)
    )
    with pytest.raises(ScenarioError, match="custom@reversed: start"):
        low.reversed()
    with pytest.raises(ConfigError, match="finite"):
        s.turned(float("nan"))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"turn": -1.0}, r"turn = -1 must be in \[0, 180\]"),
        ({"turn": 180.5}, r"turn = 180.5 must be in \[0, 180\]"),
        ({"turn": float("nan")}, r"turn = NaN must be in \[0, 180\]"),
        ({"shapes": 1.5}, r"shapes = 1.5 must be a probability in \[0, 1\]"),
        ({"shapes": -0.1}, r"shapes = -0.1 must be a probability in \[0, 1\]"),
        ({"shapes": float("nan")}, r"shapes = NaN must be a probability in \[0, 1\]"),
    ],
)
def test_bad_turn_and_shapes_name_the_key_and_range(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        Scenario.random(seed=0, **kwargs)
    with pytest.raises(ConfigError, match=match.split(" =")[0]):
        gym.make("DroneBuildings-v0", scenario="random", city=kwargs)


def test_env_city_keys_reach_the_generator():
    env = gym.make("DroneBuildings-v0", scenario="random", city={"turn": 90.0, "shapes": 0.5})
    env.reset(seed=3)
    want = Scenario.random(seed=3, turn=90.0, shapes=0.5)
    assert env.unwrapped.scenario == want and want.is_polygon.any()


def test_turned_shaped_city_envs_survive_pickle():
    import pickle

    env = gym.make("DroneBuildings-v0", scenario="random", city={"turn": 45.0, "shapes": 0.7})
    env.reset(seed=11)
    back = pickle.loads(pickle.dumps(env))
    assert back.unwrapped.scenario == env.unwrapped.scenario
    # the parameters came back too: the next city is the same
    env.reset(seed=12)
    back.reset(seed=12)
    assert back.unwrapped.scenario == env.unwrapped.scenario == Scenario.random(seed=12, turn=45.0, shapes=0.7)
