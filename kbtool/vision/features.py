"""Per-frame visual features: 3D feature points, HSV image, Canny edges and straight lines.

Everything a cue needs from an image is extracted once per frame here, so the
particle filter's inner loop only looks things up.

- 3D feature points: KLT / Shi-Tomasi corners (``cv2.goodFeaturesToTrack``)
  given depth by stereo correlation (:mod:`kbtool.vision.stereo_match`); or,
  with a registered depth image, the depth itself sampled every
  ``depth_stride`` pixels (kbtool's addition to the paper, which used stereo
  corners only: corners are few on textureless objects, 2-11 on a plain mug,
  while the dense depth covers every surface it sees).  ``depth_stride: 0``
  gives the corners-with-depth of before.  Dense samples are thinned to one per
  ``voxel`` cube by :func:`voxel_downsample` after the points explained by
  known objects are removed (in :mod:`kbtool.vision.recognition`).  A stereo
  pair can get the same dense treatment from OpenCV's semi-global matcher
  (``cv2.StereoSGBM``, ``stereo_dense=True``; ``kbtool recognize --stereo-depth
  dense``): its checked disparity becomes a depth image registered to the raw
  left image (:func:`kbtool.vision.dense_stereo.sgbm_depth`).  The default
  stays the paper's sparse corners matched by correlation (README, "Additions
  for scenes kbtool did not make", has the figures behind that choice).
- Straight edges: Canny, contours, then the paper's recursive split (join the
  end points, find the farthest point, split there if it lies beyond a
  threshold: Ramer-Douglas-Peucker, ``cv2.approxPolyDP``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from kbtool.sensors.image_sets import Frame
from kbtool.vision.dense_stereo import DenseStereoParams, depth_noise_coefficient, sgbm_depth
from kbtool.vision.stereo_match import StereoParams, match_points


@dataclass(frozen=True)
class FeatureParams:
    """Feature extraction settings.

    Attributes:
        max_corners: most KLT corners per frame (spread over the grid cells).
        corner_quality: Shi-Tomasi quality level (fraction of the cell's best corner).
        corner_distance: minimum distance between corners [px].
        stereo: stereo matching settings.
        canny_low: Canny's lower hysteresis threshold.
        canny_high: Canny's upper threshold.
        split_px: a contour is split where it strays farther than this from the
            chord between its ends [px].
        min_line_px: shortest straight segment kept [px].
        depth_stride: with a depth image, sample it every this many pixels as 3D
            points (0: Shi-Tomasi corners with depth instead).
        voxel: dense depth points are thinned to one per cube of this size [m]
            (0: no thinning).
        stereo_dense: stereo pairs give a dense SGBM depth image (default: sparse corners).
        stereo_dense_fallback: with sparse corners, an object whose estimate has too
            few points under it is searched again on dense SGBM depth
            (:mod:`kbtool.vision.depth_evidence`).
        dense_stereo: the dense matcher's settings (:mod:`kbtool.vision.dense_stereo`).
    """

    max_corners: int = 900
    corner_quality: float = 0.05
    corner_distance: int = 4
    stereo: StereoParams = field(default_factory=StereoParams)
    canny_low: int = 40
    canny_high: int = 120
    split_px: float = 1.5
    min_line_px: float = 12.0
    depth_stride: int = 4
    voxel: float = 0.005
    stereo_dense: bool = False
    stereo_dense_fallback: bool = False
    dense_stereo: DenseStereoParams = field(default_factory=DenseStereoParams)


@dataclass
class FrameFeatures:
    """What the cues use from one frame.

    Attributes:
        points: (P, 3) float64 feature points in the (raw) camera frame [m].
        corners: (P, 2) float64 their pixels in the colour image [px].
        hsv: (H, W, 3) uint8 HSV image (OpenCV ranges).
        edges: (H, W) uint8 Canny edge map (0 or 255).
        segments: (L, 4) float64 straight segments ``[x1, y1, x2, y2]`` [px].
        timings: seconds spent per step.
        dense: the points are dense depth samples (not corners).
        depth: (H, W) the depth image they came from [m], when dense.
        depth_noise: ``k`` of the points' depth error ``sigma_z = k z^2`` [1/m]
            (stereo: from the disparity error; 0: negligible, as for RGB-D).
    """

    points: np.ndarray
    corners: np.ndarray
    hsv: np.ndarray
    edges: np.ndarray
    segments: np.ndarray
    timings: dict[str, float] = field(default_factory=dict)
    dense: bool = False
    depth: np.ndarray | None = None
    depth_noise: float = 0.0


def split_contour(contour: np.ndarray, eps: float) -> np.ndarray:
    """The paper's recursive split of one contour into straight pieces.

    Args:
        contour: (K, 2) ordered pixel points.
        eps: split threshold [px].

    Returns:
        (S, 4) segments.
    """
    import cv2

    poly = cv2.approxPolyDP(contour.reshape(-1, 1, 2).astype(np.int32), eps, False).reshape(-1, 2)
    if len(poly) < 2:
        return np.zeros((0, 4))
    return np.concatenate([poly[:-1], poly[1:]], axis=1).astype(np.float64)


def split_contour_reference(points: np.ndarray, eps: float) -> list[tuple[int, int]]:
    """The same split written out: returns (start, end) index pairs of the pieces."""
    out: list[tuple[int, int]] = []

    def rec(i: int, j: int) -> None:
        a, b = points[i].astype(float), points[j].astype(float)
        if j - i < 2:
            out.append((i, j))
            return
        ab = b - a
        n = np.hypot(*ab)
        mid = points[i + 1 : j].astype(float) - a
        d = np.abs(ab[0] * mid[:, 1] - ab[1] * mid[:, 0]) / n if n > 0 else np.hypot(*mid.T)
        k = int(np.argmax(d))
        if d[k] > eps:
            rec(i, i + 1 + k)
            rec(i + 1 + k, j)
        else:
            out.append((i, j))

    rec(0, len(points) - 1)
    return out


def line_segments(edges: np.ndarray, eps: float, min_len: float) -> np.ndarray:
    """Straight segments of a Canny edge map: (L, 4) ``[x1, y1, x2, y2]`` [px]."""
    import cv2

    contours, _ = cv2.findContours(edges, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
    segs = [split_contour(c.reshape(-1, 2), eps) for c in contours if len(c) >= 2]
    if not segs:
        return np.zeros((0, 4))
    s = np.concatenate(segs, axis=0)
    length = np.hypot(s[:, 2] - s[:, 0], s[:, 3] - s[:, 1])
    s = s[length >= min_len]
    # contours of 1-px wide edges run both ways: keep one of each pair
    key = np.round(np.where((s[:, :1] <= s[:, 2:3]), s, s[:, [2, 3, 0, 1]]) / 2.0)
    _, idx = np.unique(key, axis=0, return_index=True)
    return s[np.sort(idx)]


def _stereo_points(
    frame: Frame, gray: np.ndarray, params: FeatureParams
) -> tuple[np.ndarray, np.ndarray]:
    import cv2

    rig = frame.stereo
    assert rig is not None and frame.right_bgr is not None
    right = cv2.cvtColor(frame.right_bgr, cv2.COLOR_BGR2GRAY)
    lr, rr = rig.rectify(gray, right)
    corners = cv2.goodFeaturesToTrack(
        lr, params.max_corners, params.corner_quality, params.corner_distance, blockSize=5
    )
    if corners is None:
        return np.zeros((0, 3)), np.zeros((0, 2))
    corners = corners.reshape(-1, 2).astype(np.float64)
    disp, _ = match_points(lr, rr, corners, params.stereo)
    ok = np.isfinite(disp) & (disp > 0)
    c, d = corners[ok], disp[ok]
    P = rig.left.P
    z = P[0, 0] * rig.baseline / d
    x = (c[:, 0] - P[0, 2]) * z / P[0, 0]
    y = (c[:, 1] - P[1, 2]) * z / P[1, 1]
    pts_rect = np.stack([x, y, z], axis=1)
    pts = pts_rect @ rig.left.R  # rectified -> raw left camera frame (R^T applied on the right)
    uv, _, _ = frame.camera.project(pts)
    return pts, uv


def voxel_downsample(points: np.ndarray, size: float) -> np.ndarray:
    """Indices of one point per occupied voxel (the first in input order).

    Args:
        points: (P, 3) points [m].
        size: voxel edge [m]; ``<= 0`` keeps every point.

    Returns:
        (K,) int indices into ``points``, ascending.
    """
    if size <= 0 or len(points) == 0:
        return np.arange(len(points))
    keys = np.floor(points / size).astype(np.int64)
    _, first = np.unique(keys, axis=0, return_index=True)
    return np.sort(first)


def voxel_downsample_reference(points: np.ndarray, size: float) -> np.ndarray:
    """The same thinning written as a loop over the points with a set of seen voxels."""
    if size <= 0:
        return np.arange(len(points))
    seen: set[tuple[int, ...]] = set()
    keep = []
    for i, p in enumerate(points):
        key = tuple(int(v) for v in np.floor(p / size))
        if key not in seen:
            seen.add(key)
            keep.append(i)
    return np.asarray(keep, dtype=np.int64)


def dense_depth_points(
    depth: np.ndarray, camera_rays: np.ndarray, stride: int
) -> tuple[np.ndarray, np.ndarray]:
    """Every ``stride``-th pixel of a depth image with a depth, as 3D points.

    Args:
        depth: (H, W) depth along the optical axis [m] (0 = none).
        camera_rays: (H, W, 3) per-pixel ray directions (any length, z > 0), camera frame.
        stride: sampling step [px].

    Returns:
        (P, 3) points in the camera frame [m] and (P, 2) their pixels ``(u, v)``.
    """
    off = stride // 2
    z = depth[off::stride, off::stride].astype(np.float64)
    rays = camera_rays[off::stride, off::stride]
    vs, us = np.nonzero(np.isfinite(z) & (z > 0))
    r = rays[vs, us]
    pts = r * (z[vs, us] / r[:, 2])[:, None]
    uv = np.stack([us * stride + off, vs * stride + off], axis=1).astype(np.float64)
    return pts, uv


def _depth_points(
    frame: Frame, gray: np.ndarray, params: FeatureParams
) -> tuple[np.ndarray, np.ndarray]:
    import cv2

    assert frame.depth is not None
    if params.depth_stride > 0:
        rays = frame.camera.pixel_rays()
        return dense_depth_points(frame.depth, rays, params.depth_stride)
    corners = cv2.goodFeaturesToTrack(
        gray, params.max_corners, params.corner_quality, params.corner_distance, blockSize=5
    )
    if corners is None:
        return np.zeros((0, 3)), np.zeros((0, 2))
    c = corners.reshape(-1, 2).astype(np.float64)
    xi = np.clip(np.rint(c[:, 0]).astype(int), 0, gray.shape[1] - 1)
    yi = np.clip(np.rint(c[:, 1]).astype(int), 0, gray.shape[0] - 1)
    z = frame.depth[yi, xi].astype(np.float64)
    ok = z > 0
    rays = frame.camera.rays_at(c[ok])
    return rays * (z[ok] / rays[:, 2])[:, None], c[ok]


def extract_features(
    frame: Frame, params: FeatureParams | None = None, use_points: bool = True
) -> FrameFeatures:
    """Extract every cue's features from one frame.

    Args:
        frame: the frame (stereo, RGB-D or mono).
        params: settings.
        use_points: compute 3D feature points (needs stereo or depth).

    Returns:
        The features; a mono frame, or ``use_points=False``, has no points.
    """
    import cv2

    params = params or FeatureParams()
    t: dict[str, float] = {}
    t0 = time.perf_counter()
    gray = cv2.cvtColor(frame.bgr, cv2.COLOR_BGR2GRAY)
    points, corners = np.zeros((0, 3)), np.zeros((0, 2))
    noise = 0.0
    stereo = frame.right_bgr is not None and frame.stereo is not None
    depth = frame.depth
    if use_points and stereo and params.stereo_dense and params.depth_stride > 0:
        depth = sgbm_depth(frame, gray, params.dense_stereo)
        assert frame.stereo is not None
        noise = depth_noise_coefficient(
            float(frame.stereo.left.P[0, 0]),
            frame.stereo.baseline,
            params.dense_stereo.disparity_sigma,
        )
        points, corners = dense_depth_points(depth, frame.camera.pixel_rays(), params.depth_stride)
    elif use_points and stereo:
        points, corners = _stereo_points(frame, gray, params)
    elif use_points and frame.depth is not None:
        points, corners = _depth_points(frame, gray, params)
    t["points"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    hsv = cv2.cvtColor(frame.bgr, cv2.COLOR_BGR2HSV)
    t["hsv"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    blurred = cv2.GaussianBlur(gray, (5, 5), 1.0)
    edges = cv2.Canny(blurred, params.canny_low, params.canny_high)
    segments = line_segments(edges, params.split_px, params.min_line_px)
    t["edges"] = time.perf_counter() - t0
    dense = bool(use_points and params.depth_stride > 0)
    dense &= (stereo and params.stereo_dense) or (not stereo and frame.depth is not None)
    return FrameFeatures(
        points,
        corners,
        hsv,
        edges,
        segments,
        t,
        dense=dense,
        depth=depth if dense else None,
        depth_noise=noise if dense else 0.0,
    )
