"""Smoke test of an installed drone-buildings wheel: the env through gym.make, a plan, and one
baseline flight to the end of an episode. Run it with an interpreter that has the wheel
installed, from outside the source tree (``python -I``), so that the installed package is the
one imported; scripts/smoke_wheel.sh does so. Exits non-zero on any failure."""

from __future__ import annotations

import os
import sys
import time

import drone_buildings
import gymnasium as gym
import numpy as np
from drone_buildings import PlannerPidPolicy, _core, plan


def main() -> int:
    t0 = time.perf_counter()
    # The installed package, with the compiled bindings of the wheel, not a source tree.
    pkg = os.path.dirname(os.path.abspath(drone_buildings.__file__))
    ext = "_core.pyd" if sys.platform == "win32" else "_core.abi3.so"
    assert os.path.basename(_core.__file__) == ext, _core.__file__
    assert os.path.dirname(os.path.abspath(_core.__file__)) == pkg, (_core.__file__, pkg)
    assert "site-packages" in pkg.replace("\\", "/").split("/"), pkg
    print(f"drone_buildings {_core.__version__} from {pkg} on Python {sys.version.split()[0]}")

    env = gym.make("DroneBuildings-v0")
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs), obs
    for _ in range(10):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert np.isfinite(reward) and env.observation_space.contains(obs)
        if terminated or truncated:
            obs, info = env.reset()
    env.close()
    print("gym.make, reset, step: ok")

    r = plan("case1", algorithm="hybrid", seed=0)
    assert r.length > 0 and np.isfinite(r.length) and len(r.waypoints) >= 2, r
    print(f"plan('case1', algorithm='hybrid'): {r.length:.2f} m, gap {r.gap:.3f}")

    env = gym.make("DroneBuildings-v0", scenario="case1", **PlannerPidPolicy.env_kwargs)
    policy = PlannerPidPolicy(algorithm="hybrid", speed=1.0, seed=0)
    obs, info = env.reset(seed=0)
    policy.reset(env)
    steps = 0
    while True:
        action, _ = policy.predict(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        steps += 1
        if terminated or truncated:
            break
    env.close()
    assert info["is_success"] and info["collision"] is None and terminated, info
    print(
        f"PlannerPidPolicy flight on case1: reached the target in {info['time']:.1f} s "
        f"({steps} steps, {info['path_length']:.1f} m)"
    )
    print(f"smoke test passed in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
