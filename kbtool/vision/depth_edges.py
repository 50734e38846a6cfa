"""Occluding contours of a depth image as straight segments: edges that do not need light.

The edge cue's segments come from Canny on the grey image with fixed
thresholds, so a dimly lit outline (a table's edge over a dark floor) can
give none: in dim light a self-localisation against the table then rests on
depth alone, which leaves the slide along a visible side face free, and a
few clutter edges pin it at the wrong place.  A depth image shows the same
outline whatever the light: where a surface ends in front of something
farther, the depth jumps.  :func:`depth_boundaries` marks the near side of
every such jump; :func:`depth_edge_segments` splits the marked contours
into straight segments exactly as the grey edges are split
(:func:`kbtool.vision.features.line_segments`), so they can be matched to
the model's edges like any other segment.

A jump counts when the farther neighbour lies more than ``rel_jump`` of the
depth behind (and more than ``NOISE_SIGMAS`` standard deviations of the
difference of two noisy depths).  A surface seen at incidence ``theta``
steps ``z tan(theta) / f`` between neighbouring pixels, so ``rel_jump =
0.03`` marks only surfaces steeper than about 86 degrees at ``f = 500`` px:
outlines, not slanted faces.  Pixels without depth (0) never count: a hole
is no evidence of an outline.  Not reliable where the depth sensor smears
the jump over several pixels (flying pixels of a time-of-flight camera, the
fattened borders of block-matched stereo): the contour then sits a few
pixels off the true outline, within the edge cue's tolerance.
:func:`depth_boundaries_reference` is the pixel-by-pixel loop it is tested
against.

:func:`depth_consistent` is the other use of the depth image for edges: a
model edge matched to an image segment must have, somewhere near it, a
measured depth close to its own.  A groove, a tile joint on the floor behind
a table, a picture on the wall show straight edges where no modelled edge
is, and a start a few centimetres off matches them; their depth (the floor's,
the wall's) gives them away.
"""

from __future__ import annotations

import numpy as np

from kbtool.vision.features import line_segments

#: A neighbour this share of the depth farther away marks an outline.
REL_JUMP = 0.03

#: ... and farther than this many standard deviations of a depth difference.
NOISE_SIGMAS = 4.0

#: The 4-neighbourhood, as (row, column) offsets.
_NEIGHBOURS = ((0, 1), (0, -1), (1, 0), (-1, 0))


def _threshold(z: np.ndarray, rel_jump: float, depth_noise: float) -> np.ndarray:
    """The jump [m] that marks an outline at depth ``z`` (..., ) [m]."""
    return np.maximum(rel_jump * z, NOISE_SIGMAS * np.sqrt(2.0) * depth_noise * z * z)


def depth_boundaries(
    depth: np.ndarray, rel_jump: float = REL_JUMP, depth_noise: float = 0.0
) -> np.ndarray:
    """(H, W) bool: pixels on the near side of a depth jump (an occluding contour).

    Args:
        depth: (H, W) depth image [m] (0: no measurement).
        rel_jump: a 4-neighbour farther by more than this share of the depth marks it.
        depth_noise: ``k`` of the depth's error ``k z^2`` [1/m] (0: negligible).
    """
    z = np.asarray(depth, dtype=np.float64)
    H, W = z.shape
    pad = np.pad(z, 1)
    thr = _threshold(z, rel_jump, depth_noise)
    out = np.zeros((H, W), dtype=bool)
    for dr, dc in _NEIGHBOURS:
        zn = pad[1 + dr : 1 + dr + H, 1 + dc : 1 + dc + W]
        out |= (zn > 0) & (zn - z > thr)
    return out & (z > 0)


def depth_boundaries_reference(
    depth: np.ndarray, rel_jump: float = REL_JUMP, depth_noise: float = 0.0
) -> np.ndarray:
    """The plain way: every pixel against each of its four neighbours, one at a time."""
    H, W = depth.shape
    out = np.zeros((H, W), dtype=bool)
    for r in range(H):
        for c in range(W):
            z = float(depth[r, c])
            if z <= 0:
                continue
            thr = float(_threshold(np.array(z), rel_jump, depth_noise))
            for dr, dc in _NEIGHBOURS:
                rr, cc = r + dr, c + dc
                if 0 <= rr < H and 0 <= cc < W and depth[rr, cc] > 0:
                    out[r, c] |= float(depth[rr, cc]) - z > thr
    return out


def depth_edge_segments(
    depth: np.ndarray,
    split_px: float,
    min_line_px: float,
    rel_jump: float = REL_JUMP,
    depth_noise: float = 0.0,
) -> np.ndarray:
    """Straight segments (L, 4) ``[x1, y1, x2, y2]`` [px] along a depth image's outlines.

    Args:
        depth: (H, W) depth image [m] (0: no measurement), registered to the colour image.
        split_px: a contour is split where it strays farther than this from its chord [px].
        min_line_px: shortest segment kept [px].
        rel_jump: see :func:`depth_boundaries`.
        depth_noise: see :func:`depth_boundaries`.
    """
    mask = depth_boundaries(depth, rel_jump, depth_noise)
    return line_segments(mask.astype(np.uint8) * 255, split_px, min_line_px)


def depth_consistent(
    depth: np.ndarray, uv: np.ndarray, z: np.ndarray, tol: np.ndarray, radius: int
) -> np.ndarray:
    """(M,) bool: some measured depth within ``tol`` of ``z`` near each pixel.

    A point with no measured depth anywhere in its window counts as consistent
    (a hole is no evidence against it).

    Args:
        depth: (H, W) depth image [m] (0: no measurement).
        uv: (M, 2) pixel positions ``[x, y]`` [px].
        z: (M,) the depths expected there [m].
        tol: (M,) the largest difference accepted [m].
        radius: the window's half width [px] (sampled every other pixel).
    """
    H, W = depth.shape
    off = np.arange(-radius, radius + 1, 2)
    dx, dy = np.meshgrid(off, off)
    x = np.clip(np.rint(uv[:, 0])[:, None].astype(int) + dx.ravel(), 0, W - 1)
    y = np.clip(np.rint(uv[:, 1])[:, None].astype(int) + dy.ravel(), 0, H - 1)
    d = depth[y, x]
    seen = d > 0
    close = seen & (np.abs(d - z[:, None]) < tol[:, None])
    return close.any(axis=1) | ~seen.any(axis=1)


def depth_consistent_reference(
    depth: np.ndarray, uv: np.ndarray, z: np.ndarray, tol: np.ndarray, radius: int
) -> np.ndarray:
    """The plain way: each point's window, pixel by pixel."""
    H, W = depth.shape
    out = np.zeros(len(uv), dtype=bool)
    for i in range(len(uv)):
        cx, cy = int(np.rint(uv[i, 0])), int(np.rint(uv[i, 1]))
        any_seen = False
        for oy in range(-radius, radius + 1, 2):
            for ox in range(-radius, radius + 1, 2):
                xx, yy = min(max(cx + ox, 0), W - 1), min(max(cy + oy, 0), H - 1)
                d = float(depth[yy, xx])
                if d > 0:
                    any_seen = True
                    out[i] |= abs(d - float(z[i])) < float(tol[i])
        out[i] |= not any_seen
    return out
