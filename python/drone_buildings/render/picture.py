"""The picture an env's ``render()`` returns or shows: the view ``render_view`` names, made
again when the scenario changes."""

from __future__ import annotations

from typing import Any

import numpy as np

from drone_buildings import config
from drone_buildings._core import Scenario
from drone_buildings.render.top import TopDownRenderer
from drone_buildings.render.view3d import View3D

#: The views of ``render_view``, the default (``"top"``) first: the core's table declares them.
VIEWS: tuple[str, ...] = tuple(config.BY_NAME["render_view"]["choices"])


class Picture:
    """One env's picture across its episodes, for ``render_mode`` ``"rgb_array"`` or
    ``"human"`` and ``render_view`` (``"top"``: a :class:`TopDownRenderer`; ``"chase"``,
    ``"orbit"``: a :class:`View3D`), made again whenever the scenario changes (a new procedural
    city), the drone drawn from its true state (x, y, z first, velocity, Euler angles at 6-8)."""

    def __init__(self, mode: str, view: str = "top") -> None:
        if view not in VIEWS:
            from drone_buildings._core import ConfigError

            # worded as the core words it for the env argument
            shown = f'"{view}"' if isinstance(view, str) else repr(view)
            allowed = ", ".join(f'"{v}"' for v in VIEWS[:-1]) + f' or "{VIEWS[-1]}"'
            raise ConfigError(f"render_view = {shown}; allowed: {allowed}")
        self.mode = mode
        self.view = view
        self._renderer: TopDownRenderer | View3D | None = None

    def render(
        self,
        scenario: Scenario,
        state: np.ndarray,
        trail: list[np.ndarray] | None,
        planned: np.ndarray | None,
        fps: float,
        *,
        rays: np.ndarray | None = None,
        time: float | None = None,
        target: np.ndarray | None = None,
        segments: np.ndarray | None = None,
    ) -> np.ndarray | None:
        """The frame (``"rgb_array"``), or ``None`` after showing it at ``fps`` (``"human"``);
        ``segments`` ((K, 6), m, such as a depth camera's frustum) are drawn in the 3-D views."""
        if self._renderer is None or self._renderer.scenario != scenario:
            self.close()
            self._renderer = TopDownRenderer(scenario) if self.view == "top" else View3D(scenario)
        tr = np.array(trail) if trail else None
        if isinstance(self._renderer, TopDownRenderer):
            frame = self._renderer.draw(
                position=state[:3],
                yaw=float(state[8]),
                trail=tr,
                planned=planned,
                rays=rays,
                time=time,
                velocity=state[3:6],
                target=target,
            )
        else:
            frame = self._renderer.draw(
                self.view, state, 0.0 if time is None else time, tr, rays, target, segments=segments
            )
        if self.mode == "human":
            self._renderer.show(frame, 1.0 / fps)
            return None
        return frame

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self) -> dict[str, Any]:
        # a copy (pickle, deepcopy) draws again from scratch: the renderers hold a window or
        # the core's rasterizer
        return {**self.__dict__, "_renderer": None}
