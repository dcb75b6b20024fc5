"""The repository's architecture as docs/architecture.md states it, checked on the sources.

(a) the layer order model < world < env < baseline < python: no top-level module of the
    crate uses one above it (``error`` is used by all);
(b) the module-graph picture in docs/architecture.md is the one docs/module_graph.py prints
    for the sources as they are;
(c) the repository explains itself: no file cites documents kept outside it or tracker
    threads by number.

Needs neither the compiled module nor cargo: the sources are read as text. While the crate
still has its old ``src/control`` module (the refactor into model / world / env / baseline /
python has not landed), the three tests are expected to fail and are marked ``xfail``
(not strict); once ``src/control`` is gone they run for real.
"""

from __future__ import annotations

import importlib.util
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SRC = ROOT / "src"


def _load_module_graph():
    path = ROOT / "docs" / "module_graph.py"
    spec = importlib.util.spec_from_file_location("module_graph", path)
    assert spec is not None and spec.loader is not None, f"cannot load {path}"
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("module_graph", module)
    spec.loader.exec_module(module)
    return module


mg = _load_module_graph()


def test_layer_order() -> None:
    refs = mg.collect_references(SRC, ROOT)
    assert refs, "no references between top-level modules found: is src/ there?"
    bad = mg.layer_violations(refs)
    order = " < ".join((mg.BOTTOM,) + mg.LAYERS)
    outside = sorted({m for m in mg.top_level_modules(SRC) if m not in mg.LAYERS and m != mg.BOTTOM})
    note = f" (modules outside the order, placed just below {mg.LAYERS[-1]}: {', '.join(outside)})" if outside else ""
    assert not bad, f"{len(bad)} reference(s) against the layer order {order}{note}:\n" + "\n".join(
        "  " + r.describe() for r in bad
    )


def test_layer_rule_itself() -> None:
    """The rule the test above applies, on made-up references (runs in every layout)."""
    R = mg.Reference
    ok = [
        R("world", "model", "f", 1, "p", "t"),
        R("python", "baseline", "f", 2, "p", "t"),
        R("model", "error", "f", 3, "p", "t"),
        R("python", "other", "f", 4, "p", "t"),
        R("other", "env", "f", 5, "p", "t"),
    ]
    assert mg.layer_violations(ok) == []
    bad = [
        R("model", "world", "f", 1, "p", "t"),
        R("env", "baseline", "f", 2, "p", "t"),
        R("baseline", "python", "f", 3, "p", "t"),
        R("error", "model", "f", 4, "p", "t"),
        R("env", "other", "f", 5, "p", "t"),
    ]
    assert mg.layer_violations(bad) == bad


def test_picture_is_current() -> None:
    doc = ROOT / "docs" / "architecture.md"
    have = mg.picture_in_doc(doc)
    want = mg.picture(SRC).strip()
    assert have == want, (
        "the module graph in docs/architecture.md is not the sources' current one; "
        "run `python3 docs/module_graph.py --update`.\n--- in the doc:\n" + have + "\n--- now:\n" + want
    )


# What a file of the repository must not cite. Written so that this file does not match itself.
FORBIDDEN = [
    re.compile(r"DESIGN\.md"),
    re.compile(r"STYLE\.md"),
    re.compile(r"paper\.md"),
    re.compile(r"shared[/]"),
    re.compile(r"(?:issue|Issue) \d+"),
]
SCANNED_DIRS = ["src", "python", "tests", "examples", "benches", "fuzz/fuzz_targets"]
TEXT_SUFFIXES = {".rs", ".py", ".pyi", ".md", ".toml", ".txt", ".cfg", ".ini", ".typed"}


def _scanned_files() -> list[Path]:
    files: list[Path] = []
    for d in SCANNED_DIRS:
        files += [p for p in (ROOT / d).rglob("*") if p.is_file() and p.suffix in TEXT_SUFFIXES]
    files += [p for p in (ROOT / "docs").rglob("*") if p.is_file() and p.suffix in (".md", ".py")]
    files.append(ROOT / "README.md")
    return sorted({p for p in files if "__pycache__" not in p.parts and p.exists()})


def citation_hits() -> list[str]:
    """Every line that cites an outside document or a tracker thread, as ``file:line: text``."""
    hits = []
    for path in _scanned_files():
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        for n, line in enumerate(text.splitlines(), 1):
            found = [m.group(0) for rx in FORBIDDEN for m in rx.finditer(line)]
            if found:
                hits.append(f"{path.relative_to(ROOT).as_posix()}:{n}: [{', '.join(found)}] {line.strip()}")
    return hits


def test_scan_covers_the_repository() -> None:
    files = {p.relative_to(ROOT).as_posix() for p in _scanned_files()}
    for expected in (
        "README.md",
        "docs/model.md",
        "docs/architecture.md",
        "docs/module_graph.py",
        "tests/test_architecture.py",
        "src/lib.rs",
    ):
        assert expected in files, expected
    assert not any(rx.search(Path(__file__).read_text(encoding="utf-8")) for rx in FORBIDDEN), (
        "this test file must not match its own patterns"
    )


def test_no_outside_citations() -> None:
    hits = citation_hits()
    assert not hits, (
        f"{len(hits)} line(s) cite a document outside the repository or a tracker thread by "
        "number; say it in the repository's own words or point to docs/:\n" + "\n".join("  " + h for h in hits)
    )
