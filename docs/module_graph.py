"""The crate's module graph, read from the sources.

Reads every ``src/**/*.rs`` file, finds the references one top-level module of the crate makes
to another (``use crate::world::Scenario``, ``crate::model::mix(..)``, grouped imports such as
``use crate::{env::EnvConfig, model::Params}``, and ``super::`` paths that climb out of a
top-level module), and prints a text picture of the graph: a Mermaid ``graph`` block and a
plain list of the layers with their edges. ``docs/architecture.md`` carries that picture
between the markers ``<!-- module-graph:begin -->`` and ``<!-- module-graph:end -->``, and
``tests/test_architecture.py`` checks both the picture and the layer order with the functions
below.

Usage::

    python3 docs/module_graph.py            # print the picture
    python3 docs/module_graph.py --update   # rewrite the picture in docs/architecture.md

What counts as a reference: paths in code only. Comments (doc comments included, so an
intra-doc link is not an import) and string literals are blanked before parsing, keeping the
line numbers. ``src/lib.rs`` is the module tree itself and is not read for edges, except that
its root re-exports (``pub use error::{Error, Result}``) resolve ``crate::Error`` to
``error``. Inline ``mod name { .. }`` blocks are followed, so ``use super::*`` inside a
``mod tests`` stays in its file's module.

The top-level modules are whatever exists: every ``src/<name>.rs`` (but ``lib.rs`` and
``main.rs``) and every directory ``src/<name>/`` holding Rust files. The intended layer order
is :data:`LAYERS`; :func:`layer_violations` reports each reference that points from a module
to one above it. Standard library only.
"""

from __future__ import annotations

import argparse
import re
import sys
from dataclasses import dataclass
from pathlib import Path

#: Layer order, lowest first. Each layer may use the layers below it and ``error``.
LAYERS: tuple[str, ...] = ("model", "world", "env", "baseline", "python")
#: Used by every module, uses none.
BOTTOM = "error"

ROOT = Path(__file__).resolve().parent.parent
BEGIN = "<!-- module-graph:begin -->"
END = "<!-- module-graph:end -->"


@dataclass(frozen=True)
class Reference:
    """One reference from a top-level module to another."""

    src: str  # the module holding the reference
    dst: str  # the module referred to
    file: str  # path relative to the repository root, with / separators
    line: int  # 1-based
    path: str  # the path as resolved, e.g. "crate::control::AttitudeController"
    text: str  # the source line, stripped

    def describe(self) -> str:
        return f"{self.file}:{self.line}: {self.src} -> {self.dst} ({self.path}): {self.text}"


# ---------------------------------------------------------------------------------------------
# Reading Rust


def blank_comments_and_strings(code: str) -> str:
    """``code`` with comments, string and char literals replaced by spaces (newlines kept)."""
    out: list[str] = []
    i, n = 0, len(code)

    def blank(s: str) -> str:
        return "".join(c if c == "\n" else " " for c in s)

    while i < n:
        c = code[i]
        if code.startswith("//", i):
            j = code.find("\n", i)
            j = n if j < 0 else j
            out.append(blank(code[i:j]))
            i = j
        elif code.startswith("/*", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if code.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif code.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            out.append(blank(code[i:j]))
            i = j
        elif (m := re.compile(r'b?r(#*)"').match(code, i)) and (i == 0 or not _ident(code[i - 1])):
            close = '"' + m.group(1)
            j = code.find(close, m.end())
            j = n if j < 0 else j + len(close)
            out.append(blank(code[i:j]))
            i = j
        elif c == '"':
            j = i + 1
            while j < n and code[j] != '"':
                j += 2 if code[j] == "\\" else 1
            out.append(blank(code[i : j + 1]))
            i = j + 1
        elif c == "'":
            # a char literal ('a', '\n', '\u{1F600}') or a lifetime ('a, 'static)
            if i + 1 < n and code[i + 1] == "\\":
                j = code.find("'", i + 2)
                j = n if j < 0 else j
                out.append(blank(code[i : j + 1]))
                i = j + 1
            elif i + 2 < n and code[i + 2] == "'":
                out.append("   ")
                i += 3
            else:
                out.append(c)
                i += 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def _ident(c: str) -> bool:
    return c.isalnum() or c == "_"


_TOKEN = re.compile(
    r"(?P<mod>\bmod\s+(?P<modname>[A-Za-z_]\w*)\s*\{)"
    r"|(?P<path>(?<![\w$:])(?:crate|super)\s*::)"
    r"|(?P<open>\{)|(?P<close>\})"
)
_SEG = re.compile(r"\s*(\*|[A-Za-z_]\w*|\{)")
_SEP = re.compile(r"\s*::")


def _parse_tree(text: str, pos: int, prefix: list[str]) -> tuple[list[list[str]], int]:
    """Parses the rest of a path from ``pos`` (just after a ``::``): every full path it names
    (a group ``{a::b, c}`` names several) and the position after it."""
    m = _SEG.match(text, pos)
    if not m:
        return [prefix], pos
    seg, pos = m.group(1), m.end()
    if seg != "{":
        path = prefix + [seg]
        m2 = _SEP.match(text, pos)
        if m2 and seg != "*":
            return _parse_tree(text, m2.end(), path)
        return [path], pos
    paths: list[list[str]] = []
    while True:
        m = re.compile(r"\s*(\}|,)").match(text, pos)
        if m and m.group(1) == "}":
            return paths or [prefix], m.end()
        if m:
            pos = m.end()
            continue
        m = re.compile(r"\s*(self|super|crate)\b").match(text, pos)
        if m and m.group(1) == "self":
            paths.append(prefix)
            pos = m.end()
        else:
            sub, new = _parse_tree(text, pos, prefix)
            if new == pos:  # not a path: give up on this group
                return paths or [prefix], pos
            paths.extend(sub)
            pos = new
        # skip an alias (`as Name`)
        m = re.compile(r"\s*as\s+\w+").match(text, pos)
        if m:
            pos = m.end()


def top_level_modules(src: Path) -> list[str]:
    """Every top-level module of the crate rooted at ``src``."""
    names = {p.stem for p in src.glob("*.rs") if p.name not in ("lib.rs", "main.rs")}
    names |= {d.name for d in src.iterdir() if d.is_dir() and d.name != "bin" and any(d.rglob("*.rs"))}
    return sorted(names)


def module_path(src: Path, file: Path) -> list[str]:
    """The module path of ``file``: ``src/env/single/snapshot.rs`` is ``env::single::snapshot``,
    ``src/env/mod.rs`` is ``env``."""
    parts = list(file.relative_to(src).with_suffix("").parts)
    if parts[-1] == "mod":
        parts.pop()
    return parts


def _root_reexports(src: Path) -> dict[str, str]:
    """Names that ``src/lib.rs`` re-exports at the crate root, mapped to their module."""
    lib = src / "lib.rs"
    if not lib.exists():
        return {}
    code = blank_comments_and_strings(lib.read_text(encoding="utf-8"))
    names: dict[str, str] = {}
    for m in re.finditer(r"\bpub\s+use\s+([A-Za-z_]\w*)\s*::", code):
        for path in _parse_tree(code, m.end(), [m.group(1)])[0]:
            if path and path[0] == "crate":  # e.g. the prelude's `pub use crate::env::Env`
                path = path[1:]
            if len(path) > 1 and path[-1] != "*":
                names.setdefault(path[-1], path[0])
    return names


def collect_references(src: Path | str = ROOT / "src", root: Path | str | None = None) -> list[Reference]:
    """Every reference in ``src/**/*.rs`` from one top-level module to another, in file order.
    File names are reported relative to ``root`` (default: the parent of ``src``)."""
    src = Path(src).resolve()
    root = Path(root).resolve() if root is not None else src.parent
    tops = set(top_level_modules(src))
    reexports = _root_reexports(src)
    refs: list[Reference] = []
    for file in sorted(src.rglob("*.rs")):
        if file == src / "lib.rs" or file == src / "main.rs":
            continue
        original = file.read_text(encoding="utf-8")
        lines = original.splitlines()
        code = blank_comments_and_strings(original)
        base = module_path(src, file)
        me = base[0]
        stack: list[str | None] = []  # one entry per open brace: an inline module's name or None
        pos = 0
        while (m := _TOKEN.search(code, pos)) is not None:
            pos = m.end()
            if m.group("mod"):
                stack.append(m.group("modname"))
            elif m.group("open"):
                stack.append(None)
            elif m.group("close"):
                if stack:
                    stack.pop()
            else:
                here = base + [s for s in stack if s is not None]
                head = "crate" if m.group("path").startswith("crate") else "super"
                prefix: list[str]
                if head == "crate":
                    prefix = []
                else:
                    ups, p = 1, pos
                    while (m2 := re.compile(r"\s*super\s*::").match(code, p)) is not None:
                        ups, p = ups + 1, m2.end()
                    pos = p
                    prefix = here[: max(len(here) - ups, 0)]
                    if len(here) - ups < 0:
                        continue  # climbs above the crate: not valid Rust, ignore
                paths, pos = _parse_tree(code, pos, prefix)
                line = code.count("\n", 0, m.start()) + 1
                # one reference per module named here: `use crate::a::{B, C}` is one use of `a`
                named: dict[str, list[str]] = {}
                for path in paths:
                    if not path:
                        continue
                    dst = path[0] if path[0] in tops else reexports.get(path[0], "")
                    if dst and dst != me:
                        named.setdefault(dst, []).append("::".join(path))
                for dst, shown in named.items():
                    refs.append(
                        Reference(
                            me,
                            dst,
                            file.relative_to(root).as_posix(),
                            line,
                            ", ".join("crate::" + p for p in shown),
                            lines[line - 1].strip(),
                        )
                    )
    return refs


# ---------------------------------------------------------------------------------------------
# The layer rule


def rank(module: str, layers: tuple[str, ...] = LAYERS) -> float:
    """Height of a module: ``error`` -1, the layers 0, 1, ..; a module outside the order sits
    just below the top layer (the bindings): it may use every other layer, and only the top
    layer may use it. (Until the refactor lands, today's ``plan`` and ``control`` are such
    modules, as is ``fuzz_targets``, the fuzzers' bodies.)"""
    if module == BOTTOM:
        return -1
    return layers.index(module) if module in layers else len(layers) - 1.5


def layer_violations(refs: list[Reference], layers: tuple[str, ...] = LAYERS) -> list[Reference]:
    """The references that point upward: from a module to one of a higher rank (``error`` using
    anything is one too)."""
    return [r for r in refs if rank(r.dst, layers) > rank(r.src, layers) or r.src == BOTTOM]


# ---------------------------------------------------------------------------------------------
# The picture


def edges(refs: list[Reference]) -> dict[tuple[str, str], int]:
    """Reference counts per (user, used) pair."""
    out: dict[tuple[str, str], int] = {}
    for r in refs:
        out[(r.src, r.dst)] = out.get((r.src, r.dst), 0) + 1
    return out


def _order(modules: list[str], layers: tuple[str, ...]) -> list[str]:
    """Highest first: modules outside the order (alphabetical), then the layers, then error."""
    return sorted(modules, key=lambda m: (-rank(m, layers), m))


def render(refs: list[Reference], modules: list[str], layers: tuple[str, ...] = LAYERS) -> str:
    """The picture: a Mermaid block (an edge ``a --> b`` reads "a uses b", labelled with the
    number of references; an edge against the layer order is dotted and marked ``upward``) and
    the same graph as a plain list."""
    e = edges(refs)
    mods = _order(modules, layers)
    outside = [m for m in mods if m not in layers and m != BOTTOM]
    lines = ["```mermaid", "graph TD"]
    for m in mods:
        lines.append(f"  {m}[{m}]")
    for m in mods:
        for d in _order([d for (s, d) in e if s == m], layers):
            n = e[(m, d)]
            if rank(d, layers) > rank(m, layers) or m == BOTTOM:
                lines.append(f'  {m} -.->|"{n} upward"| {d}')
            else:
                lines.append(f"  {m} -->|{n}| {d}")
    lines.append("```")
    lines.append("")
    lines.append("```text")
    order = " < ".join([BOTTOM] + [m for m in layers])
    lines.append(f"layer order (lowest first): {order}")
    if outside:
        lines.append("outside the order (placed just below " + layers[-1] + "): " + ", ".join(outside))
    width = max((len(m) for m in mods), default=0)
    for m in mods:
        uses = []
        for d in _order([d for (s, d) in e if s == m], layers):
            mark = " (upward)" if rank(d, layers) > rank(m, layers) or m == BOTTOM else ""
            uses.append(f"{d} x{e[(m, d)]}{mark}")
        tag = "" if m in layers or m == BOTTOM else "  [outside the order]"
        lines.append(f"{m:<{width}}  uses: {', '.join(uses) if uses else '-'}{tag}")
    lines.append("```")
    return "\n".join(lines)


def picture(src: Path | str = ROOT / "src") -> str:
    """The picture of the crate at ``src`` as it is now."""
    src = Path(src)
    return render(collect_references(src), top_level_modules(src.resolve()))


def picture_in_doc(doc: Path | str = ROOT / "docs" / "architecture.md") -> str:
    """The text between the markers in ``doc``, stripped."""
    text = Path(doc).read_text(encoding="utf-8")
    start, end = text.index(BEGIN) + len(BEGIN), text.index(END)
    return text[start:end].strip()


def update_doc(doc: Path | str = ROOT / "docs" / "architecture.md", src: Path | str = ROOT / "src") -> bool:
    """Writes the current picture between the markers of ``doc``. True when it changed."""
    doc = Path(doc)
    text = doc.read_text(encoding="utf-8")
    start, end = text.index(BEGIN) + len(BEGIN), text.index(END)
    new = text[:start] + "\n" + picture(src) + "\n" + text[end:]
    if new != text:
        doc.write_text(new, encoding="utf-8")
    return new != text


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--src", default=str(ROOT / "src"), help="the crate's src folder")
    ap.add_argument("--update", action="store_true", help="rewrite the picture in docs/architecture.md")
    ap.add_argument("--violations", action="store_true", help="list the references against the layer order")
    args = ap.parse_args(argv)
    if args.update:
        print("updated" if update_doc(src=args.src) else "unchanged")
    elif args.violations:
        for r in layer_violations(collect_references(args.src)):
            print(r.describe())
    else:
        print(picture(args.src))
    return 0


if __name__ == "__main__":
    sys.exit(main())
