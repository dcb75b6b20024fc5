"""The harness: ``evaluate(policies, scenarios, ...)`` checks every spec, plans the episodes the
results folder does not hold yet, writes the scenarios' TOML files, runs the episodes (see
``runners``) and derives ``results.csv`` and ``summary.md`` from the records."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from drone_buildings._core import ConfigError, Scenario
from drone_buildings.evaluate.episode import Task
from drone_buildings.evaluate.policies import check_compatible, parse_policies
from drone_buildings.evaluate.records import (
    RESULTS_CSV,
    RESULTS_JSONL,
    SCENARIO_DIR,
    SUMMARY_MD,
    TRAJECTORY_DIR,
    episode_key,
    read_records,
    safe_name,
    write_csv,
)
from drone_buildings.evaluate.runners import BACKENDS, import_ray, run_tasks
from drone_buildings.evaluate.scenarios import parse_scenarios
from drone_buildings.evaluate.stats import summary_markdown


def _check_writable(out: Path) -> None:
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write-test"
        probe.write_text("ok")
        probe.unlink()
    except OSError as e:
        raise ConfigError(f"output folder {str(out)!r} is not writable: {e}") from e


def evaluate(
    policies: Any,
    scenarios: str | Scenario | Sequence[str | Scenario],
    episodes: int = 1,
    seed: int = 0,
    workers: int | None = None,
    out: str | os.PathLike[str] = "results",
    env_kwargs: Mapping[str, Any] | None = None,
    progress: bool = True,
    backend: str = "local",
    address: str | None = None,
    rules: Mapping[str, Any] | None = None,
) -> list[dict[str, Any]]:
    """Flies every policy on every scenario and returns all records in ``out`` (old and new).

    Args:
        policies: spec strings or objects with ``predict`` (a list, or a dict name -> policy);
            see ``drone_buildings.evaluate.policies``.
        scenarios: scenario specs (``"case1,case2,random:100"``) or ``Scenario`` objects; see
            ``drone_buildings.evaluate.scenarios``.
        episodes: episodes per fixed scenario (reset seeds ``seed .. seed + episodes - 1``);
            each procedural city gets one (seed ``seed``).
        seed: the first reset seed (also the planner's seed for ``planner-pid``).
        workers: worker processes (default: the CPU count; 1 runs in this process).
        out: the results folder; episodes already in ``out/results.jsonl`` are skipped.
        env_kwargs: ``gym.make`` kwargs for every policy (e.g. ``lidar_rays``,
            ``max_episode_s``); a policy's own ``env_kwargs`` override them.
        progress: show tqdm progress bars (one per policy).
        backend: ``"local"`` (spawned worker processes) or ``"ray"`` (one Ray task per episode,
            the same records; see ``docs/ray.md``). With ``"ray"``, ``workers`` caps the episodes
            in flight (default: the cluster's CPUs) and sizes a local Ray instance.
        address: with ``backend="ray"``, the cluster to join (``ray.init(address=...)``, e.g.
            ``"auto"`` or ``"ray://head:10001"``); ``None`` starts a local instance
            (``ray.init(num_cpus=workers)``). If Ray is already initialised in this process,
            that instance is used and left running.

    Raises:
        ConfigError (a ``ValueError``): bad policy or scenario spec, a missing or incompatible
            model file, an unwritable folder, or a folder holding the same episodes run with
            other env kwargs, an unknown backend, or ``backend="ray"`` without Ray installed.
            Raised before any episode runs.
    """
    if backend not in BACKENDS:
        raise ConfigError(f"unknown backend {backend!r}; allowed: {', '.join(BACKENDS)}")
    if backend == "ray":
        import_ray()
    elif address is not None:
        raise ConfigError("address is only used with backend='ray'")
    specs = parse_policies(policies)
    items = parse_scenarios(scenarios, episodes)
    base = dict(env_kwargs or {})
    over = dict(rules or {})
    if any(k in d for d in (base, over) for k in ("scenario", "render_mode")):
        raise ConfigError("env_kwargs and rules must not set scenario or render_mode")
    out_dir = Path(out)
    _check_writable(out_dir)
    kwargs_of = {p.name: {**base, **p.env_kwargs, **over} for p in specs}
    for p in specs:
        check_compatible(p, kwargs_of[p.name], items[0].scenario)

    old = read_records(out_dir)
    done = {episode_key(r["policy"], r["scenario"], r["seed"]): r for r in old}
    tasks: list[Task] = []
    for p in specs:
        kw_json = json.dumps(kwargs_of[p.name], sort_keys=True)
        for it in items:
            first = seed if it.seed is None else it.seed
            for s in range(first, first + it.episodes):
                key = episode_key(p.name, it.name, s)
                if key in done:
                    if done[key].get("env_kwargs") != kw_json:
                        raise ConfigError(
                            f"{out_dir / RESULTS_JSONL} holds episode {key} run with env kwargs "
                            f"{done[key].get('env_kwargs')}, not {kw_json}; use another output folder"
                        )
                    continue
                traj = f"{TRAJECTORY_DIR}/{safe_name(p.name)}/{safe_name(it.name)}-s{s}.npz"
                tasks.append(Task(p, it, s, kwargs_of[p.name], traj, str(out_dir)))

    (out_dir / SCENARIO_DIR).mkdir(exist_ok=True)
    for it in items:
        path = out_dir / SCENARIO_DIR / f"{safe_name(it.name)}.toml"
        if not path.exists():
            path.write_text(f"# record name: {it.name}\n" + it.scenario.to_toml())
    index = {it.name: f"{SCENARIO_DIR}/{safe_name(it.name)}.toml" for it in items}
    idx_path = out_dir / SCENARIO_DIR / "index.json"
    prev = json.loads(idx_path.read_text()) if idx_path.exists() else {}
    idx_path.write_text(json.dumps({**prev, **index}, indent=1, sort_keys=True))

    run_tasks(tasks, specs, out_dir, workers, progress, backend=backend, address=address)
    records = read_records(out_dir)
    write_csv(records, out_dir / RESULTS_CSV)
    (out_dir / SUMMARY_MD).write_text(summary_markdown(records), encoding="utf-8")
    return records
