"""Which frames of an input to use: ``--frames-select 0,3-5``, ``--every N`` and ``--first N``.

One selection works for every input kind (image-set folders, ROS bags, BOP
datasets): it filters the input's frame entries before anything is decoded,
in this order: the image ids of ``--frames-select``, then every N-th of those,
then the first N of what is left.
Parsing is bounded: the text, the number of ranges and the ids are capped and
ranges are never expanded, so ``0-999999999`` costs no memory.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any, TypeVar

from kbtool.errors import UsageError

#: Longest selection text accepted [characters].
MAX_TEXT = 4096
#: Largest image id accepted.
MAX_ID = 10**9

_DIGITS = re.compile(r"[0-9]+")  # ASCII only: str.isdigit() takes '²'

T = TypeVar("T")

USAGE_HINT = "give image ids and ranges, e.g. --frames-select 0,3-5 (ids as kbtool prints them)"


@dataclass(frozen=True)
class FrameSelection:
    """Frames to keep.

    Attributes:
        ranges: inclusive ``(first id, last id)`` ranges, sorted (empty: every id).
        first: keep only the first N frames (after ``ranges`` and ``every``; None: all).
        text: the selection as given (for messages).
        every: keep every N-th frame of those ``ranges`` select, starting with the first.
    """

    ranges: tuple[tuple[int, int], ...] = ()
    first: int | None = None
    text: str = ""
    every: int = 1

    def __contains__(self, im_id: int) -> bool:
        return not self.ranges or any(lo <= im_id <= hi for lo, hi in self.ranges)

    @property
    def everything(self) -> bool:
        """Whether the selection keeps every frame."""
        return not self.ranges and self.first is None and self.every == 1

    def picker(self) -> Callable[[Iterable[T]], list[T]]:
        """A function keeping the selected items (anything with an ``im_id``) of each list given.

        ``every`` and ``first`` count across the calls, in order (the scenes of
        a BOP dataset, one after the other).
        """
        seen, kept = [0], [0]

        def pick(items: Iterable[T]) -> list[T]:
            out = []
            for item in items:
                if self.first is not None and kept[0] >= self.first:
                    break
                if item.im_id not in self:  # type: ignore[attr-defined]
                    continue
                seen[0] += 1
                if (seen[0] - 1) % self.every == 0:
                    out.append(item)
                    kept[0] += 1
            return out

        return pick

    def apply(self, frames: Any) -> Any:
        """A shallow copy of an input with only the selected frame entries.

        ``frames`` is an image set or bag (``entries``) or a BOP dataset
        (``scene_sets``); ``every`` and ``first`` count across scenes in order.
        A set's ground truth (``gt``) keeps only the selected images, so
        scoring and learning see the same frames.

        Raises:
            UsageError: no frame is selected.
        """
        if self.everything:
            return frames
        keep = self.picker()

        if hasattr(frames, "scene_sets"):
            out = copy.copy(frames)
            sets = {}
            for sid, s in sorted(frames.scene_sets.items()):
                sub = _narrowed(s, keep(list(s.entries)))
                if sub.entries:
                    sets[sid] = sub
            out.scene_sets = sets
            kept = sum(len(s.entries) for s in sets.values())
            ids = [e.im_id for s in frames.scene_sets.values() for e in s.entries]
        else:
            out = _narrowed(frames, keep(list(frames.entries)))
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


def _narrowed(frames: Any, entries: list[Any]) -> Any:
    """A shallow copy of a set with these entries (and its ground truth of just them)."""
    out = copy.copy(frames)
    out.entries = entries
    gt = getattr(frames, "gt", None)
    if isinstance(gt, dict):
        ids = {e.im_id for e in entries}
        out.gt = {k: v for k, v in gt.items() if k in ids}
    return out


def parse_selection(text: str | None, first: int | None = None, every: int = 1) -> FrameSelection:
    """Parse ``"0,3-5"`` (image ids and inclusive ranges), ``--first N`` and ``--every N``.

    Raises:
        UsageError: text too long, a part that is not an id or ``lo-hi`` range,
            a reversed range, an id over :data:`MAX_ID`, or ``first`` or ``every`` below 1.
    """
    if first is not None and first < 1:
        raise UsageError(f"--first must be at least 1, not {first}", key="--first")
    if every < 1:
        raise UsageError(f"--every must be at least 1, not {every}", key="--every")
    if text is None or not text.strip():
        return FrameSelection((), first, "", every)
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
    return FrameSelection(tuple(sorted(ranges)), first, text.strip(), every)


def _id(s: str, text: str) -> int:
    s = s.strip()
    if not _DIGITS.fullmatch(s) or len(s) > len(str(MAX_ID)) or int(s) > MAX_ID:
        raise UsageError(
            f"--frames-select takes image ids and ranges, not '{text[:60]}'",
            key="--frames-select",
            hint=USAGE_HINT,
        )
    return int(s)
