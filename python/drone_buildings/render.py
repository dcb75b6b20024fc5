"""Top-down pictures of a scenario: buildings shaded by height, the drone and its heading, its
trail, the target and a planned path, drawn with numpy into an (H, W, 3) uint8 array."""

from __future__ import annotations

from typing import Any

import numpy as np

from drone_buildings._core import Scenario

BACKGROUND = np.array([236, 236, 228], dtype=np.uint8)
TARGET = np.array([214, 40, 40], dtype=np.uint8)
START = np.array([40, 160, 60], dtype=np.uint8)
DRONE = np.array([20, 60, 200], dtype=np.uint8)
TRAIL = np.array([60, 110, 230], dtype=np.uint8)
PLAN = np.array([250, 160, 20], dtype=np.uint8)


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

    def _polyline(self, img: np.ndarray, pts: np.ndarray, color: np.ndarray) -> None:
        px = self.to_px(np.asarray(pts, dtype=np.float64)[:, :2])
        if len(px) == 1:
            px = np.vstack([px, px])
        seg = np.diff(px, axis=0)
        n = np.maximum(np.ceil(np.abs(seg).max(axis=1)) * 2, 1).astype(int)
        samples = np.concatenate(
            [px[i] + np.linspace(0.0, 1.0, n[i])[:, None] * seg[i] for i in range(len(seg))]
        )
        cols = np.clip(np.round(samples[:, 0]).astype(int), 0, self.width - 1)
        rows = np.clip(np.round(samples[:, 1]).astype(int), 0, self.height - 1)
        img[rows, cols] = color

    def draw(
        self,
        position: np.ndarray,
        yaw: float,
        trail: np.ndarray | None = None,
        planned: np.ndarray | None = None,
    ) -> np.ndarray:
        img = self._base.copy()
        if planned is not None and len(planned) > 1:
            self._polyline(img, planned, PLAN)
        self._disk(img, self.scenario.target[:2], max(1.0 * self.ppm, 3.0), TARGET)
        if trail is not None and len(trail) > 1:
            self._polyline(img, trail, TRAIL)
        pos = np.asarray(position, dtype=np.float64)
        self._disk(img, pos[:2], max(0.35 * self.ppm, 3.0), DRONE)
        heading = pos[:2] + 3.0 * np.array([np.cos(yaw), np.sin(yaw)]) * max(1.0, 4.0 / self.ppm)
        self._polyline(img, np.stack([pos[:2], heading]), DRONE)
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


class Picture:
    """One env's picture across its episodes, for ``render_mode`` ``"rgb_array"`` or
    ``"human"``: a :class:`TopDownRenderer` made again whenever the scenario changes (a new
    procedural city), the drone drawn from its true state (x, y, z first, yaw at index 8)."""

    def __init__(self, mode: str) -> None:
        self.mode = mode
        self._renderer: TopDownRenderer | None = None

    def render(self, scenario: Scenario, state: np.ndarray, trail: list[np.ndarray] | None,
               planned: np.ndarray | None, fps: float) -> np.ndarray | None:
        """The frame (``"rgb_array"``), or ``None`` after showing it at ``fps`` (``"human"``)."""
        if self._renderer is None or self._renderer.scenario != scenario:
            self.close()
            self._renderer = TopDownRenderer(scenario)
        frame = self._renderer.draw(position=state[:3], yaw=float(state[8]),
                                    trail=np.array(trail) if trail else None, planned=planned)
        if self.mode == "human":
            self._renderer.show(frame, 1.0 / fps)
            return None
        return frame

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
