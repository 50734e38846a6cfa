"""Tests for kbtool.vision.frame_doubts: the camera's spread and a lost track."""

import numpy as np


def test_tracking_is_lost_when_the_fresh_search_lies_elsewhere():
    from kbtool.geometry.transforms import axis_rotation, make_transform
    from kbtool.knowledge.schema.visual import Symmetry
    from kbtool.vision.frame_doubts import tracking_lost

    T = make_transform(np.eye(3), [0.9, 0.7, 0.9])
    near = make_transform(np.eye(3), [0.905, 0.7, 0.9])
    far = make_transform(np.eye(3), [0.9, 0.55, 0.9])
    turned = make_transform(axis_rotation([0, 0, 1], 1.0), [0.9, 0.7, 0.9])
    assert tracking_lost(T, near, "xy_yaw", None, 0.03, 0.3) is None
    assert "15.0 cm" in tracking_lost(T, far, "xy", None, 0.03, 0.3)
    assert "57 deg" in tracking_lost(T, turned, "xy_yaw", None, 0.03, 0.3)
    assert tracking_lost(T, turned, "xy", None, 0.03, 0.3) is None  # xy: no rotation state
    # a turn about a continuous symmetry axis is no turn at all
    assert tracking_lost(T, turned, "6dof", Symmetry(type="continuous"), 0.03, 0.3) is None


def test_the_cameras_spread_adds_to_the_objects_at_its_distance():
    from kbtool.vision.frame_doubts import camera_doubt

    assert camera_doubt(0.005, (0.0, 0.0), 0.8, 0.015) is None
    # 1 cm of camera position and 10 mrad at 0.8 m: 1.28 cm, with 5 mm of its own 1.37 cm
    assert camera_doubt(0.005, (0.01, 0.01), 0.8, 0.015) is None
    why = camera_doubt(0.005, (0.03, 0.0), 0.8, 0.015)
    assert why is not None and why.startswith("the camera itself is uncertain by 3.0 cm")
    assert "position std 0.030 m with it > 0.015 m" in why
    # a turn alone, at a distance
    assert "uncertain by 2.4 cm" in camera_doubt(0.0, (0.0, 0.02), 1.2, 0.015)
