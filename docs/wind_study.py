"""The PID baseline on case1 at 1 and 3 m/s without wind, in a 3 m/s wind, and in a 6 m/s wind
with 1.5 m/s gusts: success rate and tracking error over five seeds.
``python docs/wind_study.py``."""

import gymnasium as gym
import numpy as np
from drone_buildings.baselines import PlannerPidPolicy, fly_episode

conds = {
    "no wind": {},
    "3 m/s wind": {"wind": (3.0, 0.0, 0.0)},
    "6 m/s wind + gusts 1.5": {"wind": {"velocity": (6.0, 0.0, 0.0), "gust": 1.5}},
}
for speed in (1.0, 3.0):
    for name, kw in conds.items():
        ok, errs, rms = 0, [], []
        for seed in range(5):
            env = gym.make("DroneBuildings-v0", scenario="case1", **kw)
            r = fly_episode(env, PlannerPidPolicy("hybrid", speed=speed), seed=seed)
            ok += r["info"]["is_success"]
            errs.append(r["metrics"]["max_tracking_error"])
            rms.append(r["metrics"]["rms_tracking_error"])
        print(
            f"case1 {speed:g} m/s, {name:24}: success {ok}/5, max tracking error median {100 * np.median(errs):.2f} cm (max {100 * max(errs):.2f}), RMS {100 * np.median(rms):.2f} cm"
        )
