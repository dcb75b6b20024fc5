"""Frames per second of the pictures (docs/rendering.md), on one core.

For each view (``top``, ``chase``, ``orbit``) and scenario (the paper's ``case1``: 12 boxes;
``python/drone_buildings/data/helsinki.toml``: 446 polygon prisms), flies the env 3 s (hover thrust a
little up, 16 lidar rays), then times ``env.render()`` (``render_mode="rgb_array"``: the whole
path, the copy and the text line included) over ``--frames`` frames, and for the 3-D views the
core's ``SceneRenderer.draw`` alone into its preallocated array. Prints a Markdown table.

Usage (pinned to one core)::

    taskset -c 0 python docs/render_fps.py            # the table of docs/rendering.md
    taskset -c 0 python docs/render_fps.py --frames 50
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import drone_buildings  # noqa: F401
import gymnasium as gym
import numpy as np
from drone_buildings import Scenario

HERE = Path(__file__).resolve().parent


def measure(scenario, view: str, frames: int) -> tuple[float, float | None, tuple[int, int]]:
    env = gym.make("DroneBuildings-v0", scenario=scenario, render_mode="rgb_array", render_view=view)
    env.reset(seed=0)
    for _ in range(300):
        env.step(np.full(4, 0.05, np.float32))
    env.render()  # builds the scene
    t0 = time.perf_counter()
    for _ in range(frames):
        f = env.render()
    full = frames / (time.perf_counter() - t0)
    core = None
    if view != "top":
        pic = env.unwrapped._pictures[view]._renderer
        out = pic._out
        state = env.unwrapped.core.state()
        eye, look, fov = pic.core.camera(view, state[:3].copy(), float(state[8]), 3.0)
        t0 = time.perf_counter()
        for _ in range(frames):
            pic.core.draw(out, eye, look, fov, state[:3].copy(), state[6:9].copy(), pic.scenario.target)
        core = frames / (time.perf_counter() - t0)
    env.close()
    return full, core, (f.shape[1], f.shape[0])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--frames", type=int, default=200, help="frames timed per row (default 200)")
    args = p.parse_args()
    scenarios = [
        ("case1", "case1"),
        (
            "helsinki (446 polygons)",
            Scenario.from_toml(HERE.parent / "python" / "drone_buildings" / "data" / "helsinki.toml"),
        ),
    ]
    print("| scenario | view | size | env.render() frames/s | SceneRenderer.draw frames/s |")
    print("|---|---|---|---|---|")
    for label, sc in scenarios:
        for view in ("top", "chase", "orbit"):
            full, core, (w, h) = measure(sc, view, args.frames)
            print(f"| {label} | {view} | {w} x {h} | {full:.0f} | {'-' if core is None else f'{core:.0f}'} |")


if __name__ == "__main__":
    main()
