"""Pictures of a flight, drawn into (H, W, 3) uint8 arrays (docs/rendering.md).

- :class:`TopDownRenderer` (``render_view="top"``, the default): the map from above with numpy:
  buildings shaded by height, the drone and its heading, its trail, the target, a planned path,
  the lidar rays, a scale bar and a line of text (time, altitude, speed); antialiased lines.
- :class:`View3D` (``render_view="chase"`` or ``"orbit"``): a perspective picture drawn by the
  core's rasterizer (``_core.SceneRenderer``): shaded buildings, the ground grid, the drone
  turned by its attitude, its trail, the target and the lidar rays, with the same text line.
- :class:`Picture`: what the envs' ``render()`` use, one of the two per scenario.

One module per idea: ``font`` (the bitmap font and the text line), ``lines`` (antialiased
lines), ``top`` (the top view), ``view3d`` (the 3-D views), ``sensors`` (the lidar rays' ends
and the depth camera's frustum), ``picture`` (the env's picture) and ``video`` (the video
writer). Every name is re-exported here, so ``from drone_buildings.render import ...`` keeps
working as it did when this was one module.
"""

from __future__ import annotations

from drone_buildings.render.font import TEXT, TEXT_BOX, draw_text, status_text
from drone_buildings.render.lines import aa_polyline
from drone_buildings.render.picture import VIEWS, Picture
from drone_buildings.render.sensors import FRUSTUM_DRAW_M, body_rotation, camera_frustum, ray_ends
from drone_buildings.render.top import (
    BACKGROUND,
    DRONE,
    PLAN,
    RAY,
    START,
    TARGET,
    TRAIL,
    TopDownRenderer,
    nice_length,
)
from drone_buildings.render.video import VideoWriter, video_encoder_available
from drone_buildings.render.view3d import VIEW_SIZE, View3D, chase_heading

__all__ = [
    "BACKGROUND",
    "DRONE",
    "FRUSTUM_DRAW_M",
    "PLAN",
    "RAY",
    "START",
    "TARGET",
    "TEXT",
    "TEXT_BOX",
    "TRAIL",
    "VIEWS",
    "VIEW_SIZE",
    "Picture",
    "TopDownRenderer",
    "VideoWriter",
    "View3D",
    "aa_polyline",
    "body_rotation",
    "camera_frustum",
    "chase_heading",
    "draw_text",
    "nice_length",
    "ray_ends",
    "status_text",
    "video_encoder_available",
]
