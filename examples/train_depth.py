"""Train PPO on the depth camera with stable-baselines3's ``MultiInputPolicy``: the observation
is a dict of the egocentric state vector and a uint8 (1, H, W) depth image (docs/sensors.md),
which SB3 sends through its NatureCNN (the image) beside an MLP (the vector). The batch renders
every env's image in Rust without the GIL, into preallocated buffers.

    python examples/train_depth.py --timesteps 500000 --out runs/depth    # a longer run
    python examples/train_depth.py --smoke                                 # a few thousand steps

The recipe is docs/learning.md's (procedural cities, velocity actions at 10 Hz with the yaw
held, progress along the shortest path, a stall limit, targets 30 m away to start with) with the
camera added; this script is a starting point, not a tuned result. Writes ``<out>/model.zip``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import drone_buildings  # noqa: F401  (registers DroneBuildings-v0)

#: The camera: 64 x 48 pixels (NatureCNN needs at least 36 a side), 90 degrees wide, looking
#: 10 degrees down, a frame every agent step.
CAMERA = {"width": 64, "height": 48, "fov_deg": 90.0, "pitch_deg": -10.0}


def env_kwargs() -> dict:
    return dict(
        scenario="random",
        observation="egocentric",
        action_type="velocity",
        velocity_frame="yaw_hold",
        control_hz=10,
        progress="path",
        time_cost=0.1,
        stall_s=20.0,
        start="air",
        target_distance=30.0,
        depth_camera=CAMERA,
    )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--timesteps", type=int, default=200_000, help="env-steps to train (default 200000)")
    p.add_argument("--envs", type=int, default=16, help="envs in the Rust batch (default 16)")
    p.add_argument("--out", default="runs/depth", help="output directory (default runs/depth)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--torch-threads", type=int, default=1, help="torch threads (default 1: faster for small policies on few cores)"
    )
    p.add_argument("--smoke", action="store_true", help="a smoke test: 4096 steps on 4 envs, nothing kept")
    args = p.parse_args(argv)

    import torch
    from drone_buildings.sb3 import make_vec_env
    from stable_baselines3 import PPO

    torch.set_num_threads(args.torch_threads)  # small CNN and MLP: one thread is faster on few cores
    envs, steps, n_steps = (4, 4096, 256) if args.smoke else (args.envs, args.timesteps, 256)
    venv = make_vec_env(envs, **env_kwargs())
    venv.seed(1_000_000 + args.seed)  # training cities; cities 0..99 stay unseen (docs/learning.md)
    model = PPO(
        "MultiInputPolicy",
        venv,
        n_steps=n_steps,
        batch_size=256,
        n_epochs=2 if args.smoke else 10,
        seed=args.seed,
        verbose=0,
    )
    print(f"observation: {venv.observation_space}")
    print(
        f"policy: {type(model.policy.features_extractor).__name__} "
        f"({', '.join(type(e).__name__ for e in model.policy.features_extractor.extractors.values())})"
    )
    t0 = time.perf_counter()
    model.learn(total_timesteps=steps)
    dt = time.perf_counter() - t0
    print(
        f"trained {model.num_timesteps} env-steps in {dt:.1f} s ({model.num_timesteps / dt:,.0f} env-steps/s, "
        f"{torch.get_num_threads()} torch thread)"
    )
    if not args.smoke:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        model.save(out / "model.zip")
        print(f"wrote {out / 'model.zip'}")
    venv.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
