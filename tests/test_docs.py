"""The code blocks of README.md and docs/*.md run as written.

- ```python blocks: the blocks of one file run in order in one fresh namespace, in a subprocess
  whose working directory is a temporary folder; a failure names the file and the block's line.
- ```bash / ```console blocks (``$ `` prompts in console blocks): each ``drone-buildings ...``
  command line runs (as ``python -m drone_buildings ...``) in a temporary folder, one per doc
  file, shared by its commands in order, in which ``docs/`` and ``examples/`` of the repository
  are linked so that the documented repository-relative paths work. Other lines are skipped,
  each reported as a skipped test with its reason: install and build lines (pip, cargo,
  maturin), commands that are not ``drone-buildings`` (``ray start``, ``cp``, training scripts),
  forms with elided arguments (``...``), and commands that join a Ray cluster (``--address``).
- A block directly below an ``<!-- docs-test: skip: reason -->`` line is not run; it is reported
  as a skipped test with that reason. Blocks in other languages (or none: program output) are
  not run.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import os
import re
import shlex
import subprocess
import sys
import textwrap
from pathlib import Path

import drone_buildings
import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
#: Repository folders linked into the temporary working folder of the shell commands.
LINKED = ("docs", "examples")
SHELL = ("bash", "console", "sh", "shell")
SKIP_RE = re.compile(r"^\s*<!--\s*docs-test:\s*skip:\s*(?P<reason>.+?)\s*-->\s*$")
FENCE_RE = re.compile(r"^(?P<fence>```+)\s*(?P<lang>[\w+-]*)\s*$")
#: Modules a python block may need that are optional extras: without them the file's blocks skip.
OPTIONAL = ("stable_baselines3", "ray", "pettingzoo")
COMMAND_TIMEOUT_S = 300
PYTHON_TIMEOUT_S = 600


@dataclasses.dataclass
class Block:
    path: Path
    line: int  # of the opening fence, 1-based
    lang: str
    code: str
    skip: str | None  # the docs-test skip reason

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line}"


def read_blocks(path: Path) -> list[Block]:
    """The fenced code blocks of a markdown file, with the skip marker directly above each."""
    lines = path.read_text(encoding="utf-8").splitlines()
    blocks: list[Block] = []
    i = 0
    while i < len(lines):
        m = FENCE_RE.match(lines[i])
        if not m:
            i += 1
            continue
        start, fence = i, m.group("fence")
        j = i + 1
        while j < len(lines) and lines[j].strip() != fence:
            j += 1
        if j == len(lines):
            raise AssertionError(f"{path.relative_to(ROOT)}:{start + 1}: code block never closed")
        marker = SKIP_RE.match(lines[start - 1]) if start > 0 else None
        blocks.append(
            Block(
                path,
                start + 1,
                m.group("lang").lower(),
                "\n".join(lines[start + 1 : j]) + "\n",
                marker.group("reason") if marker else None,
            )
        )
        i = j + 1
    return blocks


BLOCKS = {path: read_blocks(path) for path in DOCS}


@dataclasses.dataclass
class Command:
    block: Block
    line: int  # in the doc file
    words: list[str]  # continuation lines joined, comments dropped, shell-split
    skip: str | None

    @property
    def text(self) -> str:
        return " ".join(self.words)

    @property
    def where(self) -> str:
        return f"{self.block.path.relative_to(ROOT)}:{self.line}"


INSTALL = re.compile(r"(^|[\s/&;|])(pip3?|cargo|maturin)(\s|$)|\bpip install\b|\bvenv\b")


def _why_not_run(words: list[str], text: str) -> str | None:
    if INSTALL.search(text):
        return "an install or build line"
    if not words or words[0] != "drone-buildings":
        return f"not a drone-buildings command ({words[0] if words else 'empty'})"
    if "..." in words:
        return "a form with elided arguments (...)"
    if any(w == "--address" or w.startswith("--address=") for w in words):
        return "joins a Ray cluster (--address)"
    if any(op in words for op in ("&&", "||", "|", ";")) or "$" in text:
        return "a shell pipeline or loop"
    return None


def shell_commands(block: Block) -> list[Command]:
    """The command lines of a bash / console block (for console, the ``$ `` lines only)."""
    out: list[Command] = []
    lines = block.code.splitlines()
    k = 0
    while k < len(lines):
        first = k
        raw = lines[k]
        if block.lang == "console":
            if not raw.lstrip().startswith("$ "):
                k += 1
                continue
            raw = raw.lstrip()[2:]
        parts = [raw]
        while parts[-1].rstrip().endswith("\\") and k + 1 < len(lines):
            parts[-1] = parts[-1].rstrip()[:-1]
            k += 1
            parts.append(lines[k])
        k += 1
        text = " ".join(p.strip() for p in parts).strip()
        try:
            words = shlex.split(text, comments=True)
        except ValueError:
            words = text.split()
        if not words:
            continue  # a blank or comment line
        out.append(Command(block, block.line + 1 + first, words, _why_not_run(words, text)))
    return out


PYTHON_FILES = [p for p, bs in BLOCKS.items() if any(b.lang == "python" and not b.skip for b in bs)]
COMMANDS = [c for bs in BLOCKS.values() for b in bs if b.lang in SHELL and not b.skip for c in shell_commands(b)]
SKIPPED_BLOCKS = [b for bs in BLOCKS.values() for b in bs if b.skip]


def _env() -> dict[str, str]:
    """This process's environment with the drone_buildings under test first on the path."""
    env = dict(os.environ)
    pkg_parent = str(Path(drone_buildings.__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join([pkg_parent, *filter(None, [env.get("PYTHONPATH")])])
    env.setdefault("MPLBACKEND", "Agg")
    return env


RUNNER = textwrap.dedent("""
    import json, sys, traceback

    def main():
        blocks = json.load(open(sys.argv[1], encoding="utf-8"))
        ns = {"__name__": "__docs__"}
        for b in blocks:
            # blank lines first, so that tracebacks give the line in the doc file
            code = compile("\\n" * b["line"] + b["code"], b["file"], "exec")
            try:
                exec(code, ns)
            except BaseException:
                print(f"FAILED: the python block at {b['file']}:{b['line']}", file=sys.stderr, flush=True)
                traceback.print_exc()
                sys.exit(1)
            print(f"ok: {b['file']}:{b['line']}", flush=True)

    if __name__ == "__main__":
        main()
""")


def test_markdown_files_found():
    assert ROOT / "README.md" in DOCS and len(DOCS) > 1
    assert PYTHON_FILES and COMMANDS


def test_block_and_command_parsing(tmp_path):
    doc = tmp_path / "doc.md"
    doc.write_text(
        textwrap.dedent("""\
        text
        <!-- docs-test: skip: a window -->
        ```python
        env.render()
        ```
        ```console
        $ drone-buildings scenario case1 \\
            --seed 3   # a comment
        [scenario output]
        $ pip install .
        ```
        ```
        output
        ```
    """)
    )
    py, con, plain = read_blocks(doc)
    assert (py.line, py.lang, py.code, py.skip) == (3, "python", "env.render()\n", "a window")
    assert (con.lang, con.skip, plain.lang, plain.code) == ("console", None, "", "output\n")
    cmds = shell_commands(con)
    assert [(c.line, c.words, c.skip) for c in cmds] == [
        (7, ["drone-buildings", "scenario", "case1", "--seed", "3"], None),
        (10, ["pip", "install", "."], "an install or build line"),
    ]


def test_skip_markers_sit_directly_above_a_block():
    for path in DOCS:
        lines = path.read_text(encoding="utf-8").splitlines()
        for n, line in enumerate(lines):
            if "docs-test" in line:
                assert SKIP_RE.match(line), f"{path.relative_to(ROOT)}:{n + 1}: malformed docs-test marker {line!r}"
                assert n + 1 < len(lines) and FENCE_RE.match(lines[n + 1]), (
                    f"{path.relative_to(ROOT)}:{n + 1}: a docs-test marker must be directly above a code block"
                )


@pytest.mark.slow
@pytest.mark.parametrize("path", PYTHON_FILES, ids=[str(p.relative_to(ROOT)) for p in PYTHON_FILES])
def test_python_blocks(path, tmp_path):
    blocks = [b for b in BLOCKS[path] if b.lang == "python" and not b.skip]
    for mod in OPTIONAL:
        used = [b.where for b in blocks if re.search(rf"^\s*(from|import)\s+{mod}\b", b.code, re.M)]
        if used and importlib.util.find_spec(mod) is None:
            pytest.skip(f"{', '.join(used)} need {mod}, which is not installed")
    spec = tmp_path / "blocks.json"
    spec.write_text(
        json.dumps([{"file": str(b.path.relative_to(ROOT)), "line": b.line, "code": b.code} for b in blocks]),
        encoding="utf-8",
    )
    runner = tmp_path / "run_blocks.py"
    runner.write_text(RUNNER, encoding="utf-8")
    work = tmp_path / "work"
    work.mkdir()
    out = subprocess.run(
        [sys.executable, str(runner), str(spec)],
        cwd=work,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=PYTHON_TIMEOUT_S,
    )
    assert out.returncode == 0, f"{out.stderr}\n(stdout of {path.relative_to(ROOT)}'s blocks:)\n{out.stdout}"
    assert out.stdout.count("ok: ") == len(blocks)


@pytest.mark.parametrize("block", SKIPPED_BLOCKS, ids=[b.where for b in SKIPPED_BLOCKS])
def test_skipped_block(block):
    pytest.skip(f"{block.where} ({block.lang or 'no language'}): {block.skip}")


@pytest.fixture(scope="module")
def workdirs(tmp_path_factory):
    """One working folder per doc file, with the repository's docs/ and examples/ linked in."""
    dirs: dict[Path, Path] = {}

    def get(path: Path) -> Path:
        if path not in dirs:
            d = tmp_path_factory.mktemp(path.stem)
            for name in LINKED:
                (d / name).symlink_to(ROOT / name, target_is_directory=True)
            dirs[path] = d
        return dirs[path]

    return get


@pytest.mark.slow
@pytest.mark.parametrize("cmd", COMMANDS, ids=[c.where for c in COMMANDS])
def test_shell_command(cmd, workdirs):
    if cmd.skip:
        pytest.skip(f"{cmd.where}: {cmd.skip}: {cmd.text}")
    words = cmd.words
    if any(w.startswith("sb3:") for w in words) and importlib.util.find_spec("stable_baselines3") is None:
        pytest.skip(f"{cmd.where}: needs stable-baselines3: {cmd.text}")
    if "ray" in words and importlib.util.find_spec("ray") is None:
        pytest.skip(f"{cmd.where}: needs Ray: {cmd.text}")
    argv = [sys.executable, "-m", "drone_buildings", *words[1:]]
    out = subprocess.run(
        argv, cwd=workdirs(cmd.block.path), env=_env(), capture_output=True, text=True, timeout=COMMAND_TIMEOUT_S
    )
    assert out.returncode == 0, f"{cmd.where}: {cmd.text}\nexit {out.returncode}\n{out.stdout}\n{out.stderr}"
