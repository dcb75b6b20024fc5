"""The docstrings of the type stub ``python/drone_buildings/_core.pyi``, taken from the compiled module.

pyo3 turns the ``///`` doc comment of each ``#[pyclass]``, ``#[pymethods]`` item and
``#[pyfunction]`` in ``src/python/`` into the Python ``__doc__``; this script writes those
``__doc__``s into the stub as the docstrings of the matching classes, methods, properties and
functions, so that editors and ``help`` on the stub show the same text as the running module.

    python3 scripts/stub_docs.py            # check: exit 1 and list the differences
    python3 scripts/stub_docs.py --update   # rewrite the stub's docstrings from the module

Checked are the public items of the stub: its classes (the exceptions included), their public
methods and properties (names not starting with ``_``: dunders such as ``__new__`` are not
checked, since pyo3 does not give them the Rust docs) and the module's functions; constants
are not. Only the docstrings change: every other byte of the stub stays as it is. Run it
against a fresh build of the core (``maturin develop``, or a wheel's ``_core.abi3.so``) after
changing a doc comment; tests/test_stub_docs.py runs the check.
"""

from __future__ import annotations

import argparse
import ast
import importlib
import inspect
import sys
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parent.parent
STUB = ROOT / "python" / "drone_buildings" / "_core.pyi"
MODULE = "drone_buildings._core"


@dataclass
class Item:
    """One public item of the stub: ``Scenario``, ``Scenario.builtin``, ``plan_path``, ..."""

    qualname: str
    node: ast.ClassDef | ast.FunctionDef
    #: the class the item is a member of (``None`` at module level)
    owner: str | None

    @property
    def name(self) -> str:
        return self.node.name


def is_public(name: str) -> bool:
    return not name.startswith("_")


def stub_items(tree: ast.Module) -> list[Item]:
    """The stub's public classes, their public methods and properties, and its functions."""
    items: list[Item] = []
    for node in tree.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)) and is_public(node.name):
            items.append(Item(node.name, node, None))
            if isinstance(node, ast.ClassDef):
                for member in node.body:
                    if isinstance(member, ast.FunctionDef) and is_public(member.name):
                        items.append(Item(f"{node.name}.{member.name}", member, node.name))
    return items


def clean(doc: str) -> str:
    """A docstring as compared: ``inspect.cleandoc``, every line's trailing spaces dropped."""
    return "\n".join(line.rstrip() for line in inspect.cleandoc(doc).splitlines())


def stub_doc(item: Item) -> str | None:
    doc = ast.get_docstring(item.node, clean=False)
    return None if doc is None else clean(doc)


class Missing(Exception):
    """The compiled module has no such attribute."""


def runtime_doc(module: ModuleType, item: Item) -> str | None:
    """The compiled item's ``__doc__``, cleaned (``None`` when it has none)."""
    try:
        obj = getattr(module, item.owner) if item.owner else module
        obj = getattr(obj, item.name)
    except AttributeError as e:
        raise Missing(item.qualname) from e
    doc = getattr(obj, "__doc__", None)
    if not isinstance(doc, str) or not doc.strip():
        return None
    return clean(doc)


def differences(source: str, module: ModuleType) -> list[str]:
    """Every public item of the stub whose docstring is missing or is not the module's."""
    out = []
    for item in stub_items(ast.parse(source)):
        have = stub_doc(item)
        try:
            want = runtime_doc(module, item)
        except Missing:
            out.append(f"{item.qualname}: not in the compiled module")
            continue
        if want is None:
            out.append(f"{item.qualname}: the compiled item has no doc (write a /// doc comment in src/python/)")
        elif have is None:
            out.append(f"{item.qualname}: no docstring in the stub")
        elif have != want:
            out.append(f"{item.qualname}: the stub's docstring differs from the compiled one")
    return out


def literal(doc: str, indent: str) -> str:
    """``doc`` as a triple-quoted string literal whose continuation lines start at ``indent``."""
    text = doc.replace("\\", "\\\\").replace('"""', '\\"""')
    if text.endswith('"'):
        text = text[:-1] + '\\"'
    lines = text.split("\n")
    body = "\n".join([lines[0]] + [indent + line if line else "" for line in lines[1:]])
    return f'"""{body}"""'


def _offsets(source: str) -> list[int]:
    """The character offset of the start of each line (1-based line numbers index it)."""
    starts = [0, 0]
    for line in source.split("\n"):
        starts.append(starts[-1] + len(line) + 1)
    return starts


def _position(source: str, starts: list[int], line: int, col_bytes: int) -> int:
    """The character offset of ``ast``'s (line, UTF-8 byte column)."""
    text = source[starts[line] : starts[line + 1]]
    return starts[line] + len(text.encode("utf-8")[:col_bytes].decode("utf-8"))


def updated(source: str, module: ModuleType) -> tuple[str, list[str]]:
    """The stub with every public item's docstring set to the compiled one's, and the items
    that could not be set (the compiled item is missing or has no doc)."""
    starts = _offsets(source)
    edits: list[tuple[int, int, str]] = []
    skipped: list[str] = []
    for item in stub_items(ast.parse(source)):
        try:
            want = runtime_doc(module, item)
        except Missing:
            skipped.append(f"{item.qualname}: not in the compiled module")
            continue
        if want is None:
            skipped.append(f"{item.qualname}: the compiled item has no doc")
            continue
        if stub_doc(item) == want:
            continue
        node = item.node
        first = node.body[0]
        header = starts[node.lineno]
        def_indent = source[header : header + node.col_offset]
        body_indent = def_indent + "    "
        begin = _position(source, starts, first.lineno, first.col_offset)
        end = _position(source, starts, first.end_lineno or first.lineno, first.end_col_offset or 0)
        is_doc = (
            isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str)
        )
        is_ellipsis = (
            isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and first.value.value is Ellipsis
        )
        own_line = not source[source.rfind("\n", 0, begin) + 1 : begin].strip()
        if is_doc:
            edits.append((begin, end, literal(want, body_indent)))
        elif is_ellipsis and len(node.body) == 1:
            if not own_line:
                # `def f() -> int: ...`: the docstring replaces ` ...` on a line of its own
                colon = source.rfind(":", 0, begin)
                edits.append((colon + 1, end, "\n" + body_indent + literal(want, body_indent)))
            else:
                edits.append((begin, end, literal(want, body_indent)))
            following = first.end_lineno + 1 if first.end_lineno else len(starts)
            if (
                item.owner is None
                and following < len(starts) - 1
                and source[starts[following] : starts[following + 1]].strip()
            ):
                # ruff's stub style: a blank line after a module-level function with a body
                edits.append((starts[following], starts[following], "\n"))
        elif isinstance(node, ast.ClassDef) and own_line:
            # a class with members and no docstring: the docstring and a blank line first
            line_start = starts[min([first.lineno] + [d.lineno for d in getattr(first, "decorator_list", [])])]
            edits.append((line_start, line_start, body_indent + literal(want, body_indent) + "\n\n"))
        else:
            skipped.append(f"{item.qualname}: cannot place a docstring in this body")
    for begin, end, text in sorted(edits, reverse=True):
        source = source[:begin] + text + source[end:]
    return source, skipped


def load_module() -> ModuleType:
    """The compiled core: as installed, else from this checkout's ``python/`` directory."""
    try:
        return importlib.import_module(MODULE)
    except ModuleNotFoundError:
        sys.path.insert(0, str(ROOT / "python"))
        return importlib.import_module(MODULE)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--update", action="store_true", help="rewrite the stub's docstrings from the module")
    parser.add_argument("--stub", type=Path, default=STUB, help=f"the stub (default {STUB.relative_to(ROOT)})")
    args = parser.parse_args(argv)
    module = load_module()
    source = args.stub.read_text(encoding="utf-8")
    if args.update:
        new, skipped = updated(source, module)
        if new != source:
            ast.parse(new)
            args.stub.write_text(new, encoding="utf-8")
        for s in skipped:
            print(s, file=sys.stderr)
        print(f"{args.stub}: {'updated' if new != source else 'unchanged'} (from {module.__file__})")
        return 1 if skipped else 0
    diffs = differences(source, module)
    for d in diffs:
        print(d)
    if diffs:
        print(
            f"{len(diffs)} difference(s) between {args.stub} and {module.__file__}; "
            "run `python3 scripts/stub_docs.py --update` (after a doc comment is added where the module has none)",
            file=sys.stderr,
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
