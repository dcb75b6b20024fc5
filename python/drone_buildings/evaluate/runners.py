"""Runners: the tasks of a run flown by local worker processes or by Ray tasks, one record
appended to ``results.jsonl`` per finished episode.

- ``local``: a ``spawn`` process pool (so it behaves the same on every platform and never forks
  the Rust thread pool) of ``workers`` processes; ``workers=1`` flies in this process.
- ``ray``: one Ray task per episode, on a local instance or a cluster (docs/ray.md).

Either way, policy objects that do not pickle fly in this process meanwhile.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import multiprocessing
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from drone_buildings._core import ConfigError
from drone_buildings.evaluate.episode import Task, run_episode, worker_init
from drone_buildings.evaluate.policies import PolicySpec
from drone_buildings.evaluate.records import RESULTS_CSV, RecordWriter, episode_key, read_records, write_csv

BACKENDS = ("local", "ray")
#: Ray re-runs an episode whose worker process died this many times before giving up on it.
RAY_MAX_RETRIES = 3
#: Episodes submitted per cluster CPU at a time.
RAY_TASKS_PER_CPU = 4

_RAY_WORKER_READY = False


def import_ray() -> Any:
    """The ``ray`` module; ``ConfigError`` naming the extra to install if it is missing."""
    try:
        import ray
    except ImportError as e:
        raise ConfigError("backend 'ray' needs Ray: pip install 'drone-buildings[ray]'") from e
    return ray


def _bars(tasks: Sequence[Task], specs: Sequence[PolicySpec], progress: bool) -> dict[str, Any]:
    if not progress:
        return {}
    try:
        from tqdm.auto import tqdm
    except ImportError:  # pragma: no cover
        return {}
    counts = {p.name: 0 for p in specs}
    for t in tasks:
        counts[t.policy.name] += 1
    width = max(len(n) for n in counts)
    return {
        name: tqdm(total=n, desc=f"{name:<{width}}", position=i, unit="ep", leave=True, dynamic_ncols=True)
        for i, (name, n) in enumerate(counts.items())
    }


def run_tasks(
    tasks: list[Task],
    specs: Sequence[PolicySpec],
    out: Path,
    workers: int | None,
    progress: bool,
    backend: str = "local",
    address: str | None = None,
) -> None:
    """Flies ``tasks`` with ``backend`` and appends their records to ``out/results.jsonl``; rewrites
    ``results.csv`` at the end, also when interrupted."""
    if not tasks:
        return
    if backend == "ray":
        _run_tasks_ray(tasks, specs, out, workers, progress, address)
        return
    workers = (os.cpu_count() or 1) if workers is None else workers
    if workers < 1:
        raise ConfigError(f"workers must be >= 1; got {workers}")
    workers = min(workers, len(tasks))
    bars = _bars(tasks, specs, progress)
    writer = RecordWriter(out)

    def done(rec: dict[str, Any]) -> None:
        writer.write(rec)
        bar = bars.get(rec["policy"])
        if bar is not None:
            bar.set_postfix_str(f"{rec['scenario']} {'ok' if rec['success'] else rec['collision'] or 'timeout'}")
            bar.update(1)

    try:
        remote = [t for t in tasks if workers > 1 and t.policy.picklable]
        local = [t for t in tasks if not (workers > 1 and t.policy.picklable)]
        if not remote:
            for t in local:
                done(run_episode(t))
            return
        ctx = multiprocessing.get_context("spawn")
        with cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=worker_init) as pool:
            futures = {pool.submit(run_episode, t) for t in remote}
            try:
                for t in local:
                    done(run_episode(t))
                    for f in [f for f in futures if f.done()]:
                        futures.discard(f)
                        done(f.result())
                for f in cf.as_completed(futures):
                    done(f.result())
            except BaseException:
                for f in futures:
                    f.cancel()
                raise
    finally:
        writer.close()
        for bar in bars.values():
            bar.close()
        write_csv(read_records(out), out / RESULTS_CSV)


def _ray_episode(task: Task) -> tuple[dict[str, Any], bytes]:
    """A Ray task: flies one episode into a scratch folder on the worker's node and returns the
    record with the trajectory file's bytes, which the driver writes (the nodes of a cluster do not
    share the driver's results folder)."""
    import tempfile

    global _RAY_WORKER_READY
    if not _RAY_WORKER_READY:
        worker_init()
        _RAY_WORKER_READY = True
    with tempfile.TemporaryDirectory(prefix="drone-buildings-ep-") as tmp:
        rec = run_episode(dataclasses.replace(task, out=tmp))
        data = (Path(tmp) / task.trajectory).read_bytes()
    return rec, data


def _run_tasks_ray(
    tasks: list[Task], specs: Sequence[PolicySpec], out: Path, workers: int | None, progress: bool, address: str | None
) -> None:
    """Episodes as Ray tasks (``num_cpus=1``, retried ``RAY_MAX_RETRIES`` times if their worker
    dies). The driver appends one record per finished episode, at most once per (policy,
    scenario, seed). Policy objects that cannot be pickled fly in this process meanwhile, as with
    the local backend."""
    ray = import_ray()
    if workers is not None and workers < 1:
        raise ConfigError(f"workers must be >= 1; got {workers}")
    started = False
    if not ray.is_initialized():
        init: dict[str, Any] = {"include_dashboard": False} if address is None else {}
        if address is None:
            init["num_cpus"] = workers or os.cpu_count() or 1
        try:
            ray.init(address=address, log_to_driver=True, **init)
        except (ConnectionError, ValueError, RuntimeError) as e:
            raise ConfigError(f"cannot start or join Ray (address {address!r}): {e}") from e
        started = True
    # Episodes in flight: a few per CPU keep every worker's queue full (an episode is often
    # shorter than a scheduling round trip); ``workers`` is an exact cap unless it sized the local
    # instance we started (which then runs ``workers`` episodes at a time anyway).
    if workers is not None and not (started and address is None):
        in_flight = workers
    else:
        in_flight = RAY_TASKS_PER_CPU * max(1, int(ray.cluster_resources().get("CPU", 1)))
    remote_fn = ray.remote(num_cpus=1, max_retries=RAY_MAX_RETRIES)(_ray_episode)

    bars = _bars(tasks, specs, progress)
    writer = RecordWriter(out)
    written: set[str] = set()

    def done(rec: dict[str, Any], traj: bytes | None) -> None:
        key = episode_key(rec["policy"], rec["scenario"], rec["seed"])
        if key in written:  # a re-executed task: the episode is in the file already
            return
        if traj is not None:
            path = out / rec["trajectory"]
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(path.name + ".tmp")
            tmp.write_bytes(traj)
            os.replace(tmp, path)
        writer.write(rec)
        written.add(key)
        bar = bars.get(rec["policy"])
        if bar is not None:
            bar.set_postfix_str(f"{rec['scenario']} {'ok' if rec['success'] else rec['collision'] or 'timeout'}")
            bar.update(1)

    remote = [t for t in tasks if t.policy.picklable]
    local = [t for t in tasks if not t.policy.picklable]
    queue = list(reversed(remote))
    pending: list[Any] = []

    def fill() -> None:
        while queue and len(pending) < in_flight:
            pending.append(remote_fn.remote(queue.pop()))

    def collect(block: bool) -> None:
        """Records the finished tasks (waits for one if ``block``) and tops the window up."""
        if pending:
            ready, rest = ray.wait(pending, num_returns=1 if block else len(pending), timeout=None if block else 0)
            pending[:] = rest
            for ref in ready:
                rec, traj = ray.get(ref)
                done(rec, traj)
        fill()

    try:
        fill()
        for t in local:
            done(run_episode(t), None)
            collect(block=False)
        while pending:
            collect(block=True)
    except BaseException:
        for ref in pending:
            try:
                ray.cancel(ref, force=True)
            except Exception:  # pragma: no cover - already finished or gone
                pass
        raise
    finally:
        writer.close()
        for bar in bars.values():
            bar.close()
        write_csv(read_records(out), out / RESULTS_CSV)
        if started:
            ray.shutdown()
