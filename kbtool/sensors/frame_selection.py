"""Which frames of an input to use: ``--frames-select 0,3-5`` (image ids) and ``--first N``.

One selection works for every input kind (image-set folders, ROS bags, BOP
datasets): it filters the input's frame entries before anything is decoded.
Parsing is bounded: the text, the number of ranges and the ids are capped and
ranges are never expanded, so ``0-999999999`` costs no memory.
"""

from __future__ import annotations

import copy
import re
from dataclasses import dataclass
from typing import Any

from kbtool.errors import UsageError

#: Longest selection text accepted [characters].
MAX_TEXT = 4096
#: Largest image id accepted.
MAX_ID = 10**9

_DIGITS = re.compile(r"[0-9]+")  # ASCII only: str.isdigit() takes '²'

USAGE_HINT = "give image ids and ranges, e.g. --frames-select 0,3-5 (ids as kbtool prints them)"


@dataclass(frozen=True)
class FrameSelection:
    """Frames to keep.

    Attributes:
        ranges: inclusive ``(first id, last id)`` ranges, sorted (empty: every id).
        first: keep only the first N frames (after ``ranges``; None: all).
        text: the selection as given (for messages).
    """

    ranges: tuple[tuple[int, int], ...] = ()
    first: int | None = None
    text: str = ""

    def __contains__(self, im_id: int) -> bool:
        return not self.ranges or any(lo <= im_id <= hi for lo, hi in self.ranges)

    @property
    def everything(self) -> bool:
        """Whether the selection keeps every frame."""
        return not self.ranges and self.first is None

    def apply(self, frames: Any) -> Any:
        """A shallow copy of an input with only the selected frame entries.

        ``frames`` is an image set or bag (``entries``) or a BOP dataset
        (``scene_sets``); ``--first`` counts across scenes in order.

        Raises:
            UsageError: no frame is selected.
        """
        if self.everything:
            return frames
        left = [self.first if self.first is not None else -1]

        def keep(entries: list[Any]) -> list[Any]:
            out = []
            for e in entries:
                if left[0] == 0:
                    break
                if e.im_id in self:
                    out.append(e)
                    left[0] -= 1
            return out

        if hasattr(frames, "scene_sets"):
            out = copy.copy(frames)
            sets = {}
            for sid, s in sorted(frames.scene_sets.items()):
                sub = copy.copy(s)
                sub.entries = keep(list(s.entries))
                if sub.entries:
                    sets[sid] = sub
            out.scene_sets = sets
            kept = sum(len(s.entries) for s in sets.values())
            ids = [e.im_id for s in frames.scene_sets.values() for e in s.entries]
        else:
            out = copy.copy(frames)
            out.entries = keep(list(frames.entries))
            kept = len(out.entries)
            ids = [e.im_id for e in frames.entries]
        if kept == 0:
            have = f"{min(ids)}-{max(ids)}" if ids else "none"
            raise UsageError(
                f"no frame matches --frames-select {self.text}" if self.ranges else "no frames",
                key="--frames-select",
                hint=f"the input's image ids are {have}; {USAGE_HINT}",
            )
        return out


def parse_selection(text: str | None, first: int | None = None) -> FrameSelection:
    """Parse ``"0,3-5"`` (image ids and inclusive ranges) and ``--first N``.

    Raises:
        UsageError: text too long, a part that is not an id or ``lo-hi`` range,
            a reversed range, an id over :data:`MAX_ID`, or ``first`` below 1.
    """
    if first is not None and first < 1:
        raise UsageError(f"--first must be at least 1, not {first}", key="--first")
    if text is None or not text.strip():
        return FrameSelection((), first, "")
    if len(text) > MAX_TEXT:
        raise UsageError(
            f"--frames-select is {len(text)} characters long (at most {MAX_TEXT})",
            key="--frames-select",
            hint="use ranges such as 0-999",
        )
    ranges = []
    for part in text.split(","):
        lo_s, sep, hi_s = part.strip().partition("-")
        lo, hi = _id(lo_s, text), _id(hi_s, text) if sep else None
        hi = lo if hi is None else hi
        if hi < lo:
            raise UsageError(
                f"--frames-select range '{part.strip()}' goes backwards",
                key="--frames-select",
                hint=f"write it as {hi}-{lo}",
            )
        ranges.append((lo, hi))
    return FrameSelection(tuple(sorted(ranges)), first, text.strip())


def _id(s: str, text: str) -> int:
    s = s.strip()
    if not _DIGITS.fullmatch(s) or len(s) > len(str(MAX_ID)) or int(s) > MAX_ID:
        raise UsageError(
            f"--frames-select takes image ids and ranges, not '{text[:60]}'",
            key="--frames-select",
            hint=USAGE_HINT,
        )
    return int(s)
