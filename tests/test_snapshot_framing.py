"""kbtool.reports.snapshots: close-ups framed on the hands and objects, beside the wide view."""

from __future__ import annotations

import numpy as np

from kbtool.reports.snapshots import framing_camera, snapshot_camera


def _pixels(camera, T_world_cam, points):
    T = np.linalg.inv(T_world_cam)
    p = points @ T[:3, :3].T + T[:3, 3]
    assert (p[:, 2] > 0).all()
    return (p[:, :2] / p[:, 2:]) * camera.K[0, 0] + camera.K[:2, 2]


def test_the_close_up_keeps_the_hands_and_objects_in_view_and_large():
    q = np.zeros(40)
    q[:3] = [0.4, 0.8, 0.9]
    q[6] = 1.0  # base facing +x
    # a bottle over a cup in front of the robot, and the two hands
    points = np.array([[0.9, 0.72, 0.95], [0.92, 0.9, 1.05], [0.85, 0.7, 1.0], [0.88, 0.95, 1.1]])
    cam, T = framing_camera(points, q)
    uv = _pixels(cam, T, points)
    assert (uv[:, 0] > 0).all() and (uv[:, 0] < cam.width).all()
    assert (uv[:, 1] > 0).all() and (uv[:, 1] < cam.height).all()
    spread = np.ptp(uv, axis=0).max()
    wide_cam, wide_T = snapshot_camera(None, q)
    wide = np.ptp(_pixels(wide_cam, wide_T, points), axis=0).max()
    assert spread > 0.3 * min(cam.width, cam.height)  # not ~20 px objects
    assert spread > 2.5 * wide  # much closer than the wide view
