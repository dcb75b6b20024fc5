"""The evaluation report: ``drone-buildings report results/ --out report/``.

Reads a results folder written by ``drone_buildings.evaluate`` and writes into ``out``:

- ``summary.md``: each policy on each scenario family, mean and 95% confidence interval;
- ``success_rate.png``: success rate per policy and family, with Wilson 95% intervals;
- ``length_ratio.png``: the distribution of flown / optimal length (successful episodes);
- ``trajectories_<scenario>_2d.png`` and ``_3d.png``: every policy's flown trajectories over the
  map of each fixed scenario (``case1``, ``case2``, ``.toml`` files) and of the first procedural city;
- ``view_<scenario>_chase.png`` and ``_orbit.png``: the baseline's first flight there in the 3-D
  views of ``render_view`` (docs/rendering.md);
- ``index.html``: one page with the table and the pictures.

Pictures are drawn with matplotlib's Agg backend (no display needed).
"""

from __future__ import annotations

import argparse
import html
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from drone_buildings import _console
from drone_buildings._core import ConfigError, Scenario
from drone_buildings.evaluate.records import RESULTS_JSONL, SCENARIO_DIR, SUMMARY_MD, read_records, safe_name, write_csv
from drone_buildings.evaluate.stats import summarize, summary_markdown


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _colors(policies: Sequence[str]) -> dict[str, Any]:
    plt = _plt()
    cmap = plt.get_cmap("tab10")
    return {p: cmap(i % 10) for i, p in enumerate(policies)}


def load_scenarios(results: Path) -> dict[str, Scenario]:
    """The scenarios of a results folder, by record name (from ``scenarios/index.json``)."""
    idx = results / SCENARIO_DIR / "index.json"
    out: dict[str, Scenario] = {}
    if idx.exists():
        for name, rel in json.loads(idx.read_text()).items():
            path = results / rel
            if path.exists():
                out[name] = Scenario.from_toml(str(path))
    return out


def _scenario_for(name: str, known: Mapping[str, Scenario]) -> Scenario | None:
    if name in known:
        return known[name]
    if name.startswith("random/") and name[7:].isdigit():
        return Scenario.random(seed=int(name[7:]))
    if name in Scenario.builtin_names():
        return Scenario.builtin(name)
    return None


def plot_success(records: Sequence[Mapping[str, Any]], path: Path) -> None:
    plt = _plt()
    rows = summarize(records)
    families = list(dict.fromkeys(r["family"] for r in rows))
    policies = list(dict.fromkeys(r["policy"] for r in sorted(rows, key=lambda r: r["policy"])))
    colors = _colors(policies)
    width = 0.8 / max(1, len(policies))
    fig, ax = plt.subplots(figsize=(max(6, 1.6 * len(families) * max(1, len(policies)) ** 0.5 + 3), 4.2))
    for j, pol in enumerate(policies):
        xs, ys, lo, hi = [], [], [], []
        for i, fam in enumerate(families):
            r = next((r for r in rows if r["family"] == fam and r["policy"] == pol), None)
            if r is None:
                continue
            xs.append(i - 0.4 + width * (j + 0.5))
            ys.append(100 * r["success_rate"])
            # max(0, ...): the Wilson bound of a 100% rate can round a hair below it
            lo.append(max(0.0, 100 * (r["success_rate"] - r["success_lo"])))
            hi.append(max(0.0, 100 * (r["success_hi"] - r["success_rate"])))
        ax.bar(xs, ys, width * 0.92, yerr=[lo, hi], capsize=3, color=colors[pol], label=pol)
    ax.set_xticks(range(len(families)), families)
    ax.set_ylim(0, 105)
    ax.set_ylabel("success rate (%)")
    ax.set_title("Success rate per policy (95% Wilson interval)")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def plot_length_ratio(records: Sequence[Mapping[str, Any]], path: Path) -> None:
    plt = _plt()
    families = list(dict.fromkeys(r["family"] for r in sorted(records, key=lambda r: r["family"])))
    policies = sorted({r["policy"] for r in records})
    colors = _colors(policies)
    fig, axes = plt.subplots(1, len(families), figsize=(max(5, 3.8 * len(families)), 4.2), squeeze=False)
    rng = np.random.default_rng(0)
    for ax, fam in zip(axes[0], families):
        data = [
            [
                r["length_ratio"]
                for r in records
                if r["family"] == fam and r["policy"] == p and r["length_ratio"] is not None
            ]
            for p in policies
        ]
        if not any(data):
            ax.text(0.5, 0.5, "no successful episodes", ha="center", va="center", transform=ax.transAxes)
        else:
            ax.boxplot([d if d else [math.nan] for d in data], widths=0.5, showfliers=False)
            for k, (p, d) in enumerate(zip(policies, data)):
                if d:
                    ax.scatter(k + 1 + rng.uniform(-0.12, 0.12, len(d)), d, s=10, color=colors[p], alpha=0.7, zorder=3)
            ax.axhline(1.0, color="0.5", lw=0.8, ls="--")
        ax.set_xticks(range(1, len(policies) + 1), policies, rotation=30, ha="right", fontsize=8)
        ax.set_title(fam)
        ax.set_ylabel("flown / optimal length")
    fig.suptitle("Flown length over the exact optimum (2 m clearance), successful episodes")
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def _trajectories(records: Sequence[Mapping[str, Any]], results: Path, scenario: str) -> dict[str, list[np.ndarray]]:
    out: dict[str, list[np.ndarray]] = {}
    for r in records:
        if r["scenario"] != scenario:
            continue
        f = results / r["trajectory"]
        if f.exists():
            out.setdefault(r["policy"], []).append(np.load(f)["xyz"])
    return out


def plot_trajectories_2d(
    sc: Scenario, trajs: Mapping[str, list[np.ndarray]], colors: Mapping[str, Any], title: str, path: Path
) -> None:
    plt = _plt()
    from matplotlib.patches import Polygon, Rectangle

    b = sc.bounds
    fig, ax = plt.subplots(figsize=(9, 9 * (b[4] - b[1]) / max(1e-9, b[3] - b[0]) + 1.0))
    hmax = max(1.0, float(sc.buildings[:, 4].max())) if len(sc) else 1.0
    polygon = sc.is_polygon
    footprints = sc.footprints if polygon.any() else None
    for k, (x0, y0, x1, y1, h) in enumerate(sc.buildings):
        color = plt.cm.Greys(0.25 + 0.6 * h / hmax)
        if footprints is not None and polygon[k]:
            ax.add_patch(Polygon(footprints[k], closed=True, color=color, zorder=1))
        else:
            ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color=color, zorder=1))
        if len(sc) <= 200:
            ax.text((x0 + x1) / 2, (y0 + y1) / 2, str(k), ha="center", va="center", fontsize=7, color="w", zorder=2)
    try:
        opt = sc.optimal_path(2.0)
        ax.plot(opt[:, 0], opt[:, 1], "k--", lw=1, label="optimum (2 m clearance)", zorder=3)
    except Exception:
        pass
    for pol, ts in trajs.items():
        for i, t in enumerate(ts):
            ax.plot(t[:, 0], t[:, 1], color=colors[pol], lw=1.2, alpha=0.8, label=pol if i == 0 else None, zorder=4)
            ax.plot(t[-1, 0], t[-1, 1], "x", color=colors[pol], ms=5, zorder=5)
    ax.plot(*sc.start[:2], "o", color="tab:green", ms=8, label="start", zorder=6)
    ax.plot(*sc.target[:2], "*", color="tab:red", ms=13, label="target", zorder=6)
    ax.set_xlim(b[0], b[3])
    ax.set_ylim(b[1], b[4])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def plot_trajectories_3d(
    sc: Scenario, trajs: Mapping[str, list[np.ndarray]], colors: Mapping[str, Any], title: str, path: Path
) -> None:
    plt = _plt()
    b = sc.bounds
    ztop = float(b[5])
    fig = plt.figure(figsize=(10, 6.5))
    ax = fig.add_subplot(projection="3d")
    polygon = sc.is_polygon
    footprints = sc.footprints if polygon.any() else None
    bases = sc.bases
    for k, (x0, y0, x1, y1, h) in enumerate(sc.buildings):
        # drawn up to the ceiling: everything above it is out of bounds anyway
        z0, z1 = min(float(bases[k]), ztop), min(h, ztop)
        if footprints is not None and polygon[k]:
            from mpl_toolkits.mplot3d.art3d import Poly3DCollection

            v = footprints[k]
            walls = [
                [(*v[i], z0), (*v[(i + 1) % len(v)], z0), (*v[(i + 1) % len(v)], z1), (*v[i], z1)]
                for i in range(len(v))
            ]
            top = [[(x, y, z1) for x, y in v]]
            ax.add_collection3d(
                Poly3DCollection(walls + top, facecolor="0.7", alpha=0.35, edgecolor="0.5", linewidth=0.3)
            )
        else:
            ax.bar3d(
                x0,
                y0,
                z0,
                x1 - x0,
                y1 - y0,
                z1 - z0,
                color="0.7",
                alpha=0.35,
                shade=True,
                edgecolor="0.5",
                linewidth=0.3,
            )
    for pol, ts in trajs.items():
        for i, t in enumerate(ts):
            ax.plot(t[:, 0], t[:, 1], t[:, 2], color=colors[pol], lw=1.3, label=pol if i == 0 else None)
    ax.scatter(*sc.start, color="tab:green", s=30, label="start")
    ax.scatter(*sc.target, color="tab:red", marker="*", s=90, label="target")
    ax.set_xlim(b[0], b[3])
    ax.set_ylim(b[1], b[4])
    ax.set_zlim(0, ztop)
    ax.set_box_aspect((b[3] - b[0], b[4] - b[1], 4 * ztop))  # height exaggerated 4x
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.view_init(elev=35, azim=-60)
    ax.set_title(title + " (height x4)")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def baseline_policy(policies: Sequence[str]) -> str:
    """The policy the 3-D stills show: the first planner-PID baseline, else the first."""
    ordered = sorted(policies)
    return next((p for p in ordered if p.startswith("planner-pid")), ordered[0])


def draw_views_3d(sc: Scenario, xyz: np.ndarray, dst: Path, stem: str) -> list[tuple[str, str]]:
    """Two stills of a flown trajectory in the 3-D views (docs/rendering.md): ``chase`` at
    the flight's middle and ``orbit`` at its end with the whole trail, as ``<stem>_chase.png``
    and ``<stem>_orbit.png``. The recorded trajectory has no attitude: the drone is drawn
    level, the chase camera along the direction of travel. Returns (file, view) pairs."""
    from drone_buildings.render import View3D

    plt = _plt()
    xyz = np.asarray(xyz, dtype=np.float64)
    view = View3D(sc)
    out = []
    for name, k in (("chase", len(xyz) // 2), ("orbit", len(xyz) - 1)):
        state = np.zeros(12)
        state[:3] = xyz[k]
        if len(xyz) > 1:
            j = min(max(k, 1), len(xyz) - 1)
            step = xyz[j] - xyz[j - 1]
            n = np.linalg.norm(step[:2])
            state[3:5] = 2.0 * step[:2] / n if n > 0 else 0.0  # the direction of travel, for the camera
        # no text line (the samples carry no time or speed); the orbit camera at its time-0 angle
        frame = view.draw(name, state, time=0.0, trail=xyz[: k + 1], text=False)
        f = f"{stem}_{name}.png"
        plt.imsave(dst / f, frame)
        out.append((f, name))
    return out


def _md_table_to_html(md: str) -> str:
    out, rows = [], [ln for ln in md.splitlines() if ln.startswith("|")]
    for ln in md.splitlines():
        if not ln.startswith("|") and ln.strip() and not ln.startswith("#"):
            out.append(f"<p>{html.escape(ln)}</p>")
    if rows:
        out.append("<table>")
        for i, ln in enumerate(rows):
            if i == 1:
                continue
            tag = "th" if i == 0 else "td"
            cells = [c.strip().strip("`") for c in ln.strip().strip("|").split("|")]
            out.append("<tr>" + "".join(f"<{tag}>{html.escape(c)}</{tag}>" for c in cells) + "</tr>")
        out.append("</table>")
    return "\n".join(out)


def read_training_log(path: str | os.PathLike[str]) -> dict[str, list[float]]:
    """Steps, success rate, mean return and curriculum level of a stable-baselines3 CSV log
    (``progress.csv``, as examples/train_sb3.py writes it: ``rollout/success_rate`` and
    ``rollout/ep_rew_mean`` over the last 100 training episodes)."""
    import csv

    cols: dict[str, list[float]] = {"steps": [], "success": [], "return": [], "level": []}
    try:
        with open(path, newline="") as f:
            for row in csv.DictReader(f):
                if not row.get("rollout/success_rate"):
                    continue
                cols["steps"].append(float(row["time/total_timesteps"]))
                cols["success"].append(float(row["rollout/success_rate"]))
                cols["return"].append(float(row.get("rollout/ep_rew_mean") or "nan"))
                cols["level"].append(float(row.get("curriculum/level") or 0))
    except (OSError, KeyError, ValueError) as e:
        raise ConfigError(
            f"{str(path)!r} is not a training log with rollout/success_rate and time/total_timesteps: {e}"
        ) from e
    return cols


def plot_learning_curves(runs: Mapping[str, str | os.PathLike[str]], path: Path) -> None:
    """Success and mean return of the training episodes against steps, one line per run."""
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for label, log in runs.items():
        c = read_training_log(log)
        ax[0].plot(c["steps"], c["success"], label=label, lw=1)
        ax[1].plot(c["steps"], c["return"], label=label, lw=1)
    ax[0].set(xlabel="training steps", ylabel="success, last 100 training episodes", ylim=(0, 1))
    ax[1].set(xlabel="training steps", ylabel="mean return, last 100 training episodes")
    for a in ax:
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=7)
    fig.suptitle("learning curves (the curriculum moves the target further, so success dips at each level)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def report(
    results: str | os.PathLike[str],
    out: str | os.PathLike[str] = "report",
    progress: Any = None,
    training: Mapping[str, str | os.PathLike[str]] | None = None,
) -> list[Path]:
    """Writes the summary, the pictures and ``index.html`` for a results folder into ``out``;
    returns the files written. ``ConfigError`` if ``results`` holds no records or ``out`` is
    not writable. ``progress`` (a tqdm bar) counts the pictures drawn. ``training``: label ->
    training log (``progress.csv``) of the learned agents, drawn as learning curves."""
    res, dst = Path(results), Path(out)
    if not (res / RESULTS_JSONL).is_file():
        raise ConfigError(
            f"{str(res)!r} is not a results folder (no {RESULTS_JSONL}); run drone-buildings evaluate first"
        )
    records = read_records(res)
    if not records:
        raise ConfigError(f"{res / RESULTS_JSONL} holds no episodes")
    try:
        dst.mkdir(parents=True, exist_ok=True)
        (dst / ".write-test").write_text("ok")
        (dst / ".write-test").unlink()
    except OSError as e:
        raise ConfigError(f"output folder {str(dst)!r} is not writable: {e}") from e

    written: list[Path] = []
    md = summary_markdown(records)
    (dst / SUMMARY_MD).write_text(md, encoding="utf-8")
    write_csv(records, dst / "results.csv")
    written += [dst / SUMMARY_MD, dst / "results.csv"]
    figures: list[tuple[str, str]] = []
    known = load_scenarios(res)
    colors = _colors(sorted({r["policy"] for r in records}))
    names = list(dict.fromkeys(r["scenario"] for r in records))
    fixed = [n for n in names if not n.startswith("random/")]
    randoms = sorted((n for n in names if n.startswith("random/")), key=lambda n: int(n[7:]) if n[7:].isdigit() else 0)
    mapped = fixed + randoms[:1]

    def drawn(n: int = 1) -> None:
        if progress is not None:
            progress.update(n)

    if progress is not None:
        progress.total = 2 + 3 * len(mapped)
    plot_success(records, dst / "success_rate.png")
    figures.append(("success_rate.png", "Success rate per policy and scenario family"))
    drawn()
    plot_length_ratio(records, dst / "length_ratio.png")
    figures.append(("length_ratio.png", "Distribution of flown / optimal length"))
    drawn()
    if training:
        plot_learning_curves(training, dst / "learning_curves.png")
        figures.append(
            (
                "learning_curves.png",
                "Learning curves of the trained agents: success and return of the training episodes against steps",
            )
        )
    for name in mapped:
        sc = _scenario_for(name, known)
        trajs = _trajectories(records, res, name) if sc is not None else []
        if sc is None or not trajs:
            drawn(3)
            continue
        stem = f"trajectories_{safe_name(name)}"
        plot_trajectories_2d(sc, trajs, colors, f"{name}: flown trajectories (top view)", dst / f"{stem}_2d.png")
        drawn()
        plot_trajectories_3d(sc, trajs, colors, f"{name}: flown trajectories", dst / f"{stem}_3d.png")
        drawn()
        figures += [(f"{stem}_2d.png", f"{name}, top view"), (f"{stem}_3d.png", f"{name}, 3-D")]
        policy = baseline_policy(list(trajs))
        for f, view in draw_views_3d(sc, trajs[policy][0], dst, f"view_{safe_name(name)}"):
            where = "mid-flight, behind the drone" if view == "chase" else "at the end, the whole trail"
            figures.append((f, f"{name}: {policy}'s first episode in the {view} view ({where})"))
        drawn()
    written += [dst / f for f, _ in figures]

    body = [
        "<!doctype html><html><head><meta charset='utf-8'><title>drone-buildings evaluation</title>",
        "<style>body{font-family:sans-serif;max-width:1300px;margin:2em auto}table{border-collapse:collapse;"
        "font-size:13px}td,th{border:1px solid #bbb;padding:3px 7px;text-align:right}th{background:#eee}"
        "img{max-width:100%;border:1px solid #ddd;margin:6px 0}figure{margin:1.5em 0}</style></head><body>",
        "<h1>drone-buildings evaluation</h1>",
        f"<p>Results folder: <code>{html.escape(str(res.resolve()))}</code></p>",
        _md_table_to_html(md),
    ]
    for f, caption in figures:
        body.append(
            f"<figure><img src='{html.escape(f)}' alt='{html.escape(caption)}'>"
            f"<figcaption>{html.escape(caption)}</figcaption></figure>"
        )
    body.append("</body></html>")
    (dst / "index.html").write_text("\n".join(body), encoding="utf-8")
    written.append(dst / "index.html")
    return written


def add_report_arguments(p: argparse.ArgumentParser) -> None:
    """The ``drone-buildings report`` options."""
    p.add_argument("results", help="a results folder written by drone-buildings evaluate (e.g. results/)")
    p.add_argument("--out", default="report", help="where to write the report (default report/)")
    p.add_argument(
        "--training",
        action="append",
        default=[],
        metavar="LABEL=PROGRESS_CSV",
        help="a trained agent's training log (examples/train_sb3.py's progress.csv) to draw as "
        "learning curves; repeatable",
    )


def report_main(args: argparse.Namespace) -> int:
    """``drone-buildings report``: writes the report and prints its summary table."""
    with _console.progress(args, desc="report", unit="picture") as bar:
        training = {}
        for spec in args.training:
            label, sep, log = spec.partition("=")
            if not sep or not label or not log:
                raise ConfigError(f"--training {spec!r}: expected LABEL=path/to/progress.csv")
            training[label] = log
        files = report(args.results, args.out, progress=bar, training=training or None)
    print(Path(args.out, SUMMARY_MD).read_text(), end="")
    _console.wrote(
        args,
        f"{_console.plural(len(files), 'file')} to {_console.folder(args.out)} (open {Path(args.out) / 'index.html'})",
        files,
    )
    return 0


__all__ = [
    "add_report_arguments",
    "load_scenarios",
    "plot_learning_curves",
    "read_training_log",
    "plot_length_ratio",
    "plot_success",
    "plot_trajectories_2d",
    "plot_trajectories_3d",
    "report",
    "report_main",
]
