"""Env-steps per second: the raw Rust step beside one env through ``gymnasium.make`` with its
default wrappers, actions drawn beforehand, resets included (``drone-buildings bench``).

The actions are rotor commands around 1.1 times hover (``a = 0.1 + 0.1 N(0, 1)`` per rotor,
clipped): the drone lifts off, tumbles and ends on the ground, a building or the ceiling,
about half its steps in the air. (Uniform actions in [-1, 1] average hover thrust, so the
drone would mostly rest on the ground, where a step costs next to nothing.) The default
scenario is ``random``: a new city per reset, with buildings within the sensor's range. Run it as ``python -m drone_buildings.bench`` or ``drone-buildings bench``.

These machines are shared and noisy: compare the ratios within one run."""

from __future__ import annotations

import argparse
import json
import platform
import time
from dataclasses import asdict, dataclass
from typing import Any

import gymnasium as gym
import numpy as np

import drone_buildings  # noqa: F401  (registers the env)
from drone_buildings._console import add_output_arguments, progress, status
from drone_buildings.env import resolve_scenario

#: Env-steps per measurement when ``--steps`` is not given: one env, and ``--vector``.
DEFAULT_STEPS = 200_000
DEFAULT_VECTOR_STEPS = 500_000
#: Lidar ray counts when ``--rays`` is not given: one env, and ``--vector``.
DEFAULT_RAYS = "0,16"
DEFAULT_VECTOR_RAYS = "16"


@dataclass
class StepRate:
    path: str
    lidar_rays: int
    steps: int
    episodes: int
    seconds: float

    @property
    def steps_per_s(self) -> float:
        return self.steps / self.seconds


def bench_raw(scenario: str, lidar_rays: int, actions: np.ndarray, seed: int = 0) -> StepRate:
    """The Rust step alone, GIL released, through ``CoreEnv.run_actions``."""
    env = gym.make("DroneBuildings-v0", scenario=scenario, lidar_rays=lidar_rays).unwrapped
    steps, episodes, seconds = env.core.run_actions(actions, seed)
    return StepRate("raw Rust step", lidar_rays, steps, episodes, seconds)


def bench_gym(scenario: str, lidar_rays: int, actions: np.ndarray, seed: int = 0) -> StepRate:
    """One env through ``gymnasium.make`` (PassiveEnvChecker and OrderEnforcing wrappers)."""
    env = gym.make("DroneBuildings-v0", scenario=scenario, lidar_rays=lidar_rays)
    env.reset(seed=seed)
    episodes = 0
    step = env.step
    t0 = time.perf_counter()
    for a in actions:
        _, _, term, trunc, _ = step(a)
        if term or trunc:
            episodes += 1
            env.reset(seed=seed + episodes)
    seconds = time.perf_counter() - t0
    return StepRate("gymnasium.make", lidar_rays, len(actions), episodes, seconds)


def bench_actions(steps: int, seed: int = 0) -> np.ndarray:
    """The (steps, 4) float32 actions of the bench (see the module docs)."""
    rng = np.random.default_rng(seed)
    return np.clip(0.1 + 0.1 * rng.standard_normal((steps, 4)), -1.0, 1.0).astype(np.float32)


def run(
    scenario: str = "random",
    steps: int = DEFAULT_STEPS,
    rays: tuple[int, ...] = (0, 16),
    seed: int = 0,
    progress: Any = None,
) -> list[StepRate]:
    """Both paths for each ray count; ``progress`` (a tqdm bar) counts the env-steps measured."""
    resolve_scenario(scenario)  # fail early on a bad name
    actions = bench_actions(steps, seed)
    if progress is not None:
        progress.total = 2 * len(rays) * steps
    out = []
    for r in rays:
        for f, a in ((bench_raw, actions), (bench_gym, list(actions))):
            if progress is not None:
                status(progress, f"{r} rays, {'raw' if f is bench_raw else 'gymnasium.make'}")
            out.append(f(scenario, r, a, seed))
            if progress is not None:
                progress.update(steps)
    return out


@dataclass
class VectorRate:
    num_envs: int
    rust_batch: float
    vector_env: float
    sync_vector_env: float
    bytes_per_env: int
    #: env-steps measured on each path (``vector_steps(num_envs, env_steps)``) and lidar rays
    env_steps: int = 0
    lidar_rays: int = 16

    @property
    def speedup(self) -> float:
        return self.vector_env / self.sync_vector_env


def vector_steps(n: int, env_steps: int) -> int:
    """Env-steps ``bench_vector`` measures per path for a batch of ``n``: ``env_steps``
    rounded down to whole batch steps, at least 20 batch steps."""
    return max(env_steps // n, 20) * n


def bench_vector(
    scenario: str = "case1",
    sizes: tuple[int, ...] = (1, 16, 256, 1024),
    lidar_rays: int = 16,
    env_steps: int = DEFAULT_VECTOR_STEPS,
    num_threads: int = 0,
    seed: int = 0,
    progress: Any = None,
) -> list[VectorRate]:
    """Env-steps per second of the Rust batch (raw, GIL released), of ``make_vec``'s VectorEnv
    stepped from Python (infos included), and of Gymnasium's ``SyncVectorEnv`` over N single
    envs, in the same run, with the same pre-drawn actions for the same number of steps
    (``vector_steps(n, env_steps)``). ``progress`` (a tqdm bar whose total the caller sets) is
    advanced between the timed loops, never inside them."""
    from drone_buildings.vector import DroneBuildingsVectorEnv

    def start(n: int, path: str) -> None:
        if progress is not None:
            status(progress, f"N={n} {path}")

    def done(steps: int) -> None:
        if progress is not None:
            progress.update(steps)

    out = []
    for n in sizes:
        t_steps = vector_steps(n, env_steps) // n
        actions = bench_actions(t_steps * n, seed).reshape(t_steps, n, 4)
        v = DroneBuildingsVectorEnv(n, scenario=scenario, lidar_rays=lidar_rays, num_threads=num_threads)
        v.reset(seed=seed)
        start(n, "Rust batch")
        raw = t_steps * n / v.core.run_actions(actions)
        done(t_steps * n)
        v.reset(seed=seed)
        start(n, "make_vec")
        t0 = time.perf_counter()
        for a in actions:
            v.step(a)
        vec = t_steps * n / (time.perf_counter() - t0)
        done(t_steps * n)
        # the same actions for the same number of steps: both see the same mix of take-off,
        # flight, crashes and autoresets
        sync = gym.make_vec(
            "DroneBuildings-v0", num_envs=n, vectorization_mode="sync", scenario=scenario, lidar_rays=lidar_rays
        )
        sync.reset(seed=seed)
        start(n, "SyncVectorEnv")
        t0 = time.perf_counter()
        for a in actions:
            sync.step(a)
        syn = t_steps * n / (time.perf_counter() - t0)
        sync.close()
        done(t_steps * n)
        out.append(VectorRate(n, raw, vec, syn, v.core.bytes_per_env, t_steps * n, lidar_rays))
    return out


#: The rows of ``--sensors``: (name, rays cast per env-step, env arguments). Every row keeps the
#: default 16 horizontal rays; the first is today's figure.
SENSOR_ROWS: tuple[tuple[str, int, dict[str, Any]], ...] = (
    ("16 rays (default)", 16, {}),
    ("3 rings x 32 rays", 16 + 96, {"lidar_rings": {"elevations": (-15, 0, 15), "rays": 32}}),
    ("64 x 48 depth camera", 16 + 3072, {"depth_camera": {"width": 64, "height": 48}}),
)
DEFAULT_SENSOR_STEPS = 2_000_000
DEFAULT_CAMERA_STEPS = 200_000


@dataclass
class SensorRate:
    sensor: str
    rays_per_step: int
    num_envs: int
    one_thread: float
    two_threads: float
    #: the batch size from which the pool steps this batch (smaller ones: the calling thread)
    parallel_from: int
    env_steps: int = 0

    @property
    def ratio(self) -> float:
        return self.two_threads / self.one_thread

    @property
    def rays_per_s(self) -> float:
        return self.two_threads * self.rays_per_step


def bench_sensors(
    scenario: str = "case1",
    num_envs: int = 256,
    steps: int = DEFAULT_SENSOR_STEPS,
    camera_steps: int = DEFAULT_CAMERA_STEPS,
    seed: int = 0,
    progress: Any = None,
) -> list[SensorRate]:
    """Env-steps per second of the Rust batch (raw, GIL released) of ``num_envs`` envs with each
    sensor row of ``SENSOR_ROWS``, stepped by one thread and by two, the same pre-drawn actions
    for the same steps (the camera renders a frame at every step)."""
    from drone_buildings._core import CoreVecEnv

    out = []
    for name, rays, kw in SENSOR_ROWS:
        n_steps = camera_steps if "depth_camera" in kw else steps
        t_steps = max(n_steps // num_envs, 20)
        actions = bench_actions(t_steps * num_envs, seed).reshape(t_steps, num_envs, 4)
        rates = []
        parallel_from = 0
        for threads in (1, 2):
            if progress is not None:
                status(progress, f"{name}, {threads} thread{'s' if threads > 1 else ''}")
            v = CoreVecEnv(num_envs, num_threads=threads, scenario=scenario, **kw)
            v.reset(seed)
            rates.append(t_steps * num_envs / v.run_actions(actions))
            parallel_from = v.parallel_from
            if progress is not None:
                progress.update(t_steps * num_envs)
        out.append(SensorRate(name, rays, num_envs, rates[0], rates[1], parallel_from, t_steps * num_envs))
    return out


def format_sensor_table(rates: list[SensorRate]) -> str:
    lines = [
        f"{'sensor':<22} {'rays/step':>9} {'1 thread':>11} {'2 threads':>11} {'ratio':>6} {'rays/s (2)':>12} {'pool from':>9}",
        "-" * 86,
    ]
    for r in rates:
        lines.append(
            f"{r.sensor:<22} {r.rays_per_step:>9} {r.one_thread:>11,.0f} {r.two_threads:>11,.0f} "
            f"{r.ratio:>5.2f}x {r.rays_per_s:>12.3g} {r.parallel_from:>9}"
        )
    return "\n".join(lines)


def format_vector_table(rates: list[VectorRate]) -> str:
    lines = [
        f"{'N':>5} {'Rust batch':>12} {'make_vec':>12} {'SyncVectorEnv':>14} {'ratio':>6} {'bytes/env':>9}",
        "-" * 63,
    ]
    for r in rates:
        lines.append(
            f"{r.num_envs:>5} {r.rust_batch:>12,.0f} {r.vector_env:>12,.0f} {r.sync_vector_env:>14,.0f} "
            f"{r.speedup:>5.0f}x {r.bytes_per_env:>9}"
        )
    return "\n".join(lines)


def format_table(rates: list[StepRate]) -> str:
    lines = [
        f"{'path':<16} {'lidar':>5} {'steps':>9} {'episodes':>8} {'env-steps/s':>13}",
        "-" * 55,
    ]
    for r in rates:
        lines.append(f"{r.path:<16} {r.lidar_rays:>5} {r.steps:>9} {r.episodes:>8} {r.steps_per_s:>13,.0f}")
    return "\n".join(lines)


#: ``--fleet``: fleets times drones, and the batch steps per measurement.
DEFAULT_FLEET_SHAPE = "256x8"
DEFAULT_FLEET_STEPS = 400_000
#: Agent steps each path of the fleet bench takes before the next path's turn.
FLEET_CHUNK_STEPS = 10


@dataclass
class FleetRate:
    """``--fleet``'s rates, drone-steps (or env-steps) per second, measured in turn in one round."""

    fleets: int
    drones: int
    neighbours: int
    lidar_rays: int
    #: the single-drone batch of fleets x drones envs, every env from the scenario's own start
    #: (``--vector``'s row)
    single_batch: float
    #: the same drones alone: a single-drone batch, each env on one drone's mission
    same_missions: float
    #: the fleet batch, every slot counted (idle slots included)
    fleet_batch: float
    steps: int = 0

    @property
    def ratio(self) -> float:
        return self.fleet_batch / self.single_batch

    @property
    def ratio_same_missions(self) -> float:
        return self.fleet_batch / self.same_missions


def bench_fleet(
    scenario: str = "case1",
    fleets: int = 256,
    drones: int = 8,
    neighbours: int = 4,
    lidar_rays: int = 16,
    steps: int = DEFAULT_FLEET_STEPS,
    rounds: int = 3,
    num_threads: int = 0,
    seed: int = 0,
    progress: Any = None,
    chunk: int = FLEET_CHUNK_STEPS,
) -> list[FleetRate]:
    """Drone-steps per second of the fleet batch (``fleets`` x ``drones``, missions drawn,
    ``neighbours`` slots, GIL released) beside the single-drone batch of as many envs, on the
    scenario from its own start and on the fleet's own missions, with the same pre-drawn rotor
    actions; ``rounds`` rounds. Within a round the three paths take ``chunk`` agent steps in
    turn until each has taken them all, and each path's rate is its steps over its own summed
    time: a machine that speeds up or slows down mid-round does so for all three alike."""
    from drone_buildings._core import CoreFleetVecEnv, CoreVecEnv

    n = fleets * drones
    t_steps = max(steps // n, 20)
    actions = bench_actions(t_steps * n, seed).reshape(t_steps, n, 4)
    parts = [np.ascontiguousarray(actions[k : k + chunk]) for k in range(0, t_steps, chunk)]
    out = []
    for r in range(rounds):
        if progress is not None:
            status(progress, f"{fleets}x{drones} round {r + 1}: building")
        single = CoreVecEnv(n, scenario=scenario, lidar_rays=lidar_rays, autoreset="same_step", num_threads=num_threads)
        single.reset(seed)
        fleet = CoreFleetVecEnv(
            fleets,
            scenario=scenario,
            lidar_rays=lidar_rays,
            n_drones=drones,
            neighbours=neighbours,
            num_threads=num_threads,
        )
        fleet.reset(seed)
        alone = fleet.solo_vec_env(seed)
        paths = [single, alone, fleet]
        seconds = [0.0] * len(paths)
        if progress is not None:
            status(progress, f"{fleets}x{drones} round {r + 1}: the three paths in turn")
        for k, part in enumerate(parts):
            # the order turns each chunk, so that no path always follows the same one
            for m in range(len(paths)):
                p = (k + m) % len(paths)
                seconds[p] += paths[p].run_actions(part)
        del single, alone
        if progress is not None:
            progress.update(len(paths) * t_steps * n)
        total = t_steps * n
        r_single, r_alone, r_fleet = (total / s for s in seconds)
        out.append(FleetRate(fleets, drones, neighbours, lidar_rays, r_single, r_alone, r_fleet, total))
    return out


def format_fleet_table(rates: list[FleetRate]) -> str:
    rows = [
        "| round | single batch, env-steps/s | same missions alone | fleet batch, drone-steps/s | ratio | "
        "ratio, same missions |",
        "|---|---|---|---|---|---|",
    ]
    for k, r in enumerate(rates):
        rows.append(
            f"| {k + 1} | {r.single_batch:,.0f} | {r.same_missions:,.0f} | {r.fleet_batch:,.0f} | {r.ratio:.2f} | "
            f"{r.ratio_same_missions:.2f} |"
        )

    def median(v: list[float]) -> float:
        return sorted(v)[len(v) // 2]

    med = median([r.ratio for r in rates])
    med2 = median([r.ratio_same_missions for r in rates])
    rows.append(f"| median | | | | {med:.2f} | {med2:.2f} |")
    return "\n".join(rows)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--scenario",
        default="random",
        help="built-in name, 'random' (default: a procedural city per reset, "
        "buildings within sensor range; case1 for --vector) or a .toml path",
    )
    p.add_argument(
        "--steps",
        type=int,
        default=None,
        help=f"env-steps per measurement (default {DEFAULT_STEPS}; {DEFAULT_VECTOR_STEPS} per path and "
        "batch size for --vector)",
    )
    p.add_argument(
        "--rays",
        default=None,
        help=f"comma-separated lidar ray counts (default {DEFAULT_RAYS}; {DEFAULT_VECTOR_RAYS} for --vector, "
        "one table per count)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the pre-drawn actions and of the resets (default 0)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument(
        "--vector", action="store_true", help="the batched env: N = 1, 16, 256, 1024 (16 rays) beside SyncVectorEnv"
    )
    p.add_argument(
        "--sizes", default="1,16,256,1024", help="comma-separated batch sizes for --vector (default 1,16,256,1024)"
    )
    p.add_argument("--threads", type=int, default=0, help="threads of the batch for --vector (0: one per core)")
    p.add_argument(
        "--fleet",
        action="store_true",
        help=f"the fleet batch (docs/fleets.md): drone-steps/s of {DEFAULT_FLEET_SHAPE} (--fleet-shape) "
        "fleets x drones, 16 rays, beside the single-drone batch of as many envs, three rounds",
    )
    p.add_argument(
        "--fleet-shape",
        default=DEFAULT_FLEET_SHAPE,
        help=f"fleets x drones for --fleet (default {DEFAULT_FLEET_SHAPE})",
    )
    p.add_argument("--neighbours", type=int, default=4, help="neighbour slots per drone for --fleet (default 4)")
    p.add_argument(
        "--sensors",
        action="store_true",
        help="the 3-D sensors (docs/sensors.md): 16 rays, three 32-ray rings and a 64 x 48 depth camera at "
        "every step, a batch of 256 envs (--sizes: its first size) on one thread and on two",
    )
    p.add_argument(
        "--scale",
        action="store_true",
        help="how cost grows with the map (docs/scale.md): load, exact optimum, env-steps/s and memory "
        "on the shipped town tiled and on procedural cities of --scale-sizes buildings, with log-log slopes",
    )
    p.add_argument(
        "--scale-sizes",
        default="1000,5000,20000,100000",
        help="building counts for --scale (default 1000,5000,20000,100000)",
    )
    p.add_argument(
        "--scale-pairs", type=int, default=5, help="pairs of ends 2-5 km apart per size for --scale (default 5)"
    )


def _ints(text: str, option: str) -> tuple[int, ...]:
    try:
        values = tuple(int(x) for x in str(text).split(",") if x.strip())
    except ValueError:
        raise SystemExit(f"{option} takes comma-separated integers; got {text!r}") from None
    if not values or min(values) < 0:
        raise SystemExit(f"{option} takes comma-separated integers >= 0; got {text!r}")
    return values


def main_from_args(args: argparse.Namespace) -> int:
    if args.steps is not None and args.steps <= 0:
        raise SystemExit("--steps must be a positive integer")
    if getattr(args, "scale", False):
        from drone_buildings import scale

        sizes = _ints(args.scale_sizes, "--scale-sizes")
        if min(sizes) < 1:
            raise SystemExit("--scale-sizes: building counts of at least 1")
        steps = 5_000 if args.steps is None else args.steps
        with progress(args, total=3 * len(sizes), desc="bench --scale", unit="map") as bar:
            rows = scale.bench_scale(sizes, steps=steps, seed=args.seed, progress=bar)
            pairs = []
            for n in sizes:
                pairs += scale.pair_times(n, args.scale_pairs, seed=args.seed)
                bar.update(1)
        if args.json:
            print(json.dumps({"maps": scale.rows_json(rows), "pairs": [asdict(p) for p in pairs]}))
        else:
            print(scale.format_scale_table(rows))
            print(f"\nExact optima between ends 2-5 km apart on the tiled town ({args.scale_pairs} per size):\n")
            print(scale.format_pair_table(pairs))
        return 0
    if getattr(args, "fleet", False):
        try:
            fleets, drones = (int(x) for x in str(args.fleet_shape).lower().split("x"))
        except ValueError:
            raise SystemExit(f"--fleet-shape must be FLEETSxDRONES, e.g. 256x8; got {args.fleet_shape!r}") from None
        if fleets < 1 or not 1 <= drones <= 64:
            raise SystemExit("--fleet-shape: at least 1 fleet of 1 to 64 drones")
        steps = DEFAULT_FLEET_STEPS if args.steps is None else args.steps
        rays = _ints(DEFAULT_VECTOR_RAYS if args.rays is None else args.rays, "--rays")[0]
        scenario = args.scenario if args.scenario != "random" else "case1"
        n = fleets * drones
        total = 3 * 3 * max(steps // n, 20) * n
        with progress(args, total=total, desc="bench --fleet", unit="drone-step", unit_scale=True) as bar:
            frates = bench_fleet(
                scenario, fleets, drones, args.neighbours, rays, steps, 3, args.threads, args.seed, progress=bar
            )
        if args.json:
            print(
                json.dumps([dict(asdict(r), ratio=r.ratio, ratio_same_missions=r.ratio_same_missions) for r in frates])
            )
        else:
            print(
                f"drone-steps per second of {fleets} fleets x {drones} drones on {scenario} (missions drawn, "
                f"{args.neighbours} neighbour slots, {rays} rays, rotor actions 0.1 + 0.1 N(0, 1), GIL released),"
            )
            print(
                f"beside the single-drone batch of {n} envs from the scenario's start, and of the same drones "
                f"alone on their missions, the three in turn, {FLEET_CHUNK_STEPS} agent steps at a time;"
            )
            print("ratio: fleet over single batch, in each round (the machine is shared: compare within a round)")
            print(format_fleet_table(frates))
        return 0
    if getattr(args, "sensors", False):
        n = _ints(args.sizes, "--sizes")[0] if args.sizes != "1,16,256,1024" else 256
        if n < 1:
            raise SystemExit("--sizes must be positive")
        steps = DEFAULT_SENSOR_STEPS if args.steps is None else args.steps
        camera = DEFAULT_CAMERA_STEPS if args.steps is None else max(args.steps // 10, n)
        scenario = args.scenario if args.scenario != "random" else "case1"
        total = 2 * sum(max((camera if "depth_camera" in kw else steps) // n, 20) * n for _, _, kw in SENSOR_ROWS)
        with progress(args, total=total, desc="bench --sensors", unit="env-step", unit_scale=True) as bar:
            srates = bench_sensors(scenario, n, steps, camera, args.seed, progress=bar)
        if args.json:
            print(json.dumps([dict(asdict(r), ratio=r.ratio, rays_per_s=r.rays_per_s) for r in srates]))
        else:
            print(
                f"env-steps per second of the Rust batch (raw, GIL released) on {scenario}, N={n}, "
                "rotor actions 0.1 + 0.1 N(0, 1), autoresets included;"
            )
            print("each sensor beside the 16 horizontal rays, the camera rendering at every step;")
            print("pool from: the batch size from which the pool steps the batch (below it: the calling thread)")
            print(format_sensor_table(srates))
        return 0
    if args.vector:
        steps = DEFAULT_VECTOR_STEPS if args.steps is None else args.steps
        sizes = _ints(args.sizes, "--sizes")
        if min(sizes) < 1:
            raise SystemExit("--sizes must be positive")
        rays = _ints(DEFAULT_VECTOR_RAYS if args.rays is None else args.rays, "--rays")
        scenario = args.scenario if args.scenario != "random" else "case1"
        tables: list[tuple[int, list[VectorRate]]] = []
        with progress(
            args,
            total=3 * len(rays) * sum(vector_steps(n, steps) for n in sizes),
            desc="bench --vector",
            unit="env-step",
            unit_scale=True,
        ) as bar:
            for r in rays:
                tables.append(
                    (
                        r,
                        bench_vector(
                            scenario,
                            sizes,
                            lidar_rays=r,
                            env_steps=steps,
                            num_threads=args.threads,
                            seed=args.seed,
                            progress=bar,
                        ),
                    )
                )
        if args.json:
            print(json.dumps([dict(asdict(v), speedup=v.speedup) for _, vr in tables for v in vr]))
        else:
            for i, (r, vrates) in enumerate(tables):
                if i:
                    print()
                print(
                    f"env-steps per second on {scenario}, {r} lidar rays, rotor actions 0.1 + 0.1 N(0, 1), "
                    "autoresets included"
                )
                print("Rust batch: raw, GIL released; make_vec: the VectorEnv stepped from Python with infos;")
                print("ratio: make_vec over Gymnasium's SyncVectorEnv of N single envs, in this run")
                print(format_vector_table(vrates))
        return 0
    steps = DEFAULT_STEPS if args.steps is None else args.steps
    rays = _ints(DEFAULT_RAYS if args.rays is None else args.rays, "--rays")
    with progress(args, desc="bench", unit="env-step", unit_scale=True) as bar:
        rates = run(args.scenario, steps, rays, args.seed, progress=bar)
    if args.json:
        print(
            json.dumps(
                {
                    "machine": platform.processor() or platform.machine(),
                    "results": [dict(asdict(r), steps_per_s=r.steps_per_s) for r in rates],
                }
            )
        )
    else:
        print(f"env-steps per second on {args.scenario}, rotor actions 0.1 + 0.1 N(0, 1), resets included")
        print(format_table(rates))
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m drone_buildings.bench", description=__doc__.split("\n\n")[0].replace("``", "'")
    )
    add_arguments(p)
    add_output_arguments(p, top_level=True)
    return main_from_args(p.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
