"""Correlation stereo matching of sparse feature points along rectified epipolar lines.

For each left feature, the normalised cross-correlation (``cv2.matchTemplate``,
``TM_CCOEFF_NORMED``) of a patch is evaluated at every disparity of the search
range on the same row of the right image.  The peak is refined to sub-pixel
precision by a parabola through its neighbours, and a match is kept only if

- its correlation is high enough and clearly better than the next-best
  disparity (uniqueness), and
- matching back from the right image lands on the same disparity
  (left-right consistency).

:func:`match_integer_reference` is the plain integer-disparity search, the
baseline the refinements are measured against.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StereoParams:
    """Stereo matching settings.

    Attributes:
        patch: correlation window side [px] (odd).
        d_min: smallest disparity searched [px].
        d_max: largest disparity searched [px].
        min_score: minimum NCC of a kept match.
        uniqueness: the best NCC must exceed the best one outside its
            neighbourhood by this margin.
        lr_tolerance: maximum left-right disagreement [px].
        min_texture: minimum standard deviation of the left patch [grey levels].
    """

    patch: int = 7
    d_min: int = 0
    d_max: int = 128
    min_score: float = 0.8
    uniqueness: float = 0.05
    lr_tolerance: float = 1.0
    min_texture: float = 2.0


def _parabola(r: np.ndarray, k: int) -> float:
    if 0 < k < len(r) - 1:
        a, b, c = r[k - 1], r[k], r[k + 1]
        den = a - 2 * b + c
        if den < 0:
            return float(np.clip(0.5 * (a - c) / den, -0.5, 0.5))
    return 0.0


def _search(
    src: np.ndarray, dst: np.ndarray, x: int, y: int, lo: int, hi: int, h: int, direction: int
) -> tuple[np.ndarray, int] | None:
    """NCC of the patch at (x, y) of ``src`` against ``dst`` at x - direction*d, d in [lo, hi]."""
    import cv2

    H, W = src.shape
    if y - h < 0 or y + h >= H or x - h < 0 or x + h >= W:
        return None
    if direction > 0:  # left -> right: right x = x - d
        x0, x1 = x - hi - h, x - lo + h + 1
    else:  # right -> left: left x = x + d
        x0, x1 = x + lo - h, x + hi + h + 1
    x0c, x1c = max(x0, 0), min(x1, W)
    if x1c - x0c < 2 * h + 1:
        return None
    tpl = src[y - h : y + h + 1, x - h : x + h + 1]
    strip = dst[y - h : y + h + 1, x0c:x1c]
    r = cv2.matchTemplate(strip, tpl, cv2.TM_CCOEFF_NORMED)[0]
    return r, x0c


def match_points(
    left: np.ndarray, right: np.ndarray, points: np.ndarray, params: StereoParams = StereoParams()
) -> tuple[np.ndarray, np.ndarray]:
    """Disparities of left feature points in a rectified pair.

    Args:
        left: (H, W) uint8 rectified left image.
        right: (H, W) uint8 rectified right image.
        points: (M, 2) float pixel coordinates in the left image [px].
        params: matching settings.

    Returns:
        disparity: (M,) float64 sub-pixel disparities [px] (NaN where rejected).
        score: (M,) float64 NCC of the match (NaN where rejected).
    """
    h = params.patch // 2
    left = np.ascontiguousarray(left, dtype=np.float32)
    right = np.ascontiguousarray(right, dtype=np.float32)
    disp = np.full(len(points), np.nan)
    score = np.full(len(points), np.nan)
    for i, (px, py) in enumerate(np.asarray(points, dtype=np.float64)):
        x, y = int(round(px)), int(round(py))
        tpl = left[max(y - h, 0) : y + h + 1, max(x - h, 0) : x + h + 1]
        if tpl.size == 0 or float(tpl.std()) < params.min_texture:
            continue
        found = _search(left, right, x, y, params.d_min, params.d_max, h, +1)
        if found is None:
            continue
        r, x0 = found
        k = int(np.argmax(r))
        best = float(r[k])
        if best < params.min_score:
            continue
        others = np.concatenate([r[: max(k - 2, 0)], r[k + 3 :]])
        if len(others) and best - float(others.max()) < params.uniqueness:
            continue
        xr = x0 + h + k  # right x of the best match
        d = x - xr
        back = _search(right, left, xr, y, params.d_min, params.d_max, h, -1)
        if back is None:
            continue
        rb, xb0 = back
        kb = int(np.argmax(rb))
        d_back = (xb0 + h + kb) - xr
        if abs(d_back - d) > params.lr_tolerance:
            continue
        # the right x grows with k, so the disparity shrinks by the parabola's offset
        disp[i] = d - _parabola(r, k)
        score[i] = best
    return disp, score


def match_integer_reference(
    left: np.ndarray, right: np.ndarray, points: np.ndarray, params: StereoParams = StereoParams()
) -> np.ndarray:
    """The plain way: integer disparity of the NCC peak, no refinement, no checks.

    Returns:
        (M,) float64 disparities [px] (NaN at the image border).
    """
    h = params.patch // 2
    left = np.ascontiguousarray(left, dtype=np.float32)
    right = np.ascontiguousarray(right, dtype=np.float32)
    out = np.full(len(points), np.nan)
    for i, (px, py) in enumerate(np.asarray(points, dtype=np.float64)):
        x, y = int(round(px)), int(round(py))
        found = _search(left, right, x, y, params.d_min, params.d_max, h, +1)
        if found is not None:
            r, x0 = found
            out[i] = x - (x0 + h + int(np.argmax(r)))
    return out
