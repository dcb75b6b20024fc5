"""Build a scenario in code, save it as TOML, load it back and fly it."""

import tempfile
from pathlib import Path

import gymnasium as gym
import numpy as np
from drone_buildings import Scenario
from drone_buildings.env import observation_slice

scenario = Scenario(
    buildings=[(30, 0, 45, 35, 25), (30, 45, 45, 80, 30), (70, 20, 90, 60, 40)],
    start=(10, 40, 0),
    target=(110, 40, 5),
    bounds=(0, 0, 0, 120, 80, 12),
    cruise_altitude=5.0,
    name="two-gaps",
)
path = Path(tempfile.mkdtemp()) / "two-gaps.toml"
path.write_text(scenario.to_toml())
loaded = Scenario.from_toml(path)
assert loaded == scenario
print(
    f"{loaded.name}: straight line {loaded.straight_line:.2f} m, "
    f"exact optimum with 2 m clearance {loaded.optimal_length(2.0):.2f} m"
)

env = gym.make("DroneBuildings-v0", scenario=loaded, render_mode="rgb_array")
obs, info = env.reset(seed=0)
for _ in range(300):  # climb straight up for 3 s
    obs, reward, terminated, truncated, info = env.step(np.full(4, 0.1, np.float32))
    if terminated or truncated:
        break
frame = env.render()
x, y, z = obs[observation_slice("position")]  # the observation's slices come from the core
print(f"altitude {z:.2f} m, picture {frame.shape}")
