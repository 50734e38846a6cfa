"""The background ring of the colour window: the scene round an object must not look like it.

The paper's colour window cannot tell an object from a bigger one of its
colour: a window fitted inside the bigger one matches the reference as well.
The ring between the box round the window's visible samples and that box
widened by ``RING_WIDTH`` (at the object's distance) sees the scene round the
hypothesis: round the real object that is whatever stands behind it, round a
window inside a bigger same-coloured object it is more of that object.  The
ring's Bhattacharyya coefficient to the reference, less the whole image's (the
similarity any region of the scene has by chance), scored in the paper's
``exp(-... / (2 sigma^2))`` form, is added to the colour cue
(:func:`kbtool.vision.frame_context.cue_log_likelihoods`).

Measured on the independent benchmark's dev frames (stereo, pybullet_data's
mug beside a red box): the ring round the true mug scored 0.12-0.48, round the
mug's pose fitted into the box 0.46-0.75.  Not reliable when another object of
the target's colour touches it in the image: the true pose's ring pays too.
:func:`ring_log_likelihood_reference` is the per-particle mask version the
integral-histogram path is tested against.
"""

from __future__ import annotations

import numpy as np

from kbtool.vision.color_cue import ColorModel, IntegralHistogram

#: Width of the ring around the silhouette window that is scored as background [m at
#: the object's distance]; 0 turns the ring off.
RING_WIDTH = 0.015


def ring_boxes(
    u: np.ndarray, v: np.ndarray, ok: np.ndarray, depth: np.ndarray, focal: float, width: float
) -> tuple[np.ndarray, np.ndarray]:
    """The box around each particle's visible samples, and that box widened by ``width``.

    Args:
        u: (N, S) sample columns [px].
        v: (N, S) sample rows [px].
        ok: (N, S) which samples are usable (facing, in the image, not hidden).
        depth: (N,) the object's distance along the optical axis [m].
        focal: focal length [px].
        width: the ring's width at the object [m].

    Returns:
        (N, 4) inner and (N, 4) outer boxes ``[x0, y0, x1, y1)`` [px] (not clipped;
        all zero for a particle without usable samples).
    """
    big = np.iinfo(np.int64).max
    x0 = np.where(ok, u, big).min(axis=1)
    y0 = np.where(ok, v, big).min(axis=1)
    x1 = np.where(ok, u, -1).max(axis=1) + 1
    y1 = np.where(ok, v, -1).max(axis=1) + 1
    inner = np.stack([x0, y0, x1, y1], axis=1).astype(np.float64)
    m = focal * width / np.maximum(depth, 1e-3)
    outer = inner + np.stack([-m, -m, m, m], axis=1)
    none = ~ok.any(axis=1)
    inner[none], outer[none] = 0.0, 0.0
    return inner, outer


def ring_log_likelihood(
    inner: np.ndarray,
    outer: np.ndarray,
    condition: np.ndarray,
    model: ColorModel,
    integral: IntegralHistogram,
    min_pixels: int = 30,
) -> np.ndarray:
    """The background ring's term: the ring round the window must not look like the object.

    ``-max(0, BC_ring - BC_image) / (2 sigma^2)``, where ``BC`` is the
    Bhattacharyya coefficient to the reference of the condition the window
    matched best, for the ring between ``inner`` and ``outer`` and for the whole
    image (the similarity a region of the scene has by chance).  A window put on
    a bigger object of the same colour has that object all round it; the real
    object has the scene round it.

    Args:
        inner: (N, 4) boxes ``[x0, y0, x1, y1)`` of the windows [px].
        outer: (N, 4) the same widened by the ring [px].
        condition: (N,) index of the condition each window matched best.
        model: the object's colour model.
        integral: the frame's integral histogram of ``model.used_bins``.
        min_pixels: rings with fewer usable pixels add nothing.

    Returns:
        (N,) log-likelihood terms (<= 0).
    """
    ci, ti = integral.counts(inner)
    co, to = integral.counts(outer)
    H, W = integral.valid.shape[0] - 1, integral.valid.shape[1] - 1
    s = integral.stride
    call, tall = integral.counts(np.array([[0.0, 0.0, W * s, H * s]]))
    refs = model.references[:, integral.bins]  # (C, K)
    ring = (co - ci) / np.maximum(to - ti, 1)[:, None]
    bc = np.sqrt(ring[:, None, :] * refs[None]).sum(axis=2)  # (N, C)
    bc_image = np.sqrt(call / max(int(tall[0]), 1) * refs).sum(axis=1)  # (C,)
    excess = bc[np.arange(len(bc)), condition] - bc_image[condition]
    ll = -np.maximum(excess, 0.0) / (2 * model.sigma**2)
    return np.where((to - ti) * s * s >= min_pixels, ll, 0.0)


def ring_log_likelihood_reference(
    inner: np.ndarray,
    outer: np.ndarray,
    condition: np.ndarray,
    model: ColorModel,
    bin_img: np.ndarray,
    mask: np.ndarray | None = None,
    stride: int = 2,
    min_pixels: int = 30,
) -> np.ndarray:
    """The same with explicit pixel masks, one particle at a time (same pixel grid)."""
    sub = bin_img[::stride, ::stride]
    valid = np.ones(sub.shape, bool) if mask is None else mask[::stride, ::stride]
    H, W = sub.shape
    n_bins = model.layout.size()

    def box_mask(b: np.ndarray) -> np.ndarray:
        x0, y0, x1, y1 = np.rint(np.asarray(b, np.float64) / stride).astype(int)
        m = np.zeros((H, W), bool)
        m[np.clip(y0, 0, H) : np.clip(y1, 0, H), np.clip(x0, 0, W) : np.clip(x1, 0, W)] = True
        return m

    def coefficient(sel: np.ndarray, c: int) -> float:
        h = np.bincount(sub[sel & valid], minlength=n_bins)[:n_bins].astype(np.float64)
        h /= max(h.sum(), 1.0)
        return float(np.sum(np.sqrt(h * model.references[c])))

    out = np.zeros(len(inner))
    for i in range(len(inner)):
        ring = box_mask(outer[i]) & ~box_mask(inner[i])
        if (ring & valid).sum() * stride * stride < min_pixels:
            continue
        c = int(condition[i])
        excess = coefficient(ring, c) - coefficient(np.ones((H, W), bool), c)
        out[i] = -max(excess, 0.0) / (2 * model.sigma**2)
    return out
