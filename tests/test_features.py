"""kbtool.vision.features: corners, stereo points, the recursive split and line segments."""

from __future__ import annotations

import numpy as np

from kbtool.sensors.image_sets import open_image_set
from kbtool.vision.features import (
    extract_features,
    line_segments,
    split_contour,
    split_contour_reference,
)

from .conftest import SAMPLE


def test_split_matches_the_written_out_recursion():
    # an L-shaped polyline with noise
    t = np.arange(60)
    pts = np.concatenate(
        [np.stack([t, np.zeros(60)], 1), np.stack([np.full(40, 59), np.arange(1, 41)], 1)]
    )
    pts = pts + np.random.default_rng(0).normal(0, 0.3, pts.shape)
    pts = np.rint(pts).astype(int)
    segs = split_contour(pts, 1.5)
    ref = split_contour_reference(pts, 1.5)
    assert len(segs) == len(ref) == 2
    np.testing.assert_array_equal(segs[:, :2], pts[[i for i, _ in ref]])


def test_line_segments_of_a_rectangle():
    import cv2

    img = np.zeros((200, 300), np.uint8)
    cv2.rectangle(img, (50, 40), (250, 160), 255, -1)
    edges = cv2.Canny(img, 50, 150)
    segs = line_segments(edges, 1.5, 20)
    lengths = np.hypot(segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1])
    assert 4 <= len(segs) <= 8
    assert lengths.max() > 180


def test_stereo_points_agree_with_the_depth_image():
    frame = next(iter(open_image_set(SAMPLE)))
    ff = extract_features(frame)
    assert len(ff.points) > 200 and ff.hsv.shape == frame.bgr.shape
    xi = np.rint(ff.corners[:, 0]).astype(int)
    yi = np.rint(ff.corners[:, 1]).astype(int)
    z = frame.depth[yi, xi]
    ok = z > 0
    assert np.median(np.abs(ff.points[ok, 2] - z[ok])) < 0.01
    assert set(ff.timings) == {"points", "hsv", "edges"}


def test_mono_frames_have_no_points():
    frame = next(iter(open_image_set(SAMPLE)))
    frame.right_bgr = None
    frame.depth = None
    assert len(extract_features(frame).points) == 0


def test_voxel_downsample_matches_the_loop():
    from kbtool.vision.features import voxel_downsample, voxel_downsample_reference

    pts = np.random.default_rng(0).uniform(-0.1, 0.1, (500, 3))
    fast = voxel_downsample(pts, 0.02)
    np.testing.assert_array_equal(fast, voxel_downsample_reference(pts, 0.02))
    assert 0 < len(fast) < len(pts)
    assert len(voxel_downsample(pts, 0.0)) == len(pts)


def test_dense_depth_points_lie_on_the_plane_they_sample():
    from kbtool.sensors.camera import PinholeCamera
    from kbtool.vision.features import dense_depth_points

    cam = PinholeCamera(np.array([[100.0, 0, 31.5], [0, 100, 23.5], [0, 0, 1]]), 64, 48)
    depth = np.full((48, 64), 0.8, np.float32)
    depth[:10] = 0  # no depth there
    pts, uv = dense_depth_points(depth, cam.pixel_rays(), 4)
    assert len(pts) == 16 * 10  # rows 2, 6, ... 46 minus the two without depth
    np.testing.assert_allclose(pts[:, 2], 0.8, atol=1e-6)
    np.testing.assert_allclose(pts[:, 0], (uv[:, 0] - 31.5) * 0.8 / 100, atol=1e-6)
