"""Episode records and the results folder: ``results.jsonl`` (one JSON line per finished episode,
appended and fsynced), ``results.csv`` derived from it, and the file names of the folder.

Every record (``EpisodeRecord``): policy, scenario, family, seed, success, collision (``None`` or
what was hit), time to target (s, successes only), flown length (m), the exact optimal length
with ``OPTIMAL_CLEARANCE_M`` clearance (visibility) and the ratio flown/optimal (successes only),
energy (J), return, steps, episode time (s), final distance (m), max tracking error (m, where the
policy follows a reference, else ``None``), the env kwargs and the trajectory file.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import json
import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

RESULTS_JSONL = "results.jsonl"
RESULTS_CSV = "results.csv"
SUMMARY_MD = "summary.md"
TRAJECTORY_DIR = "trajectories"
SCENARIO_DIR = "scenarios"
#: Trajectory samples are kept every this many seconds of flight (plus the last position).
TRAJECTORY_DT_S = 0.1
#: The clearance of the reference optimum (m): the exact shortest path with 2 m clearance.
OPTIMAL_CLEARANCE_M = 2.0


@dataclasses.dataclass
class EpisodeRecord:
    """One finished episode. Lengths in m, times in s, energy in J."""

    policy: str
    scenario: str
    family: str
    seed: int
    success: bool
    collision: str | None
    time_to_target_s: float | None
    flown_length_m: float
    optimal_length_m: float | None
    length_ratio: float | None
    energy_j: float
    episode_return: float
    steps: int
    episode_time_s: float
    final_distance_m: float
    truncated: bool
    max_tracking_error_m: float | None
    min_clearance_m: float | None
    env_kwargs: str
    trajectory: str
    wall_s: float

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


FIELDS = [f.name for f in dataclasses.fields(EpisodeRecord)]


def episode_key(policy: str, scenario: str, seed: int) -> str:
    return f"{policy}|{scenario}|{seed}"


def read_records(out: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The records in ``out/results.jsonl`` (a torn last line, from a kill mid-write, is ignored)."""
    path = Path(out) / RESULTS_JSONL
    if not path.exists():
        return []
    records = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            try:
                records.append(json.loads(line))
            except json.JSONDecodeError:
                continue
    return records


def write_csv(records: Sequence[Mapping[str, Any]], path: str | os.PathLike[str]) -> None:
    tmp = Path(str(path) + ".tmp")
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in records:
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in FIELDS})
    os.replace(tmp, path)


def safe_name(name: str) -> str:
    """A file-name-safe form of a policy or scenario name, unique by a short hash of the name."""
    s = re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("_")[:60]
    return f"{s}-{hashlib.sha1(name.encode()).hexdigest()[:8]}"


class RecordWriter:
    """Appends records to results.jsonl, one fsynced line each."""

    def __init__(self, out: Path) -> None:
        path = out / RESULTS_JSONL
        if path.exists():  # drop a torn last line (a kill mid-write) so that appends start clean
            data = path.read_bytes()
            if data and not data.endswith(b"\n"):
                with open(path, "r+b") as f:
                    f.truncate(data.rfind(b"\n") + 1)
        self._f = open(path, "a", encoding="utf-8")

    def write(self, rec: Mapping[str, Any]) -> None:
        self._f.write(json.dumps(rec) + "\n")
        self._f.flush()
        os.fsync(self._f.fileno())

    def close(self) -> None:
        self._f.close()
