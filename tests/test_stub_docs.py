"""Every public item of the type stub ``_core.pyi`` has a docstring, and it is the compiled module's.

The public items are the stub's classes, their public methods and properties and its module
functions (constants and dunders are not checked). The docstrings are written from the
compiled ``__doc__``s, which pyo3 takes from the ``///`` doc comments in ``src/python/``, by
``python3 scripts/stub_docs.py --update``; this test runs that script's check.
"""

from __future__ import annotations

import ast
import importlib.util
import sys
import textwrap
from pathlib import Path
from types import SimpleNamespace

import drone_buildings._core as core

ROOT = Path(__file__).resolve().parent.parent
STUB = ROOT / "python" / "drone_buildings" / "_core.pyi"


def _load_script():
    path = ROOT / "scripts" / "stub_docs.py"
    spec = importlib.util.spec_from_file_location("stub_docs", path)
    assert spec is not None and spec.loader is not None, f"cannot load {path}"
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("stub_docs", module)
    spec.loader.exec_module(module)
    return module


sd = _load_script()


def test_every_public_item_has_the_compiled_docstring() -> None:
    diffs = sd.differences(STUB.read_text(encoding="utf-8"), core)
    assert not diffs, (
        f"{len(diffs)} public item(s) of _core.pyi lack a docstring or differ from the compiled module "
        f"({core.__file__}); add a /// doc comment in src/python/ where the module has none, rebuild, and run "
        "`python3 scripts/stub_docs.py --update`:\n" + "\n".join("  " + d for d in diffs)
    )


def test_the_checked_items_are_the_public_ones() -> None:
    names = {i.qualname for i in sd.stub_items(ast.parse(STUB.read_text(encoding="utf-8")))}
    # classes (exceptions too), static methods, methods, properties and module functions
    for expected in (
        "ScenarioError",
        "Scenario",
        "Scenario.builtin",
        "Scenario.turned",
        "Scenario.name",
        "CoreEnv.step",
        "CoreEnv.steps",
        "CoreVecEnv.from_snapshot",
        "plan_path",
    ):
        assert expected in names, expected
    # neither private helpers, dunders nor constants
    assert not any(part.startswith("_") for n in names for part in n.split(".")), sorted(names)
    assert "PLANNER_NAMES" not in names
    assert len(names) > 150


FAKE_STUB = '''\
"""A stub."""

import os

X: int

class A:
    """Old."""

    def __new__(cls) -> A: ...
    @property
    def size(self) -> int: ...
    @staticmethod
    def make(
        n: int,
    ) -> A: ...
    def done(self) -> None:
        """Already."""

class B:
    def f(self) -> int: ...

class C:
    @property
    def p(self) -> int:
        """P."""

def g() -> int: ...
def h() -> str: ...
'''


def _fake_module() -> SimpleNamespace:
    def doc(text: str) -> SimpleNamespace:
        return SimpleNamespace(__doc__=text)

    a = SimpleNamespace(
        __doc__="New class doc.\n\nSecond paragraph, ``x``.",
        size=doc("Size, m."),
        make=doc('A made "A"'),
        done=doc("Already."),
    )
    b = SimpleNamespace(__doc__="B's doc \\ with a backslash.", f=doc("    Indented\n    on two lines."))
    c = SimpleNamespace(__doc__="C.", p=doc("P."))
    return SimpleNamespace(A=a, B=b, C=c, g=doc("G."), h=doc(None))


def test_update_writes_only_docstrings_and_then_checks_clean() -> None:
    module = _fake_module()
    before = sd.differences(FAKE_STUB, module)
    assert "A: the stub's docstring differs from the compiled one" in before
    assert "A.size: no docstring in the stub" in before
    assert "h: the compiled item has no doc (write a /// doc comment in src/python/)" in before
    assert not any(d.startswith("A.done") or "__new__" in d for d in before)

    new, skipped = sd.updated(FAKE_STUB, module)
    assert skipped == ["h: the compiled item has no doc"]
    assert sd.differences(new, module) == ["h: the compiled item has no doc (write a /// doc comment in src/python/)"]
    assert new == textwrap.dedent('''\
        """A stub."""

        import os

        X: int

        class A:
            """New class doc.

            Second paragraph, ``x``."""

            def __new__(cls) -> A: ...
            @property
            def size(self) -> int:
                """Size, m."""
            @staticmethod
            def make(
                n: int,
            ) -> A:
                """A made "A\\""""
            def done(self) -> None:
                """Already."""

        class B:
            """B's doc \\\\ with a backslash."""

            def f(self) -> int:
                """Indented
                on two lines."""

        class C:
            """C."""

            @property
            def p(self) -> int:
                """P."""

        def g() -> int:
            """G."""

        def h() -> str: ...
        ''')
    # an updated stub updates to itself
    assert sd.updated(new, module)[0] == new
