"""Fly random actions in DroneBuildings-v0 and print what ended each episode."""

import gymnasium as gym
import numpy as np

import drone_buildings  # noqa: F401  (registers DroneBuildings-v0)

env = gym.make("DroneBuildings-v0", scenario="random", lidar_rays=16, control_hz=20)
obs, info = env.reset(seed=0)
returns, total = [], 0.0
for step in range(2_000):
    # bias the rotors a little above hover so that the drone leaves the ground
    action = np.clip(env.action_space.sample() * 0.3 + 0.05, -1, 1)
    obs, reward, terminated, truncated, info = env.step(action)
    total += reward
    if terminated or truncated:
        print(f"episode over after {info['time']:.1f} s: success={info['is_success']} "
              f"collision={info['collision']} return={total:.1f}")
        returns.append(total)
        total = 0.0
        obs, info = env.reset()
print(f"{len(returns)} episodes, distance to target now {info['distance']:.1f} m")
env.close()
