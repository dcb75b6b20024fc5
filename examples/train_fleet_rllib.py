"""Train RLlib's PPO on a fleet of drones: one policy shared by every drone.

The fleet is ``drone_buildings.fleet.parallel_env`` (a PettingZoo ``ParallelEnv``, docs/fleets.md),
handed to RLlib through ``ray.rllib.env.wrappers.pettingzoo_env.ParallelPettingZooEnv`` and
registered with ``ray.tune.registry.register_env``. Every drone (``"drone_0"`` ...) maps to the one
module ``"shared"``, so each drone's steps train the same network (parameter sharing). It runs on
RLlib's new API stack (RLModule, Learner, ``MultiAgentEnvRunner``), the default in ray 2.61.

Needs RLlib and PettingZoo, which the ``[ray]`` and ``[fleet]`` extras bring:
``pip install 'drone-buildings[ray,fleet]'`` (``ray[rllib]`` pins gymnasium to 1.2.2, which
drone-buildings accepts; install it in an environment of its own if the rest of your setup wants a
newer gymnasium).

    python examples/train_fleet_rllib.py             # a smoke run: 1 iteration, 400 env steps, 4 drones, 2 s episodes
    python examples/train_fleet_rllib.py --iterations 300 --batch 4000 --runners 2 --n-drones 4 \
        --scenario random --max-episode-s 120 --out /tmp/fleet-ppo

It prints one line per iteration (env steps and drone steps sampled, episodes, the mean fleet
return: the sum over the drones, and its share per drone) and saves a checkpoint at the end if
``--out`` is given. ``--batch`` counts env steps (one env step is a step of every flying drone).
``tests/test_fleet_rllib.py`` runs it as a smoke test (one iteration, a checkpoint).

One correction to ``ParallelPettingZooEnv`` (``FleetPettingZooEnv`` below): ray 2.61's wrapper ends
the episode only when every drone that stepped was terminated, or every one truncated; when the
last drones end together in mixed ways (one reaches its target, or crashes, at the very step where
the others hit the time limit) neither ``"__all__"`` is set, the fleet has no agent left and the
next step fails. The subclass ends the episode when no drone is left (``truncateds["__all__"]``
unless every drone of the last step terminated, so the drones cut by the time limit are still
bootstrapped).
"""

from __future__ import annotations

import argparse
import sys

try:
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
except ImportError:  # no RLlib: main() says how to get it
    ParallelPettingZooEnv = object

ENV_NAME = "DroneBuildingsFleet"
SHARED = "shared"


class FleetPettingZooEnv(ParallelPettingZooEnv):  # type: ignore[misc, valid-type]
    """``ParallelPettingZooEnv`` whose episode ends when the fleet has no drone left."""

    def step(self, action_dict):
        obs, rewards, terminateds, truncateds, infos = super().step(action_dict)
        if not self.par_env.agents and not terminateds["__all__"]:
            truncateds["__all__"] = True
        return obs, rewards, terminateds, truncateds, infos


def make_env(config: dict) -> FleetPettingZooEnv:
    from drone_buildings.fleet import parallel_env

    return FleetPettingZooEnv(parallel_env(**dict(config)))


def shared_policy(agent_id, episode=None, **kwargs) -> str:
    """Every drone flies the one shared module."""
    return SHARED


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--iterations", type=int, default=1)
    p.add_argument("--batch", type=int, default=400, help="train batch size (env steps per iteration)")
    p.add_argument("--n-drones", type=int, default=4)
    p.add_argument("--scenario", default="random", help="random (a new city per episode), case1, case2, ...")
    p.add_argument("--max-episode-s", type=float, default=2.0)
    p.add_argument("--runners", type=int, default=0, help="RLlib env runners (0: sample in the learner process)")
    p.add_argument("--num-cpus", type=int, default=2)
    p.add_argument("--out", default=None, help="checkpoint folder")
    args = p.parse_args(argv)

    try:
        import pettingzoo  # noqa: F401
        import ray
        from ray.rllib.algorithms.ppo import PPOConfig
        from ray.tune.registry import register_env
    except ImportError as e:
        print(f"RLlib or PettingZoo is not installed ({e}); pip install 'drone-buildings[ray,fleet]'", file=sys.stderr)
        return 2

    import gymnasium

    env_config = {
        "n_drones": args.n_drones,
        "scenario": args.scenario,
        "max_episode_s": args.max_episode_s,
        "action_type": "velocity",
        "observation": "egocentric",
        "lidar_rays": 16,
        "neighbours": 3,
    }
    register_env(ENV_NAME, make_env)
    ray.init(num_cpus=args.num_cpus, include_dashboard=False, log_to_driver=False)
    try:
        config = (
            PPOConfig()
            .environment(ENV_NAME, env_config=env_config)
            .framework("torch")
            .env_runners(num_env_runners=args.runners, num_envs_per_env_runner=1)
            .multi_agent(policies={SHARED}, policy_mapping_fn=shared_policy)
            .training(
                train_batch_size_per_learner=args.batch, minibatch_size=min(128, args.batch), num_epochs=2, lr=3e-4
            )
            .debugging(seed=0)
        )
        algo = config.build_algo()
        api = "new" if config.enable_rl_module_and_learner else "old"
        print(
            f"ray {ray.__version__}, gymnasium {gymnasium.__version__}, {api} API stack, env config {env_config}",
            flush=True,
        )
        for i in range(args.iterations):
            result = algo.train()
            runners = result.get("env_runners", {})
            steps = result.get("num_env_steps_sampled_lifetime", runners.get("num_env_steps_sampled_lifetime"))
            drone_steps = runners.get("num_agent_steps_sampled_lifetime", {})
            if isinstance(drone_steps, dict):
                drone_steps = sum(drone_steps.values())
            episodes = runners.get("num_episodes_lifetime", runners.get("num_episodes", 0))
            ret = runners.get("episode_return_mean", float("nan"))
            print(
                f"iteration {i + 1}: {int(steps)} env steps, {int(drone_steps)} drone steps, {int(episodes)} episodes, "
                f"mean episode return {ret:.2f} (fleet), {ret / args.n_drones:.2f} per drone",
                flush=True,
            )
        if args.out:
            path = algo.save(args.out)
            print(f"checkpoint: {getattr(path, 'checkpoint', path)}")
        algo.stop()
    finally:
        ray.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
