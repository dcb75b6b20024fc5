"""What the commands print besides their results, the same way in every command.

- ``-q`` / ``--quiet`` and ``-v`` / ``--verbose``, accepted before the subcommand and after it
  (``add_output_arguments``); ``verbosity(args)`` reads them as -1, 0 or 1.
- Progress bars (tqdm) on stderr: a bar shows once its run has lasted ``PROGRESS_DELAY_S``
  seconds (at once with ``--verbose``, never with ``--quiet``).
- Notes on stderr (``note``), off with ``--quiet``.
- The final line, on stderr, saying what was written where (``wrote``); with ``--verbose`` each
  file is listed above it. It prints with ``--quiet`` too: stdout carries only the results
  (a table, or JSON with ``--json``).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

#: A progress bar appears once its run has lasted this long, s (at once with ``--verbose``).
PROGRESS_DELAY_S = 2.0

QUIET_HELP = "no progress bars and no notes on stderr; the results and the final 'wrote ...' line still print"
VERBOSE_HELP = "progress bars from the first moment, and every file written, one per line"


def add_output_arguments(p: argparse.ArgumentParser, *, top_level: bool = False) -> None:
    """Adds ``-q/--quiet`` and ``-v/--verbose``. On a subcommand's parser (``top_level=False``)
    an option left out keeps the value given before the subcommand."""
    default: Any = False if top_level else argparse.SUPPRESS
    g = p.add_argument_group("output")
    x = g.add_mutually_exclusive_group()
    x.add_argument("-q", "--quiet", action="store_true", default=default, help=QUIET_HELP)
    x.add_argument("-v", "--verbose", action="store_true", default=default, help=VERBOSE_HELP)


def verbosity(args: argparse.Namespace | None) -> int:
    """-1 with ``--quiet``, 1 with ``--verbose``, else 0 (also for a namespace without them)."""
    if args is None:
        return 0
    if getattr(args, "quiet", False):
        return -1
    return 1 if getattr(args, "verbose", False) else 0


def plural(n: int, word: str, many: str | None = None) -> str:
    """``"1 episode"``, ``"2 episodes"``, ``"1,024 env-steps"``."""
    return f"{n:,} {word if n == 1 else (many or word + 's')}"


def folder(path: str | os.PathLike[str]) -> str:
    """A folder as written in messages: ``results/`` (one trailing slash, whatever was typed)."""
    s = str(Path(path))
    return s if s.endswith(os.sep) else s + os.sep


def progress(
    args: argparse.Namespace | None, total: float | None = None, desc: str | None = None, unit: str = "it", **kw: Any
) -> Any:
    """A tqdm bar on stderr, shown after ``PROGRESS_DELAY_S`` (at once with ``--verbose``),
    disabled with ``--quiet``; it disappears when closed."""
    from tqdm import tqdm

    v = verbosity(args)
    kw.setdefault("leave", False)
    return tqdm(
        total=total,
        desc=desc,
        unit=unit,
        file=sys.stderr,
        disable=v < 0,
        delay=0.0 if v > 0 else PROGRESS_DELAY_S,
        dynamic_ncols=True,
        **kw,
    )


def status(bar: Any, text: str) -> None:
    """Sets the bar's postfix to what runs now; redraws it only once the bar is due to show
    (tqdm's own ``set_postfix_str`` would draw it before its delay, and then never clear it)."""
    if getattr(bar, "disable", True):  # off, or not a tqdm bar
        return
    bar.set_postfix_str(text, refresh=False)
    if time.time() - bar.start_t >= bar.delay:
        bar.refresh()


def note(args: argparse.Namespace | None, text: str) -> None:
    """A remark on stderr (a hint, a missing optional package); off with ``--quiet``."""
    if verbosity(args) >= 0:
        print(text, file=sys.stderr)


def wrote(args: argparse.Namespace | None, what: str, files: Iterable[str | os.PathLike[str]] = ()) -> None:
    """The final line: ``wrote <what>``; with ``--verbose`` every file above it."""
    if verbosity(args) > 0:
        for f in files:
            print(f"  {f}", file=sys.stderr)
    print(f"wrote {what}", file=sys.stderr)
