"""Train PPO (or SAC) on DroneBuildings-v0 with stable-baselines3, on the Rust batched env.

    python examples/train_sb3.py --timesteps 1000000 --out runs/ppo           # PPO, velocity actions
    python examples/train_sb3.py --algo sac --timesteps 200000 --out runs/sac
    python examples/train_sb3.py --smoke                                       # a tiny budget

Writes ``<out>/model.zip``, ``<out>/model.env.json`` (the env kwargs, read by the evaluation
harness), checkpoints under ``<out>/checkpoints/`` and TensorBoard logs under ``<out>/tb/`` (if
tensorboard is installed). Then evaluate against the baselines:

    drone-buildings evaluate --policy sb3:ppo:runs/ppo/model.zip --policy hover --scenarios case1,case2 --out results/
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import gymnasium as gym

import drone_buildings  # noqa: F401  (registers DroneBuildings-v0)
from drone_buildings import DroneBuildingsError


def env_kwargs_for(args: argparse.Namespace) -> dict:
    """The env kwargs; falls back to rotor actions if this build has no velocity actions."""
    kw = dict(action_type=args.action_type, control_hz=args.control_hz, lidar_rays=args.lidar_rays)
    if args.max_episode_s is not None:
        kw["max_episode_s"] = args.max_episode_s
    try:
        gym.make("DroneBuildings-v0", scenario=args.scenario, **kw).close()
    except DroneBuildingsError as e:
        if kw["action_type"] == "rotor":
            raise
        print(f"action_type={kw['action_type']!r} is not available in this build ({e}); training on rotor actions")
        kw["action_type"] = "rotor"
    return kw


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--algo", choices=("ppo", "sac"), default="ppo")
    p.add_argument("--scenario", default="case1", help="case1, case2, random (a new city per episode) or a .toml path")
    p.add_argument("--timesteps", type=int, default=1_000_000)
    p.add_argument("--n-envs", type=int, default=16)
    p.add_argument("--action-type", default="velocity", help="velocity (default), attitude or rotor")
    p.add_argument("--control-hz", type=int, default=10, help="agent rate, divides 100 (default 10)")
    p.add_argument("--lidar-rays", type=int, default=16)
    p.add_argument("--max-episode-s", type=float, default=None, help="episode time limit, s (default: the env's)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--checkpoint-every", type=int, default=100_000, help="timesteps between checkpoints")
    p.add_argument("--out", default="runs/sb3")
    p.add_argument("--torch-threads", type=int, default=1,
                   help="torch's intra-op threads (default 1: see below)")
    p.add_argument("--smoke", action="store_true", help="a tiny budget (seconds), for the tests")
    args = p.parse_args()
    if args.smoke:
        args.timesteps, args.n_envs, args.max_episode_s = 512, 4, 10.0
        args.checkpoint_every = 256

    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.callbacks import CheckpointCallback
    from stable_baselines3.common.vec_env import VecMonitor

    # These policies are small MLPs: torch's threads cost more in synchronisation than they give
    # (PPO learn(20000) here: 107 s with torch's default two threads on 2 cores, 14 s with one).
    torch.set_num_threads(args.torch_threads)

    from drone_buildings.sb3 import make_vec_env

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    kw = env_kwargs_for(args)
    venv = VecMonitor(make_vec_env(n_envs=args.n_envs, scenario=args.scenario, **kw))
    venv.seed(args.seed)
    try:
        import tensorboard  # noqa: F401

        tb = str(out / "tb")
    except ImportError:
        tb = None
        print("tensorboard is not installed: no TensorBoard logs (pip install tensorboard)")
    if args.algo == "ppo":
        n_steps = 64 if args.smoke else 512
        model = sb3.PPO("MlpPolicy", venv, n_steps=n_steps, batch_size=min(256, n_steps * args.n_envs),
                        seed=args.seed, tensorboard_log=tb, device="cpu", verbose=0)
    else:
        model = sb3.SAC("MlpPolicy", venv, learning_starts=100 if args.smoke else 10_000,
                        buffer_size=10_000 if args.smoke else 1_000_000, batch_size=64 if args.smoke else 256,
                        seed=args.seed,
                        tensorboard_log=tb, device="cpu", verbose=0)
    ckpt = CheckpointCallback(save_freq=max(1, args.checkpoint_every // args.n_envs),
                              save_path=str(out / "checkpoints"), name_prefix=args.algo)
    threads = torch.get_num_threads()
    print(f"training {args.algo.upper()} for {args.timesteps} steps on {args.scenario} "
          f"({args.n_envs} envs, {kw}, {threads} torch thread{'' if threads == 1 else 's'})")
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.timesteps, callback=ckpt, tb_log_name=args.algo)
    dt = time.perf_counter() - t0
    model.save(out / "model.zip")
    # the kwargs that shape the spaces and the control; the evaluation harness reads them
    spaces_kw = {k: v for k, v in kw.items() if k in ("action_type", "control_hz", "lidar_rays")}
    (out / "model.env.json").write_text(json.dumps(spaces_kw, indent=1, sort_keys=True))
    rewards = [ep["r"] for ep in model.ep_info_buffer] if model.ep_info_buffer else []
    mean = f"{sum(rewards) / len(rewards):.1f} over the last {len(rewards)} episodes" if rewards else "no episode finished"
    print(f"done: {model.num_timesteps} steps in {dt:.1f} s ({model.num_timesteps / dt:.0f} steps/s); "
          f"mean return {mean}")
    print(f"model: {out / 'model.zip'}  (evaluate: drone-buildings evaluate --policy sb3:{args.algo}:{out / 'model.zip'})")
    venv.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
