"""The benchmark (docs/benchmark.md): its splits are fixed and versioned, no test map or tile is
in training or validation, the tiles are cut as documented, SPL is Anderson et al.'s, a run is
resumable and gives the same table bit for bit, and bad input is refused before any record."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from drone_buildings import ConfigError, Scenario, benchmark
from drone_buildings.benchmark import protocol as sp
from drone_buildings.benchmark import tiles
from drone_buildings.cli import main as cli_main
from drone_buildings.config import named_tiles
from drone_buildings.evaluate.records import RESULTS_JSONL

ROOT = Path(__file__).resolve().parent.parent


def test_versions_and_split_names():
    assert benchmark.VERSION in benchmark.VERSIONS
    names = list(benchmark.splits())
    assert names[:2] == ["train", "validation"]
    assert benchmark.test_split_names() == [
        "test-seeds",
        "test-turned",
        "test-polygons",
        "test-tiles",
        "test-cases",
        "test-realism",
    ]
    for s in benchmark.splits().values():
        assert s.differs and s.role in ("train", "validation", "test")
    with pytest.raises(ConfigError, match=r"unknown benchmark version 'v0'; allowed: v1"):
        benchmark.splits("v0")
    with pytest.raises(ConfigError, match=r"unknown split 'test-moon'.*allowed: train, validation, test-seeds"):
        benchmark.get_split("test-moon")
    with pytest.raises(ConfigError, match="train split is drawn per episode"):
        benchmark.get_split("train").items()


def test_no_test_seed_is_trained_or_validated():
    train, val = sp.TRAIN_CITY_SEEDS, sp.VALIDATION_CITY_SEEDS
    for s in benchmark.splits().values():
        if s.role == "test" and s.city_seeds:
            assert not set(s.city_seeds) & set(val)
            assert s.city_seeds.stop <= train.start or s.city_seeds.start >= train.stop
    assert val.stop <= train.start or val.start >= train.stop
    # the recipe's batch seeds: each of its 16 envs resets from 1,000,000 + 1000 * seed + i on
    assert train.start <= 1_000_000 and 1_000_000 + 1000 * 100 < train.stop


def _keys(s: Scenario) -> set[bytes]:
    return {np.round(f, 9).tobytes() for f in s.footprints}


def test_no_test_tile_or_map_appears_in_training_or_validation():
    train, val = benchmark.get_split("train"), benchmark.get_split("validation")
    test_tiles = benchmark.get_split("test-tiles").tiles
    assert test_tiles and train.tiles and val.tiles
    assert not set(test_tiles) & (set(train.tiles) | set(val.tiles)) and not set(train.tiles) & set(val.tiles)
    bld = lambda ts: {k for (r, c) in ts for k in tiles.tile_buildings("helsinki", r, c)}  # noqa: E731
    assert not bld(test_tiles) & (bld(train.tiles) | bld(val.tiles))
    assert not bld(train.tiles) & bld(val.tiles)
    # by content: no test tile's footprint is a footprint of a training or validation tile
    seen: set[bytes] = set()
    for r, c in train.tiles + val.tiles:
        seen |= _keys(benchmark.tile(r, c))
    for r, c in test_tiles:
        assert not _keys(benchmark.tile(r, c)) & seen, (r, c)
    # the test-tiles split lies east of every training and validation building (split by area)
    x_train = max(float(f[:, 0].max()) for (r, c) in train.tiles + val.tiles for f in benchmark.tile(r, c).footprints)
    x_test = min(float(f[:, 0].min()) for (r, c) in test_tiles for f in benchmark.tile(r, c).footprints)
    assert x_test > x_train
    # the paper city is in no training entry (it is a test split)
    paper = _keys(Scenario.builtin("case1"))
    test_keys = {k for t in test_tiles for k in _keys(benchmark.tile(*t))}
    entries = benchmark.train_env_kwargs(16)["scenario"]
    assert entries.count("random") == 12
    for entry in entries:
        if entry != "random":  # a training tile, by name
            s = named_tiles(entry)
            assert isinstance(s, Scenario) and not _keys(s) & paper and not _keys(s) & test_keys
            assert tuple(int(x) for x in entry.split("/")[1][1:].split("c")) in train.tiles


def test_a_pooled_train_batch_flies_every_training_tile():
    from drone_buildings.sb3 import make_vec_env

    train = benchmark.get_split("train")
    assert benchmark.train_env_kwargs(16, pool=False) == benchmark.train_env_kwargs(16)
    kw = benchmark.train_env_kwargs(16, pool=True)
    scen = kw["scenario"]
    assert len(scen) == 16 and scen[:12] == ["random"] * 12
    names = {f"helsinki/r{r}c{c}/{train.pairs.start + j}" for j, (r, c) in enumerate(train.tiles)}
    assert all(isinstance(e, list) and set(e) == names and len(e) == len(train.tiles) for e in scen[12:])
    with pytest.raises(ConfigError, match="pool"):
        benchmark.train_env_kwargs(16, pool="yes")
    venv = make_vec_env(16, **kw)
    flown: set[str] = set()
    for k in range(40):
        venv.seed(1_000_000 + 16 * k)
        venv.reset()
        scenarios = venv.get_attr("scenario")
        assert not {s.name for s in scenarios[:12]} & names  # the city envs fly cities
        flown |= {s.name for s in scenarios[12:]}
    assert flown == names
    venv.close()


def test_tiles_are_cut_as_documented():
    g = benchmark.grid()
    assert g["tile_m"] == 250.0 and g["rows"] == 7 and g["cols"] == 5
    usable = benchmark.usable_tiles()
    assert len(usable) >= 15
    all_idx = [
        k
        for (r, c) in [(r, c) for r in range(g["rows"]) for c in range(g["cols"])]
        for k in tiles.tile_buildings("helsinki", r, c)
    ]
    assert len(all_idx) == len(set(all_idx))  # no building in two tiles
    town = benchmark.town()
    for r, c in usable[:6]:
        s = benchmark.tile(r, c, 3)
        ax, ay = g["x0"] + c * 250.0, g["y0"] + r * 250.0
        assert np.allclose(s.bounds, [ax, ay, 0.0, ax + 250.0, ay + 250.0, town.bounds[5]])
        assert len(s) == len(tiles.tile_buildings("helsinki", r, c)) >= tiles.MIN_TILE_BUILDINGS
        for f in s.footprints:
            assert (
                (f[:, 0] >= ax).all()
                and (f[:, 0] < ax + 250).all()
                and (f[:, 1] >= ay).all()
                and (f[:, 1] < ay + 250).all()
            )
        assert s.start[2] == 0.0 and s.target[2] == s.cruise_altitude
        # the pick: at least half the buildings' box diagonal apart and connected under 2 m
        assert math.isfinite(s.optimal_length(2.0)) and s.optimal_length(2.0) >= s.straight_line - 1e-9
        assert s == benchmark.tile(r, c, 3) and s != benchmark.tile(r, c, 4)
        assert s.name == f"helsinki/r{r}c{c}/3"


def test_bad_tiles_are_refused():
    with pytest.raises(
        ConfigError, match=r"tile \(7, 0\) is outside the helsinki extract; allowed: rows 0\.\.6, columns 0\.\.4"
    ):
        benchmark.tile(7, 0)
    with pytest.raises(ConfigError, match="outside"):
        benchmark.tile(0, -1)
    empty = next((r, c) for r in range(7) for c in range(5) if len(tiles.tile_buildings("helsinki", r, c)) < 8)
    with pytest.raises(ConfigError, match=r"tiles with at least 8 are used"):
        benchmark.tile(*empty)
    with pytest.raises(ConfigError, match="unknown town"):
        benchmark.town("atlantis")


def test_spl_is_anderson_et_al():
    recs = [
        dict(success=True, optimal_length_m=100.0, flown_length_m=125.0),
        dict(success=True, optimal_length_m=100.0, flown_length_m=90.0),  # shorter than l: counts as 1
        dict(success=False, optimal_length_m=100.0, flown_length_m=50.0),
        dict(success=True, optimal_length_m=None, flown_length_m=10.0),
    ]
    assert benchmark.spl(recs) == pytest.approx((0.8 + 1.0 + 0.0 + 0.0) / 4)
    assert math.isnan(benchmark.spl([]))


def test_split_items_have_their_seeds():
    cases = benchmark.get_split("test-cases").items()
    assert [it.name for it in cases] == [
        "paper-city/case1",
        "paper-city/case1@reversed",
        "paper-city/case2",
        "paper-city/case2@reversed",
    ]
    assert all(it.episodes == 10 and it.seed == 0 for it in cases)
    rev = cases[1].scenario
    assert np.allclose(rev.start[:2], Scenario.builtin("case1").target[:2]) and rev.start[2] == 0.0
    assert rev.optimal_length(2.0) == pytest.approx(Scenario.builtin("case1").optimal_length(2.0), abs=1e-6)
    seeds = benchmark.get_split("test-seeds").items(limit=3)
    turned = benchmark.get_split("test-turned").items(limit=3)
    for a, b in zip(seeds, turned):
        assert a.seed == b.seed and b.name.startswith(a.name + "@turn")
        assert b.scenario.optimal_length(2.0) == pytest.approx(a.scenario.optimal_length(2.0), abs=1e-6)
    tiles_ = benchmark.get_split("test-tiles").items(limit=1)
    assert [it.seed for it in tiles_] == list(range(10)) and all(it.episodes == 1 for it in tiles_)


POLICIES = ["random", "planner-pid:visibility:speed=5"]


def test_a_run_is_resumable_and_the_same_seeds_give_the_same_table(tmp_path):
    run = lambda out, splits: benchmark.run(POLICIES, splits=splits, out=out, workers=1, progress=False, limit=1)  # noqa: E731
    a = run(tmp_path / "a", "test-cases,test-tiles")
    assert set(a) == {"test-cases", "test-tiles"}
    assert len(a["test-cases"]) == 2 * 2 * 10 and len(a["test-tiles"]) == 2 * 10
    md = benchmark.table_markdown(benchmark.table(a))
    path = tmp_path / "a" / "v1" / "test-cases" / RESULTS_JSONL
    n = len(path.read_text().splitlines())
    again = run(tmp_path / "a", "test-cases,test-tiles")  # resumed: nothing new flown
    assert len(path.read_text().splitlines()) == n
    assert benchmark.table_markdown(benchmark.table(again)) == md
    b = run(tmp_path / "b", "test-cases")  # another folder, the same seeds: the same rows, bit for bit
    rows_b = benchmark.table_markdown(benchmark.table(b))
    assert rows_b.splitlines()[2:] == [x for x in md.splitlines()[2:] if x.startswith("| test-cases")]
    rows = {(r["split"], r["policy"]): r for r in benchmark.table(a)}
    for split in ("test-cases", "test-tiles"):
        base = rows[(split, POLICIES[1])]
        assert base["success"] == 1.0 and 0.85 < base["spl"] < 1.0 and base["contacts"] == {}, base
        assert rows[(split, "random")]["success"] == 0.0 and rows[(split, "random")]["spl"] == 0.0
    # every record flew under the split's rules, over the policy's own env arguments
    for r in a["test-cases"]:
        kw = json.loads(r["env_kwargs"])
        assert kw["randomize"] == sp.CASE_SPREAD and kw["stall_s"] is None
    cmp = benchmark.comparison_markdown(benchmark.table(a), agent="random", baselines=[POLICIES[1]])
    assert "100 points of success" in cmp


def test_bad_input_writes_no_record(tmp_path):
    with pytest.raises(ConfigError, match="unknown split"):
        benchmark.run(["hover"], splits="test-nowhere", out=tmp_path / "x")
    with pytest.raises(ConfigError, match="train split is not flown"):
        benchmark.run(["hover"], splits="train", out=tmp_path / "x")
    with pytest.raises(ConfigError, match="unknown benchmark version"):
        benchmark.run(["hover"], version="v9", out=tmp_path / "x")
    assert not (tmp_path / "x").exists()


@pytest.mark.sb3
def test_a_policy_whose_spaces_do_not_match_is_refused_before_any_record(tmp_path):
    pytest.importorskip("stable_baselines3")
    model = tmp_path / "model.zip"  # the shipped agent without its sidecar: the env's default spaces
    shutil.copy(ROOT / "docs" / "eval" / "learned" / "model.zip", model)
    with pytest.raises(ConfigError, match="does not match the env"):
        benchmark.run([f"sb3:ppo:{model}"], splits="test-cases", out=tmp_path / "out", limit=1, progress=False)
    assert not list((tmp_path / "out").rglob(RESULTS_JSONL))


def test_the_command_lists_and_flies(tmp_path, capsys):
    assert cli_main(["benchmark", "--list"]) == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert [x["name"] for x in lines][:3] == ["train", "validation", "test-seeds"]
    out = tmp_path / "bm"
    assert (
        cli_main(
            [
                "benchmark",
                "--policy",
                "random",
                "--splits",
                "test-cases",
                "--limit",
                "1",
                "--out",
                str(out),
                "--workers",
                "1",
                "--no-progress",
            ]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "| test-cases | `random` | 20 | 0% (0-16%) | 0.000 |" in text
    assert (out / "v1" / "benchmark.md").read_text() in text
    assert cli_main(["benchmark", "--policy", "random", "--splits", "test-x", "--out", str(out)]) == 2
    assert "unknown split 'test-x'" in capsys.readouterr().err
