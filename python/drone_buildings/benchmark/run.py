"""Flying the benchmark: every policy on every chosen split through the evaluation harness
(records, resume, the local and Ray backends), and the table per split: success with its
Wilson interval, SPL, contacts, time to target and flown / optimum (docs/benchmark.md).

SPL, success weighted by (normalised inverse) path length (Anderson et al. 2018, "On
evaluation of embodied navigation agents"): the mean over a split's episodes of
``S_i * l_i / max(p_i, l_i)``, with ``S_i`` 1 on success, ``l_i`` the exact optimum (2 m
clearance, in the plane of flight) and ``p_i`` the flown length (the harness's, from the true
state, take-off included). A perfect flight of a 300 m optimum scores about 0.98 (the 5 m
climb).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from drone_buildings._core import ConfigError
from drone_buildings.benchmark.protocol import VERSION, get_split, test_split_names
from drone_buildings.benchmark.protocol import splits as all_splits
from drone_buildings.evaluate.harness import evaluate
from drone_buildings.evaluate.policies import check_compatible, parse_policies
from drone_buildings.evaluate.stats import mean_ci, wilson_ci


def _chosen(names: str | Sequence[str] | None, version: str) -> list[str]:
    all_splits(version)  # an unknown version first
    if names is None:
        return test_split_names(version)
    if isinstance(names, str):
        names = [n.strip() for n in names.split(",") if n.strip()]
    if not names:
        raise ConfigError(f"no splits given; allowed: {', '.join(n for n in all_splits(version) if n != 'train')}")
    out = []
    for n in names:
        s = get_split(n, version)
        if s.role == "train":
            raise ConfigError(
                f"the train split is not flown by the benchmark; allowed: "
                f"{', '.join(x for x in all_splits(version) if x != 'train')}"
            )
        if n not in out:
            out.append(n)
    return out


def run(
    policies: Any,
    splits: str | Sequence[str] | None = None,
    version: str = VERSION,
    out: str | os.PathLike[str] = "benchmark",
    workers: int | None = None,
    backend: str = "local",
    address: str | None = None,
    progress: bool = True,
    limit: int | None = None,
) -> dict[str, list[dict[str, Any]]]:
    """Flies ``policies`` (spec strings or objects, as ``evaluate`` takes them) on the test
    splits (``splits``: names, or a comma-separated string; default every test split) of
    benchmark ``version`` and returns each split's records (old and new). Records go to
    ``out/<version>/<split>/`` (``results.jsonl``; a rerun skips the finished episodes).
    ``limit`` flies at most that many cities, tiles and cases of each split (for smoke runs;
    a limited run is not the benchmark's figure).

    Every policy is checked against every split's env before any episode is flown: an unknown
    split or version, or a policy whose spaces do not match a split's env, raises
    ``ConfigError`` and writes no record."""
    names = _chosen(splits, version)
    if limit is not None and (not isinstance(limit, int) or limit < 1):
        raise ConfigError(f"limit = {limit!r} must be a positive integer or None")
    specs = parse_policies(policies)
    chosen = {n: get_split(n, version) for n in names}
    items = {n: s.items(limit) for n, s in chosen.items()}
    for n, s in chosen.items():
        for p in specs:
            try:
                check_compatible(p, {**p.env_kwargs, **s.env_kwargs}, items[n][0].scenario)
            except ConfigError as e:
                raise ConfigError(f"split {n!r}: {e}") from e
    root = Path(out) / version
    results: dict[str, list[dict[str, Any]]] = {}
    objs = [p.obj if p.obj is not None else p.spec for p in specs]
    named = {p.name: o for p, o in zip(specs, objs)}
    for n, s in chosen.items():
        results[n] = evaluate(
            named,
            items[n],
            out=root / n,
            workers=workers,
            rules=dict(s.env_kwargs),
            progress=progress,
            backend=backend,
            address=address,
        )
        results[n] = [r for r in results[n] if r["policy"] in named]
    return results


def spl(records: Sequence[Mapping[str, Any]]) -> float:
    """Success weighted by path length over ``records`` (this module's docstring)."""
    if not records:
        return math.nan
    total = 0.0
    for r in records:
        lo, p = r.get("optimal_length_m"), r.get("flown_length_m")
        if r["success"] and lo and p:
            total += lo / max(p, lo)
    return total / len(records)


def table(results: Mapping[str, Sequence[Mapping[str, Any]]]) -> list[dict[str, Any]]:
    """One row per (split, policy): episodes, successes, the success rate and its Wilson 95%
    interval, SPL, contacts by kind (buildings, ground, bounds), time-outs, and over the successes
    the mean time to target and flown / optimum (mean, 95% half-width, count)."""
    rows = []
    for split, recs in results.items():
        by: dict[str, list[Mapping[str, Any]]] = {}
        for r in recs:
            by.setdefault(r["policy"], []).append(r)
        for policy, rs in by.items():
            rs = sorted(rs, key=lambda r: (r["scenario"], r["seed"]))
            n, k = len(rs), sum(bool(r["success"]) for r in rs)
            lo, hi = wilson_ci(k, n)
            contacts: dict[str, int] = {}
            for r in rs:
                c = r["collision"]
                if c:
                    kind = "building" if str(c).startswith("building") else str(c)
                    contacts[kind] = contacts.get(kind, 0) + 1
            rows.append(
                dict(
                    split=split,
                    policy=policy,
                    episodes=n,
                    successes=k,
                    success=k / n if n else math.nan,
                    success_lo=lo,
                    success_hi=hi,
                    spl=spl(rs),
                    contacts=contacts,
                    timeouts=sum(bool(r["truncated"]) and not r["success"] for r in rs),
                    time_to_target_s=mean_ci(r["time_to_target_s"] for r in rs),
                    flown_over_optimal=mean_ci(r["length_ratio"] for r in rs),
                )
            )
    return rows


def _ci(m: tuple[float, float, int], fmt: str) -> str:
    mean, half, n = m
    if n == 0:
        return "-"
    return fmt.format(mean) if n == 1 or math.isnan(half) else f"{fmt.format(mean)} ± {fmt.format(half)}"


def table_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """The per-split table (markdown)."""
    head = [
        "split",
        "policy",
        "episodes",
        "success (95% CI)",
        "SPL",
        "contacts",
        "time-outs",
        "time to target (s)",
        "flown / optimum",
    ]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    for r in rows:
        contacts = ", ".join(f"{k} {v}" for k, v in sorted(r["contacts"].items())) or "0"
        lines.append(
            "| "
            + " | ".join(
                [
                    r["split"],
                    f"`{r['policy']}`",
                    str(r["episodes"]),
                    f"{100 * r['success']:.0f}% ({100 * r['success_lo']:.0f}-{100 * r['success_hi']:.0f}%)",
                    f"{r['spl']:.3f}",
                    contacts,
                    str(r["timeouts"]),
                    _ci(r["time_to_target_s"], "{:.1f}"),
                    _ci(r["flown_over_optimal"], "{:.3f}"),
                ]
            )
            + " |"
        )
    return "\n".join(lines) + "\n"


def comparison_markdown(rows: Sequence[Mapping[str, Any]], agent: str, baselines: Sequence[str]) -> str:
    """One line per split: each policy's success and SPL, and by how much ``agent`` trails the
    best of ``baselines`` there (success points and SPL; "-" where it does not trail)."""
    names = list(dict.fromkeys(r["split"] for r in rows))
    pols = list(dict.fromkeys(r["policy"] for r in rows))
    at = {(r["split"], r["policy"]): r for r in rows}
    head = ["split"] + [f"`{p}`" for p in pols] + [f"`{agent}` trails the best baseline by"]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    for s in names:
        cells = [s]
        for p in pols:
            r = at.get((s, p))
            cells.append("-" if r is None else f"{100 * r['success']:.0f}%, SPL {r['spl']:.2f}")
        a = at.get((s, agent))
        base = [at[(s, b)] for b in baselines if (s, b) in at]
        gap = "-"
        if a is not None and base:
            best_s = max(b["success"] for b in base)
            best_spl = max(b["spl"] for b in base)
            parts = []
            if a["success"] < best_s:
                parts.append(f"{100 * (best_s - a['success']):.0f} points of success")
            if a["spl"] < best_spl:
                parts.append(f"SPL {best_spl - a['spl']:.2f}")
            gap = ", ".join(parts) or "-"
        cells.append(gap)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def read_results(
    out: str | os.PathLike[str], version: str = VERSION, splits: str | Sequence[str] | None = None
) -> dict[str, list[dict[str, Any]]]:
    """The records a run left in ``out/<version>/<split>/`` (the splits present)."""
    from drone_buildings.evaluate.records import read_records

    names = _chosen(splits, version)
    return {n: read_records(Path(out) / version / n) for n in names if (Path(out) / version / n).is_dir()}


def describe(version: str = VERSION) -> str:
    """Every split of ``version`` as JSON lines (name, role, what differs, maps, seeds, env)."""
    return "\n".join(json.dumps(s.describe()) for s in all_splits(version).values())


__all__ = ["run", "spl", "table", "table_markdown", "comparison_markdown", "read_results", "describe"]
