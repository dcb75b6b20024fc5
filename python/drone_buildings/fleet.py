"""Fleets: several drones in one city, as a PettingZoo env (docs/fleets.md).

::

    from drone_buildings.fleet import parallel_env

    env = parallel_env(scenario="random", n_drones=4, lidar_rays=16, neighbours=3)
    observations, infos = env.reset(seed=0)
    while env.agents:
        actions = {a: env.action_space(a).sample() for a in env.agents}
        observations, rewards, terminations, truncations, infos = env.step(actions)

The drones are ``"drone_0"`` ... ``"drone_{n-1}"``; each flies the single env's physics, realism,
onboard loops and reward (every ``DroneBuildings-v0`` argument applies to each drone, but
``target_distance``), on its own mission, in one world with the others. Two drones touch when
their 0.35 m balls meet within a physics step (swept): both end, with
``info["collision"] == "drone K"``. The lidar, the rings and the depth camera see the other
drones. With ``depth_camera`` each observation is a ``Dict`` as the single env's: ``"state"``,
the vector below, and ``"depth"``, the drone's own uint8 ``(1, height, width)`` image. A drone that ends
leaves ``agents`` and the world. Each observation is the single env's (``observation="state"``
or ``"egocentric"``) followed by ``neighbours`` slots of 7 values, nearest drone first: present
(1, or 0 for an empty slot), relative position and relative velocity (the state layout: world
frame, m and m/s; egocentric: the drone's heading frame, over the lidar range and over 5 m/s).
``state()`` is the global state: 16 values per drone (live, position, velocity, Euler angles,
Euler rates, target).

``env(...)`` is the AEC form, through PettingZoo's ``parallel_to_aec``. The PettingZoo name is
``drone_buildings_fleet_v0`` (``metadata["name"]``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from drone_buildings._core import ActionError, ConfigError, CoreFleet
from drone_buildings.env import observation_space

try:
    from pettingzoo import ParallelEnv
    from pettingzoo.utils.conversions import parallel_to_aec
except ImportError as e:  # pragma: no cover - the [fleet] extra
    raise ImportError(
        "drone_buildings.fleet needs PettingZoo: pip install 'drone-buildings[fleet]' (or pettingzoo)"
    ) from e

#: The PettingZoo name of the fleet env.
ENV_NAME = "drone_buildings_fleet_v0"
#: Values per drone in ``state()``.
STATE_LEN = 16
#: The fleet's picture views (``render_view``): the top view and the two 3-D views.
RENDER_VIEWS = ("top", "chase", "orbit")


def agent_name(i: int) -> str:
    """Drone ``i``'s agent name."""
    return f"drone_{i}"


class FleetParallelEnv(ParallelEnv):  # type: ignore[misc]
    """The fleet as a PettingZoo ``ParallelEnv`` (see the module's doc). Keyword arguments:
    ``n_drones`` (1 to 64, missions drawn from each reset seed, drone 0 on the scenario's own
    start and target) or ``missions`` (a fixed scenario's list of ``{"start": [x, y, z],
    "target": [x, y, z]}``), ``neighbours`` (default 4), ``separation_weight`` and
    ``separation_distance`` (the reward's separation term: each step, minus the weight times
    how far the nearest drone is inside the distance, 0 to 1; off by default), and every
    argument of ``DroneBuildings-v0``."""

    metadata = {"name": ENV_NAME, "render_modes": ["rgb_array"], "is_parallelizable": True}

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ConfigError(
                f"render_mode = {render_mode!r}; allowed: None or 'rgb_array' (a picture, every drone in its colour)"
            )
        view = kwargs.get("render_view", "top")
        if view not in RENDER_VIEWS:
            raise ConfigError(f"render_view = {view!r}; allowed: {', '.join(map(repr, RENDER_VIEWS))}")
        self.core = CoreFleet(**kwargs)
        self.render_mode = render_mode
        self.render_view = view
        self._renderer: Any = None
        self._trails: list[list[np.ndarray]] = []
        self._steps = 0
        n = self.core.n_drones
        self.possible_agents: list[str] = [agent_name(i) for i in range(n)]
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        low, high = self.core.observation_bounds()
        self._depth = self.core.depth_shape is not None
        self._observation_spaces = {
            a: observation_space(spaces.Box(low, high, dtype=np.float32), self.core.depth_shape)
            for a in self.possible_agents
        }
        shape = (self.core.action_len,)
        self._action_spaces = {a: spaces.Box(-1.0, 1.0, shape, np.float32) for a in self.possible_agents}
        self.state_space = spaces.Box(-np.inf, np.inf, (n * STATE_LEN,), np.float64)
        self._actions = np.zeros((n, self.core.action_len), np.float64)

    def observation_space(self, agent: str) -> spaces.Space[Any]:
        """The agent's observation space (the same object at every call): a ``Box``, or with
        ``depth_camera`` a ``Dict`` of it as ``"state"`` and the image as ``"depth"``."""
        return self._observation_spaces[self._known(agent)]

    def action_space(self, agent: str) -> spaces.Box:
        """The agent's action space, ``Box(-1, 1, (4,), float32)`` as the single env's."""
        return self._action_spaces[self._known(agent)]

    def _known(self, agent: str) -> str:
        if agent not in self._index:
            raise ConfigError(f"unknown agent {agent!r}; allowed: {', '.join(self.possible_agents)}")
        return agent

    def _observations(self, obs: np.ndarray, agents: list[tuple[str, int]]) -> dict[str, Any]:
        if not self._depth:
            return {a: obs[i] for a, i in agents}
        depth = self.core.depth_images()
        return {a: {"state": obs[i], "depth": depth[i]} for a, i in agents}

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
        """Starts an episode (the map, the missions and every drone from ``seed``). ``options``
        is accepted, as PettingZoo's API asks, and not used."""
        obs, infos = self.core.reset(seed)
        self.agents = list(self.possible_agents)
        self._steps = 0
        if self.render_mode is not None:
            self._record(restart=True)
        return (
            self._observations(obs, [(a, i) for i, a in enumerate(self.agents)]),
            {a: infos[i] for i, a in enumerate(self.agents)},
        )

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """One step of every flying drone; ``actions`` must name each of ``agents`` and no
        other (an unknown agent, one that has ended, or one missing: ``ActionError``, the
        env unharmed)."""
        if not self.agents:
            raise ActionError("step() with no agent flying: every drone has ended; call reset() first")
        live = set(self.agents)
        extra = [a for a in actions if a not in live]
        if extra:
            ended = [a for a in extra if a in self._index]
            what = f"{', '.join(map(repr, ended))} ended before" if ended else f"unknown {', '.join(map(repr, extra))}"
            raise ActionError(f"actions for agents not flying ({what}); allowed: the live agents {self.agents}")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ActionError(f"no action for {', '.join(map(repr, missing))}; every live agent needs one")
        a_len = self.core.action_len
        self._actions.fill(0.0)
        for a in self.agents:
            try:
                row = np.asarray(actions[a], dtype=np.float64)
            except (TypeError, ValueError) as e:
                raise ActionError(f"{a}: cannot convert the action to a float array: {e}") from e
            if row.shape != (a_len,):
                raise ActionError(f"{a}: expected an action of shape ({a_len},), got shape {row.shape}")
            self._actions[self._index[a]] = row
        obs, rew, term, trunc, infos = self.core.step(self._actions)
        self._steps += 1
        if self.render_mode is not None:
            self._record()
        idx = [(a, self._index[a]) for a in self.agents]
        out = (
            self._observations(obs, idx),
            {a: float(rew[i]) for a, i in idx},
            {a: bool(term[i]) for a, i in idx},
            {a: bool(trunc[i]) for a, i in idx},
            {a: infos[i] for a, i in idx},
        )
        self.agents = [a for a, i in idx if not (term[i] or trunc[i])]
        return out

    def _record(self, restart: bool = False) -> None:
        s = self.core.state()
        if restart:
            self._trails = [[row[1:4].copy()] for row in s]
            return
        for trail, row in zip(self._trails, s):
            if row[0] or not np.array_equal(trail[-1], row[1:4]):
                trail.append(row[1:4].copy())

    def render(self) -> np.ndarray | None:
        """With ``render_mode="rgb_array"``: a picture in ``render_view``, an (H, W, 3) uint8
        array; else ``None``. ``"top"`` (default): the map from above, every drone with its
        trail, heading and target in its own colour (``FLEET_COLOURS[i % 10]``; an ended drone
        hollow). ``"chase"`` or ``"orbit"``: the 3-D view of the first drone still flying (drone
        0 once all have ended), every other drone drawn in its colour with its trail and target
        (an ended one greyed, without its target)."""
        if self.render_mode is None:
            return None
        from drone_buildings.render.top import FLEET_COLOURS, TopDownRenderer
        from drone_buildings.render.view3d import View3D

        scenario = self.core.scenario
        kind = TopDownRenderer if self.render_view == "top" else View3D
        if not isinstance(self._renderer, kind) or self._renderer.scenario != scenario:
            self._renderer = kind(scenario)
        s = self.core.state()
        if not self._trails:
            self._record(restart=True)
        time = self._steps / self.core.control_hz
        if self.render_view != "top":
            live = np.flatnonzero(s[:, 0] > 0)
            focus = int(live[0]) if len(live) else 0

            def colour(i: int) -> tuple[int, int, int]:
                r, g, b = (int(v) for v in FLEET_COLOURS[i % len(FLEET_COLOURS)])
                return r, g, b

            others = [
                (s[i, 1:4], s[i, 7:10], s[i, 13:16], colour(i), np.array(self._trails[i]), not s[i, 0] > 0)
                for i in range(len(s))
                if i != focus
            ]
            return self._renderer.draw(
                self.render_view,
                s[focus, 1:10],
                time,
                trail=np.array(self._trails[focus]),
                target=s[focus, 13:16],
                colour=colour(focus),
                others=others,
            )
        return self._renderer.draw_fleet(
            s[:, 1:4],
            s[:, 9],
            [np.array(t) for t in self._trails],
            s[:, 13:16],
            s[:, 0] > 0,
            time=time,
        )

    def state(self) -> np.ndarray:
        """The global state: ``STATE_LEN`` values per drone, drone after drone."""
        return self.core.state().reshape(-1)

    @property
    def max_num_agents(self) -> int:
        return len(self.possible_agents)

    def close(self) -> None:
        pass


def parallel_env(**kwargs: Any) -> FleetParallelEnv:
    """The fleet as a PettingZoo ``ParallelEnv`` (``FleetParallelEnv``'s arguments)."""
    return FleetParallelEnv(**kwargs)


def env(**kwargs: Any) -> Any:
    """The fleet as a PettingZoo AEC env: ``parallel_env(**kwargs)`` through PettingZoo's
    ``parallel_to_aec`` (the drones act in turn; their actions are applied together)."""
    return parallel_to_aec(parallel_env(**kwargs))
