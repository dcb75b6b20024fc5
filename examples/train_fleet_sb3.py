"""Train one policy shared by every drone of a fleet with stable-baselines3's PPO, on the Rust
batch of fleets (``drone_buildings.fleet_sb3``; docs/fleets.md): each slot is a drone, so every
drone's transitions train the same policy (parameter sharing).

    python examples/train_fleet_sb3.py --out runs/fleet                 # 4 drones, 30 minutes
    python examples/train_fleet_sb3.py --init docs/eval/train-v1/s0-pool/model.zip --out runs/fleet-init
    python examples/train_fleet_sb3.py --smoke                          # a tiny budget

The env is the single-drone recipe's (docs/learning.md: procedural cities, the egocentric
observation, velocity actions at 10 Hz with the yaw held, progress along the exact shortest path,
a time cost and a stall limit) with ``--drones`` drones per city (drone 0 on the city's own start
and target, the others on missions drawn from the reset seed), ``--neighbours`` neighbour slots
and the reward's separation term (``--separation-weight`` inside ``--separation-distance``).
Training cities come from reset seeds 1,000,000 and up, so cities 0..99 stay unseen.

``--init`` starts from a single-drone agent (an SB3 PPO zip with the same env arguments): its
weights are copied, with the inputs of the neighbour slots, which it never saw, starting at
zero, so the fleet's policy starts as the single agent flying each drone alone.

Writes ``<out>/model.zip``, ``<out>/model.fleet.json`` (every ``parallel_env`` argument the agent
needs beside the scenario) and ``<out>/train.json`` (the arguments, steps, wall time).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

#: Reset seeds of the training cities start here (cities 0..99 are the held-out test).
TRAIN_SEED_BASE = 1_000_000


def fleet_kwargs(args: argparse.Namespace) -> dict:
    """The fleet's arguments beside ``scenario`` (what ``model.fleet.json`` records)."""
    return dict(
        n_drones=args.drones,
        neighbours=args.neighbours,
        separation_weight=args.separation_weight,
        separation_distance=args.separation_distance,
        action_type="velocity",
        velocity_frame="yaw_hold",
        control_hz=10,
        lidar_rays=16,
        observation="egocentric",
        progress="path",
        time_cost=0.5,
        stall_s=20.0,
    )


def init_from(model, path: str, single_len: int) -> None:
    """Copies a single-drone PPO's weights into ``model``: every tensor as it is, but the first
    layers (whose inputs are the observation), whose extra columns (the neighbour slots) start
    at zero."""
    from drone_buildings.checkpoints import load_sb3

    single = load_sb3(path)
    src = single.policy.state_dict()
    dst = model.policy.state_dict()
    for k, v in src.items():
        if k not in dst:
            raise SystemExit(f"--init: {path} has a tensor {k!r} this policy lacks (another network?)")
        d = dst[k]
        if d.shape == v.shape:
            d.copy_(v)
        elif d.dim() == 2 and d.shape[0] == v.shape[0] and v.shape[1] == single_len:
            d.zero_()
            d[:, :single_len].copy_(v)
        else:
            raise SystemExit(f"--init: {k!r} is {tuple(v.shape)} in {path}, {tuple(d.shape)} here")
    model.policy.load_state_dict(dst)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--drones", type=int, default=4)
    p.add_argument("--fleets", type=int, default=4, help="fleets in the batch (slots: fleets x drones)")
    p.add_argument("--neighbours", type=int, default=3)
    p.add_argument("--separation-weight", type=float, default=0.5)
    p.add_argument("--separation-distance", type=float, default=4.0)
    p.add_argument("--minutes", type=float, default=30.0, help="wall-clock budget of learn (default 30)")
    p.add_argument("--timesteps", type=int, default=50_000_000)
    p.add_argument("--init", default=None, help="a single-drone PPO zip to start from")
    p.add_argument("--n-steps", type=int, default=256)
    p.add_argument("--batch-size", type=int, default=512)
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="runs/fleet")
    p.add_argument("--smoke", action="store_true", help="a tiny budget (seconds), for the tests")
    args = p.parse_args(argv)
    if args.smoke:
        args.fleets, args.drones, args.timesteps, args.n_steps, args.batch_size = 2, 3, 384, 64, 64

    import stable_baselines3 as sb3
    import torch
    from drone_buildings.fleet_sb3 import make_fleet_vec_env
    from drone_buildings.validation import WallClockCallback
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import VecMonitor

    torch.set_num_threads(1)  # small MLPs: one thread is faster on this 2-core machine
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    kw = fleet_kwargs(args)
    venv = make_fleet_vec_env(args.fleets, scenario="random", **kw)
    single_len = venv.core.observation_len - args.neighbours * 7
    venv.seed(TRAIN_SEED_BASE + 1000 * args.seed)
    venv = VecMonitor(venv)
    model = sb3.PPO(
        "MlpPolicy",
        venv,
        n_steps=args.n_steps,
        batch_size=min(args.batch_size, args.n_steps * venv.num_envs),
        n_epochs=5,
        learning_rate=args.lr,
        gamma=0.99,
        seed=args.seed,
        device="cpu",
        verbose=0,
        policy_kwargs=dict(net_arch=[64, 64]),
    )
    if args.init:
        init_from(model, args.init, single_len)
    model.set_logger(configure(str(out), ["csv"]))
    callbacks = [] if args.smoke else [WallClockCallback(args.minutes, verbose=1)]
    t0 = time.perf_counter()
    model.learn(args.timesteps, callback=callbacks)
    wall = time.perf_counter() - t0
    model.save(out / "model.zip")
    (out / "model.fleet.json").write_text(json.dumps(kw, indent=1) + "\n")
    record = dict(vars(args), steps=int(model.num_timesteps), wall_s=wall, steps_per_s=model.num_timesteps / wall)
    (out / "train.json").write_text(json.dumps(record, indent=1) + "\n")
    rate = model.num_timesteps / wall
    print(
        f"{model.num_timesteps} steps in {wall:.0f} s ({rate:,.0f} steps/s, {torch.get_num_threads()} torch thread) -> {out}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
