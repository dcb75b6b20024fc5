"""Statistics of the records: 95% confidence intervals (Student t for means, Wilson score for
success rates), the summary per (policy, scenario family) and its markdown table (``summary.md``)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from drone_buildings._console import plural
from drone_buildings.evaluate.records import OPTIMAL_CLEARANCE_M

_T975 = (
    12.706,
    4.303,
    3.182,
    2.776,
    2.571,
    2.447,
    2.365,
    2.306,
    2.262,
    2.228,
    2.201,
    2.179,
    2.160,
    2.145,
    2.131,
    2.120,
    2.110,
    2.101,
    2.093,
    2.086,
    2.080,
    2.074,
    2.069,
    2.064,
    2.060,
    2.056,
    2.052,
    2.048,
    2.045,
    2.042,
)


def _t_quantile(n: int) -> float:
    """The two-sided 95% Student t quantile for n samples (n - 1 degrees of freedom): the table
    to 30 degrees of freedom, then the Cornish-Fisher expansion (error below 1e-4), so that
    no scipy is needed."""
    df = n - 1
    if df < 1:
        return math.nan
    if df <= len(_T975):
        return _T975[df - 1]
    z = 1.959963984540054
    return (
        z
        + (z**3 + z) / (4 * df)
        + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * df**2)
        + (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / (384 * df**3)
    )


def mean_ci(values: Iterable[float | None]) -> tuple[float, float, int]:
    """Mean and the half-width of its 95% confidence interval (Student t) over the non-None
    values, and their count. ``(nan, nan, 0)`` with no values; half-width ``nan`` with one."""
    v = np.array([x for x in values if x is not None and not (isinstance(x, float) and math.isnan(x))], float)
    if len(v) == 0:
        return math.nan, math.nan, 0
    if len(v) == 1:
        return float(v[0]), math.nan, 1
    return float(v.mean()), _t_quantile(len(v)) * float(v.std(ddof=1)) / math.sqrt(len(v)), len(v)


def wilson_ci(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The 95% Wilson score interval of a proportion (sensible at 0% and 100% too)."""
    if n == 0:
        return math.nan, math.nan
    p = successes / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, centre - half), min(1.0, centre + half)


SUMMARY_METRICS = (
    ("length_ratio", "flown / optimal", "{:.3f}"),
    ("flown_length_m", "flown length (m)", "{:.1f}"),
    ("time_to_target_s", "time to target (s)", "{:.1f}"),
    ("energy_j", "energy (J)", "{:.0f}"),
    ("episode_return", "return", "{:.1f}"),
    ("max_tracking_error_m", "max tracking error (m)", "{:.3f}"),
    ("min_clearance_m", "min clearance (m)", "{:.2f}"),
)


def summarize(records: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One row per (policy, family): episodes, success rate and its Wilson 95% interval,
    collision counts, and mean / 95% half-width / count of each metric in ``SUMMARY_METRICS``
    (length ratio and time to target over successful episodes only)."""
    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for r in records:
        groups.setdefault((r["policy"], r["family"]), []).append(r)
    rows = []
    for (policy, family), rs in groups.items():
        n = len(rs)
        k = sum(bool(r["success"]) for r in rs)
        lo, hi = wilson_ci(k, n)
        collisions: dict[str, int] = {}
        for r in rs:
            if r["collision"]:
                kind = "building" if str(r["collision"]).startswith("building") else str(r["collision"])
                collisions[kind] = collisions.get(kind, 0) + 1
        row: dict[str, Any] = {
            "policy": policy,
            "family": family,
            "episodes": n,
            "successes": k,
            "success_rate": k / n,
            "success_lo": lo,
            "success_hi": hi,
            "timeouts": sum(bool(r["truncated"]) and not r["success"] for r in rs),
            "collisions": collisions,
        }
        for key, _, _ in SUMMARY_METRICS:
            row[key] = mean_ci(r.get(key) for r in rs)
        rows.append(row)
    rows.sort(key=lambda r: (_family_order(r["family"]), r["family"], r["policy"]))
    return rows


def _family_order(family: str) -> int:
    return {"case1": 0, "case2": 1, "random": 3}.get(family, 2)


def _fmt_ci(m: tuple[float, float, int], fmt: str) -> str:
    mean, half, n = m
    if n == 0:
        return "-"
    if n == 1 or math.isnan(half):
        return fmt.format(mean)
    return f"{fmt.format(mean)} ± {fmt.format(half)}"


def summary_markdown(records: Sequence[Mapping[str, Any]]) -> str:
    """The summary table (markdown): each policy on each scenario family, mean ± 95% CI."""
    rows = summarize(records)
    head = ["family", "policy", "episodes", "success (95% CI)", "collisions", "timeouts"] + [
        label for _, label, _ in SUMMARY_METRICS
    ]
    lines = [
        "# Evaluation summary",
        "",
        f"{plural(len(records), 'episode')}. Values are mean ± half-width of the 95% confidence interval "
        "(Student t; success rate: Wilson score interval). Flown / optimal and time to target "
        f"are over successful episodes; optimal = exact shortest path with {OPTIMAL_CLEARANCE_M:g} m "
        "clearance (visibility graph).",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "|".join("---" for _ in head) + "|",
    ]
    for r in rows:
        coll = ", ".join(f"{k} {v}" for k, v in sorted(r["collisions"].items())) or "0"
        cells = [
            r["family"],
            f"`{r['policy']}`",
            str(r["episodes"]),
            f"{100 * r['success_rate']:.0f}% ({100 * r['success_lo']:.0f}-{100 * r['success_hi']:.0f}%)",
            coll,
            str(r["timeouts"]),
        ] + [_fmt_ci(r[key], fmt) for key, _, fmt in SUMMARY_METRICS]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
