"""An input whose iteration reports progress: ``(frames read, frames)`` after each frame.

Readers and the vision code iterate an image set themselves; wrapping the set
lets a task report each frame without those layers knowing about progress.
Everything but iteration is the wrapped set's own.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any


class CountedFrames:
    """``frames`` as it is, but each frame iterated calls ``progress(done, total)``.

    Attributes:
        frames: the wrapped input (an image set, a bag).
        progress: the callback.
    """

    def __init__(self, frames: Any, progress: Callable[[int, int], None]) -> None:
        self.frames = frames
        self.progress = progress

    def __getattr__(self, name: str) -> Any:
        return getattr(self.frames, name)

    def __len__(self) -> int:
        return len(self.frames)

    def __iter__(self) -> Iterator[Any]:
        total = len(self.frames)
        self.progress(0, total)
        for done, frame in enumerate(self.frames, start=1):
            yield frame
            self.progress(done, total)


def counted(frames: Any, progress: Callable[[int, int], None] | None) -> Any:
    """``frames`` wrapped in :class:`CountedFrames`, or as it is without a callback."""
    return frames if progress is None else CountedFrames(frames, progress)
