"""Quick batched evaluation of a stable-baselines3 agent, for training and for docs/learning.md.

``run_family(model, n, scenario, env_kwargs, seed=s)`` flies one episode in each of the ``n``
envs of one Rust batch (env ``i`` reset with seed ``s + i``; for ``scenario="random"`` that is
city ``s + i``), the policy deterministic, and returns one record per episode: success, the
contact if any, stall, time-out, flown length, the exact optimum (2 m clearance) and the time.
``summary(records)`` gives the family's success rate, crashes, stalls, time-outs, and over the
successes the mean and the largest flown length over the optimum and the mean time to target.

``ValidationCallback`` runs such an evaluation inside stable-baselines3's ``learn`` every
``every`` steps on validation episodes (cities and paper-case seeds that neither the training
nor the held-out test draws), keeps the checkpoint with the best score, and logs
``validation/*``. ``WallClockCallback`` stops ``learn`` after a wall-clock budget. The full
comparison with the baselines, with confidence intervals, is ``drone-buildings evaluate``
(docs/evaluation.md).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

#: Reset seeds of the validation cities (training draws from 1,000,000 up, the test is 0..99).
VALIDATION_CITY_SEED = 5_000_000
#: Reset seeds of the validation episodes of the paper cases (the test uses 0..9).
VALIDATION_CASE_SEED = 100


def _is_recurrent(model: Any) -> bool:
    return type(model).__name__ == "RecurrentPPO"


def run_family(model: Any, n: int, scenario: Any, env_kwargs: dict, seed: int = 0) -> list[dict]:
    """One deterministic episode in each of the ``n`` envs of a batch (env ``i``: seed ``seed + i``;
    ``scenario`` a list of ``n`` puts env ``i`` on entry ``i``)."""
    from drone_buildings.sb3 import make_vec_env

    venv = make_vec_env(n, scenario=scenario, **env_kwargs)
    try:
        venv.seed(seed)
        obs = venv.reset()
        optimal = [venv.core.scenario(i).optimal_length(2.0) for i in range(n)]
        out: list[dict | None] = [None] * n
        recurrent = _is_recurrent(model)
        state, starts = None, np.ones(n, dtype=bool)
        while any(o is None for o in out):
            if recurrent:
                act, state = model.predict(obs, state=state, episode_start=starts, deterministic=True)
            else:
                act, _ = model.predict(obs, deterministic=True)
            obs, _, dones, infos = venv.step(act)
            starts = dones
            for i in np.flatnonzero(dones):
                if out[i] is None:
                    inf = infos[i]
                    out[i] = dict(
                        seed=int(seed + i),
                        success=bool(inf["is_success"]),
                        collision=inf["collision"],
                        stalled=bool(inf.get("stalled", False)),
                        timeout=bool(inf["TimeLimit.truncated"]),
                        path_length=float(inf["path_length"]),
                        optimal=float(optimal[i]),
                        time=float(inf["time"]),
                    )
        return out  # type: ignore[return-value]
    finally:
        venv.close()


def summary(rows: list[dict]) -> dict:
    """Success rate, crashes, stalls, time-outs; flown over optimal and time over the successes."""
    ok = [r for r in rows if r["success"]]
    ratio = [r["path_length"] / r["optimal"] for r in ok]
    return dict(
        episodes=len(rows),
        success=len(ok) / len(rows) if rows else 0.0,
        crashes=sum(r["collision"] is not None for r in rows),
        stalls=sum(r["stalled"] for r in rows),
        timeouts=sum(r["timeout"] for r in rows),
        flown_over_optimal=float(np.mean(ratio)) if ratio else None,
        flown_over_optimal_max=float(np.max(ratio)) if ratio else None,
        time_to_target=float(np.mean([r["time"] for r in ok])) if ok else None,
    )


def evaluate_families(
    model: Any, env_kwargs: dict, cities: int, case_seeds: int, city_seed: int, case_seed: int, randomize: float = 0.05
) -> dict:
    """``random`` (cities ``city_seed ..``), ``case1`` and ``case2`` (reset seeds ``case_seed ..``
    with ``randomize``, so that each seed is another episode): each family's ``summary``."""
    kw = {k: v for k, v in env_kwargs.items() if k not in ("scenario", "target_distance", "city")}
    res: dict = {}
    if cities:
        res["random"] = summary(run_family(model, cities, "random", kw, seed=city_seed))
    for case in ("case1", "case2"):
        if case_seeds:
            res[case] = summary(run_family(model, case_seeds, case, {**kw, "randomize": randomize}, seed=case_seed))
    return res


def evaluate_split(
    model: Any,
    env_kwargs: dict,
    split: str = "validation",
    cities: int | None = None,
    realism_cities: int = 100,
    version: str | None = None,
) -> dict:
    """The benchmark's ``split`` (docs/benchmark.md) in batches: ``"cities"`` (its procedural
    cities, the first ``cities`` of them, default all), ``"tiles"`` (its real-map tiles and
    missions) and, with ``realism_cities``, ``"cities-realism"`` (that many of its cities under
    the realism the train split draws per episode); each family's ``summary``. The split's rules
    (``benchmark.RULES``) go over the agent's ``env_kwargs``."""
    from drone_buildings import benchmark

    sp = benchmark.get_split(split, version or benchmark.VERSION)
    kw = {k: v for k, v in env_kwargs.items() if k not in ("scenario", "target_distance", "city")}
    kw.update(sp.env_kwargs)
    res: dict = {}
    n = len(sp.city_seeds) if cities is None else min(cities, len(sp.city_seeds))
    if n:
        res["cities"] = summary(
            run_family(model, n, "random", {**kw, "city": dict(sp.city or {})}, seed=sp.city_seeds.start)
        )
    tiles = [benchmark.tile(r, c, p) for (r, c) in sp.tiles for p in sp.pairs]
    if tiles:
        res["tiles"] = summary(run_family(model, len(tiles), tiles, kw, seed=sp.pairs.start if sp.pairs else 0))
    m = min(realism_cities, len(sp.city_seeds))
    if m:
        res["cities-realism"] = summary(
            run_family(
                model,
                m,
                "random",
                {**kw, **benchmark.train_realism(), "city": dict(sp.city or {})},
                seed=sp.city_seeds.start,
            )
        )
    return res


def score(families: dict) -> float:
    """The validation score: the sum of the families' success rates (each family weighs the same),
    less a hundredth of the mean flown-over-optimal excess (a tie-break toward shorter flights)."""
    s = sum(f["success"] for f in families.values())
    excess = [f["flown_over_optimal"] - 1.0 for f in families.values() if f["flown_over_optimal"] is not None]
    return s - 0.01 * (float(np.mean(excess)) if excess else 1.0)


def _callback_base() -> type:
    try:
        from stable_baselines3.common.callbacks import BaseCallback
    except ImportError:  # the callbacks need the sb3 extra; the rest of the module does not
        return object
    return BaseCallback


class WallClockCallback(_callback_base()):  # type: ignore[misc]
    """Stops ``learn`` once ``minutes`` of wall-clock time have passed since training started."""

    def __init__(self, minutes: float, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.seconds = 60.0 * minutes
        self.t0 = 0.0
        self.stopped_at: int | None = None

    def _on_training_start(self) -> None:
        self.t0 = time.perf_counter()

    def _on_step(self) -> bool:
        if time.perf_counter() - self.t0 < self.seconds:
            return True
        self.stopped_at = int(self.num_timesteps)
        if self.verbose:
            print(f"wall-clock budget of {self.seconds / 60:.1f} min reached at {self.num_timesteps} steps", flush=True)
        return False


class ValidationCallback(_callback_base()):  # type: ignore[misc]
    """Every ``every`` steps, evaluates the policy on the validation episodes
    (``evaluate_families`` with ``VALIDATION_CITY_SEED`` and ``VALIDATION_CASE_SEED``, or with
    ``split`` the benchmark's split through ``evaluate_split``) and saves
    it to ``best_path`` when its ``score`` is the best so far; ``history`` holds every evaluation."""

    def __init__(
        self,
        env_kwargs: dict,
        best_path: str | Path,
        every: int = 1_000_000,
        cities: int = 100,
        case_seeds: int = 10,
        verbose: int = 0,
        split: str | None = None,
        version: str | None = None,
        realism_cities: int = 100,
    ) -> None:
        super().__init__(verbose)
        self.env_kwargs = dict(env_kwargs)
        self.best_path = Path(best_path)
        self.every, self.cities, self.case_seeds = int(every), int(cities), int(case_seeds)
        # with split: the benchmark's split (evaluate_split) instead of cities and paper cases
        self.split, self.version, self.realism_cities = split, version, int(realism_cities)
        self.best_score = -np.inf
        self.best_steps: int | None = None
        self.history: list[dict] = []
        self._next = self.every

    def evaluate(self) -> dict:
        t0 = time.perf_counter()
        if self.split is not None:
            fam = evaluate_split(
                self.model,
                self.env_kwargs,
                self.split,
                cities=self.cities,
                realism_cities=self.realism_cities,
                version=self.version,
            )
        else:
            fam = evaluate_families(
                self.model, self.env_kwargs, self.cities, self.case_seeds, VALIDATION_CITY_SEED, VALIDATION_CASE_SEED
            )
        sc = score(fam)
        row = dict(
            steps=int(self.num_timesteps),
            score=sc,
            wall_s=round(time.perf_counter() - t0, 2),
            **{f"{k}_success": v["success"] for k, v in fam.items()},
        )
        self.history.append(row)
        for k, v in fam.items():
            self.logger.record(f"validation/{k}_success", v["success"])
        self.logger.record("validation/score", sc)
        if sc > self.best_score:
            self.best_score, self.best_steps = sc, int(self.num_timesteps)
            self.model.save(self.best_path)
        if self.verbose:
            rates = ", ".join(f"{k} {v['success']:.0%}" for k, v in fam.items())
            print(
                f"validation at {self.num_timesteps} steps: {rates} (score {sc:.3f}, best at {self.best_steps})",
                flush=True,
            )
        return row

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self._next += self.every
            self.evaluate()
        return True

    def _on_training_end(self) -> None:
        # the last policy is a candidate too
        if not self.history or self.history[-1]["steps"] != self.num_timesteps:
            self.evaluate()
