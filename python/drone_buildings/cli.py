"""The ``drone-buildings`` command line.

Subcommands:

- ``fly SCENARIO``: fly one episode with the planner-PID baseline (or ``--policy random|hover``),
  print its metrics and a row of the paper's Table 7, write Figs. 8-13 and the episode's picture.
- ``plan SCENARIO``: plan a path with a metaheuristic, beside the exact optimum.
- ``paper``: the main job, the four planners with the PID on the paper's cases, Table 7 and the report.
- ``evaluate`` / ``report``: the evaluation harness (``drone_buildings.evaluate``).
- ``fleet-eval``: fleets of drones, the deconflicting baseline beside fleet policies, per-drone
  and per-fleet records (``drone_buildings.fleet_eval``).
- ``bench``: env-steps per second (see ``drone_buildings.bench``).
- ``scenario NAME``: print a scenario as TOML, with its straight-line and optimal lengths.
- ``import MAP --out FILE``: a scenario from an OpenStreetMap extract or a GeoJSON map.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import drone_buildings
from drone_buildings import DroneBuildingsError, bench, config, fleet_eval
from drone_buildings._console import add_output_arguments, folder, note, plural, progress, status, verbosity, wrote
from drone_buildings._core import PLANNER_NAMES
from drone_buildings.benchmark.cli import add_benchmark_arguments, benchmark_main
from drone_buildings.env import resolve_scenario
from drone_buildings.evaluate import RESULTS_JSONL, add_evaluate_arguments, evaluate_main
from drone_buildings.report import add_report_arguments, report_main

#: Who flies with the fly command: the baseline with the command's own options, or one of the
#: harness's simple policies (drone_buildings.evaluate.policies).
POLICIES = ("planner-pid", "random", "hover")


def cmd_fly(args: argparse.Namespace) -> int:
    """Flies one episode through the env; with the planner-PID baseline (the default) prints its
    flight metrics and a row of the paper's Table 7, and writes Figs. 8-13."""
    from drone_buildings import plots
    from drone_buildings.baselines import PlannerPidPolicy
    from drone_buildings.evaluate.policies import build_policy
    from drone_buildings.loop import fly_episode

    env = gym.make("DroneBuildings-v0", scenario=args.scenario, render_mode="rgb_array", lidar_rays=args.lidar_rays)
    baseline = None
    if args.policy == "planner-pid":
        baseline = PlannerPidPolicy(
            args.algorithm, speed=args.speed, online_tuning=args.online, seed=args.seed, tune=args.tune
        )
        policy = baseline
    else:
        # the harness's random and hover: random draws from the env's np_random, seeded by the
        # reset seed, so this flies the episode `evaluate --policy random` flies for that seed
        policy = build_policy(args.policy)
    if args.plots and baseline is None:
        note(args, f"--plots needs --policy planner-pid: no flight figures for --policy {args.policy}")
    video, stride = None, 1
    if args.video:
        from drone_buildings.render import VideoWriter

        # one frame every `stride` agent steps: args.video_fps frames per second of video,
        # args.video_speed seconds of flight per second of video
        hz = env.unwrapped.core.control_hz
        stride = max(int(round(hz * args.video_speed / args.video_fps)), 1)
        Path(args.video).parent.mkdir(parents=True, exist_ok=True)
        video = VideoWriter(args.video, fps=hz * args.video_speed / stride)
    bar: Any = None
    t0 = cpu = 0.0

    def on_step(steps: int, info: dict[str, Any], done: bool) -> None:
        # what the command shows of the flight, called by the loop after the reset and each step
        nonlocal bar, t0, cpu
        if steps == 0:  # reset, and the baseline has planned: the flight starts here
            scenario = env.unwrapped.scenario
            if baseline is None:
                try:  # the optimum drawn on the picture, for a policy that plans nothing
                    env.unwrapped.set_planned_path(scenario.optimal_path(2.0))
                except DroneBuildingsError:
                    pass
            # simulated seconds; the planner-PID flight lasts about as long as its trajectory
            traj = None if baseline is None else baseline.trajectory
            duration = None if traj is None else math.ceil(traj.duration)
            bar = progress(args, total=duration, desc=f"fly {scenario.name}", unit="sim s")
            if video is not None:
                video.add(env.unwrapped.render_frame(args.view))
            t0 = time.process_time()  # cpu_s: the steps' CPU time, the planning excluded
            return
        if video is not None and (steps % stride == 0 or done):
            video.add(env.unwrapped.render_frame(args.view))
        if steps % 100 == 0 and int(info["time"]) > bar.n:
            bar.update(int(info["time"]) - bar.n)
        if done:
            cpu = time.process_time() - t0

    flight = fly_episode(env, policy, seed=args.seed, on_step=on_step)
    bar.close()
    scenario = env.unwrapped.scenario
    info = flight["info"]
    result: dict = {
        "scenario": scenario.name,
        "policy": args.policy if baseline is None else baseline.name,
        "seed": args.seed,
        "steps": flight["steps"],
        "return": flight["return"],
        "terminated": flight["terminated"],
        "truncated": flight["truncated"],
        **{k: info[k] for k in ("is_success", "collision", "distance", "path_length", "energy", "time")},
        "cpu_s": cpu,
    }
    if baseline is not None:
        assert baseline.plan is not None and baseline.trajectory is not None
        result.update(
            speed=args.speed,
            online=args.online,
            plan_length=baseline.plan.length,
            optimal_length=baseline.plan.optimal_length,
            plan_gap=baseline.plan.gap,
            trajectory_duration=baseline.trajectory.duration,
            metrics=flight["metrics"],
        )
        if baseline.tuned is not None:
            result["tuned_cost"] = baseline.tuned.cost
            result["hand_set_cost"] = baseline.tuned.hand_set_cost
        if args.plots:
            figs = plots.flight_figures(flight["log"], args.plots)
            result["plots"] = [str(p) for p in figs]
    if args.out:
        _save_png(env.render(), Path(args.out))
        result["picture"] = str(args.out)
    if video is not None:
        video.close()
        result["video"] = str(args.video)
        result["video_frames"] = video.frames
    if args.json:
        print(json.dumps(result))
    else:
        for k, v in result.items():
            if k == "metrics":
                # the flight's metrics, less those the episode's lines above already give
                # (energy, steps; and cpu_s, which the pilot does not measure inside the env)
                for mk, mv in v.items():
                    if mk not in result:
                        print(f"{mk:>34}: {mv:.6g}" if isinstance(mv, float) else f"{mk:>34}: {mv}")
            elif k not in ("plots", "picture", "video", "video_frames"):
                print(f"{k:>34}: {v:.6g}" if isinstance(v, float) else f"{k:>34}: {v}")
        if baseline is not None:
            tuning = "On-line MSE (CPSO)" if args.online else "Off-line MSE (CPSO)" if args.tune else "hand-set gains"
            row = plots.table7_row(
                f"ours: {args.algorithm} + PID at {args.speed:g} m/s",
                result["metrics"],
                scenario.cruise_altitude,
                tuning,
            )
            print()
            print(plots.table7([row]))
    env.close()
    written = [Path(p) for p in result.get("plots", [])]
    parts = []
    if written:
        parts.append(f"{plural(len(written), 'plot')} to {folder(args.plots)}")
    if args.out:
        parts.append(f"the episode's picture to {args.out}")
        written.append(Path(args.out))
    if video is not None:
        parts.append(f"the {args.view} view's video ({plural(video.frames, 'frame')}) to {args.video}")
        written.append(Path(args.video))
    if parts:
        wrote(args, " and ".join(parts), written)
    else:
        note(
            args,
            "no files written: --plots DIR writes Figs. 8-13, --out FILE.png the episode's picture, "
            "--video FILE.mp4 a video of the flight",
        )
    return 0 if (baseline is None or info["is_success"]) else 1


def _positive(text: str) -> float:
    v = float(text)
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number above 0, got {text}")
    return v


def _save_png(frame: np.ndarray, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    plt.imsave(path, frame)


def cmd_plan(args: argparse.Namespace) -> int:
    """Plans one path and reports it beside the exact optimum."""
    from drone_buildings.planning import plan, plot_plan

    scenario = (
        resolve_scenario(args.scenario)
        if args.scenario != "random"
        else drone_buildings.Scenario.random(seed=args.seed)
    )
    assert scenario is not None
    r = plan(
        scenario,
        args.algorithm,
        seed=args.seed,
        iterations=args.iterations,
        population=args.population,
        clearance=args.clearance,
    )
    out = {
        "scenario": scenario.name,
        "algorithm": r.algorithm,
        "seed": args.seed,
        "length": r.length,
        "optimal_length": r.optimal_length,
        "gap": r.gap,
        "collision_free": r.collision_free,
        "evaluations": r.evaluations,
        "seconds": r.seconds,
        "waypoints": r.waypoints.tolist(),
    }
    if args.plot:
        plot_plan(scenario, r, args.plot, clearance=args.clearance)
        out["plot"] = args.plot
    if args.json:
        print(json.dumps(out))
    else:
        gap = "n/a" if r.gap is None else f"{100 * r.gap:.3f} %"
        opt = "n/a" if r.optimal_length is None else f"{r.optimal_length:.2f} m"
        print(
            f"{scenario.name} {r.algorithm} seed {args.seed}: length {r.length:.2f} m, optimum {opt}, gap {gap}, "
            f"collision-free {r.collision_free}, {r.evaluations} evaluations, {1000 * r.seconds:.2f} ms"
        )
    if args.plot:
        wrote(args, f"the map with the path and the cost per iteration to {args.plot}", [args.plot])
    return 0 if r.collision_free else 1


def cmd_bench(args: argparse.Namespace) -> int:
    if args.planners:
        from drone_buildings.planning_bench import MEALPY_MISSING, bench_planners, format_bench_table, mealpy_available

        if args.json and not mealpy_available():  # the table says it in its last line
            note(args, MEALPY_MISSING)
        with progress(args, desc="bench planners", unit="run") as bar:
            rows = bench_planners(seeds=args.plan_seeds, cities=args.cities, progress=bar)
        print(json.dumps(rows) if args.json else format_bench_table(rows))
        return 0
    return bench.main_from_args(args)


PAPER_PLANNERS = ("cpso", "firefly", "bees", "hybrid")
PAPER_CASES = ("case1", "case2")


def cmd_paper(args: argparse.Namespace) -> int:
    """The main job: the paper's baseline, each of the four planners with the PID controller,
    on the paper's two cases; prints the comparison in the form of the paper's Table 7 next to
    the paper's figures, runs the evaluation harness on the same episodes and writes the report."""
    from drone_buildings import plots
    from drone_buildings.baselines import PlannerPidPolicy
    from drone_buildings.evaluate import evaluate
    from drone_buildings.loop import fly_episode
    from drone_buildings.planning_bench import compare_planners, format_compare_table
    from drone_buildings.report import report

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with progress(args, total=2 * len(PAPER_PLANNERS) * args.plan_seeds, desc="paper: plans", unit="plan") as bar:
        compared = compare_planners(PAPER_CASES, PAPER_PLANNERS, seeds=args.plan_seeds, progress=bar)
    table = format_compare_table(compared)
    print(
        f"The planners as the paper compares them, {args.plan_seeds} seeds each: each one's own result "
        "(its best path before the polish step), then after the polish step (shortcut + pattern search, "
        "not in the paper), mean +- standard deviation over the seeds:"
    )
    print(table)
    print()
    (out / "planners.md").write_text(table + "\n")
    (out / "planners.json").write_text(json.dumps(compared, indent=1))
    rows = []
    lines = []
    bar = progress(args, total=2 * len(PAPER_PLANNERS), desc="paper: flights", unit="flight")
    for case in PAPER_CASES:
        for alg in PAPER_PLANNERS:
            status(bar, f"{case} {alg}")
            env = gym.make("DroneBuildings-v0", scenario=case)
            policy = PlannerPidPolicy(alg, speed=args.speed, online_tuning=args.online, seed=args.seed)
            r = fly_episode(env, policy, seed=args.seed)
            m, info = r["metrics"], r["info"]
            assert policy.plan is not None
            tuning = "On-line MSE (CPSO)" if args.online else "hand-set gains"
            rows.append(plots.table7_row(f"ours: {case}, {alg} + PID, {args.speed:g} m/s", m, 5.0, tuning))
            lines.append(
                f"{case:6} {alg:8} plan {policy.plan.length:7.2f} m (optimum {policy.plan.optimal_length:.2f}, "
                f"paper's hybrid {'310' if case == 'case1' else '337'}), flown {info['path_length']:7.2f} m in "
                f"{info['time']:6.1f} s, success {info['is_success']}, contact {info['collision']}"
            )
            bar.update()
    bar.close()
    print(f"Planned (polished, seed {args.seed}) and flown paths:")
    print("\n".join(lines))
    print()
    print("Table 7 of the paper, with our flights below its rows:")
    print(plots.table7(rows))
    policies = [f"planner-pid:{a}" for a in PAPER_PLANNERS]
    records = evaluate(
        policies,
        ["case1", "case2"],
        episodes=args.episodes,
        seed=args.seed,
        workers=args.workers,
        out=str(out / "results"),
        progress=verbosity(args) >= 0,
    )
    with progress(args, desc="paper: report", unit="picture") as bar:
        written = report(str(out / "results"), str(out / "report"), progress=bar)
    wrote(
        args,
        f"the planner table to {out / 'planners.md'} (and .json), "
        f"{plural(len(records), 'record')} to {out / 'results' / RESULTS_JSONL} and "
        f"{plural(len(written), 'file')} to {folder(out / 'report')} (open {out / 'report' / 'index.html'})",
        [out / "planners.md", out / "planners.json", out / "results" / RESULTS_JSONL, *written],
    )
    return 0


def cmd_scenario(args: argparse.Namespace) -> int:
    s = resolve_scenario(args.name) if args.name != "random" else drone_buildings.Scenario.random(seed=args.seed)
    assert s is not None
    print(s.to_toml(), end="")
    print(f"# straight line: {s.straight_line:.2f} m")
    for c in (0.0, 1.0, 2.0, 3.0):
        print(f"# exact optimum with {c:g} m clearance: {s.optimal_length(c):.2f} m")
    return 0


def cmd_import(args: argparse.Namespace) -> int:
    from pathlib import Path

    src = Path(args.map)
    kw: dict[str, Any] = dict(
        seed=args.seed,
        margin=args.margin,
        ceiling=args.ceiling,
        default_height=args.default_height,
        cruise_altitude=args.cruise_altitude,
    )
    if args.start is not None:
        kw["start"] = tuple(args.start)
    if args.target is not None:
        kw["target"] = tuple(args.target)
    kw["skip_invalid"] = not args.strict
    if src.suffix.lower() in (".geojson", ".json"):
        s = drone_buildings.Scenario.from_geojson(src, lonlat=not args.metres, name=src.stem, **kw)
    else:
        bbox = tuple(args.bbox) if args.bbox is not None else None
        s = drone_buildings.Scenario.from_osm(src, bbox=bbox, **kw)
    out = Path(args.out)
    out.write_text(s.to_toml())
    polygons = int(s.is_polygon.sum())
    print(
        f"{src}: {plural(len(s), 'building')} ({polygons} polygons), start {s.start.tolist()}, "
        f"target {s.target.tolist()}, exact optimum (2 m clearance) {s.optimal_length(2.0):.2f} m"
    )
    wrote(args, f"the scenario to {out}", [out])
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="drone-buildings",
        description="DroneBuildings-v0: a quadrotor flying between buildings. Fly the paper's planner-PID "
        "baseline, plan paths, run the paper's comparison, evaluate policies and report on them, "
        "measure the env's speed, or print a scenario.",
        epilog="Run 'drone-buildings COMMAND --help' for a command's options. -q / -v work before or after "
        "the command.",
    )
    p.add_argument("--version", action="version", version=drone_buildings.__version__)
    add_output_arguments(p, top_level=True)
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def command(name: str, help: str, description: str) -> argparse.ArgumentParser:
        c = sub.add_parser(name, help=help, description=description)
        add_output_arguments(c)
        return c

    fly = command(
        "fly",
        "fly one episode (default: the planner-PID baseline) and report it",
        "Fly one episode through the env, by default with the paper's baseline (a planned path "
        "tracked by six PID loops): print the episode's metrics and a row of the paper's Table 7; "
        "--plots writes Figs. 8-13, --out the episode's top-down picture, --video a video of the flight "
        "(docs/rendering.md). Exit code 1 if the "
        "baseline does not reach the target.",
    )
    fly.add_argument("scenario", nargs="?", default="case1", help="case1 (default), case2, random or a .toml path")
    fly.add_argument(
        "--policy",
        default="planner-pid",
        choices=POLICIES,
        help="who flies: planner-pid (default), random (uniform actions) or hover (zero actions)",
    )
    fly.add_argument("--algorithm", default="hybrid", help=f"planner: {', '.join(PLANNER_NAMES)} (default hybrid)")
    fly.add_argument("--speed", type=float, default=1.0, help="cruise speed, m/s (default 1)")
    fly.add_argument("--online", action="store_true", help="re-tune the PID gains online during flight")
    fly.add_argument("--tune", action="store_true", help="tune the PID gains offline with chaotic PSO first")
    fly.add_argument("--plots", default=None, metavar="DIR", help="write Figs. 8-13 as PNG files into this folder")
    fly.add_argument("--seed", type=int, default=0, help="reset seed, also the planner's (default 0)")
    fly.add_argument(
        "--lidar-rays",
        type=int,
        default=config.DEFAULTS["lidar_rays"],
        help=f"horizontal range-sensor rays ({config.BY_NAME['lidar_rays']['allowed']}; default {config.DEFAULTS['lidar_rays']})",
    )
    fly.add_argument("--out", default=None, metavar="FILE", help="write the episode's top-down picture here (PNG)")
    fly.add_argument(
        "--video",
        default=None,
        metavar="FILE",
        help="write a video of the flight here (.mp4; needs the [video] extra), seen as --view says",
    )
    fly.add_argument(
        "--view",
        default="chase",
        choices=config.BY_NAME["render_view"]["choices"],
        help="the video's view: chase (default; behind the drone), orbit (round the scene) or top",
    )
    fly.add_argument(
        "--video-fps", type=_positive, default=25.0, metavar="FPS", help="frames per second of the video (default 25)"
    )
    fly.add_argument(
        "--video-speed",
        type=_positive,
        default=1.0,
        metavar="X",
        help="seconds of flight per second of video (default 1: real time)",
    )
    fly.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    fly.set_defaults(func=cmd_fly)

    pl = command(
        "plan",
        "plan a path and compare it with the exact optimum",
        "Plan one path with a metaheuristic (or the exact visibility-graph planner) and print its "
        "length beside the exact optimum, the gap, the evaluations spent and the time. Exit code 1 "
        "if the path touches a building's footprint grown by the clearance.",
    )
    pl.add_argument("scenario", nargs="?", default="case1", help="case1 (default), case2, random or a .toml path")
    pl.add_argument("--algorithm", default="hybrid", help=f"{', '.join(PLANNER_NAMES)} (default hybrid)")
    pl.add_argument("--seed", type=int, default=0, help="the planner's seed, also the city's for 'random' (default 0)")
    pl.add_argument("--iterations", type=int, default=50, help="iterations (default 50, the paper's Table 5)")
    pl.add_argument("--population", type=int, default=50, help="agents per iteration (default 50, the paper's Table 5)")
    pl.add_argument("--clearance", type=float, default=2.0, help="distance kept from the buildings, m (default 2)")
    pl.add_argument(
        "--plot", default=None, metavar="FILE", help="write the map with the path and the cost per iteration here (PNG)"
    )
    pl.add_argument("--json", action="store_true", help="print one JSON object instead of a line")
    pl.set_defaults(func=cmd_plan)

    b = command(
        "bench",
        "env-steps per second (--vector: batched; --planners: planners)",
        "Measure env-steps per second: the raw Rust step beside one env through gymnasium.make "
        "(default), the batched env beside Gymnasium's SyncVectorEnv (--vector), or the planners "
        "against the exact optimum, beside mealpy's PSO if installed (--planners).",
    )
    bench.add_arguments(b)
    b.add_argument(
        "--planners",
        action="store_true",
        help="the four planners on case1/case2 over seeds and on procedural cities, beside mealpy's PSO",
    )
    b.add_argument("--plan-seeds", type=int, default=30, help="seeds per paper case for --planners (default 30)")
    b.add_argument("--cities", type=int, default=100, help="procedural cities for --planners (default 100)")
    b.set_defaults(func=cmd_bench)

    pp = command(
        "paper",
        "the main job: the four planners with the PID on case1 and case2, Table 7 and the report",
        "The main job: first the four planners as the paper compares them, each one's own result "
        "before the polish step beside the polished one, over --plan-seeds seeds (OUT/planners.md); "
        "then each with the PID controller, flown through the env on the paper's two cases; prints the "
        "paths and the comparison in the form of the paper's Table 7, then writes the evaluation "
        "records (OUT/results/) and the report (OUT/report/).",
    )
    pp.add_argument("--out", default="paper", help="folder for the results and the report (default paper/)")
    pp.add_argument("--speed", type=float, default=1.0, help="cruise speed, m/s (default 1, as the paper)")
    pp.add_argument(
        "--plan-seeds", type=int, default=10, help="seeds per case and planner in the planner table (default 10)"
    )
    pp.add_argument("--online", action="store_true", help="tune the gains online")
    pp.add_argument("--seed", type=int, default=0, help="reset and planner seed of the flights (default 0)")
    pp.add_argument("--episodes", type=int, default=3, help="evaluation episodes per planner and case (default 3)")
    pp.add_argument("--workers", type=int, default=1, help="worker processes for the evaluation (default 1)")
    pp.set_defaults(func=cmd_paper)

    ev = command(
        "evaluate",
        "every policy on every scenario, one record per episode (resumable)",
        "Fly every policy on every scenario, one record per episode in OUT/results.jsonl (with "
        "results.csv, summary.md, the scenarios and the trajectories), in worker processes or on "
        "Ray; print the summary. A rerun into the same folder flies only the missing episodes.",
    )
    add_evaluate_arguments(ev)
    ev.set_defaults(func=evaluate_main)

    bm = command(
        "benchmark",
        "score policies on the benchmark's held-out splits (docs/benchmark.md)",
        "Fly every policy on the benchmark's test splits (unseen seeds, turned cities, polygon "
        "footprints, real-map tiles, the paper cases both ways, realism), one record per episode "
        "under OUT/<version>/<split>/ (resumable, as evaluate), and print per split: success with its "
        "Wilson interval, SPL, contacts, time to target and flown / optimum.",
    )
    add_benchmark_arguments(bm)
    bm.set_defaults(func=benchmark_main)

    fe = command(
        "fleet-eval",
        "fleets of drones: the deconflicting baseline and fleet policies, per-drone and per-fleet records",
        "Fly fleets (missions drawn from each reset seed, a procedural city each by default) with "
        "each policy: the deconflicting baseline (deconflict), its plans without the delays "
        "(undelayed), hover, random or a shared stable-baselines3 policy (sb3:<path> with its "
        "model.fleet.json); one record per fleet with one per drone (success, what it touched, "
        "time, flown length, the exact optimum) in DIR/fleet_results.jsonl with --out (a rerun "
        "flies only the missing episodes), and a table: fleet success, drone success, contacts by "
        "kind, minimum separation, makespan, flown / optimum (docs/fleets.md).",
    )
    fleet_eval.add_arguments(fe)
    fe.set_defaults(func=fleet_eval.run)

    rp = command(
        "report",
        "summary, pictures and an HTML page from an evaluate results folder",
        "Write the summary table, the success-rate and length-ratio pictures, the flown "
        "trajectories over each fixed scenario and an index.html page from a results folder "
        "of 'drone-buildings evaluate'.",
    )
    add_report_arguments(rp)
    rp.set_defaults(func=report_main)

    sc = command(
        "scenario",
        "print a scenario as TOML with its optimal lengths",
        "Print a scenario as TOML (the format Scenario.from_toml and every command read), with "
        "its straight-line length and the exact optimum at 0, 1, 2 and 3 m clearance.",
    )
    sc.add_argument("name", help="case1, case2, random or a .toml path")
    sc.add_argument("--seed", type=int, default=0, help="the city's seed for 'random' (default 0)")
    sc.set_defaults(func=cmd_scenario)

    im = command(
        "import",
        "write a scenario from an OpenStreetMap extract or a GeoJSON map",
        "Read the buildings of an OpenStreetMap extract (.osm.pbf or .osm; needs the [osm] extra) or "
        "of a GeoJSON FeatureCollection (.geojson / .json) into a scenario in a local metric frame "
        "(docs/real-cities.md) and write it as TOML. Start and target are given or picked on the "
        "ground clear of the buildings.",
    )
    im.add_argument("map", help="a .osm.pbf, .osm, .geojson or .json file")
    im.add_argument("--out", required=True, metavar="FILE", help="the scenario TOML to write")
    im.add_argument(
        "--bbox",
        type=float,
        nargs=4,
        default=None,
        metavar=("MIN_LON", "MIN_LAT", "MAX_LON", "MAX_LAT"),
        help="keep the buildings inside this box (OpenStreetMap only)",
    )
    im.add_argument(
        "--start", type=float, nargs=3, default=None, metavar=("X", "Y", "Z"), help="start, m (default: picked)"
    )
    im.add_argument(
        "--target", type=float, nargs=3, default=None, metavar=("X", "Y", "Z"), help="target, m (default: picked)"
    )
    im.add_argument("--seed", type=int, default=0, help="seed of the start and target pick (default 0)")
    im.add_argument("--margin", type=float, default=20.0, help="free ground around the buildings, m (default 20)")
    im.add_argument("--ceiling", type=float, default=12.0, help="the flight ceiling, m (default 12)")
    im.add_argument("--cruise-altitude", type=float, default=5.0, help="cruise altitude, m (default 5)")
    im.add_argument(
        "--default-height",
        type=float,
        default=10.0,
        help="height of a building with neither height nor building:levels, m (default 10)",
    )
    im.add_argument("--metres", action="store_true", help="GeoJSON coordinates are metres, not longitude/latitude")
    im.add_argument(
        "--strict", action="store_true", help="refuse the map if a footprint is invalid (default: skip such buildings)"
    )
    im.set_defaults(func=cmd_import)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except DroneBuildingsError as e:
        print(f"drone-buildings: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
