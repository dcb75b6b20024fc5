"""Pictures of a flight, drawn into (H, W, 3) uint8 arrays (docs/rendering.md).

- :class:`TopDownRenderer` (``render_view="top"``, the default): the map from above with numpy:
  buildings shaded by height, the drone and its heading, its trail, the target, a planned path,
  the lidar rays, a scale bar and a line of text (time, altitude, speed); antialiased lines.
- :class:`View3D` (``render_view="chase"`` or ``"orbit"``): a perspective picture drawn by the
  core's rasterizer (``_core.SceneRenderer``): shaded buildings, the ground grid, the drone
  turned by its attitude, its trail, the target and the lidar rays, with the same text line.
- :class:`Picture`: what the envs' ``render()`` use, one of the two per scenario.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from drone_buildings._core import Scenario, SceneRenderer

BACKGROUND = np.array([236, 236, 228], dtype=np.uint8)
TARGET = np.array([214, 40, 40], dtype=np.uint8)
START = np.array([40, 160, 60], dtype=np.uint8)
DRONE = np.array([20, 60, 200], dtype=np.uint8)
TRAIL = np.array([60, 110, 230], dtype=np.uint8)
PLAN = np.array([250, 160, 20], dtype=np.uint8)
RAY = np.array([250, 150, 20], dtype=np.uint8)
TEXT = np.array([20, 20, 20], dtype=np.uint8)
TEXT_BOX = np.array([250, 250, 245], dtype=np.uint8)

#: The views of ``render_view``; ``"top"`` is the default.
VIEWS = ("top", "chase", "orbit")
#: The size of the 3-D views' pictures, px (width, height).
VIEW_SIZE = (640, 480)

# A 3 x 5 bitmap font: each glyph is five rows of three bits, the top row first.
_GLYPHS = {
    "0": "111101101101111",
    "1": "010110010010111",
    "2": "111001111100111",
    "3": "111001111001111",
    "4": "101101111001001",
    "5": "111100111001111",
    "6": "111100111101111",
    "7": "111001010010010",
    "8": "111101111101111",
    "9": "111101111001111",
    ".": "000000000000010",
    "-": "000000111000000",
    ":": "000010000010000",
    "/": "001001010100100",
    " ": "000000000000000",
    "=": "000111000111000",
    "A": "010101111101101",
    "B": "110101110101110",
    "C": "011100100100011",
    "D": "110101101101110",
    "E": "111100110100111",
    "F": "111100110100100",
    "G": "011100101101011",
    "H": "101101111101101",
    "I": "111010010010111",
    "J": "001001001101010",
    "K": "101101110101101",
    "L": "100100100100111",
    "M": "101111111101101",
    "N": "110101101101101",
    "O": "010101101101010",
    "P": "110101110100100",
    "Q": "010101101110011",
    "R": "110101110101101",
    "S": "011100010001110",
    "T": "111010010010010",
    "U": "101101101101111",
    "V": "101101101101010",
    "W": "101101111111101",
    "X": "101101010101101",
    "Y": "101101010010010",
    "Z": "111001010100111",
}
_FONT = {c: np.array([int(b) for b in bits], dtype=bool).reshape(5, 3) for c, bits in _GLYPHS.items()}


def draw_text(
    img: np.ndarray,
    text: str,
    col: int,
    row: int,
    scale: int = 2,
    color: np.ndarray = TEXT,
    box: np.ndarray | None = TEXT_BOX,
) -> None:
    """Writes ``text`` (upper-cased; digits, A-Z and ``.-:/=``) into ``img`` with its top-left
    corner at pixel (``col``, ``row``), each font dot ``scale`` px, on a light box."""
    text = text.upper()
    h, w = img.shape[:2]
    cw = 4 * scale  # 3 dots and a gap
    if box is not None:
        r0, r1 = max(row - scale, 0), min(row + 6 * scale, h)
        c0, c1 = max(col - scale, 0), min(col + cw * len(text) + scale, w)
        if r0 < r1 and c0 < c1:
            img[r0:r1, c0:c1] = (img[r0:r1, c0:c1].astype(np.uint16) + 3 * box.astype(np.uint16)) // 4
    for k, ch in enumerate(text):
        glyph = _FONT.get(ch)
        if glyph is None:
            continue
        dots = np.kron(glyph, np.ones((scale, scale), dtype=bool))
        r0, c0 = row, col + k * cw
        r1, c1 = min(r0 + dots.shape[0], h), min(c0 + dots.shape[1], w)
        if r0 >= h or c0 >= w or r0 < 0 or c0 < 0:
            continue
        img[r0:r1, c0:c1][dots[: r1 - r0, : c1 - c0]] = color


def status_text(time_s: float | None, position: np.ndarray, velocity: np.ndarray | None) -> str:
    """The text line of both views: time (s), altitude (m), speed (m/s)."""
    parts = []
    if time_s is not None:
        parts.append(f"T {time_s:5.1f} S")
    parts.append(f"ALT {float(position[2]):5.1f} M")
    if velocity is not None:
        parts.append(f"SPEED {float(np.linalg.norm(velocity[:3])):4.1f} M/S")
    return "  ".join(parts)


def aa_polyline(img: np.ndarray, px: np.ndarray, color: np.ndarray, alpha: float = 1.0) -> None:
    """An antialiased polyline through the pixel points ``px`` ((N, 2) col, row; pixel (i, j)
    is the square [i, i + 1) x [j, j + 1)): Xiaolin Wu's lines, each step along the major axis
    covering the two pixels nearest the line with weights that sum to one, blended into ``img``
    (the largest cover wins where segments meet)."""
    px = np.asarray(px, dtype=np.float64) - 0.5  # pixel centres at integers
    if len(px) < 2:
        return
    h, w = img.shape[:2]
    a, d = px[:-1], np.diff(px, axis=0)
    keep = np.isfinite(a).all(axis=1) & np.isfinite(d).all(axis=1)
    a, d = a[keep], d[keep]
    if len(a) == 0:
        return
    # every segment at once: sample k of segment i at t = k / (n_i - 1) along it
    steep = np.abs(d[:, 1]) > np.abs(d[:, 0])
    major = np.where(steep, d[:, 1], d[:, 0])
    minor = np.where(steep, d[:, 0], d[:, 1])
    a_major = np.where(steep, a[:, 1], a[:, 0])
    a_minor = np.where(steep, a[:, 0], a[:, 1])
    # (a segment far longer than the picture is sampled no finer than 4 (w + h) steps)
    n = np.minimum(np.ceil(np.abs(major)), 4 * (w + h)).astype(np.int64) + 1
    seg = np.repeat(np.arange(len(a)), n)
    k = np.arange(len(seg)) - np.repeat(np.cumsum(n) - n, n)
    t = k / np.maximum(n[seg] - 1, 1)
    m0 = np.round(a_major[seg] + t * major[seg])
    slope = np.divide(minor, major, out=np.zeros_like(minor), where=major != 0)
    q = a_minor[seg] + (m0 - a_major[seg]) * slope[seg]
    lo = np.floor(q)
    f = q - lo
    st = steep[seg]
    mi = np.concatenate([lo, lo + 1.0])
    mm = np.concatenate([m0, m0])
    s2 = np.concatenate([st, st])
    r = np.where(s2, mm, mi).astype(np.int64)
    c = np.where(s2, mi, mm).astype(np.int64)
    k = np.concatenate([1.0 - f, f]) * alpha
    ok = (r >= 0) & (r < h) & (c >= 0) & (c < w) & (k > 0)
    r, c, k = r[ok], c[ok], k[ok]
    if len(r) == 0:
        return
    r0, r1, c0, c1 = r.min(), r.max() + 1, c.min(), c.max() + 1
    cov = np.zeros((r1 - r0, c1 - c0), dtype=np.float32)
    np.maximum.at(cov, (r - r0, c - c0), k.astype(np.float32))
    region = img[r0:r1, c0:c1].astype(np.float32)
    region += (color.astype(np.float32) - region) * cov[..., None]
    img[r0:r1, c0:c1] = np.round(region).astype(np.uint8)


def nice_length(max_m: float) -> float:
    """The longest of 1, 2, 5 x 10^k m at most ``max_m``."""
    if max_m <= 0:
        return 0.0
    k = 10.0 ** np.floor(np.log10(max_m))
    return float(max(m * k for m in (1.0, 2.0, 5.0) if m * k <= max_m))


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
    """The frustum of a ``depth_camera`` (its ``width``, ``height``, ``fov_deg``, ``pitch_deg``;
    docs/sensors.md) on the drone in ``state`` (x, y, z, velocity, roll, pitch, yaw) as (8, 6)
    segments, m: the four edges from the camera to the corner rays' points at ``min(reach_m,
    range_m)``, and the rectangle joining those points. The corner rays are the image's outer
    edges (not the corner pixels' centres): body forward turned up by the camera's pitch, plus
    or minus ``tan(fov / 2)`` to the left and that times ``height / width`` up."""
    state = np.asarray(state, dtype=np.float64)
    w, h = int(camera.get("width", 64)), int(camera.get("height", 48))
    tx = np.tan(np.radians(float(camera.get("fov_deg", 90.0))) / 2.0)
    ty = tx * h / w
    cp = np.radians(float(camera.get("pitch_deg", 0.0)))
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
    ) -> np.ndarray:
        """The frame of ``view`` for the drone's state (x, y, z, velocity, then roll, pitch,
        yaw at 6-8) at episode time ``time`` (s), with the text line unless ``text`` is false;
        ``segments`` ((K, 6), m): other lines to draw, such as a camera sensor's frustum."""
        state = np.asarray(state, dtype=np.float64)
        pos, euler = state[:3].copy(), state[6:9].copy()
        eye, look_at, fov = self.core.camera(view, pos, chase_heading(float(euler[2]), state[3:5]), float(time))
        tg = self.scenario.target if target is None else np.asarray(target, dtype=np.float64)
        tr = None if trail is None or len(trail) < 2 else np.ascontiguousarray(trail, dtype=np.float64)[:, :3]
        ry = None if rays is None else np.ascontiguousarray(rays, dtype=np.float64)
        sg = None if segments is None else np.ascontiguousarray(segments, dtype=np.float64).reshape(-1, 6)
        self.core.draw(self._out, eye, look_at, fov, pos, euler, np.asarray(tg, dtype=np.float64), tr, ry, arm, sg)
        frame = self._out.copy()
        if text:
            draw_text(frame, status_text(time, pos, state[3:6]), 8, 8)
        return frame

    show = TopDownRenderer.show
    close = TopDownRenderer.close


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


def chase_heading(yaw: float, velocity_xy: np.ndarray) -> float:
    """The direction the chase camera looks along: the drone's heading blended with its
    horizontal velocity, ``atan2`` of ``(cos yaw, sin yaw) / 2 + v_xy`` (m/s): the heading when
    hovering, nearly the direction of travel above 1 m/s (a planner-PID flight keeps yaw 0)."""
    d = 0.5 * np.array([np.cos(yaw), np.sin(yaw)]) + np.asarray(velocity_xy, dtype=np.float64)[:2]
    if not np.isfinite(d).all() or np.hypot(*d) < 1e-9:
        return yaw
    return float(np.arctan2(d[1], d[0]))


def video_encoder_available() -> bool:
    """Whether :class:`VideoWriter` can encode (the ``[video]`` extra: imageio-ffmpeg)."""
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        return False
    return True


class VideoWriter:
    """Frames into an H.264 ``.mp4`` file as they come (nothing kept in memory), through
    imageio-ffmpeg's ffmpeg (the ``[video]`` extra)."""

    def __init__(self, path: str, fps: float) -> None:
        try:
            import imageio_ffmpeg
        except ImportError as e:  # pragma: no cover - the extra is installed in CI
            raise ImportError("writing a video needs imageio-ffmpeg: pip install 'drone-buildings[video]'") from e
        self._ffmpeg = imageio_ffmpeg
        self.path = path
        self.fps = float(fps)
        self.frames = 0
        self._gen: Any = None

    def add(self, frame: np.ndarray) -> None:
        if self._gen is None:
            h, w = frame.shape[:2]
            self._gen = self._ffmpeg.write_frames(
                self.path,
                (w, h),
                fps=self.fps,
                codec="libx264",
                pix_fmt_out="yuv420p",
                macro_block_size=2,
                ffmpeg_log_level="error",
            )
            self._gen.send(None)
        self._gen.send(np.ascontiguousarray(frame))
        self.frames += 1

    def close(self) -> None:
        if self._gen is not None:
            self._gen.close()
            self._gen = None
