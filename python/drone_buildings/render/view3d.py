"""The 3-D views (``render_view="chase"`` or ``"orbit"``): a thin wrapper over the core's
rasterizer (``_core.SceneRenderer``), which draws the scene; this side picks the chase
camera's heading and writes the text line."""

from __future__ import annotations

from typing import Any

import numpy as np

from drone_buildings._core import Scenario, SceneRenderer
from drone_buildings.render.font import draw_text, status_text
from drone_buildings.render.top import TopDownRenderer

#: The size of the 3-D views' pictures, px (width, height).
VIEW_SIZE = (640, 480)


class View3D:
    """The 3-D views (``"chase"``, ``"orbit"``) of one scenario, ``width x height`` px: the core's
    rasterizer draws into a preallocated array; each frame is returned as a new array."""

    def __init__(self, scenario: Scenario, width: int = VIEW_SIZE[0], height: int = VIEW_SIZE[1]):
        self.scenario = scenario
        self.core = SceneRenderer(scenario, width, height)
        self._out = np.zeros((height, width, 3), dtype=np.uint8)
        self._fig: Any = None
        self._im: Any = None

    def draw(
        self,
        view: str,
        state: np.ndarray,
        time: float = 0.0,
        trail: np.ndarray | None = None,
        rays: np.ndarray | None = None,
        target: np.ndarray | None = None,
        arm: float = 0.23,
        text: bool = True,
        segments: np.ndarray | None = None,
        colour: tuple[int, int, int] | None = None,
        others: list[tuple[Any, ...]] | None = None,
    ) -> np.ndarray:
        """The frame of ``view`` for the drone's state (x, y, z, velocity, then roll, pitch,
        yaw at 6-8) at episode time ``time`` (s), with the text line unless ``text`` is false;
        ``segments`` ((K, 6), m): other lines to draw, such as a camera sensor's frustum.
        ``colour``: the drone's body (r, g, b); ``others``: a fleet's other drones, each
        ``(position, euler, target, colour, trail, ended)`` (the core's ``draw``)."""
        state = np.asarray(state, dtype=np.float64)
        pos, euler = state[:3].copy(), state[6:9].copy()
        eye, look_at, fov = self.core.camera(view, pos, chase_heading(float(euler[2]), state[3:5]), float(time))
        tg = self.scenario.target if target is None else np.asarray(target, dtype=np.float64)
        tr = None if trail is None or len(trail) < 2 else np.ascontiguousarray(trail, dtype=np.float64)[:, :3]
        ry = None if rays is None else np.ascontiguousarray(rays, dtype=np.float64)
        sg = None if segments is None else np.ascontiguousarray(segments, dtype=np.float64).reshape(-1, 6)
        self.core.draw(
            self._out,
            eye,
            look_at,
            fov,
            pos,
            euler,
            np.asarray(tg, dtype=np.float64),
            tr,
            ry,
            arm,
            sg,
            colour=colour,
            others=others,
        )
        frame = self._out.copy()
        if text:
            draw_text(frame, status_text(time, pos, state[3:6]), 8, 8)
        return frame

    show = TopDownRenderer.show
    close = TopDownRenderer.close


def chase_heading(yaw: float, velocity_xy: np.ndarray) -> float:
    """The direction the chase camera looks along: the drone's heading blended with its
    horizontal velocity, ``atan2`` of ``(cos yaw, sin yaw) / 2 + v_xy`` (m/s): the heading when
    hovering, nearly the direction of travel above 1 m/s (a planner-PID flight keeps yaw 0)."""
    d = 0.5 * np.array([np.cos(yaw), np.sin(yaw)]) + np.asarray(velocity_xy, dtype=np.float64)[:2]
    if not np.isfinite(d).all() or np.hypot(*d) < 1e-9:
        return yaw
    return float(np.arctan2(d[1], d[0]))
