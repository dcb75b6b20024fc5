"""The tables of figures the docs generate from committed results files (docs/tables.py) are
what those files give: each block between its ``<!-- NAME:begin/end -->`` markers in README.md,
docs/evaluation.md, docs/benchmark.md and docs/learning.md is the one its renderer makes from
docs/eval/. When a test here fails, ``python docs/tables.py --update`` rewrites the blocks (after
a new run has been committed), or the hand edit of a figure is undone."""

from __future__ import annotations

import importlib.util
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _load_tables():
    path = ROOT / "docs" / "tables.py"
    spec = importlib.util.spec_from_file_location("docs_tables", path)
    assert spec is not None and spec.loader is not None, f"cannot load {path}"
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


tables = _load_tables()


@pytest.mark.parametrize("block", tables.BLOCKS, ids=[b.where for b in tables.BLOCKS])
def test_each_table_is_its_files(block):
    for src in block.sources:
        assert src.exists(), f"{block.where}: {src.relative_to(ROOT)} is missing"
        # an empty source would render an empty table, which an emptied block would match
        assert any(src.iterdir()) if src.is_dir() else src.stat().st_size > 0, f"{src.relative_to(ROOT)} is empty"
    have = tables.in_doc(block)
    assert have is not None, f"{block.where}: no block between the markers"
    assert have == block.render(), f"{block.where} differs from its files: run python docs/tables.py --update"


@pytest.mark.parametrize("block", tables.BLOCKS, ids=[b.where for b in tables.BLOCKS])
def test_a_figure_changed_by_hand_is_caught_and_update_restores_it(block, tmp_path):
    """The check on a copy of the doc with the block's first digit changed: the block no longer
    matches its files, and ``update`` writes their figures back, leaving the rest as it was."""
    text = block.path.read_text(encoding="utf-8")
    m = tables.block_re(block.name).search(text)
    assert m, f"{block.where}: no block between the markers"
    digit = re.search(r"\d", m.group(2))
    assert digit, f"{block.where} holds no figure"
    at = m.start(2) + digit.start()
    doc = tmp_path / block.path.name
    doc.write_text(text[:at] + str((int(text[at]) + 1) % 10) + text[at + 1 :], encoding="utf-8")
    copy = block._replace(path=doc)
    assert tables.in_doc(copy) != copy.render()
    assert tables.update(copy)
    assert doc.read_text(encoding="utf-8") == text


def test_update_refuses_a_file_without_the_markers(tmp_path):
    block = tables.BLOCKS[0]
    doc = tmp_path / "plain.md"
    doc.write_text("# no table here\n", encoding="utf-8")
    assert not tables.update(block._replace(path=doc))
    assert doc.read_text(encoding="utf-8") == "# no table here\n"


def test_the_transcribed_runs_agree_with_themselves():
    """The early runs were transcribed by hand into docs/eval/history/runs.json: each row's rate
    is its steps over its wall time (both rounded when they were printed), so a slip in a
    figure shows."""
    doc = json.loads(tables.HISTORY.read_text(encoding="utf-8"))
    checked = 0
    for r in doc["runs"]:
        if all(isinstance(r[k], int) for k in ("steps", "wall_s", "steps_per_s")):
            assert r["steps"] / r["wall_s"] == pytest.approx(r["steps_per_s"], rel=0.005), r["run"]
            checked += 1
    assert checked >= 10


def test_the_conditions_table_flies_the_shipped_agent():
    """Every line of docs/eval/learned/conditions.jsonl is the shipped model on the held-out
    families (100 cities, 10 seeds of each case), and its no-change row is the harness's."""
    lines = [json.loads(x) for x in tables.CONDITIONS.read_text(encoding="utf-8").splitlines()]
    assert lines and all(c["model"] == "docs/eval/learned/model.zip" for c in lines)
    assert all(c["cities"] == 100 and c["case_seeds"] == 10 for c in lines)
    base = next(c for c in lines if c["env_kwargs"] == {})
    records = [r for r in tables.read_records(tables.LEARNED_RESULTS) if r["policy"] == tables.AGENT]
    for fam, key in (("random", "random"), ("case1", "case1"), ("case2", "case2")):
        ok = [r["success"] for r in records if r["family"] == fam]
        assert base["result"][key]["success"] == pytest.approx(sum(ok) / len(ok)), fam
