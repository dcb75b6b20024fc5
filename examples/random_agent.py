"""Fly random actions in DroneBuildings-v0 and print what ended each episode."""

import drone_buildings  # noqa: F401  (registers DroneBuildings-v0)
import gymnasium as gym
import numpy as np

env = gym.make(
    "DroneBuildings-v0",
    scenario="random",
    lidar_rays=16,
    control_hz=20,
    # The default time limit is sized for a pilot that flies to the target: several minutes of
    # simulated time (48,305 steps at 100 Hz on case1). A random agent never gets there, so an
    # episode that does not crash would run that long; 20 s lets every episode end quickly.
    max_episode_s=20.0,
)
env.action_space.seed(0)
obs, info = env.reset(seed=0)
for episode in range(5):
    total, steps = 0.0, 0
    while True:
        # Uniform actions in [-1, 1] average hover thrust, so the drone would never leave the
        # ground. Centred a little above hover (0.1: 1.1 x hover thrust at the default twr=2), it
        # often lifts off, tips over and hits the ground; when it does not, the time limit ends it.
        action = np.clip(0.1 + 0.3 * env.action_space.sample(), -1, 1)
        obs, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        steps += 1
        if terminated or truncated:
            break
    if info["is_success"]:
        reason = "reached the target"
    elif info["collision"] is not None:
        reason = f"hit {info['collision']}"
    else:
        reason = f"time limit ({info['time']:.0f} s)"
    print(
        f"episode {episode}: {reason} after {info['time']:.1f} s ({steps} steps), "
        f"flew {info['path_length']:.1f} m, return {total:.1f}"
    )
    obs, info = env.reset()
env.close()
