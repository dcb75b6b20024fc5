"""Train PPO (or RecurrentPPO, or SAC) on DroneBuildings-v0 with stable-baselines3, on the Rust
batched env, with the recipe of docs/learning.md: procedural cities, the egocentric observation,
velocity actions at 10 Hz with the yaw held, progress along the exact shortest path, a time
cost, a stall limit and a curriculum of target distances.

    python examples/train_sb3.py --out runs/ppo                               # the recipe (29 minutes)
    python examples/train_sb3.py --algo recurrentppo --out runs/rppo          # LSTM policy (sb3-contrib)
    python examples/train_sb3.py --seen-patch 11 --out runs/ppo-patch         # with the seen-map patch
    python examples/train_sb3.py --smoke                                      # a tiny budget

The recipe trains for at most 29 minutes of wall-clock time (``--minutes``) or 20 M steps, and
evaluates the policy every 0.5 M steps on validation episodes (200 cities from reset seed
5,000,000 and case1 / case2 over reset seeds 100..109 with ``randomize=0.05``): ``model.zip`` is
the best of those policies, ``final.zip`` the last. Writes ``<out>/model.zip``, ``<out>/model.env.json`` (every ``gym.make`` argument the agent
needs: ``gym.make("DroneBuildings-v0", scenario=..., **sidecar)`` is its env), checkpoints under
``<out>/checkpoints/``, ``<out>/progress.csv`` (return, success and curriculum level against
steps: the learning curves) and ``<out>/train.json`` (the command's arguments, steps, wall time).
Training cities are drawn from reset seeds 1,000,000 and up, so cities 0..99 (``random:100``
in the evaluation) stay unseen. Then evaluate against the baselines:

    drone-buildings evaluate --policy sb3:ppo:runs/ppo/model.zip --policy planner-pid:hybrid \\
        --scenarios case1,case2,random:100 --out results/
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import drone_buildings  # noqa: F401  (registers DroneBuildings-v0)

#: Reset seeds of the training cities start here (the evaluation's held-out cities are 0..99).
TRAIN_SEED_BASE = 1_000_000
#: The recipe's training list: env i on entry i % 5, so 10 of 16 envs fly procedural cities and 3
#: each fly case1 and case2 (with the target moved along their shortest path by the curriculum).
RECIPE_SCENARIOS = ("random", "random", "random", "case1", "case2")
#: The realism arguments: drawn per episode in training, set by the benchmark's splits in testing,
#: never in the agent's sidecar.
REALISM_KEYS = ("wind", "drag", "randomize", "motor_tau", "obs_noise")


def parse_levels(text: str) -> list:
    """``"30,60,120,none"`` -> ``[30.0, 60.0, 120.0, None]``; ``a-b`` is a range."""
    out: list = []
    for part in filter(None, text.split(",")):
        if part.lower() == "none":
            out.append(None)
        elif "-" in part:
            lo, hi = part.split("-")
            out.append((float(lo), float(hi)))
        else:
            out.append(float(part))
    return out


def env_kwargs_for(args: argparse.Namespace) -> dict:
    """The env's keyword arguments (all but the scenario and the curriculum's target)."""
    kw = dict(
        action_type=args.action_type,
        control_hz=args.control_hz,
        lidar_rays=args.lidar_rays,
        observation=args.observation,
        progress=args.progress,
        time_cost=args.time_cost,
    )
    if args.action_type == "velocity":
        kw["velocity_frame"] = args.velocity_frame
    if args.seen_patch:
        kw["seen_patch"] = args.seen_patch
    if args.stall_s:
        kw["stall_s"] = args.stall_s
    if args.clearance_weight:
        kw["clearance_weight"] = args.clearance_weight
    if args.max_episode_s is not None:
        kw["max_episode_s"] = args.max_episode_s
    if args.city:
        kw["city"] = json.loads(args.city)
    return kw


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--algo", choices=("ppo", "recurrentppo", "sac"), default="ppo")
    p.add_argument(
        "--benchmark",
        default="v1",
        help="train on this benchmark version's train split (docs/benchmark.md): its procedural cities "
        "and tiles, the realism drawn per episode, validation on its validation split (default v1); "
        "'none': --scenario and no realism, validation on cities and the paper cases (the old recipe)",
    )
    p.add_argument("--no-realism", action="store_true", help="with --benchmark: without the realism draws")
    p.add_argument(
        "--no-pool",
        action="store_true",
        help="with --benchmark: keep each tile env on one tile (train_env_kwargs(pool=False), the first "
        "measured run's form) rather than drawing a training tile at each reset",
    )
    p.add_argument(
        "--scenario",
        default=",".join(RECIPE_SCENARIOS),
        help="random (a new city per episode), case1, case2, a .toml path, or a comma-separated list of "
        "them: env i trains on entry i %% len (default: %(default)s)",
    )
    p.add_argument("--timesteps", type=int, default=20_000_000, help="at most this many steps (default 20 M)")
    p.add_argument(
        "--minutes", type=float, default=60.0, help="wall-clock budget of the learn call, minutes (default 60; 0: none)"
    )
    p.add_argument(
        "--eval-every",
        type=int,
        default=500_000,
        help="steps between validation evaluations; model.zip is the best of them (0: the last policy)",
    )
    p.add_argument("--eval-cities", type=int, default=200, help="validation cities (default 200)")
    p.add_argument("--n-envs", type=int, default=16)
    p.add_argument("--action-type", default="velocity", help="velocity (default), attitude or rotor")
    p.add_argument("--velocity-frame", default="yaw_hold", help="world, body or yaw_hold (default)")
    p.add_argument("--observation", default="egocentric", help="egocentric (default) or state")
    p.add_argument("--seen-patch", type=int, default=0, help="side of the seen-map patch, cells (0: none)")
    p.add_argument("--control-hz", type=int, default=10, help="agent rate, divides 100 (default 10)")
    p.add_argument("--lidar-rays", type=int, default=16)
    p.add_argument("--progress", default="path", help="path (default) or euclidean")
    p.add_argument("--time-cost", type=float, default=0.5, help="reward per second of flight subtracted (0.5)")
    p.add_argument("--stall-s", type=float, default=20.0, help="stall limit, s (0: none; default 20)")
    p.add_argument("--clearance-weight", type=float, default=0.0)
    p.add_argument(
        "--curriculum",
        default="30,60,120,none",
        help="target distances, comma-separated (a-b a range, none the scenario's target); '' for none",
    )
    p.add_argument("--promote-at", type=float, default=0.8, help="success rate that moves the curriculum on")
    p.add_argument("--city", default=None, help="procedural-city parameters as JSON (the env's city argument)")
    p.add_argument("--max-episode-s", type=float, default=None, help="episode time limit, s (default: the env's)")
    p.add_argument("--n-steps", type=int, default=256, help="PPO rollout length per env")
    p.add_argument("--batch-size", type=int, default=512)
    p.add_argument("--n-epochs", type=int, default=5)
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--ent-coef", type=float, default=0.0)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--net", default="64,64", help="hidden layer sizes of the policy and value MLPs")
    p.add_argument("--lstm", type=int, default=64, help="LSTM size of --algo recurrentppo (default 64)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--checkpoint-every", type=int, default=250_000, help="timesteps between checkpoints")
    p.add_argument("--out", default="runs/sb3")
    p.add_argument("--torch-threads", type=int, default=1, help="torch's intra-op threads (default 1: see below)")
    p.add_argument("--smoke", action="store_true", help="a tiny budget (seconds), for the tests")
    args = p.parse_args(argv)
    if args.smoke:
        args.timesteps, args.n_envs, args.max_episode_s = 640, 5, 10.0
        args.checkpoint_every, args.n_steps, args.batch_size = 320, 64, 64
        args.eval_every = 256

    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import VecMonitor

    # These policies are small MLPs: torch's threads cost more in synchronisation than they give
    # (PPO learn(20000) here: 107 s with torch's default two threads on 2 cores, 14 s with one).
    torch.set_num_threads(args.torch_threads)

    from drone_buildings.curriculum import Curriculum, CurriculumCallback
    from drone_buildings.sb3 import make_vec_env
    from drone_buildings.validation import ValidationCallback, WallClockCallback

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    kw = env_kwargs_for(args)
    bench = None if args.benchmark.lower() == "none" else args.benchmark
    if bench is not None:
        from drone_buildings import benchmark

        # the train split: a list of n_envs entries (cities and tiles), its city generator and
        # its rules; the realism ranges drawn per episode unless --no-realism
        train = benchmark.train_env_kwargs(args.n_envs, version=bench, pool=not args.no_pool)
        world = {k: v for k, v in train.items() if k not in ("scenario",)}
        if args.no_realism:
            world = {k: (None if k in REALISM_KEYS else v) for k, v in world.items()}
        world.pop("stall_s", None)  # the recipe's own stall limit (kw) ends stuck training episodes
        world.pop("max_episode_s", None)
        scenario = train["scenario"]
        kw = {**kw, **world}
    else:
        # a comma-separated list: env i trains on scenario i % len (the batch takes a list)
        scenario = args.scenario.split(",") if "," in args.scenario else args.scenario
    venv = VecMonitor(make_vec_env(n_envs=args.n_envs, scenario=scenario, **kw))
    venv.seed(TRAIN_SEED_BASE + 1000 * args.seed)
    net = [int(v) for v in args.net.split(",") if v]
    if args.algo in ("ppo", "recurrentppo"):
        common = dict(
            n_steps=args.n_steps,
            batch_size=min(args.batch_size, args.n_steps * args.n_envs),
            n_epochs=args.n_epochs,
            learning_rate=args.lr,
            ent_coef=args.ent_coef,
            gamma=args.gamma,
            seed=args.seed,
            device="cpu",
            verbose=0,
            policy_kwargs=dict(net_arch=net),
        )
        if args.algo == "ppo":
            model = sb3.PPO("MlpPolicy", venv, **common)
        else:
            try:
                import sb3_contrib
            except ImportError:
                print("--algo recurrentppo needs sb3-contrib: pip install 'drone-buildings[sb3]'", file=sys.stderr)
                return 2
            common["policy_kwargs"]["lstm_hidden_size"] = args.lstm
            model = sb3_contrib.RecurrentPPO("MlpLstmPolicy", venv, **common)
    else:
        model = sb3.SAC(
            "MlpPolicy",
            venv,
            learning_starts=100 if args.smoke else 10_000,
            buffer_size=10_000 if args.smoke else 1_000_000,
            batch_size=64 if args.smoke else 256,
            seed=args.seed,
            device="cpu",
            verbose=0,
        )
    model.set_logger(configure(str(out), ["csv"]))
    callbacks = [
        CheckpointCallback(
            save_freq=max(1, args.checkpoint_every // args.n_envs),
            save_path=str(out / "checkpoints"),
            name_prefix=args.algo,
        )
    ]
    curriculum = None
    if args.curriculum:
        curriculum = Curriculum(parse_levels(args.curriculum), promote_at=args.promote_at, window=200)
        callbacks.append(CurriculumCallback(curriculum, verbose=1))
    # model.zip is the policy that did best on validation episodes (cities and paper-case seeds
    # that neither training nor the held-out test uses), evaluated every --eval-every steps
    validation = None
    if args.eval_every:
        sizes = dict(cities=8, case_seeds=2) if args.smoke else dict(cities=args.eval_cities, case_seeds=10)
        if bench is not None:
            sizes = (
                dict(cities=8, realism_cities=4) if args.smoke else dict(cities=args.eval_cities, realism_cities=100)
            )
        validation = ValidationCallback(
            kw,
            out / "model.zip",
            every=args.eval_every,
            verbose=1,
            split=None if bench is None else "validation",
            version=bench,
            **sizes,
        )
        callbacks.append(validation)
    clock = None
    if args.minutes:
        clock = WallClockCallback(args.minutes, verbose=1)
        callbacks.append(clock)
    threads = torch.get_num_threads()
    print(
        f"training {args.algo} for {args.timesteps} steps on {','.join(map(str, scenario)) if isinstance(scenario, list) else scenario} "
        f"({args.n_envs} envs, {kw}, curriculum {args.curriculum or 'none'}, "
        f"{threads} torch thread{'' if threads == 1 else 's'})",
        flush=True,
    )
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.timesteps, callback=CallbackList(callbacks))
    dt = time.perf_counter() - t0
    model.save(out / ("final.zip" if validation is not None else "model.zip"))
    # every gym.make argument the agent needs (the evaluation harness reads them)
    # (not the training cities' parameters: like the scenario, they are the task, not the agent)
    # (nor the realism drawn in training, nor the benchmark's rules: the benchmark sets them)
    sidecar = {k: v for k, v in kw.items() if k != "city" and k not in REALISM_KEYS}
    (out / "model.env.json").write_text(json.dumps(sidecar, indent=1, sort_keys=True))
    ok = [ep for ep in model.ep_info_buffer] if model.ep_info_buffer else []
    success = list(model.ep_success_buffer) if model.ep_success_buffer else []
    summary = dict(
        argv=sys.argv[1:] if argv is None else argv,
        algo=args.algo,
        steps=int(model.num_timesteps),
        wall_s=round(dt, 1),
        steps_per_s=round(model.num_timesteps / dt),
        last_returns_mean=float(sum(e["r"] for e in ok) / len(ok)) if ok else None,
        last_success=float(sum(success) / len(success)) if success else None,
        curriculum=None
        if curriculum is None
        else dict(level=curriculum.level, levels=curriculum.levels, history=curriculum.history),
        env_kwargs=kw,
        stopped_by_clock=None if clock is None else clock.stopped_at is not None,
        validation=None
        if validation is None
        else dict(best_steps=validation.best_steps, best_score=validation.best_score, history=validation.history),
    )
    (out / "train.json").write_text(json.dumps(summary, indent=1))
    print(
        f"done: {model.num_timesteps} steps in {dt:.1f} s ({model.num_timesteps / dt:.0f} steps/s); "
        f"training success {summary['last_success']}, curriculum level "
        f"{None if curriculum is None else curriculum.level}",
        flush=True,
    )
    print(
        f"model: {out / 'model.zip'}  (evaluate: drone-buildings evaluate --policy sb3:{args.algo}:{out / 'model.zip'})"
    )
    venv.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
