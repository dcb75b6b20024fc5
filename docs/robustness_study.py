"""The planner + PID baseline (``PlannerPidPolicy("hybrid")``, full knowledge) under observation
noise and wind, with its state estimator and disturbance observer: one row per scenario, speed,
wind and noise, with success (target reached without contact) and the true maximum and RMS
tracking error over the episodes.

The tracking error is measured on the env's true state (``env.unwrapped.core.state()``), which
the policy never sees, against the trajectory's reference at the same time, after take-off
(from the end of Region I, as the pilot's own metrics). ``python docs/robustness_study.py``
runs the whole table (a few minutes on two cores); ``--quick`` a small part of it;
``--only noise|wind`` one half; ``--without`` the same flights on the raw observation.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp

import drone_buildings  # noqa: F401  (registers the env)
import gymnasium as gym
import numpy as np
from drone_buildings import Scenario
from drone_buildings.baselines import PlannerPidPolicy, fly_episode

NOISE_FULL = {"position": 0.5, "velocity": 0.2, "attitude": 0.02, "rates": 0.05}
NOISE_TENTH = {k: v / 10 for k, v in NOISE_FULL.items()}
WINDS = {"none": None, "3 m/s": (3.0, 0.0, 0.0), "6 m/s + gusts 1.5": {"velocity": (6.0, 0.0, 0.0), "gust": 1.5}}


OFF = {"obs_noise": {"position": 0.0, "velocity": 0.0, "attitude": 0.0, "rates": 0.0}, "disturbance_observer": False}


def fly(scenario: str | int, speed: float, wind: str, noise: str, seed: int, estimator: bool = True) -> dict:
    """One episode from env seed ``seed``; ``scenario`` a name or the seed of a procedural
    city; ``estimator=False`` flies the policy on the raw observation (told no noise, no
    disturbance observer), as before the estimator."""
    sc = scenario if isinstance(scenario, str) else Scenario.random(seed=scenario)
    kw = {}
    if WINDS[wind] is not None:
        kw["wind"] = WINDS[wind]
    if noise != "none":
        kw["obs_noise"] = NOISE_FULL if noise == "full" else NOISE_TENTH
    env = gym.make("DroneBuildings-v0", scenario=sc, **kw)
    policy = PlannerPidPolicy("hybrid", speed=speed, record=False, **({} if estimator else OFF))
    errs = []

    def measure(k: int, info: dict, done: bool) -> None:
        # after step k: the true position against the trajectory's reference at that time
        core = env.unwrapped.core
        t = k * core.dt
        if k and t >= policy.trajectory.takeoff_duration:
            p, _, _ = policy.trajectory.sample(t)
            errs.append(float(np.linalg.norm(core.state()[:3] - p)))

    info = fly_episode(env, policy, seed=seed, on_step=measure)["info"]
    e = np.asarray(errs)
    # an episode that ends before the take-off does has no tracking error to report (NaN)
    return {
        "success": bool(info["is_success"]) and info["collision"] is None,
        "collision": info["collision"],
        "max": float(e.max()) if errs else float("nan"),
        "rms": float(np.sqrt(np.mean(e * e))) if errs else float("nan"),
        "t": float(info["time"]),
    }


def cells(only: str | None, quick: bool) -> list[tuple]:
    """(scenario, speed, wind, noise, seed): the paper's cases from seeds 0-2, city k from
    seed k (the noise's stream follows the seed; the filter's error does not depend on the
    path, so one seed for all would give every city the same error)."""
    out = []
    seeds = range(2 if quick else 3)
    cities = list(range(3 if quick else 20))
    if only in (None, "noise"):
        for noise in ("full", "tenth"):
            for sc in ("case1", "case2"):
                for seed in seeds:
                    out.append((sc, 1.0, "none", noise, seed))
            for k in cities:
                out.append((k, 1.0, "none", noise, k))
    if only in (None, "wind"):
        for wind in ("3 m/s", "6 m/s + gusts 1.5"):
            for sc in ("case1", "case2"):
                for speed in (1.0, 3.0):
                    for seed in seeds:
                        out.append((sc, speed, wind, "none", seed))
    return out


def _run(c: tuple) -> tuple:
    return c, fly(*c[:5], estimator=c[5])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--only", choices=("noise", "wind"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--without", action="store_true", help="fly without the estimator (the raw observation)")
    a = ap.parse_args()
    todo = [(*c, not a.without) for c in cells(a.only, a.quick)]
    with mp.Pool(a.workers) as pool:
        results = pool.map(_run, todo, chunksize=1)
    # one row per scenario group: the procedural cities are summarised together
    rows: dict[tuple, list[dict]] = {}
    for (sc, speed, wind, noise, _seed, _est), r in results:
        name = sc if isinstance(sc, str) else "cities"
        rows.setdefault((name, speed, wind, noise), []).append(r)
    print(
        "estimator "
        + ("off (raw observation)" if a.without else "on")
        + "; max and RMS: median over the flights, worst: the largest max"
    )
    print(
        f"{'scenario':12} {'speed':>5} {'wind':18} {'noise':6} {'success':>8} {'max err cm':>10} {'worst cm':>9} {'RMS cm':>7}"
    )

    def cm(v: list[float], f) -> str:
        v = [x for x in v if np.isfinite(x)]
        return f"{f(v):.1f}" if v else "-"

    for (name, speed, wind, noise), rs in rows.items():
        ok = sum(r["success"] for r in rs)
        mx = [100 * r["max"] for r in rs]
        rms = [100 * r["rms"] for r in rs]
        line = f"{name:12} {speed:5g} {wind:18} {noise:6} {ok:>4}/{len(rs):<3} {cm(mx, np.median):>10} {cm(mx, max):>9} {cm(rms, np.median):>7}"
        hits = [r for r in rs if r["collision"] is not None]
        if hits:
            kinds = sorted({r["collision"] for r in hits})
            line += f"  contact: {', '.join(kinds)} x{len(hits)}, at {min(r['t'] for r in hits):.2f}-{max(r['t'] for r in hits):.2f} s"
        print(line)


if __name__ == "__main__":
    main()
