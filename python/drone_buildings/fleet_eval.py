"""Fleet episodes flown and recorded: per drone (success, what it touched, time, flown length and
the exact optimum of its mission) and per fleet (every drone reached, contacts by kind, the
minimum separation, the makespan, flown / optimum); docs/fleets.md.

    drone-buildings fleet-eval --policy deconflict --policy sb3:runs/fleet/model.zip --drones 4 --cities 20 --out runs/fleet-eval
    python -m drone_buildings.fleet_eval --policy hover --drones 4 --cities 5 --json

A policy is a callable ``policy(observations: dict[agent, array]) -> dict[agent, action]``, or one
of the names ``hover`` (zero actions), ``random`` (uniform actions from a seeded generator),
``sb3:<path>`` (a stable-baselines3 zip with its ``model.fleet.json`` beside it, which gives the
fleet's arguments; acting deterministically, one batch per step for every drone),
``deconflict`` (the deconflicting baseline, ``fleet_baseline.fly_fleet``, at ``speed``) and
``undelayed`` (the same plans flown at once, without the delays). With ``out``, every record
goes to ``out/fleet_results.jsonl`` as it is flown, and a rerun into the same folder flies only
the episodes not recorded there yet (a record is keyed by policy, scenario, drones, speed and
seed).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from drone_buildings._core import ConfigError, Scenario

#: The exact optimum's clearance, m (the single env's flown / optimum uses the same).
OPTIMUM_CLEARANCE_M = 2.0
#: Cities of the held-out test (reset seeds; training draws from 1,000,000 up).
TEST_CITY_SEEDS = range(0, 100)
#: The fleet baselines by name: ``fleet_baseline.fly_fleet``'s ``deconflict`` argument.
BASELINES = {"deconflict": True, "undelayed": False}
#: The records' file in an ``out`` folder.
FLEET_RESULTS_JSONL = "fleet_results.jsonl"

Policy = Callable[[dict[str, np.ndarray]], dict[str, Any]]


@dataclasses.dataclass
class DroneRecord:
    agent: str
    start: list[float]
    target: list[float]
    success: bool
    #: what ended it badly: "building K", "ground", "out_of_bounds", "drone K", or None
    collision: str | None
    truncated: bool
    time_s: float
    path_length_m: float
    #: the mission's exact shortest path at 2 m clearance in the plane of flight, m (None when
    #: there is none)
    optimum_m: float | None

    @property
    def contact_kind(self) -> str | None:
        return None if self.collision is None else self.collision.split(" ")[0]


@dataclasses.dataclass
class FleetRecord:
    scenario: str
    seed: int
    n_drones: int
    drones: list[DroneRecord]
    min_separation_m: float
    steps: int

    @property
    def fleet_success(self) -> bool:
        return all(d.success for d in self.drones)

    @property
    def contacts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for d in self.drones:
            if d.contact_kind is not None:
                out[d.contact_kind] = out.get(d.contact_kind, 0) + 1
        return out

    @property
    def makespan_s(self) -> float | None:
        """When the last drone arrived, s (None unless every drone did)."""
        return max(d.time_s for d in self.drones) if self.fleet_success else None

    @property
    def flown_over_optimum(self) -> float | None:
        """Mean flown / optimum over the drones that arrived."""
        r = [d.path_length_m / d.optimum_m for d in self.drones if d.success and d.optimum_m]
        return float(np.mean(r)) if r else None

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> FleetRecord:
        """A record from ``as_dict``'s dict (the derived fields are recomputed)."""
        names = {f.name for f in dataclasses.fields(DroneRecord)}
        drones = [DroneRecord(**{k: v for k, v in x.items() if k in names}) for x in d["drones"]]
        sep = d["min_separation_m"]
        return cls(
            d["scenario"], int(d["seed"]), int(d["n_drones"]), drones, math.inf if sep is None else sep, d["steps"]
        )

    def as_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d.update(
            fleet_success=self.fleet_success,
            contacts=self.contacts,
            makespan_s=self.makespan_s,
            flown_over_optimum=self.flown_over_optimum,
        )
        return d


def optimum_m(scenario: Scenario, start: Iterable[float], target: Iterable[float]) -> float | None:
    """The exact shortest path of one mission on ``scenario``'s map, m."""
    try:
        return float(scenario.with_ends(list(start), list(target)).optimal_length(OPTIMUM_CLEARANCE_M))
    except Exception:  # noqa: BLE001 - no path at the clearance: recorded as None
        return None


def load_policy(spec: str | Policy, seed: int = 0) -> tuple[Policy, dict[str, Any]]:
    """A policy and the fleet arguments it needs (``sb3:``'s ``model.fleet.json``; ``{}``)."""
    if callable(spec):
        return spec, {}
    if spec == "hover":
        return (lambda obs: {a: np.zeros(4, np.float32) for a in obs}), {}
    if spec == "random":
        rng = np.random.default_rng(seed)
        return (lambda obs: {a: rng.uniform(-1, 1, 4).astype(np.float32) for a in obs}), {}
    if spec.startswith("sb3:"):
        path = Path(spec[4:])
        sidecar = path.with_name("model.fleet.json")
        if not sidecar.is_file():
            raise ConfigError(f"{spec}: no model.fleet.json beside {path} (the fleet arguments the agent needs)")
        kwargs = json.loads(sidecar.read_text())
        from drone_buildings.checkpoints import load_sb3
        from drone_buildings.fleet import parallel_env

        env = parallel_env(scenario="case1", **kwargs)
        model = load_sb3(str(path), env=_SpacesOf(env))

        def act(obs: dict[str, np.ndarray]) -> dict[str, Any]:
            agents = list(obs)
            a, _ = model.predict(np.stack([obs[k] for k in agents]), deterministic=True)
            return dict(zip(agents, a))

        return act, kwargs
    raise ConfigError(
        f"unknown fleet policy {spec!r}; allowed: hover, random, sb3:<path>, {', '.join(BASELINES)}, or a callable"
    )


class _SpacesOf:
    """What ``load_sb3`` reads of an env: one agent's spaces."""

    def __init__(self, env: Any) -> None:
        a = env.possible_agents[0]
        self.observation_space = env.observation_space(a)
        self.action_space = env.action_space(a)


def fly(policy: Policy, seed: int, **fleet_kwargs: Any) -> FleetRecord:
    """One fleet episode from reset seed ``seed`` with ``parallel_env(**fleet_kwargs)``."""
    from drone_buildings.fleet import parallel_env

    env = parallel_env(**fleet_kwargs)
    obs, infos = env.reset(seed=seed)
    scenario = env.core.scenario
    missions = env.core.missions
    last: dict[str, dict[str, Any]] = {a: infos[a] for a in env.agents}
    truncated: dict[str, bool] = {a: False for a in env.agents}
    steps = 0
    while env.agents:
        obs, _, _, trunc, infos = env.step(policy({a: obs[a] for a in env.agents}))
        steps += 1
        last.update(infos)
        for a, t in trunc.items():
            truncated[a] = truncated[a] or t
    drones = []
    for i, a in enumerate(env.possible_agents):
        start, target = missions[i]
        info = last[a]
        drones.append(
            DroneRecord(
                agent=a,
                start=list(start),
                target=list(target),
                success=bool(info["is_success"]),
                collision=info["collision"],
                truncated=truncated[a],
                time_s=float(info["time"]),
                path_length_m=float(info["path_length"]),
                optimum_m=optimum_m(scenario, start, target),
            )
        )
    sep = env.core.min_separation
    return FleetRecord(scenario.name, seed, len(drones), drones, sep if math.isfinite(sep) else math.inf, steps)


def fly_baseline(name: str, seed: int, speed: float = 1.0, **fleet_kwargs: Any) -> FleetRecord:
    """One fleet episode from reset seed ``seed`` flown by the fleet baseline ``name``
    (``BASELINES``), as a ``FleetRecord``: the same missions as ``fly`` with the same
    arguments (drawn from the seed), the baseline's time limit unless told."""
    from drone_buildings._core import CoreFleet
    from drone_buildings.fleet_baseline import fly_fleet

    kw = {k: v for k, v in fleet_kwargs.items() if k not in ("neighbours",)}
    rec = fly_fleet(seed=seed, deconflict=BASELINES[name], speed=speed, **kw)
    ends = CoreFleet(**{k: v for k, v in kw.items() if k != "max_episode_s"})
    ends.reset(seed)
    drones = []
    for i, (d, (start, target)) in enumerate(zip(rec["drones"], ends.missions)):
        drones.append(
            DroneRecord(
                agent=f"drone_{i}",
                start=list(start),
                target=list(target),
                success=bool(d["success"]),
                collision=d["collision"],
                truncated=bool(d["truncated"]),
                time_s=float(d["time"]),
                path_length_m=float(d["flown_length"]),
                optimum_m=float(d["optimal_length"]) if d["optimal_length"] > 0 else None,
            )
        )
    sep = rec["fleet"]["min_separation"]
    # the baseline's pilots act at every physics step (control_hz 100)
    steps = max((round(x.time_s * 100) for x in drones), default=0)
    return FleetRecord(ends.scenario.name, seed, len(drones), drones, math.inf if sep is None else sep, steps)


def summary(records: list[FleetRecord]) -> dict[str, Any]:
    """Fleet success, drone success, contacts by kind, the minimum separation, makespan and
    flown / optimum over the records."""
    drones = [d for r in records for d in r.drones]
    contacts: dict[str, int] = {}
    for r in records:
        for k, v in r.contacts.items():
            contacts[k] = contacts.get(k, 0) + v
    spans = [r.makespan_s for r in records if r.makespan_s is not None]
    ratios = [r.flown_over_optimum for r in records if r.flown_over_optimum is not None]
    return dict(
        episodes=len(records),
        fleet_success=sum(r.fleet_success for r in records) / max(len(records), 1),
        drone_success=sum(d.success for d in drones) / max(len(drones), 1),
        contacts=contacts,
        min_separation_m=min((r.min_separation_m for r in records), default=math.inf),
        makespan_s=float(np.mean(spans)) if spans else None,
        flown_over_optimum=float(np.mean(ratios)) if ratios else None,
    )


def record_key(policy: str, scenario: Any, n_drones: int, speed: float, seed: int) -> str:
    """What identifies a record in an ``out`` folder."""
    return json.dumps([policy, str(scenario), n_drones, speed, seed])


def evaluate(
    policy: str | Policy,
    seeds: Iterable[int] = TEST_CITY_SEEDS,
    scenario: Any = "random",
    n_drones: int = 4,
    out: str | Path | None = None,
    speed: float = 1.0,
    **fleet_kwargs: Any,
) -> list[FleetRecord]:
    """One episode per reset seed (a city each for ``scenario="random"``), the policy's own
    fleet arguments under ``fleet_kwargs``; the baselines fly at ``speed`` m/s (the learned and
    simple policies fly as the env lets them). With ``out`` (a folder, made if missing), each
    record is appended to ``out/fleet_results.jsonl`` as it is flown, and the episodes recorded
    there already are read back instead of flown again. Nothing is written for a policy that
    cannot be loaded or an argument the fleet refuses: both are checked before the first
    episode."""
    from drone_buildings.fleet import parallel_env

    seeds = list(seeds)
    name = policy if isinstance(policy, str) else getattr(policy, "__name__", "callable")
    act: Policy | None = None
    own: dict[str, Any] = {}
    if not (isinstance(policy, str) and policy in BASELINES):
        act, own = load_policy(policy)
    kw: dict[str, Any] = {**own, **fleet_kwargs, "scenario": scenario, "n_drones": n_drones}
    parallel_env(**kw)  # refuses bad arguments before anything is written
    done: dict[str, FleetRecord] = {}
    path = None
    if out is not None:
        Path(out).mkdir(parents=True, exist_ok=True)
        path = Path(out) / FLEET_RESULTS_JSONL
        if path.is_file():
            for line in path.read_text().splitlines():
                if line.strip():
                    d = json.loads(line)
                    done[d["key"]] = FleetRecord.from_dict(d)
    records = []
    for s in seeds:
        key = record_key(name, scenario, n_drones, speed, s)
        if key in done:
            records.append(done[key])
            continue
        r = fly_baseline(str(policy), s, speed=speed, **kw) if act is None else fly(act, s, **kw)
        if path is not None:
            with path.open("a") as f:
                f.write(json.dumps({"key": key, "policy": name, "speed": speed, **r.as_dict()}) + "\n")
        records.append(r)
    return records


def format_summary(name: str, s: dict[str, Any]) -> str:
    c = ", ".join(f"{k} {v}" for k, v in sorted(s["contacts"].items())) or "none"
    span = "-" if s["makespan_s"] is None else f"{s['makespan_s']:.1f} s"
    ratio = "-" if s["flown_over_optimum"] is None else f"{s['flown_over_optimum']:.3f}"
    return (
        f"| {name} | {s['episodes']} | {100 * s['fleet_success']:.0f}% | {100 * s['drone_success']:.0f}% | {c} | "
        f"{s['min_separation_m']:.2f} m | {span} | {ratio} |"
    )


TABLE_HEAD = (
    "| policy | episodes | fleet success | drone success | contacts | min separation | makespan | flown / optimum |\n"
    "|---|---|---|---|---|---|---|---|"
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The ``fleet-eval`` options."""
    p.add_argument(
        "--policy",
        action="append",
        required=True,
        help=f"hover, random, sb3:<path>, {', '.join(BASELINES)} (repeatable)",
    )
    p.add_argument("--scenario", default="random", help="random (default: a city per seed), case1, case2 or a .toml")
    p.add_argument("--drones", type=int, default=4, help="drones per fleet, missions drawn from each seed (default 4)")
    p.add_argument("--cities", type=int, default=20, help="reset seeds 0..N-1 (held-out cities; default 20)")
    p.add_argument("--speed", type=float, default=1.0, help="the baselines' cruise speed, m/s (default 1)")
    p.add_argument("--json", action="store_true", help="print the summaries as JSON")
    p.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help=f"append every record to DIR/{FLEET_RESULTS_JSONL}; a rerun flies only the missing episodes",
    )


def run(args: argparse.Namespace) -> int:
    """``fleet-eval``: every policy on the seeds, one table row (or JSON summary) each."""
    try:
        import drone_buildings.fleet  # noqa: F401
    except ImportError as e:  # the [fleet] extra: an error the command line prints, not a traceback
        raise ConfigError(str(e)) from e
    scenario: Any = args.scenario
    if str(scenario).endswith(".toml"):
        scenario = Scenario.from_toml(scenario)
    rows = []
    for spec in args.policy:
        records = evaluate(
            spec, range(args.cities), scenario=scenario, n_drones=args.drones, out=args.out, speed=args.speed
        )
        rows.append((spec, summary(records)))
    if args.json:
        print(json.dumps({name: s for name, s in rows}))
    else:
        print(TABLE_HEAD)
        for name, s in rows:
            print(format_summary(name, s))
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m drone_buildings.fleet_eval", description=__doc__.split("\n\n")[0])
    add_arguments(p)
    return run(p.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
