"""kbtool.sensors.camera: vectorised projection checked against cv2.projectPoints."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.geometry.transforms import make_transform, rpy_to_matrix
from kbtool.sensors.camera import PinholeCamera, project_points_reference

K = np.array([[600.0, 0, 320], [0, 610, 240], [0, 0, 1]])
MODELS = [
    ("plumb_bob", np.zeros(5)),
    ("plumb_bob", np.array([0.1, -0.05, 0.001, 0.002, 0.01])),
    ("rational_polynomial", np.array([0.1, -0.05, 0.001, 0.002, 0.01, 0.02, 0.001, 0.003])),
    ("equidistant", np.array([0.05, -0.01, 0.002, 0.0001])),
]


@pytest.mark.parametrize(("model", "D"), MODELS)
def test_vectorised_projection_matches_opencv(model, D):
    rng = np.random.default_rng(0)
    cam = PinholeCamera(K, 640, 480, D, model)
    T = make_transform(
        rpy_to_matrix(rng.uniform(-0.2, 0.2, (7, 3))), rng.uniform(-0.1, 0.1, (7, 3))
    )
    P = rng.uniform([-0.5, -0.4, 1.0], [0.5, 0.4, 3.0], (50, 3))
    uv, depth, vis = cam.project_from(T, P)
    assert uv.shape == (7, 50, 2) and depth.shape == (7, 50) and vis.shape == (7, 50)
    np.testing.assert_allclose(uv, project_points_reference(cam, T, P), atol=1e-9)


@pytest.mark.parametrize(("model", "D"), MODELS)
def test_pixel_rays_invert_projection(model, D):
    cam = PinholeCamera(K, 640, 480, D, model)
    rays = cam.pixel_rays()
    assert rays.shape == (480, 640, 3) and not rays.flags.writeable
    pts = rays[::37, ::41].reshape(-1, 3) * 2.5
    uv, _, vis = cam.project(pts)
    v, u = np.meshgrid(np.arange(0, 480, 37), np.arange(0, 640, 41), indexing="ij")
    np.testing.assert_allclose(uv, np.stack([u, v], -1).reshape(-1, 2), atol=1e-6)
    assert vis.all()


def test_visibility_mask():
    cam = PinholeCamera(K, 640, 480)
    pts = np.array([[0, 0, 1.0], [0, 0, -1.0], [10, 0, 1.0], [0, 0, 0.0]])
    _, depth, vis = cam.project(pts)
    assert vis.tolist() == [True, False, False, False]
    np.testing.assert_allclose(depth, [1, -1, 1, 0])


def test_backproject_round_trip():
    cam = PinholeCamera(K, 640, 480)
    pts = np.array([[0.1, -0.2, 1.5], [-0.3, 0.1, 0.7]])
    uv, z, _ = cam.project(pts)
    np.testing.assert_allclose(cam.backproject(uv, z), pts, atol=1e-12)
