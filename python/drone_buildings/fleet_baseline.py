"""The deconflicting fleet baseline (docs/fleet-baseline.md): prioritised planning in space and
time, flown by one PID pilot a drone through the fleet.

::

    from drone_buildings.fleet_baseline import fly_fleet

    rec = fly_fleet("random", n_drones=8, seed=3)
    rec["fleet"]["success"], rec["fleet"]["min_separation"], rec["fleet"]["makespan"]

Each drone plans alone on the exact visibility graph (the single-drone baseline's path and
flight path at ``speed``); then, drone 0 first, each gets the smallest start delay on a grid of
``delay_step`` seconds that keeps its reference ``separation`` metres from every drone before
it at every physics step, waiting on the ground until then. ``deconflict=False`` flies the same
plans at once with no delays, each drone as if it were alone: the conflicts that the delays
remove. The core does the planning and the flight (``_core.fly_fleet_baseline``, the GIL
released); ``_core.FleetPilot`` gives the same pilot step by step.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

from drone_buildings._core import CoreFleet, fly_fleet_baseline

#: The time limit of every drone unless told, s: a delayed drone waits on the ground, so the
#: single env's limit (made for one drone at 1 m/s) is too short for the later drones of a fleet.
DEFAULT_MAX_EPISODE_S = 3600.0
#: The kinds of contact a drone's flight can end with, as counted in ``fleet["contacts"]``.
CONTACT_KINDS = ("drone", "building", "ground", "out_of_bounds")


def _kind(collision: str | None) -> str | None:
    return None if collision is None else collision.split(" ")[0]


def summarise(flight: dict[str, Any]) -> dict[str, Any]:
    """The records of one flight of ``_core.fly_fleet_baseline``: ``drones``, each drone's
    record with ``contact`` (its kind: ``"drone"``, ``"building"``, ``"ground"``,
    ``"out_of_bounds"`` or None) and ``flown_over_optimal`` (flown length over the exact
    optimum, for a drone that reached its target); and ``fleet``: ``success`` (every drone
    reached), ``reached`` (how many), ``contacts`` (drones ended by each kind), ``truncated``,
    ``min_separation`` (m, the fleet's: two flying drones' centres), ``makespan`` (s, the last
    drone's end), ``flown_over_optimal`` (the mean over the drones that reached, or None), and
    the plan's ``planned_min_separation``, ``planned_makespan``, ``planned_conflicts``."""
    drones = []
    for d in flight["drones"]:
        r = dict(d)
        r["contact"] = _kind(d["collision"])
        ok = d["success"] and d["optimal_length"] > 0
        r["flown_over_optimal"] = d["flown_length"] / d["optimal_length"] if ok else None
        drones.append(r)
    kinds = Counter(r["contact"] for r in drones if r["contact"] is not None)
    ratios = [r["flown_over_optimal"] for r in drones if r["flown_over_optimal"] is not None]
    sep = flight["min_separation"]
    fleet = dict(
        n_drones=len(drones),
        success=bool(flight["success"]),
        reached=sum(r["success"] for r in drones),
        contacts={k: kinds.get(k, 0) for k in CONTACT_KINDS},
        truncated=sum(r["truncated"] for r in drones),
        min_separation=sep if math.isfinite(sep) else None,
        makespan=flight["makespan"],
        flown_over_optimal=sum(ratios) / len(ratios) if ratios else None,
        planned_min_separation=flight["planned_min_separation"]
        if math.isfinite(flight["planned_min_separation"])
        else None,
        planned_makespan=flight["planned_makespan"],
        planned_conflicts=[list(p) for p in flight["planned_conflicts"]],
    )
    return dict(drones=drones, fleet=fleet)


def fly_fleet(
    scenario: Any = "random",
    *,
    n_drones: int | None = None,
    missions: list[Any] | None = None,
    seed: int | None = 0,
    deconflict: bool = True,
    speed: float = 1.0,
    separation: float = 2.0,
    delay_step: float = 0.25,
    clearance: float = 2.0,
    max_episode_s: float = DEFAULT_MAX_EPISODE_S,
    **env_kwargs: Any,
) -> dict[str, Any]:
    """One episode of a fleet on ``scenario`` (a built-in name, ``"random"`` or a ``Scenario``)
    with ``n_drones`` (missions drawn from the seed, drone 0 on the scenario's own) or
    ``missions``, from ``reset(seed)``, flown by the fleet baseline; returns ``summarise``'s
    records. ``deconflict``, ``speed``, ``separation``, ``delay_step`` and ``clearance`` are
    ``_core.FleetPilot.build``'s; other keyword arguments are the env's (the baseline flies
    ``action_type="rotor"`` at ``control_hz=100`` with ``observation="state"``). A bad value
    raises ``ConfigError`` naming what is allowed; a mission the exact planner cannot serve,
    ``PlanningError``."""
    env_kwargs.setdefault("neighbours", 0)  # the pilots read only the single env's part of a row
    fleet = CoreFleet(
        scenario=scenario,
        n_drones=n_drones,
        missions=missions,
        max_episode_s=max_episode_s,
        **env_kwargs,
    )
    flight = fly_fleet_baseline(
        fleet,
        seed,
        speed=speed,
        separation=separation,
        delay_step=delay_step,
        clearance=clearance,
        deconflict=deconflict,
    )
    return summarise(flight)
