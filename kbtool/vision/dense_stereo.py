"""Dense stereo depth: OpenCV's semi-global matcher with the checks that make its depth honest.

``cv2.StereoSGBM`` fills every pixel it can, and on a textureless surface its
smoothness term makes up a disparity from the neighbours: the inside of a plain
mug becomes a flat lid, the faces of a plain box a smeared plane.  kbtool keeps
a disparity only where

- **left-right consistency** holds: matching the mirrored pair (right as the
  reference) lands back on the same disparity within ``lr_tolerance`` pixels
  (:func:`lr_consistent`; occlusions and mismatches fail it).  OpenCV's own
  ``disp12MaxDiff`` approximates this check inside one pass; the explicit
  second pass is stricter (``opencv-python-headless`` has no ``ximgproc`` WLS
  filter, which is contrib);
- **texture** is there to match: the intensity standard deviation of the
  matching window is at least ``min_texture`` times the image's noise
  (:func:`texture_mask`, noise from :func:`estimate_noise`).  Where it is not,
  the disparity came from the smoothness prior, not from the images;
- plus SGBM's own uniqueness ratio, speckle filter and 1/16-pixel sub-pixel
  refinement.

The depth that survives is still noisy: its error grows as ``z^2 / (f b)``
times the disparity error.  :func:`depth_noise_coefficient` gives that
coefficient for the cues' per-point noise model.

Not reliable: textureless surfaces keep only their outlines (a plain box
shows its edges, not its faces); repeated texture can pass both checks at a
wrong disparity; objects nearer than ``f b / numDisparities`` get none.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from kbtool.sensors.image_sets import Frame

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class DenseStereoParams:
    """Dense stereo settings.

    Attributes:
        min_depth: nearest depth the disparity range covers [m].
        block: SGBM matching window side [px] (odd).
        lr_tolerance: largest left-right disagreement kept [px] (< 0: no check).
        min_texture: smallest window intensity std kept, in multiples of the
            image's estimated noise (0: no texture check).
        uniqueness: SGBM's uniqueness ratio [%].
        disparity_sigma: the disparity error the cues assume [px] (0: the cues'
            own ``sigma`` only).  Measured on the independent benchmark's renders:
            0.19-0.26 px (1.4826 MAD) on the textured table, 0.44-0.49 px on the
            mug; weighting by 0.25 px lost the mug in 2 more frames of 30 (a
            noisier point model lets the same-colour box explain the mug's
            points as well), so it is off by default.
    """

    min_depth: float = 0.3
    block: int = 5
    lr_tolerance: float = 1.0
    min_texture: float = 1.0
    uniqueness: int = 10
    disparity_sigma: float = 0.0


def estimate_noise(gray: np.ndarray) -> float:
    """Standard deviation of the image noise [grey levels] (Immerkaer 1996, robust form).

    The image is filtered by the Laplacian-difference mask ``[[1,-2,1],[-2,4,-2],[1,-2,1]]``,
    which cancels intensity ramps; the median absolute response over 6 (the
    mask's norm) and 0.6745 (the median of a unit half-normal) is the noise's
    std.  Texture raises it a little; the median keeps edges from raising it much.

    Args:
        gray: (H, W) grey image, H, W >= 3.
    """
    import cv2

    mask = np.array([[1, -2, 1], [-2, 4, -2], [1, -2, 1]], np.float32)
    r = cv2.filter2D(gray.astype(np.float32), -1, mask)[1:-1, 1:-1]
    return float(np.median(np.abs(r)) / (6.0 * 0.6745))


def estimate_noise_reference(gray: np.ndarray) -> float:
    """The same estimate written as a loop over the interior pixels."""
    g = gray.astype(np.float64)
    H, W = g.shape
    mask = np.array([[1, -2, 1], [-2, 4, -2], [1, -2, 1]], np.float64)
    values = [
        abs(float(np.sum(g[y - 1 : y + 2, x - 1 : x + 2] * mask)))
        for y in range(1, H - 1)
        for x in range(1, W - 1)
    ]
    return float(np.median(values) / (6.0 * 0.6745))


def texture_mask(gray: np.ndarray, block: int, min_std: float) -> np.ndarray:
    """Pixels whose ``block`` x ``block`` window has an intensity std of at least ``min_std``.

    Returns:
        (H, W) bool (windows are clipped by replicating the border).
    """
    import cv2

    g = gray.astype(np.float32)
    k = (block, block)
    m = cv2.boxFilter(g, -1, k, borderType=cv2.BORDER_REPLICATE)
    m2 = cv2.boxFilter(g * g, -1, k, borderType=cv2.BORDER_REPLICATE)
    return np.sqrt(np.maximum(m2 - m * m, 0.0)) >= min_std


def texture_mask_reference(gray: np.ndarray, block: int, min_std: float) -> np.ndarray:
    """The same, one window at a time (border replicated)."""
    h = block // 2
    g = np.pad(gray.astype(np.float64), h, mode="edge")
    H, W = gray.shape
    out = np.zeros((H, W), dtype=bool)
    for y in range(H):
        for x in range(W):
            out[y, x] = g[y : y + block, x : x + block].std() >= min_std
    return out


def lr_consistent(d_left: np.ndarray, d_right: np.ndarray, tolerance: float) -> np.ndarray:
    """Left-right consistency of two disparity maps of a rectified pair.

    Args:
        d_left: (H, W) disparity of each left pixel [px] (<= 0: none); its match
            in the right image is at ``x - d``.
        d_right: (H, W) disparity of each right pixel [px] (<= 0: none); its
            match in the left image is at ``x + d``.
        tolerance: largest disagreement kept [px].

    Returns:
        (H, W) bool: the left disparity is valid, its right match is in the image
        and has a disparity within ``tolerance`` of it.
    """
    H, W = d_left.shape
    xr = np.rint(np.arange(W)[None, :] - d_left).astype(np.int64)
    ok = (d_left > 0) & (xr >= 0) & (xr < W)
    rows = np.broadcast_to(np.arange(H)[:, None], (H, W))
    back = d_right[rows, np.clip(xr, 0, W - 1)]
    return ok & (back > 0) & (np.abs(back - d_left) <= tolerance)


def lr_consistent_reference(
    d_left: np.ndarray, d_right: np.ndarray, tolerance: float
) -> np.ndarray:
    """The same check, one pixel at a time."""
    H, W = d_left.shape
    out = np.zeros((H, W), dtype=bool)
    for y in range(H):
        for x in range(W):
            d = float(d_left[y, x])
            if d <= 0:
                continue
            xr = int(np.rint(x - d))
            if 0 <= xr < W and d_right[y, xr] > 0 and abs(d_right[y, xr] - d) <= tolerance:
                out[y, x] = True
    return out


def too_small_to_match(shape: tuple[int, ...], n_disp: int, block: int) -> bool:
    """Whether an (H, W) rectified pair leaves no pixel SGBM can match.

    SGBM needs a whole matching window in height and, beyond the disparity
    range, more than half a window in width (it asserts otherwise); the
    texture check needs a 3 x 3 neighbourhood.
    """
    H, W = shape[:2]
    return H < max(block, 3) or W - n_disp <= block // 2 or W < 3


def _sgbm(left: np.ndarray, right: np.ndarray, n_disp: int, params: DenseStereoParams):
    import cv2

    b = params.block
    sgbm = cv2.StereoSGBM_create(  # type: ignore[attr-defined]
        minDisparity=0,
        numDisparities=n_disp,
        blockSize=b,
        P1=8 * b * b,
        P2=32 * b * b,
        disp12MaxDiff=1,
        uniquenessRatio=params.uniqueness,
        speckleWindowSize=100,
        speckleRange=2,
    )
    return sgbm.compute(left, right).astype(np.float32) / 16.0


def dense_disparity(
    left: np.ndarray, right: np.ndarray, n_disp: int, params: DenseStereoParams
) -> np.ndarray:
    """Checked SGBM disparity of a rectified grey pair.

    Args:
        left: (H, W) uint8 rectified left image.
        right: (H, W) uint8 rectified right image.
        n_disp: disparities searched (a multiple of 16) [px].
        params: settings.

    Returns:
        (H, W) float32 disparity [px], 0 where unknown or rejected: all 0 for
        a pair too small to match (:func:`too_small_to_match`).
    """
    if too_small_to_match(left.shape, n_disp, params.block):
        log.warning(
            "the %dx%d stereo pair is too small for dense matching (%d disparities, a %d px "
            "window); no dense depth",
            left.shape[1],
            left.shape[0],
            n_disp,
            params.block,
        )
        return np.zeros(left.shape, np.float32)
    d = _sgbm(left, right, n_disp, params)
    keep = d > 0.5
    if params.lr_tolerance >= 0:
        # the right image's disparities: match the mirrored pair, mirror back
        mirrored = (np.ascontiguousarray(right[:, ::-1]), np.ascontiguousarray(left[:, ::-1]))
        d_right = _sgbm(*mirrored, n_disp, params)[:, ::-1]
        keep &= lr_consistent(d, d_right, params.lr_tolerance)
    if params.min_texture > 0:
        keep &= texture_mask(left, params.block, params.min_texture * estimate_noise(left))
    return np.where(keep, d, 0.0).astype(np.float32)


def depth_noise_coefficient(focal: float, baseline: float, disparity_sigma: float) -> float:
    """``k`` of the depth error ``sigma_z = k z^2`` of a stereo pair [1/m].

    From ``z = f b / d``: ``dz/dd = -z^2 / (f b)``.

    Args:
        focal: rectified focal length [px].
        baseline: [m].
        disparity_sigma: disparity error [px].
    """
    return float(disparity_sigma / (focal * baseline))


def sgbm_depth(frame: Frame, gray: np.ndarray, params: DenseStereoParams) -> np.ndarray:
    """A dense depth image of a stereo pair, registered to the raw left image.

    The checked disparity (:func:`dense_disparity`) of the rectified pair is
    turned back into points of the raw left camera frame and splatted into a
    depth image (the nearest point wins a pixel).

    Args:
        frame: a stereo frame (``frame.stereo`` and ``frame.right_bgr`` set).
        gray: (H, W) uint8 grey raw left image.
        params: settings.

    Returns:
        (H, W) float32 depth [m] of the raw left image, 0 where unknown.
    """
    import cv2

    rig = frame.stereo
    assert rig is not None and frame.right_bgr is not None
    right = cv2.cvtColor(frame.right_bgr, cv2.COLOR_BGR2GRAY)
    lr, rr = rig.rectify(gray, right)
    f = float(rig.left.P[0, 0])
    n_disp = int(np.clip(np.ceil(f * rig.baseline / params.min_depth / 16) * 16, 16, 256))
    disp = dense_disparity(lr, rr, n_disp, params)
    H, W = gray.shape
    depth = np.zeros((H, W), np.float32)
    vs, us = np.nonzero(disp > 0.5)
    if len(us) == 0:
        return depth
    P = rig.left.P
    z = f * rig.baseline / disp[vs, us]
    if rig.is_identity:
        depth[vs, us] = z
        return depth
    x = (us - P[0, 2]) * z / P[0, 0]
    y = (vs - P[1, 2]) * z / P[1, 1]
    pts = np.stack([x, y, z], axis=1) @ rig.left.R  # rectified -> raw left camera frame
    uv, zc, _ = frame.camera.project(pts)
    u, v = np.rint(uv[:, 0]).astype(int), np.rint(uv[:, 1]).astype(int)
    ok = (u >= 0) & (u < W) & (v >= 0) & (v < H) & (zc > 0)
    order = np.argsort(-zc[ok])  # far first: the nearest point is written last
    depth[v[ok][order], u[ok][order]] = zc[ok][order]
    return depth
