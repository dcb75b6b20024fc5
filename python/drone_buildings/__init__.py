"""drone_buildings: a quadrotor flying between buildings, as a Gymnasium environment.

``import drone_buildings`` registers ``DroneBuildings-v0``::

    import gymnasium as gym
    import drone_buildings

    env = gym.make("DroneBuildings-v0", scenario="case1", lidar_rays=16)
    obs, info = env.reset(seed=0)

The core (model, world, planners, controller) is Rust, in ``drone_buildings._core``.
"""

from __future__ import annotations

import gymnasium

from drone_buildings._core import (
    ActionError,
    ConfigError,
    DroneBuildingsError,
    FileError,
    PlanningError,
    ResetNeeded,
    Scenario,
    ScenarioError,
    __version__,
)

ENV_ID = "DroneBuildings-v0"


def register_envs() -> None:
    """Registers ``DroneBuildings-v0`` with Gymnasium (done on import; safe to call again)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(
            id=ENV_ID,
            entry_point="drone_buildings.env:DroneBuildingsEnv",
            vector_entry_point="drone_buildings.vector:DroneBuildingsVectorEnv",
        )


register_envs()

from drone_buildings import evaluate  # noqa: E402  (the package: drone_buildings.evaluate.evaluate(...))
from drone_buildings._core import Trajectory  # noqa: E402
from drone_buildings.baselines import PlannerPidPolicy, TunedGains, tune_pid  # noqa: E402
from drone_buildings.env import DroneBuildingsEnv  # noqa: E402
from drone_buildings.planning import PlanResult, plan, plot_plan  # noqa: E402
from drone_buildings.planning_bench import bench_planners, format_bench_table  # noqa: E402

__all__ = [
    "ENV_ID",
    "ActionError",
    "ConfigError",
    "DroneBuildingsEnv",
    "DroneBuildingsError",
    "FileError",
    "PlanResult",
    "PlannerPidPolicy",
    "PlanningError",
    "ResetNeeded",
    "Scenario",
    "ScenarioError",
    "Trajectory",
    "TunedGains",
    "__version__",
    "bench_planners",
    "evaluate",
    "format_bench_table",
    "plan",
    "plot_plan",
    "register_envs",
    "tune_pid",
]
