"""Frames into a video file, for ``drone-buildings fly --video`` and the examples."""

from __future__ import annotations

from typing import Any

import numpy as np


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
