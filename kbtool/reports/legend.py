"""Legends and label placement for pictures people read.

:func:`draw_legend` boxes colour swatches with their meaning in a corner of
an image; :func:`place_labels` puts each object's label next to its outline
where it covers no object and no other label (above, below, left, right, in
that order; the least covered spot when all overlap).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

#: (x0, y0, x1, y1) pixel box.
Box = tuple[int, int, int, int]

FONT_SCALE = 0.45
LINE = 16  # legend line height [px]


def _overlap(a: Box, b: Box) -> int:
    w = min(a[2], b[2]) - max(a[0], b[0])
    h = min(a[3], b[3]) - max(a[1], b[1])
    return max(w, 0) * max(h, 0)


def place_labels(
    objects: Sequence[Box], sizes: Sequence[tuple[int, int]], width: int, height: int, gap: int = 4
) -> list[Box]:
    """Where each object's label goes: beside its box, clear of every object and earlier label.

    Args:
        objects: (N) boxes of the objects in the image [px].
        sizes: (N) ``(w, h)`` of each label [px].
        width: image width [px].
        height: image height [px].
        gap: space between an object and its label [px].

    Returns:
        (N) label boxes inside the image.
    """
    placed: list[Box] = []
    for box, (w, h) in zip(objects, sizes, strict=True):
        x0, y0, x1, y1 = box
        cx = (x0 + x1) // 2 - w // 2
        cy = (y0 + y1) // 2 - h // 2
        candidates = [
            (cx, y0 - gap - h),  # above
            (cx, y1 + gap),  # below
            (x0 - gap - w, cy),  # left
            (x1 + gap, cy),  # right
        ]
        best, best_cost = None, None
        for u, v in candidates:
            u = int(np.clip(u, 0, max(width - w, 0)))
            v = int(np.clip(v, 0, max(height - h, 0)))
            cand = (u, v, u + w, v + h)
            cost = sum(_overlap(cand, o) for o in objects) + sum(_overlap(cand, p) for p in placed)
            if best_cost is None or cost < best_cost:
                best, best_cost = cand, cost
            if cost == 0:
                break
        assert best is not None
        placed.append(best)
    return placed


def draw_legend(
    img: np.ndarray, entries: Sequence[tuple[tuple[int, int, int], str]], corner: str = "bl"
) -> np.ndarray:
    """Draw a legend box of ``(BGR colour, text)`` lines into ``img`` (in place; returned).

    Args:
        img: (H, W, 3) uint8 BGR image.
        entries: swatch colour and meaning per line.
        corner: ``bl`` bottom left, ``br`` bottom right, ``tl``, ``tr``.
    """
    import cv2

    if not entries:
        return img
    widths = [cv2.getTextSize(t, cv2.FONT_HERSHEY_SIMPLEX, FONT_SCALE, 1)[0][0] for _, t in entries]
    w, h = max(widths) + 30, LINE * len(entries) + 8
    H, W = img.shape[:2]
    x0 = 6 if corner[1] == "l" else max(W - w - 6, 0)
    y0 = max(H - h - 6, 0) if corner[0] == "b" else 28
    roi = img[y0 : y0 + h, x0 : x0 + w]
    roi[:] = (roi.astype(np.float32) * 0.35).astype(np.uint8)  # darkened box behind the text
    for k, (colour, text) in enumerate(entries):
        y = y0 + 6 + k * LINE
        cv2.rectangle(img, (x0 + 6, y + 2), (x0 + 18, y + 12), colour, -1)
        cv2.putText(
            img,
            text,
            (x0 + 24, y + 12),
            cv2.FONT_HERSHEY_SIMPLEX,
            FONT_SCALE,
            (255, 255, 255),
            1,
            cv2.LINE_AA,
        )
    return img
