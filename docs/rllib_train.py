"""Train RLlib's PPO on DroneBuildings-v0, registered through ``ray.tune.register_env``.

Needs RLlib, which the ``[ray]`` extra brings: ``pip install 'drone-buildings[ray]'`` (it carries
``ray[rllib]``, whose pin moves gymnasium to 1.2.2, which drone-buildings accepts; install it in
an environment of its own if the rest of your setup wants a newer gymnasium).

    python docs/rllib_train.py                         # a smoke run: 1 iteration, 400 steps, 2 s episodes
    python docs/rllib_train.py --iterations 200 --batch 4000 --runners 2 --max-episode-s 120 \
        --scenario random --out /tmp/rllib-ppo

It prints one line per iteration (env steps, mean episode return) and saves a checkpoint at the end
if ``--out`` is given. ``tests/test_ray.py`` runs it as a smoke test (one iteration, a checkpoint).
"""

from __future__ import annotations

import argparse
import sys


def make_env(config: dict):
    import drone_buildings  # noqa: F401  (registers DroneBuildings-v0 in each env runner)
    import gymnasium as gym

    return gym.make("DroneBuildings-v0", **dict(config))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--iterations", type=int, default=1)
    p.add_argument("--batch", type=int, default=400, help="train batch size (env steps per iteration)")
    p.add_argument("--runners", type=int, default=0, help="RLlib env runners (0: sample in the learner process)")
    p.add_argument("--max-episode-s", type=float, default=2.0)
    p.add_argument("--scenario", default="case1", help="case1, case2 or random (a new city per episode)")
    p.add_argument("--action-type", default="velocity")
    p.add_argument("--num-cpus", type=int, default=2)
    p.add_argument("--out", default=None, help="checkpoint folder")
    args = p.parse_args(argv)

    try:
        import ray
        from ray.rllib.algorithms.ppo import PPOConfig
        from ray.tune.registry import register_env
    except ImportError as e:
        print(f"RLlib is not installed ({e}); pip install 'drone-buildings[ray]'", file=sys.stderr)
        return 2

    import gymnasium

    env_config = {"scenario": args.scenario, "max_episode_s": args.max_episode_s, "action_type": args.action_type}
    register_env("DroneBuildings", make_env)
    ray.init(num_cpus=args.num_cpus, include_dashboard=False, log_to_driver=False)
    try:
        config = (
            PPOConfig()
            .environment("DroneBuildings", env_config=env_config)
            .framework("torch")
            .env_runners(num_env_runners=args.runners, num_envs_per_env_runner=1)
            .training(
                train_batch_size_per_learner=args.batch, minibatch_size=min(128, args.batch), num_epochs=2, lr=3e-4
            )
            .debugging(seed=0)
        )
        algo = config.build_algo()
        print(f"ray {ray.__version__}, gymnasium {gymnasium.__version__}, env config {env_config}", flush=True)
        for i in range(args.iterations):
            result = algo.train()
            runners = result.get("env_runners", {})
            steps = result.get("num_env_steps_sampled_lifetime", runners.get("num_env_steps_sampled_lifetime"))
            ret = runners.get("episode_return_mean", float("nan"))
            print(f"iteration {i + 1}: {steps} env steps, mean episode return {ret:.2f}", flush=True)
        if args.out:
            path = algo.save(args.out)
            print(f"checkpoint: {getattr(path, 'checkpoint', path)}")
        algo.stop()
    finally:
        ray.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
