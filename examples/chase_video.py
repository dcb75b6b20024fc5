"""Fly towards the target for 10 s and write what the chase camera saw to chase.mp4.

The env draws its 3-D chase view (``render_view="chase"``, docs/rendering.md); each agent
step's frame streams into the video, which plays in real time at the control rate
(``metadata["render_fps"]``). Needs imageio-ffmpeg (the ``[video]`` extra).
"""

import drone_buildings  # noqa: F401  (registers DroneBuildings-v0)
import gymnasium as gym
import numpy as np
from drone_buildings.env import observation_slice
from drone_buildings.render import VideoWriter, video_encoder_available

env = gym.make(
    "DroneBuildings-v0",
    scenario="case2",
    start="air",
    action_type="velocity",
    control_hz=25,
    max_episode_s=10.0,
    render_mode="rgb_array",
    render_view="chase",
)
obs, info = env.reset(seed=0)
if not video_encoder_available():
    print("no video encoder: pip install 'drone-buildings[video]'")
    raise SystemExit(0)
video = VideoWriter("chase.mp4", fps=env.metadata["render_fps"])
video.add(env.render())
offset = observation_slice("target_offset")
while True:
    # velocity set-points: 2 m/s straight at the target (5 m/s per unit action), level
    d = obs[offset][:2]
    action = np.array([*(0.4 * d / max(np.linalg.norm(d), 1e-6)), 0.0, 0.0], np.float32)
    obs, reward, terminated, truncated, info = env.step(action)
    video.add(env.render())
    if terminated or truncated:
        break
video.close()
print(
    f"{video.frames} frames at {video.fps:g} frames/s ({info['time']:.1f} s of flight, "
    f"{'target reached' if info['is_success'] else info['collision'] or 'time limit'}) written to chase.mp4"
)
