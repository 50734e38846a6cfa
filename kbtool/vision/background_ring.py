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
    depth: np.ndarray | None = None,
    z_far: np.ndarray | None = None,
    sigma: float = 0.01,
    depth_noise: float = 0.0,
) -> np.ndarray:
    """The same with explicit pixel masks, one particle at a time (same pixel grid).

    With ``depth`` (H, W) [m] and ``z_far`` (N,) [m], a ring pixel clearly
    behind particle ``i``'s farthest visible sample (``depth > z_far[i] +``
    :func:`behind_tolerance`) counts as background in its ring: the slow, obvious
    version of :func:`ring_histograms_at_depth` with
    :func:`ring_at_depth_log_likelihood`.
    """
    sub = bin_img[::stride, ::stride]
    valid = np.ones(sub.shape, bool) if mask is None else mask[::stride, ::stride]
    d = None if depth is None else np.asarray(depth[::stride, ::stride], np.float64)
    H, W = sub.shape
    n_bins = model.layout.size()

    def box_mask(b: np.ndarray) -> np.ndarray:
        x0, y0, x1, y1 = np.rint(np.asarray(b, np.float64) / stride).astype(int)
        m = np.zeros((H, W), bool)
        m[np.clip(y0, 0, H) : np.clip(y1, 0, H), np.clip(x0, 0, W) : np.clip(x1, 0, W)] = True
        return m

    def coefficient(sel: np.ndarray, c: int, behind: np.ndarray | None = None) -> float:
        keep = sel & valid if behind is None else sel & valid & ~behind
        h = np.bincount(sub[keep], minlength=n_bins)[:n_bins].astype(np.float64)
        h /= max(float((sel & valid).sum()), 1.0)  # a pixel behind: background, in no bin
        return float(np.sum(np.sqrt(h * model.references[c])))

    out = np.zeros(len(inner))
    for i in range(len(inner)):
        ring = box_mask(outer[i]) & ~box_mask(inner[i])
        behind = np.zeros((H, W), bool)
        if d is not None and z_far is not None:
            for y, x in zip(*np.nonzero(ring), strict=True):
                far = z_far[i] + behind_tolerance(d[y, x], sigma, depth_noise)
                behind[y, x] = d[y, x] > 0 and d[y, x] > far
        if (ring & valid).sum() * stride * stride < min_pixels:
            continue
        c = int(condition[i])
        excess = coefficient(ring, c, behind) - coefficient(np.ones((H, W), bool), c)
        out[i] = -max(excess, 0.0) / (2 * model.sigma**2)
    return out


#: A ring pixel is behind the object when its measured depth exceeds the
#: object's farthest visible surface point by this many depth standard deviations.
BEHIND_SIGMAS = 3.0


def behind_tolerance(depth: np.ndarray, sigma: float, depth_noise: float) -> np.ndarray:
    """How far behind the object a measured depth must lie to be clearly behind it [m].

    ``BEHIND_SIGMAS * sqrt(sigma^2 + (k d^2)^2)``: the shape cue's distance
    scale ``sigma`` (how far a measured surface may stray from the model) and
    the camera's depth noise ``k d^2`` (stereo's disparity noise; 0 for a depth
    camera, whose error ``sigma`` covers), added in quadrature.

    Args:
        depth: (...) measured depths [m].
        sigma: the shape cue's distance scale [m].
        depth_noise: ``k`` of the depth error ``k d^2`` [1/m].
    """
    d = np.asarray(depth, dtype=np.float64)
    return BEHIND_SIGMAS * np.sqrt(sigma * sigma + (depth_noise * d * d) ** 2)


def ring_histograms_at_depth(
    inner: np.ndarray,
    outer: np.ndarray,
    z_far: np.ndarray,
    bin_img: np.ndarray,
    depth: np.ndarray,
    used_bins: np.ndarray,
    sigma: float,
    depth_noise: float,
    mask: np.ndarray | None = None,
    stride: int = 2,
    chunk_cells: int = 1_000_000,
) -> tuple[np.ndarray, np.ndarray]:
    """Counts of the ring pixels that are not clearly behind the object, every particle at once.

    A ring pixel whose measured depth lies clearly behind the object's
    farthest visible surface point (:func:`behind_tolerance`) sees what stands
    behind the object: it is evidence of the object's boundary whatever its
    colour, so it counts as background (in the ring's pixel total, in none of
    the object's bins).  Pixels without depth (0) and pixels at or in front of
    the object count by their colour, as without depth.  The pixel grid and box
    rounding are :class:`~kbtool.vision.color_cue.IntegralHistogram`'s.

    Args:
        inner: (N, 4) window boxes ``[x0, y0, x1, y1)`` [px].
        outer: (N, 4) the same widened by the ring [px].
        z_far: (N,) depth of each particle's farthest visible sample [m].
        bin_img: (H, W) histogram bin of every pixel.
        depth: (H, W) measured depth [m] (0 = none), aligned with ``bin_img``.
        used_bins: (K,) the bins counted.
        sigma: the shape cue's distance scale [m].
        depth_noise: ``k`` of the depth error ``k d^2`` [1/m].
        mask: (H, W) pixels that may count (None: all).
        stride: grid spacing [px].
        chunk_cells: at most this many grid cells gathered at once (memory bound).

    Returns:
        (N, K) counts of ``used_bins`` among the pixels not behind, and (N,)
        counts of all usable ring pixels (behind or not).
    """
    sub = bin_img[::stride, ::stride]
    d = np.asarray(depth[::stride, ::stride], dtype=np.float64)
    ok = np.ones(sub.shape, bool) if mask is None else mask[::stride, ::stride].copy()
    H, W = sub.shape
    lookup = np.full(int(max(sub.max(initial=0), np.max(used_bins, initial=0))) + 2, -1)
    lookup[np.asarray(used_bins)] = np.arange(len(used_bins))
    k_of = lookup[np.where(sub >= 0, sub, len(lookup) - 1)]  # (H, W) used-bin index or -1
    tol = behind_tolerance(d, sigma, depth_noise)

    def grid(b: np.ndarray) -> np.ndarray:
        g = np.rint(np.asarray(b, dtype=np.float64) / stride).astype(np.int64)
        g[:, [0, 2]] = np.clip(g[:, [0, 2]], 0, W)
        g[:, [1, 3]] = np.clip(g[:, [1, 3]], 0, H)
        return g

    gi, go = grid(inner), grid(outer)
    n, n_k = len(inner), len(used_bins)
    counts, totals = np.zeros((n, n_k)), np.zeros(n)
    hm = int(max(np.max(go[:, 3] - go[:, 1], initial=0), 1))
    wm = int(max(np.max(go[:, 2] - go[:, 0], initial=0), 1))
    step = max(1, chunk_cells // (hm * wm))
    for s in range(0, n, step):
        o, i_ = go[s : s + step], gi[s : s + step]
        ys = o[:, 1, None] + np.arange(hm)  # (n, hm)
        xs = o[:, 0, None] + np.arange(wm)  # (n, wm)
        in_outer = (ys < o[:, 3, None])[:, :, None] & (xs < o[:, 2, None])[:, None, :]
        in_y = (ys >= i_[:, 1, None]) & (ys < i_[:, 3, None])
        in_x = (xs >= i_[:, 0, None]) & (xs < i_[:, 2, None])
        ring = in_outer & ~(in_y[:, :, None] & in_x[:, None, :])
        yc, xc = np.minimum(ys, H - 1)[:, :, None], np.minimum(xs, W - 1)[:, None, :]
        dd = d[yc, xc]
        behind = (dd > 0) & (dd > z_far[s : s + step, None, None] + tol[yc, xc])
        usable = ring & ok[yc, xc]  # (n, hm, wm)
        totals[s : s + step] = usable.sum(axis=(1, 2))
        use = usable & ~behind
        kk = k_of[yc, xc]
        sel = use & (kk >= 0)
        p = np.nonzero(sel)[0]
        flat = np.bincount(p * n_k + kk[sel], minlength=len(o) * n_k)
        counts[s : s + step] = flat.reshape(len(o), n_k)
    return counts, totals


def ring_at_depth_log_likelihood(
    counts: np.ndarray,
    totals: np.ndarray,
    condition: np.ndarray,
    model: ColorModel,
    used_bins: np.ndarray,
    image_share: np.ndarray,
    stride: int = 2,
    min_pixels: int = 30,
) -> np.ndarray:
    """The ring's term from the depth-aware counts (:func:`ring_histograms_at_depth`).

    The same ``-max(0, BC_ring - BC_image) / (2 sigma^2)`` as
    :func:`ring_log_likelihood`, over the ring pixels not clearly behind the object.

    Args:
        counts: (N, K) ring counts of ``used_bins``.
        totals: (N,) usable ring pixels.
        condition: (N,) index of the condition each window matched best.
        model: the object's colour model.
        used_bins: (K,) the bins counted.
        image_share: (K,) each used bin's share of the whole image's usable pixels.
        stride: grid spacing [px] (``totals`` are grid cells).
        min_pixels: rings with fewer usable pixels add nothing.

    Returns:
        (N,) log-likelihood terms (<= 0).
    """
    refs = model.references[:, used_bins]  # (C, K)
    ring = counts / np.maximum(totals, 1)[:, None]
    bc = np.sqrt(ring[:, None, :] * refs[None]).sum(axis=2)  # (N, C)
    bc_image = np.sqrt(image_share[None] * refs).sum(axis=1)  # (C,)
    excess = bc[np.arange(len(bc)), condition] - bc_image[condition]
    ll = -np.maximum(excess, 0.0) / (2 * model.sigma**2)
    return np.where(totals * stride * stride >= min_pixels, ll, 0.0)
