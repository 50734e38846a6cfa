"""The colour cue: an HSV histogram over the particle's image window, against the reference.

Likelihood (Okada et al. 2007): ``p = exp(-B^2 / (2 sigma^2))`` with the
Bhattacharyya distance ``B = sqrt(1 - sum_b sqrt(h1_b h2_b))``.  Pixels whose
saturation or value is too low to carry a hue go to separate white and black
bins.  With several lighting conditions, the best-matching one counts.

Per frame, an integral histogram is built for just the bins the references
use (the others add nothing to the Bhattacharyya sum), on a grid of ``stride``
pixels; a particle then costs four look-ups per bin.
:func:`color_log_likelihood_reference` is the plain ``cv2.calcHist`` per box.

The window (``visual.color.window``):

- ``box`` — the paper's: the bounding box of the projected model (shrunk by
  ``box_scale``).  For an object that is not round in the image (a mug with
  its handle) the box holds background on the handle's side, and the best box
  shifts sideways, about 2 cm for a mug.
- ``silhouette`` — kbtool's (the default): the histogram of the pixels under
  ``SILHOUETTE_SAMPLES`` points spread evenly over the model's surface, those
  whose face turns towards the camera and which no known object hides
  (:func:`silhouette_bins`).  This is the projected silhouette, sampled; it
  holds no background at the true pose.  Not reliable when the knowledge's
  model differs from the real object's outline (a cylinder for a mug: the
  handle's pixels are then missed, not counted as background), and, for a
  state without yaw (``xy``), the handle's samples sit at the knowledge's yaw.
  :func:`silhouette_bins_reference` projects one particle at a time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kbtool.knowledge.schema.visual import HistogramLayout
from kbtool.vision.surface_samples import project_samples


def bin_image(hsv: np.ndarray, layout: HistogramLayout) -> np.ndarray:
    """The histogram bin of every pixel.

    Args:
        hsv: (H, W, 3) uint8 OpenCV HSV image.
        layout: bins, ranges and achromatic settings.

    Returns:
        (H, W) int32 bin index in ``[0, layout.size())``, H-major then S then V,
        then white and black.
    """
    b, r = layout.bins, layout.ranges
    h, s, v = (hsv[..., i].astype(np.float32) for i in range(3))

    def index(x: np.ndarray, n: int, rng: list[float]) -> np.ndarray:
        lo, hi = rng
        return np.clip(((x - lo) * (n / (hi - lo))).astype(np.int32), 0, n - 1)

    out = (index(h, b.h, r.h) * b.s + index(s, b.s, r.s)) * b.v + index(v, b.v, r.v)
    a = layout.achromatic
    if a.enabled:
        n = b.h * b.s * b.v
        out = np.where(hsv[..., 1] < a.s_min, n, out)
        out = np.where(hsv[..., 2] < a.v_min, n + 1, out)
    return out.astype(np.int32)


def histogram(bins: np.ndarray, n_bins: int, mask: np.ndarray | None = None) -> np.ndarray:
    """Normalised histogram of a bin image (optionally within a mask): (n_bins,)."""
    values = bins[mask] if mask is not None else bins.ravel()
    h = np.bincount(values.ravel(), minlength=n_bins).astype(np.float64)
    total = h.sum()
    return h / total if total > 0 else h


def bhattacharyya(h1: np.ndarray, h2: np.ndarray) -> np.ndarray:
    """``sqrt(1 - sum sqrt(h1 h2))`` over the last axis (normalised histograms)."""
    bc = np.sum(np.sqrt(np.clip(h1, 0, None) * np.clip(h2, 0, None)), axis=-1)
    return np.sqrt(np.clip(1.0 - bc, 0.0, 1.0))


@dataclass
class IntegralHistogram:
    """Integral images of selected bins on a ``stride``-pixel grid.

    Attributes:
        bins: (K,) the bin indices tabulated.
        table: (K, Hs + 1, Ws + 1) int32 integral counts.
        valid: (Hs + 1, Ws + 1) int32 integral count of usable pixels.
        stride: grid spacing [px].
    """

    bins: np.ndarray
    table: np.ndarray
    valid: np.ndarray
    stride: int

    @classmethod
    def build(
        cls, bin_img: np.ndarray, bins: np.ndarray, stride: int = 2, mask: np.ndarray | None = None
    ) -> IntegralHistogram:
        """Tabulate ``bins`` of a bin image; pixels outside ``mask`` are not counted."""
        import cv2

        sub = np.ascontiguousarray(bin_img[::stride, ::stride])
        ok = np.ones(sub.shape, dtype=bool) if mask is None else mask[::stride, ::stride]
        masked = np.where(ok, sub, -1)
        table = np.empty((len(bins), sub.shape[0] + 1, sub.shape[1] + 1), dtype=np.int32)
        for k, b in enumerate(np.asarray(bins)):
            table[k] = cv2.integral((masked == b).view(np.uint8), sdepth=cv2.CV_32S)
        valid = cv2.integral(ok.view(np.uint8), sdepth=cv2.CV_32S)
        return cls(np.asarray(bins), table, valid, stride)

    def grid_boxes(self, boxes: np.ndarray) -> np.ndarray:
        """Pixel boxes ``[x0, y0, x1, y1)`` to grid cells (rounded, clipped): (N, 4) int."""
        H, W = self.valid.shape[0] - 1, self.valid.shape[1] - 1
        g = np.rint(np.asarray(boxes, dtype=np.float64) / self.stride).astype(np.int64)
        g[:, [0, 2]] = np.clip(g[:, [0, 2]], 0, W)
        g[:, [1, 3]] = np.clip(g[:, [1, 3]], 0, H)
        return g

    def counts(self, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bin counts (N, K) and usable-pixel counts (N,) inside boxes ``[x0, y0, x1, y1)``."""
        g = self.grid_boxes(boxes)
        x0, y0, x1, y1 = g.T

        def rect(t: np.ndarray) -> np.ndarray:
            return t[..., y1, x1] - t[..., y0, x1] - t[..., y1, x0] + t[..., y0, x0]

        return rect(self.table).T, rect(self.valid)


@dataclass
class ColorModel:
    """An object's colour knowledge, ready to score.

    Attributes:
        layout: the histogram layout.
        references: (C, B) normalised reference histograms, one per condition.
        conditions: their names.
        sigma: scale of the Bhattacharyya distance.
    """

    layout: HistogramLayout
    references: np.ndarray
    conditions: list[str]
    sigma: float

    @property
    def used_bins(self) -> np.ndarray:
        """Bins with any reference mass (the only ones that can match)."""
        return np.flatnonzero(np.any(self.references > 1e-9, axis=0))


def projected_boxes(
    uv: np.ndarray, visible_depth: np.ndarray, width: int, height: int, scale: float = 1.0
) -> np.ndarray:
    """Bounding boxes of projected corners: (N, 4) ``[x0, y0, x1, y1)`` clipped [px].

    Args:
        uv: (N, C, 2) projected corners of each particle's model box.
        visible_depth: (N, C) depth of the corners; boxes with a corner behind
            the camera are emptied.
        width: image width [px].
        height: image height [px].
        scale: shrink factor of the boxes about their centres.
    """
    lo = uv.min(axis=1)
    hi = uv.max(axis=1) + 1
    if scale != 1.0:
        centre, half = (lo + hi) / 2, (hi - lo) / 2 * scale
        lo, hi = centre - half, centre + half
    boxes = np.concatenate([lo, hi], axis=1)
    boxes[:, [0, 2]] = np.clip(boxes[:, [0, 2]], 0, width)
    boxes[:, [1, 3]] = np.clip(boxes[:, [1, 3]], 0, height)
    behind = np.any(visible_depth <= 1e-3, axis=1)
    boxes[behind] = 0
    return boxes


def color_log_likelihood(
    boxes: np.ndarray, model: ColorModel, integral: IntegralHistogram, min_pixels: int = 30
) -> tuple[np.ndarray, np.ndarray]:
    """Log-likelihoods of particles from their boxes' colour histograms.

    Args:
        boxes: (N, 4) ``[x0, y0, x1, y1)`` [px].
        model: the object's colour model.
        integral: the frame's integral histogram of ``model.used_bins``.
        min_pixels: boxes with fewer usable pixels score the worst.

    Returns:
        (N,) log-likelihoods and (N,) index of the best-matching condition.
    """
    counts, total = integral.counts(boxes)
    refs = model.references[:, integral.bins]  # (C, K)
    h = counts / np.maximum(total, 1)[:, None]
    bc = np.sqrt(h[:, None, :] * refs[None, :, :]).sum(axis=2)  # (N, C)
    B2 = np.clip(1.0 - bc, 0.0, 1.0)
    best = np.argmin(B2, axis=1)
    ll = -B2[np.arange(len(best)), best] / (2 * model.sigma**2)
    worst = -1.0 / (2 * model.sigma**2)
    pixels = total * integral.stride**2
    return np.where(pixels >= min_pixels, ll, worst), best


def color_log_likelihood_reference(
    boxes: np.ndarray, model: ColorModel, bin_img: np.ndarray, stride: int = 2, min_pixels: int = 30
) -> np.ndarray:
    """The plain way: ``cv2.calcHist`` over each box (on the same pixel grid)."""
    import cv2

    sub = np.ascontiguousarray(bin_img[::stride, ::stride]).astype(np.float32)
    n = model.layout.size()
    worst = -1.0 / (2 * model.sigma**2)
    out = np.empty(len(boxes))
    H, W = sub.shape
    for i, box in enumerate(np.asarray(boxes, dtype=np.float64)):
        x0, y0, x1, y1 = np.rint(box / stride).astype(int)
        x0, x1 = np.clip([x0, x1], 0, W)
        y0, y1 = np.clip([y0, y1], 0, H)
        patch = np.ascontiguousarray(sub[y0:y1, x0:x1])  # calcHist misreads strided views
        if patch.size * stride * stride < min_pixels:
            out[i] = worst
            continue
        h = cv2.calcHist([patch], [0], None, [n], [0, n]).ravel().astype(np.float64)
        h /= h.sum()
        B = bhattacharyya(h[None, :], model.references)
        out[i] = -float(np.min(B) ** 2) / (2 * model.sigma**2)
    return out


#: Surface samples per object for the ``silhouette`` window.
SILHOUETTE_SAMPLES = 300

#: Fewest usable samples for a silhouette window to be scored.
MIN_SAMPLES = 15


def silhouette_bins(
    T_cam_obj: np.ndarray,
    samples: np.ndarray,
    normals: np.ndarray,
    K: np.ndarray,
    bin_img: np.ndarray,
    occluder_depth: np.ndarray | None,
) -> np.ndarray:
    """The histogram bin under every visible surface sample of every particle.

    Args:
        T_cam_obj: (N, 4, 4) particle poses in the camera frame.
        samples: (S, 3) surface points, object frame [m].
        normals: (S, 3) their outward face normals, object frame.
        K: (3, 3) camera intrinsics [px] (distortion ignored).
        bin_img: (H, W) int32 bin of every pixel.
        occluder_depth: (H, W) depth of known objects [m] (0 = none), or None.

    Returns:
        (N, S) int32 bin, or -1 where the sample faces away from the camera,
        falls outside the image, or lies behind a known object.
    """
    u, v, z, ok = project_samples(T_cam_obj, samples, normals, K, bin_img.shape)
    pix = v * bin_img.shape[1] + u  # flat look-ups: several times faster than [v, u]
    if occluder_depth is not None:
        d = occluder_depth.reshape(-1).take(pix)
        ok &= ~((d > 0) & (d < z - 0.01))
    return np.where(ok, bin_img.reshape(-1).take(pix), -1).astype(np.int32)


def silhouette_bins_reference(
    T_cam_obj: np.ndarray,
    samples: np.ndarray,
    normals: np.ndarray,
    K: np.ndarray,
    bin_img: np.ndarray,
    occluder_depth: np.ndarray | None,
) -> np.ndarray:
    """The same, one particle and one sample at a time."""
    H, W = bin_img.shape
    out = np.full((len(T_cam_obj), len(samples)), -1, dtype=np.int32)
    for i, T in enumerate(T_cam_obj):
        for j, (s, nrm) in enumerate(zip(samples, normals, strict=True)):
            p = T[:3, :3] @ s + T[:3, 3]
            if p[2] <= 1e-3 or (T[:3, :3] @ nrm) @ p >= 0:
                continue
            uvw = K @ (p / p[2])
            u, v = int(np.rint(uvw[0])), int(np.rint(uvw[1]))
            if not (0 <= u < W and 0 <= v < H):
                continue
            if occluder_depth is not None and 0 < occluder_depth[v, u] < p[2] - 0.01:
                continue
            out[i, j] = bin_img[v, u]
    return out


def silhouette_log_likelihood(
    bins: np.ndarray, model: ColorModel, min_samples: int = MIN_SAMPLES
) -> tuple[np.ndarray, np.ndarray]:
    """Log-likelihoods of particles from the bins under their visible samples.

    Args:
        bins: (N, S) from :func:`silhouette_bins` (-1 = not usable).
        model: the object's colour model.
        min_samples: particles with fewer usable samples score the worst.

    Returns:
        (N,) log-likelihoods and (N,) index of the best-matching condition.
    """
    n, n_bins = len(bins), model.layout.size()
    at = np.flatnonzero(bins.reshape(-1) >= 0)
    rows = at // max(bins.shape[1], 1)
    counts = np.bincount(rows * n_bins + bins.reshape(-1).take(at), minlength=n * n_bins)
    total = np.bincount(rows, minlength=n)
    # only the bins with reference mass add to the Bhattacharyya sum
    used = np.flatnonzero(np.any(model.references > 0, axis=0))
    h = counts.reshape(n, n_bins)[:, used] / np.maximum(total, 1)[:, None]
    bc = np.sqrt(h[:, None, :] * model.references[None, :, used]).sum(axis=2)  # (N, C)
    B2 = np.clip(1.0 - bc, 0.0, 1.0)
    best = np.argmin(B2, axis=1)
    ll = -B2[np.arange(n), best] / (2 * model.sigma**2)
    worst = -1.0 / (2 * model.sigma**2)
    return np.where(total >= min_samples, ll, worst), best


def silhouette_log_likelihood_reference(
    bins: np.ndarray, model: ColorModel, min_samples: int = MIN_SAMPLES
) -> np.ndarray:
    """:func:`silhouette_log_likelihood` one particle at a time, over every bin."""
    worst = -1.0 / (2 * model.sigma**2)
    out = np.full(len(bins), worst)
    for i, row in enumerate(bins):
        seen = row[row >= 0]
        if len(seen) >= min_samples:
            B = bhattacharyya(histogram(seen, model.layout.size())[None], model.references)
            out[i] = -float(np.min(B) ** 2) / (2 * model.sigma**2)
    return out
