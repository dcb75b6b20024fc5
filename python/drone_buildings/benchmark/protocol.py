"""The benchmark's splits, versioned: their maps, reset seeds and env arguments, fixed here
(docs/benchmark.md).

``train`` and ``validation`` are what an agent may learn and select on; every ``test-*`` split
differs from ``train`` in one stated way (``Split.differs``). A version, once published, never
changes: a change to any split is a new version.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from drone_buildings._core import ConfigError, Scenario
from drone_buildings.benchmark import tiles as _tiles
from drone_buildings.evaluate.scenarios import ScenarioItem

#: The benchmark versions this package knows; ``VERSION`` is the newest.
VERSIONS = ("v1",)
VERSION = VERSIONS[-1]

#: The procedural cities of ``train`` (``Scenario.random`` / the env's ``city`` keywords): the
#: whole city turned by an angle drawn from its seed in [-180, 180] degrees (so start and target
#: lie in any direction), and half of the buildings polygons (rotated blocks, L, T and U shapes,
#: courtyards, rows of small houses).
TRAIN_CITY: Mapping[str, float] = MappingProxyType({"turn": 180.0, "shapes": 0.5})
#: ``test-polygons``: the same generator with every building a polygon.
POLYGON_CITY: Mapping[str, float] = MappingProxyType({"turn": 180.0, "shapes": 1.0})
#: Reset seeds of the training cities: ``[start, stop)``.
TRAIN_CITY_SEEDS = range(1_000_000, 5_000_000)
#: Validation cities.
VALIDATION_CITY_SEEDS = range(5_000_000, 5_000_200)
#: Test cities (never drawn by ``train`` nor ``validation``).
TEST_CITY_SEEDS = range(0, 100)

#: Real-map tiles of central Helsinki (``benchmark.tiles``), split by area: the eastern column
#: of tiles is the test set, the two northern rows of the rest validation, the others training.
TEST_TILE_COLUMNS = (3, 4)
VALIDATION_TILE_ROWS = (5, 6)
#: Missions per tile (reset seed = mission number).
TRAIN_TILE_PAIRS = range(0, 1000)
VALIDATION_TILE_PAIRS = range(1000, 1005)
TEST_TILE_PAIRS = range(0, 10)

#: The full sensor noise of docs/robustness.md, with the lidar's noise and dropout.
FULL_NOISE: Mapping[str, float] = MappingProxyType(
    {"position": 0.5, "velocity": 0.2, "attitude": 0.02, "rates": 0.05, "lidar": 0.03, "lidar_dropout": 0.05}
)
#: ``test-realism``: a 3 m/s wind from a direction drawn per episode with 1.5 m/s gusts, the full
#: sensor noise, a 50 ms rotor lag and a 10% spread of every drone parameter.
REALISM: Mapping[str, Any] = MappingProxyType(
    {"wind": {"speed": 3.0, "gust": 1.5}, "obs_noise": dict(FULL_NOISE), "motor_tau": 0.05, "randomize": 0.1}
)
#: The realism ``train`` draws per episode (each value uniformly in its range): what the recipe
#: trains under, covering ``REALISM``.
TRAIN_REALISM: Mapping[str, Any] = MappingProxyType(
    {
        "wind": {"speed": (0.0, 4.0), "gust": (0.0, 2.0)},
        "obs_noise": {k: (0.0, 1.2 * v) for k, v in FULL_NOISE.items()},
        "motor_tau": (0.0, 0.06),
        "randomize": 0.1,
    }
)
#: The task's rules in every split, over a policy's own env arguments: a ground start, the
#: scenario's target, a 1 m success radius, the env's time limit, no stall limit (a trained
#: agent's sidecar may stop its training episodes on a stall; the benchmark does not) and no
#: realism unless the split sets it.
RULES: Mapping[str, Any] = MappingProxyType(
    {
        "start": "ground",
        "target_distance": None,
        "success_radius": 1.0,
        "stall_s": None,
        "max_episode_s": None,
        "wind": None,
        "drag": None,
        "randomize": None,
        "motor_tau": None,
        "obs_noise": None,
    }
)
#: The env arguments that are the world and the task, not the agent: a split sets them, a
#: policy's own env arguments (its sidecar) may not.
WORLD_ARGUMENTS = tuple(RULES) + ("scenario", "city")
#: The paper cases' episodes: each reset seed draws other drone parameters (as the harness's
#: docs/learning.md evaluation did), so each seed is another episode.
CASE_SPREAD = 0.05


@dataclasses.dataclass(frozen=True)
class Split:
    """One split: its maps and reset seeds, and the env arguments it fixes."""

    name: str
    role: str  # "train", "validation" or "test"
    differs: str  # the one way a test split differs from train; what the others are
    city: Mapping[str, float] | None = None  # Scenario.random keywords of its procedural cities
    city_seeds: range = range(0)  # one episode per city, reset with the city's seed
    turns: tuple[int, ...] = ()  # city k turned by turns[k % len(turns)] degrees
    tiles: tuple[tuple[int, int], ...] = ()  # real-map tiles (row, col) of Helsinki
    pairs: range = range(0)  # missions per tile, reset with the mission number
    cases: tuple[str, ...] = ()  # paper cases, each also reversed (start and target swapped)
    case_seeds: range = range(0)
    env_kwargs: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    def items(self, limit: int | None = None) -> list[ScenarioItem]:
        """The split's scenarios (at most ``limit`` of each kind: cities, tiles, cases), each
        with its first reset seed and episode count, in a fixed order."""
        if self.role == "train":
            raise ConfigError(
                "the train split is drawn per episode, not listed; train on it with "
                "drone_buildings.benchmark.train_env_kwargs() (examples/train_sb3.py does)"
            )
        out: list[ScenarioItem] = []
        cap = (lambda seq: seq) if limit is None else (lambda seq: list(seq)[:limit])
        for k in cap(self.city_seeds):
            s = Scenario.random(seed=k, **dict(self.city or {}))
            if self.turns:
                s = s.turned(self.turns[k % len(self.turns)])
            out.append(ScenarioItem(s.name, self.name, s, 1, seed=k))
        for r, c in cap(self.tiles):
            for p in self.pairs:
                s = _tiles.tile(r, c, p)
                out.append(ScenarioItem(s.name, self.name, s, 1, seed=p))
        for case in cap(self.cases):
            base = Scenario.builtin(case)
            for s in (base, base.reversed()):
                out.append(ScenarioItem(s.name, self.name, s, len(self.case_seeds), seed=self.case_seeds.start))
        return out

    def describe(self) -> dict[str, Any]:
        """What the split holds, as plain data (``drone-buildings benchmark --list``)."""
        return dict(
            name=self.name,
            role=self.role,
            differs=self.differs,
            city=dict(self.city or {}) or None,
            city_seeds=_span(self.city_seeds),
            turns=list(self.turns),
            tiles=[list(t) for t in self.tiles],
            pairs=_span(self.pairs),
            cases=list(self.cases),
            case_seeds=_span(self.case_seeds),
            env_kwargs=_plain(self.env_kwargs),
        )


def train_realism() -> dict[str, Any]:
    """``TRAIN_REALISM`` as plain ``gym.make`` arguments."""
    return _plain(TRAIN_REALISM)


def _span(r: range) -> list[int] | None:
    return [r.start, r.stop] if len(r) else None


def _plain(v: Any) -> Any:
    if isinstance(v, Mapping):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (tuple, list)):
        return [_plain(x) for x in v]
    return v


def _tile_sets() -> tuple[tuple[tuple[int, int], ...], ...]:
    usable = _tiles.usable_tiles("helsinki")
    test = tuple(t for t in usable if t[1] in TEST_TILE_COLUMNS)
    val = tuple(t for t in usable if t not in test and t[0] in VALIDATION_TILE_ROWS)
    train = tuple(t for t in usable if t not in test and t not in val)
    return train, val, test


def _v1() -> dict[str, Split]:
    train_tiles, val_tiles, test_tiles = _tile_sets()
    rules = dict(RULES)
    splits = [
        Split(
            "train",
            "train",
            "procedural cities turned any way with half their buildings polygons, Helsinki's "
            "training tiles, the realism drawn per episode",
            city=TRAIN_CITY,
            city_seeds=TRAIN_CITY_SEEDS,
            tiles=train_tiles,
            pairs=TRAIN_TILE_PAIRS,
            env_kwargs={**rules, **_plain(TRAIN_REALISM)},
        ),
        Split(
            "validation",
            "validation",
            "unseen cities of the training generator and Helsinki's validation tiles, for choosing a checkpoint",
            city=TRAIN_CITY,
            city_seeds=VALIDATION_CITY_SEEDS,
            tiles=val_tiles,
            pairs=VALIDATION_TILE_PAIRS,
            env_kwargs=rules,
        ),
        Split(
            "test-seeds",
            "test",
            "unseen seeds of the training generator",
            city=TRAIN_CITY,
            city_seeds=TEST_CITY_SEEDS,
            env_kwargs=rules,
        ),
        Split(
            "test-turned",
            "test",
            "the test-seeds cities turned by 90, 180 and 270 degrees",
            city=TRAIN_CITY,
            city_seeds=TEST_CITY_SEEDS,
            turns=(90, 180, 270),
            env_kwargs=rules,
        ),
        Split(
            "test-polygons",
            "test",
            "every building a polygon footprint (training: half)",
            city=POLYGON_CITY,
            city_seeds=TEST_CITY_SEEDS,
            env_kwargs=rules,
        ),
        Split(
            "test-tiles",
            "test",
            "a real town's tiles never trained on (Helsinki's eastern tiles)",
            tiles=test_tiles,
            pairs=TEST_TILE_PAIRS,
            env_kwargs=rules,
        ),
        Split(
            "test-cases",
            "test",
            "the paper city, never trained on, in both directions (start and target swapped)",
            cases=("case1", "case2"),
            case_seeds=range(0, 10),
            env_kwargs={**rules, "randomize": CASE_SPREAD},
        ),
        Split(
            "test-realism",
            "test",
            "the test-seeds cities in a 3 m/s wind with 1.5 m/s gusts, the full sensor "
            "noise, a 50 ms rotor lag and a 10% parameter spread",
            city=TRAIN_CITY,
            city_seeds=TEST_CITY_SEEDS,
            env_kwargs={**rules, **_plain(REALISM)},
        ),
    ]
    return {s.name: s for s in splits}


_BUILDERS = {"v1": _v1}
_CACHE: dict[str, dict[str, Split]] = {}


def splits(version: str = VERSION) -> dict[str, Split]:
    """Every split of ``version``, by name; ``ConfigError`` for an unknown version."""
    if version not in _BUILDERS:
        raise ConfigError(f"unknown benchmark version {version!r}; allowed: {', '.join(VERSIONS)}")
    if version not in _CACHE:
        _CACHE[version] = _BUILDERS[version]()
    return _CACHE[version]


def test_split_names(version: str = VERSION) -> list[str]:
    """The names of the test splits of ``version``, in order."""
    return [n for n, s in splits(version).items() if s.role == "test"]


def get_split(name: str, version: str = VERSION) -> Split:
    """The split ``name`` of ``version``; ``ConfigError`` naming the splits there are."""
    all_ = splits(version)
    if name not in all_:
        raise ConfigError(f"unknown split {name!r} in benchmark {version}; allowed: {', '.join(all_)}")
    return all_[name]


#: Of a training batch's envs, this share flies procedural cities; the others Helsinki's
#: training tiles.
TRAIN_CITY_SHARE = 0.75


def train_env_kwargs(n_envs: int, version: str = VERSION, pool: bool = False) -> dict[str, Any]:
    """The ``make_vec_env`` / ``gym.make_vec`` arguments of the train split for a batch of
    ``n_envs`` envs: ``scenario``, a list of ``n_envs`` entries (env ``i`` flies entry ``i``:
    ``TRAIN_CITY_SHARE`` of them ``"random"``, a new procedural city of the training generator
    from each reset seed; the rest Helsinki's training tiles in turn, tile ``j`` with its mission
    ``j``), ``city`` and the realism drawn per episode. A batch keeps each env on its entry, so a
    tile env keeps its map and start (the target moves with a ``target_distance`` curriculum).
    With ``pool=True`` each tile env's entry is instead one pool of every training tile (tile
    ``j`` with its mission ``j``), from which the env draws a tile at each reset, so that every
    training tile is flown whatever ``n_envs``; the city entries are the same.
    Reset the batch with a seed in ``TRAIN_CITY_SEEDS``, far enough below its end (the recipe
    seeds from 1,000,000)."""
    if not (isinstance(n_envs, int) and n_envs >= 1):
        raise ConfigError(f"n_envs = {n_envs!r} must be a positive integer")
    if not isinstance(pool, bool):
        raise ConfigError(f"pool = {pool!r}; allowed: True or False")
    s = get_split("train", version)
    cities = max(1, round(TRAIN_CITY_SHARE * n_envs))
    scen: list[Any] = ["random"] * cities

    def tile_name(j: int) -> str:
        r, c = s.tiles[j % len(s.tiles)]
        return f"helsinki/r{r}c{c}/{s.pairs.start + j}"  # a tile's name (gym.make resolves it)

    if pool:
        every_tile = [tile_name(j) for j in range(len(s.tiles))]
        scen += [list(every_tile) for _ in range(n_envs - cities)]
    else:
        scen += [tile_name(j) for j in range(n_envs - cities)]
    return dict(scenario=scen, city=dict(s.city or {}), **_plain(s.env_kwargs))
