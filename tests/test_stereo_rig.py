"""kbtool.sensors.stereo_rig: baselines from P, rectification, disparity to depth."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.errors import KnowledgeError
from kbtool.sensors.calibration import CameraCalibration, read_calibration
from kbtool.sensors.stereo_rig import StereoRig

from .conftest import ROBOTS


def rig():
    cams = ROBOTS / "kbhumanoid" / "cameras"
    return StereoRig(read_calibration(cams / "left.yaml"), read_calibration(cams / "right.yaml"))


def test_bundled_rig():
    r = rig()
    assert r.baseline == pytest.approx(0.07)
    assert r.is_identity
    a = np.zeros((480, 640, 3), np.uint8)
    assert r.rectify(a, a)[0] is a
    np.testing.assert_allclose(r.depth_from_disparity(np.array([63.0])), [450 * 0.07 / 63])


def test_rectification_with_distortion_and_rotation():
    import cv2

    K = np.array([[500.0, 0, 320], [0, 500, 240], [0, 0, 1]])
    D = np.array([0.05, -0.02, 0, 0, 0])
    R1, R2, P1, P2, *_ = cv2.stereoRectify(
        K,
        D,
        K,
        D,
        (640, 480),
        cv2.Rodrigues(np.array([0.0, 0.02, 0.0]))[0],
        np.array([[-0.1], [0.0], [0.0]]),
    )
    left = CameraCalibration("l", 640, 480, K, D, R1, P1)
    right = CameraCalibration("r", 640, 480, K, D, R2, P2)
    r = StereoRig(left, right)
    assert r.baseline == pytest.approx(0.1, rel=1e-6)
    assert not r.is_identity
    img = (np.random.default_rng(0).random((480, 640)) * 255).astype(np.uint8)
    lr, rr = r.rectify(img, img)
    assert lr.shape == img.shape and not np.array_equal(lr, img)


def test_bad_rigs():
    cams = ROBOTS / "kbhumanoid" / "cameras"
    left = read_calibration(cams / "left.yaml")
    with pytest.raises(KnowledgeError, match="baseline"):
        StereoRig(left, left)
    small = CameraCalibration("r", 320, 240, left.K, left.D, left.R, left.P)
    with pytest.raises(KnowledgeError, match="image sizes"):
        StereoRig(left, small)
