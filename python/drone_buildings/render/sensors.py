"""What the sensors are drawn as: the end points of the lidar rays and the frustum of a depth
camera, in world coordinates (m), so that either view can draw them as segments."""

from __future__ import annotations

from typing import Any

import numpy as np

from drone_buildings.config import key_defaults

#: How far the drawn frustum of a depth camera reaches, m (at most its range).
FRUSTUM_DRAW_M = 6.0


def body_rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """The body-to-world rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` (the dynamics' Z-Y-X order)."""
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return rz @ ry @ rx


def camera_frustum(
    state: np.ndarray, camera: dict[str, Any], range_m: float, reach_m: float = FRUSTUM_DRAW_M
) -> np.ndarray:
    """The frustum of a ``depth_camera`` (its ``width``, ``height``, ``fov_deg``, ``pitch_deg``, a
    key not given at the core's default; docs/sensors.md) on the drone in ``state`` (x, y, z, velocity, roll, pitch, yaw) as (8, 6)
    segments, m: the four edges from the camera to the corner rays' points at ``min(reach_m,
    range_m)``, and the rectangle joining those points. The corner rays are the image's outer
    edges (not the corner pixels' centres): body forward turned up by the camera's pitch, plus
    or minus ``tan(fov / 2)`` to the left and that times ``height / width`` up."""
    camera = {**key_defaults("depth_camera"), **camera}
    state = np.asarray(state, dtype=np.float64)
    w, h = int(camera["width"]), int(camera["height"])
    tx = np.tan(np.radians(float(camera["fov_deg"])) / 2.0)
    ty = tx * h / w
    cp = np.radians(float(camera["pitch_deg"]))
    fwd = np.array([np.cos(cp), 0.0, np.sin(cp)])
    left = np.array([0.0, 1.0, 0.0])
    up = np.array([-np.sin(cp), 0.0, np.cos(cp)])
    m = body_rotation(*state[6:9])
    reach = min(float(reach_m), float(range_m))
    p = state[:3]
    corners = []
    for sl, su in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
        d = m @ (fwd + sl * tx * left + su * ty * up)
        corners.append(p + reach * d / np.linalg.norm(d))
    seg = [np.concatenate([p, c]) for c in corners]
    seg += [np.concatenate([corners[k], corners[(k + 1) % 4]]) for k in range(4)]
    return np.array(seg)


def ray_ends(position: np.ndarray, yaw: float, ranges: np.ndarray | None, lidar_range: float) -> np.ndarray | None:
    """The end points ((n, 3), m) of the n horizontal lidar rays (ray k at yaw + 2 pi k / n)
    from the observed ``ranges`` (over ``lidar_range``, in [0, 1]; 1: nothing within range)."""
    if ranges is None or len(ranges) == 0:
        return None
    n = len(ranges)
    a = yaw + 2.0 * np.pi * np.arange(n) / n
    d = np.clip(np.asarray(ranges, dtype=np.float64), 0.0, 1.0) * lidar_range
    p = np.asarray(position, dtype=np.float64)
    return np.stack([p[0] + d * np.cos(a), p[1] + d * np.sin(a), np.full(n, p[2])], axis=1)
