"""The top view (``render_view="top"``, the default): the map from above, drawn with numpy."""

from __future__ import annotations

from typing import Any

import numpy as np

from drone_buildings._core import Scenario
from drone_buildings.render.font import TEXT, draw_text, status_text
from drone_buildings.render.lines import aa_polyline

BACKGROUND = np.array([236, 236, 228], dtype=np.uint8)
TARGET = np.array([214, 40, 40], dtype=np.uint8)
START = np.array([40, 160, 60], dtype=np.uint8)
DRONE = np.array([20, 60, 200], dtype=np.uint8)
TRAIL = np.array([60, 110, 230], dtype=np.uint8)
PLAN = np.array([250, 160, 20], dtype=np.uint8)
RAY = np.array([250, 150, 20], dtype=np.uint8)
#: A fleet's drones, each in its own colour (drone i in FLEET_COLOURS[i % 10]; Tableau's ten).
FLEET_COLOURS = np.array(
    [
        [31, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [214, 39, 40],
        [148, 103, 189],
        [140, 86, 75],
        [227, 119, 194],
        [127, 127, 127],
        [188, 189, 34],
        [23, 190, 207],
    ],
    dtype=np.uint8,
)


def nice_length(max_m: float) -> float:
    """The longest of 1, 2, 5 x 10^k m at most ``max_m``."""
    if max_m <= 0:
        return 0.0
    k = 10.0 ** np.floor(np.log10(max_m))
    return float(max(m * k for m in (1.0, 2.0, 5.0) if m * k <= max_m))


class TopDownRenderer:
    """Draws frames of one scenario; the static map is drawn once."""

    def __init__(self, scenario: Scenario, pixels_per_m: float | None = None, max_width: int = 800):
        self.scenario = scenario
        b = scenario.bounds
        self.x0, self.y0, self.x1, self.y1 = float(b[0]), float(b[1]), float(b[3]), float(b[4])
        span = max(self.x1 - self.x0, 1e-9)
        self.ppm = pixels_per_m if pixels_per_m is not None else max_width / span
        self.width = max(int(round(span * self.ppm)), 16)
        self.height = max(int(round((self.y1 - self.y0) * self.ppm)), 16)
        self._base = self._draw_map()
        self._fig: Any = None
        self._im: Any = None

    def to_px(self, xy: np.ndarray) -> np.ndarray:
        """World (x, y) in m to pixel (col, row); y grows upwards in the picture."""
        xy = np.asarray(xy, dtype=np.float64)
        col = (xy[..., 0] - self.x0) * self.ppm
        row = (self.y1 - xy[..., 1]) * self.ppm
        return np.stack([col, row], axis=-1)

    def _draw_map(self) -> np.ndarray:
        img = np.empty((self.height, self.width, 3), dtype=np.uint8)
        img[:] = BACKGROUND
        bs = self.scenario.buildings
        hmax = float(bs[:, 4].max()) if len(bs) else 1.0
        polygon = self.scenario.is_polygon
        footprints = self.scenario.footprints if polygon.any() else None
        for k, (x0, y0, x1, y1, h) in enumerate(bs):
            c0, r1 = self.to_px(np.array([x0, y0]))
            c1, r0 = self.to_px(np.array([x1, y1]))
            shade = int(200 - 150 * h / hmax)  # taller is darker
            rs, re_ = int(max(np.floor(r0), 0)), int(min(np.ceil(r1), self.height))
            cs, ce = int(max(np.floor(c0), 0)), int(min(np.ceil(c1), self.width))
            color = (shade, shade, shade + 20 if shade < 235 else 255)
            if footprints is None or not polygon[k]:
                img[rs:re_, cs:ce] = color
            elif rs < re_ and cs < ce:
                # a polygon footprint: the pixels of its bounding box whose centre lies inside
                from matplotlib.path import Path as MplPath

                rr, cc = np.mgrid[rs:re_, cs:ce]
                centres = np.stack([cc.ravel() + 0.5, rr.ravel() + 0.5], axis=1)
                inside = MplPath(self.to_px(footprints[k])).contains_points(centres).reshape(rr.shape)
                img[rs:re_, cs:ce][inside] = color
        self._disk(img, self.scenario.start[:2], 3.0, START)
        return img

    def _disk(self, img: np.ndarray, xy: np.ndarray, radius_px: float, color: np.ndarray) -> None:
        c, r = self.to_px(np.asarray(xy, dtype=np.float64)[:2])
        rad = max(radius_px, 1.0)
        r0, r1 = int(max(r - rad, 0)), int(min(r + rad + 1, self.height))
        c0, c1 = int(max(c - rad, 0)), int(min(c + rad + 1, self.width))
        if r0 >= r1 or c0 >= c1:
            return
        rr, cc = np.mgrid[r0:r1, c0:c1]
        mask = (rr - r) ** 2 + (cc - c) ** 2 <= rad**2
        img[r0:r1, c0:c1][mask] = color

    def _polyline(self, img: np.ndarray, pts: np.ndarray, color: np.ndarray, alpha: float = 1.0) -> None:
        aa_polyline(img, self.to_px(np.asarray(pts, dtype=np.float64)[:, :2]), color, alpha)

    def _scale_bar(self, img: np.ndarray) -> None:
        """A bar of a round length (about a fifth of the width) at the bottom left, with its
        length in metres."""
        length = nice_length(0.2 * self.width / self.ppm)
        if length <= 0:
            return
        n = int(round(length * self.ppm))
        r, c = self.height - 8, 8
        if r - 14 < 0 or c + n >= self.width:
            return
        img[r : r + 2, c : c + n] = TEXT
        img[r - 4 : r + 2, c : c + 2] = TEXT
        img[r - 4 : r + 2, c + n - 2 : c + n] = TEXT
        draw_text(img, f"{length:g} M", c + n + 6, r - 8)

    def draw(
        self,
        position: np.ndarray,
        yaw: float,
        trail: np.ndarray | None = None,
        planned: np.ndarray | None = None,
        rays: np.ndarray | None = None,
        time: float | None = None,
        velocity: np.ndarray | None = None,
        target: np.ndarray | None = None,
    ) -> np.ndarray:
        """A frame: the map, the planned path, the target (``target`` or the scenario's), the
        trail, the lidar rays (their (n, 3) end points), the drone and its heading, the scale
        bar and the text line (time, altitude, speed)."""
        img = self._base.copy()
        if planned is not None and len(planned) > 1:
            self._polyline(img, planned, PLAN)
        tg = self.scenario.target if target is None else np.asarray(target, dtype=np.float64)
        self._disk(img, tg[:2], max(1.0 * self.ppm, 3.0), TARGET)
        if trail is not None and len(trail) > 1:
            self._polyline(img, trail, TRAIL)
        pos = np.asarray(position, dtype=np.float64)
        if rays is not None:
            for end in np.asarray(rays, dtype=np.float64):
                self._polyline(img, np.stack([pos[:2], end[:2]]), RAY, 0.7)
        self._disk(img, pos[:2], max(0.35 * self.ppm, 3.0), DRONE)
        heading = pos[:2] + 3.0 * np.array([np.cos(yaw), np.sin(yaw)]) * max(1.0, 4.0 / self.ppm)
        self._polyline(img, np.stack([pos[:2], heading]), DRONE)
        self._scale_bar(img)
        draw_text(img, status_text(time, pos, velocity), 8, 8)
        return img

    def draw_fleet(
        self,
        positions: np.ndarray,
        yaws: np.ndarray,
        trails: list[np.ndarray],
        targets: np.ndarray,
        live: np.ndarray,
        time: float | None = None,
    ) -> np.ndarray:
        """A fleet's frame: the map, then drone i's target (a ring), trail and drone (a disk
        with its heading; an ended drone hollow) in ``FLEET_COLOURS[i % 10]``, the scale bar and
        the time."""
        img = self._base.copy()
        ring = max(1.0 * self.ppm, 3.0)
        body = max(0.35 * self.ppm, 3.0)
        for i in range(len(positions)):
            colour = FLEET_COLOURS[i % len(FLEET_COLOURS)]
            self._disk(img, targets[i][:2], ring, colour)
            self._disk(img, targets[i][:2], max(ring - 1.5, 1.0), BACKGROUND)
            if len(trails[i]) > 1:
                self._polyline(img, trails[i], colour, 0.8)
        for i in range(len(positions)):
            colour = FLEET_COLOURS[i % len(FLEET_COLOURS)]
            pos = np.asarray(positions[i], dtype=np.float64)
            self._disk(img, pos[:2], body, colour)
            if not live[i]:
                self._disk(img, pos[:2], max(body - 1.5, 1.0), BACKGROUND)
                continue
            heading = pos[:2] + 3.0 * np.array([np.cos(yaws[i]), np.sin(yaws[i])]) * max(1.0, 4.0 / self.ppm)
            self._polyline(img, np.stack([pos[:2], heading]), colour)
        self._scale_bar(img)
        if time is not None:
            draw_text(img, f"T {time:5.1f} S  {int(np.sum(live))} OF {len(positions)} FLYING", 8, 8)
        return img

    def show(self, frame: np.ndarray, pause_s: float) -> None:
        """Shows a frame in a matplotlib window (``render_mode="human"``)."""
        import matplotlib.pyplot as plt

        if self._fig is None:
            plt.ion()
            self._fig, ax = plt.subplots()
            self._im = ax.imshow(frame)
            ax.set_axis_off()
            ax.set_title(self.scenario.name)
        else:
            self._im.set_data(frame)
        self._fig.canvas.draw_idle()
        plt.pause(max(pause_s, 1e-3))

    def close(self) -> None:
        if self._fig is not None:
            import matplotlib.pyplot as plt

            plt.close(self._fig)
            self._fig = None
