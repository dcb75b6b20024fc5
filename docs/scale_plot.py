"""The plot of docs/scale.md (``docs/scale.png``): load time, first optimum and env-steps/s
against the building count on log-log axes, the tiled town and the procedural city, each with
its least-squares slope, drawn from the table of section 4 as pasted there from one run of
``drone-buildings bench --scale``. The slopes it fits are the ones the page's slope table
gives (``tests/test_scale.py`` checks that the two tables agree).

    python docs/scale_plot.py            # writes docs/scale.png
"""

from __future__ import annotations

import math
import re
import sys
from pathlib import Path

import numpy as np

DOC = Path(__file__).with_name("scale.md")
PNG = Path(__file__).with_name("scale.png")

#: (column in the table, label) of each panel.
PANELS = (("load_s", "load (s)"), ("optimum_s", "first optimum (s)"), ("steps_per_s", "env-steps/s"))


def rows(text: str) -> list[dict[str, float | str]]:
    """The rows of the bench table (``| tiled | 1,000 | ... |``) in ``text``, as dicts of
    ``kind``, ``buildings``, ``load_s``, ``optimum_s``, ``steps_per_s``."""
    out: list[dict[str, float | str]] = []
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 8 or cells[0] not in ("tiled", "procedural"):
            continue
        steps = re.match(r"([\d,]+)", cells[6])
        if steps is None:
            raise ValueError(f"docs/scale.md: no env-steps/s in {line!r}")
        out.append(
            {
                "kind": cells[0],
                "buildings": float(cells[1].replace(",", "")),
                "load_s": float(cells[3]),
                "optimum_s": float(cells[4]),
                "steps_per_s": float(steps.group(1).replace(",", "")),
            }
        )
    return out


def slopes(text: str) -> dict[tuple[str, str], float]:
    """The slope table of ``text`` (``| tiled | 0.58 | 1.39 | 0.09 |``): (kind, column) ->
    slope."""
    out: dict[tuple[str, str], float] = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 4 and cells[0] in ("tiled", "procedural"):
            for (col, _), v in zip(PANELS, cells[1:]):
                out[(cells[0], col)] = float(v)
    return out


def fit(table: list[dict[str, float | str]], kind: str, col: str) -> float:
    """The least-squares slope of ``col`` against the building count on log-log axes (as
    ``drone_buildings.scale.slope`` fits it)."""
    xs = [math.log(float(r["buildings"])) for r in table if r["kind"] == kind]
    ys = [math.log(float(r[col])) for r in table if r["kind"] == kind]
    return float(np.polyfit(xs, ys, 1)[0])


def main(out: Path = PNG) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table = rows(DOC.read_text())
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.8))
    for ax, (col, label) in zip(axes, PANELS):
        for kind, marker in (("tiled", "o"), ("procedural", "s")):
            xs = [float(r["buildings"]) for r in table if r["kind"] == kind]
            ys = [float(r[col]) for r in table if r["kind"] == kind]
            ax.loglog(xs, ys, marker=marker, label=f"{kind} (slope {fit(table, kind, col):.2f})")
        ax.set_xlabel("buildings")
        ax.set_title(label)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("How cost grows with the map: drone-buildings bench --scale (docs/scale.md)")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else PNG)
