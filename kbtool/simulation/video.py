"""Writing the simulation's frames: mp4 through ffmpeg when it is installed, else animated GIF.

:class:`VideoWriter` streams frames to ffmpeg (nothing is kept in memory); without
ffmpeg it keeps frames at half size and writes an animated GIF with Pillow at
:meth:`VideoWriter.close`.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path
from typing import Any

import numpy as np

from kbtool.errors import WriteError


class VideoWriter:
    """Frames of one size to a video file.

    Args:
        stem: the file's path without suffix (``.mp4`` or ``.gif`` is added).
        fps: frames per second of the video.
    """

    def __init__(self, stem: Path, fps: float) -> None:
        self.fps = fps
        self.ffmpeg = shutil.which("ffmpeg")
        self.path = stem.with_suffix(".mp4" if self.ffmpeg else ".gif")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._proc: Any = None
        self._frames: list[Any] = []

    def add(self, rgb: np.ndarray) -> None:
        """Append one (H, W, 3) uint8 RGB frame."""
        if self.ffmpeg:
            if self._proc is None:
                h, w = rgb.shape[:2]
                self._proc = subprocess.Popen(
                    [
                        self.ffmpeg,
                        "-loglevel",
                        "error",
                        "-y",
                        "-f",
                        "rawvideo",
                        "-pix_fmt",
                        "rgb24",
                        "-s",
                        f"{w}x{h}",
                        "-r",
                        f"{self.fps:g}",
                        "-i",
                        "-",
                        "-pix_fmt",
                        "yuv420p",
                        "-vcodec",
                        "libx264",
                        str(self.path),
                    ],
                    stdin=subprocess.PIPE,
                )
            self._proc.stdin.write(np.ascontiguousarray(rgb).tobytes())
            return
        from PIL import Image

        self._frames.append(Image.fromarray(rgb[::2, ::2]).quantize(colors=128))

    def close(self) -> Path | None:
        """Finish the file; its path, or None when no frame was added.

        Raises:
            WriteError: ffmpeg failed or the GIF could not be written.
        """
        if self._proc is not None:
            self._proc.stdin.close()
            if self._proc.wait() != 0:
                raise WriteError("ffmpeg failed to write the video", path=self.path)
            return self.path
        if not self._frames:
            return None
        try:
            self._frames[0].save(
                self.path,
                save_all=True,
                append_images=self._frames[1:],
                duration=int(1000 / self.fps),
                loop=0,
            )
        except OSError as e:
            raise WriteError(f"cannot write the GIF: {e}", path=self.path) from e
        finally:
            self._frames.clear()
        return self.path
