"""Train PPO (or RecurrentPPO, or SAC) on DroneBuildings-v0 with stable-baselines3, on the Rust
batched env, with the recipe of docs/learning.md: procedural cities, the egocentric observation,
velocity actions at 10 Hz with the yaw held, progress along the exact shortest path, a time
cost, a stall limit and a curriculum of target distances.

    python examples/train_sb3.py --timesteps 2000000 --out runs/ppo            # the recipe
    python examples/train_sb3.py --algo recurrentppo --out runs/rppo          # LSTM policy (sb3-contrib)
    python examples/train_sb3.py --seen-patch 11 --out runs/ppo-patch         # with the seen-map patch
    python examples/train_sb3.py --smoke                                      # a tiny budget

Writes ``<out>/model.zip``, ``<out>/model.env.json`` (every ``gym.make`` argument the agent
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
    kw = dict(action_type=args.action_type, control_hz=args.control_hz, lidar_rays=args.lidar_rays,
              observation=args.observation, progress=args.progress, time_cost=args.time_cost)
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
    p.add_argument("--scenario", default="random",
                   help="random (a new city per episode, default), case1, case2, a .toml path, or a comma-separated list of them")
    p.add_argument("--timesteps", type=int, default=2_000_000)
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
    p.add_argument("--curriculum", default="30,60,120,none",
                   help="target distances, comma-separated (a-b a range, none the scenario's target); '' for none")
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
        args.timesteps, args.n_envs, args.max_episode_s = 512, 4, 10.0
        args.checkpoint_every, args.n_steps, args.batch_size = 256, 64, 64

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

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    kw = env_kwargs_for(args)
    # a comma-separated list: env i trains on scenario i % len (the batch takes a list)
    scenario = args.scenario.split(",") if "," in args.scenario else args.scenario
    venv = VecMonitor(make_vec_env(n_envs=args.n_envs, scenario=scenario, **kw))
    venv.seed(TRAIN_SEED_BASE + 1000 * args.seed)
    net = [int(v) for v in args.net.split(",") if v]
    if args.algo in ("ppo", "recurrentppo"):
        common = dict(n_steps=args.n_steps, batch_size=min(args.batch_size, args.n_steps * args.n_envs),
                      n_epochs=args.n_epochs, learning_rate=args.lr, ent_coef=args.ent_coef, gamma=args.gamma,
                      seed=args.seed, device="cpu", verbose=0, policy_kwargs=dict(net_arch=net))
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
        model = sb3.SAC("MlpPolicy", venv, learning_starts=100 if args.smoke else 10_000,
                        buffer_size=10_000 if args.smoke else 1_000_000, batch_size=64 if args.smoke else 256,
                        seed=args.seed, device="cpu", verbose=0)
    model.set_logger(configure(str(out), ["csv"]))
    callbacks = [CheckpointCallback(save_freq=max(1, args.checkpoint_every // args.n_envs),
                                    save_path=str(out / "checkpoints"), name_prefix=args.algo)]
    curriculum = None
    if args.curriculum:
        curriculum = Curriculum(parse_levels(args.curriculum), promote_at=args.promote_at, window=200)
        callbacks.append(CurriculumCallback(curriculum, verbose=1))
    threads = torch.get_num_threads()
    print(f"training {args.algo} for {args.timesteps} steps on {args.scenario} "
          f"({args.n_envs} envs, {kw}, curriculum {args.curriculum or 'none'}, "
          f"{threads} torch thread{'' if threads == 1 else 's'})", flush=True)
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.timesteps, callback=CallbackList(callbacks))
    dt = time.perf_counter() - t0
    model.save(out / "model.zip")
    # every gym.make argument the agent needs (the evaluation harness reads them)
    # (not the training cities' parameters: like the scenario, they are the task, not the agent)
    sidecar = {k: v for k, v in kw.items() if k != "city"}
    (out / "model.env.json").write_text(json.dumps(sidecar, indent=1, sort_keys=True))
    ok = [ep for ep in model.ep_info_buffer] if model.ep_info_buffer else []
    success = list(model.ep_success_buffer) if model.ep_success_buffer else []
    summary = dict(argv=sys.argv[1:] if argv is None else argv, algo=args.algo, steps=int(model.num_timesteps),
                   wall_s=round(dt, 1), steps_per_s=round(model.num_timesteps / dt),
                   last_returns_mean=float(sum(e["r"] for e in ok) / len(ok)) if ok else None,
                   last_success=float(sum(success) / len(success)) if success else None,
                   curriculum=None if curriculum is None else dict(level=curriculum.level, levels=curriculum.levels,
                                                                 history=curriculum.history),
                   env_kwargs=kw)
    (out / "train.json").write_text(json.dumps(summary, indent=1))
    print(f"done: {model.num_timesteps} steps in {dt:.1f} s ({model.num_timesteps / dt:.0f} steps/s); "
          f"training success {summary['last_success']}, curriculum level "
          f"{None if curriculum is None else curriculum.level}", flush=True)
    print(f"model: {out / 'model.zip'}  (evaluate: drone-buildings evaluate --policy sb3:{args.algo}:{out / 'model.zip'})")
    venv.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
