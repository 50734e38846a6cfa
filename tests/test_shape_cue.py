"""kbtool.vision.shape_cue: the distance field path against brute force."""

from __future__ import annotations

import numpy as np
import trimesh

from kbtool.geometry.so3 import quat_exp
from kbtool.vision.poses import pose_matrices
from kbtool.vision.shape_cue import (
    DistanceField,
    shape_log_likelihood,
    shape_log_likelihood_reference,
)


def setup():
    mesh = trimesh.creation.cylinder(radius=0.04, height=0.1, sections=48)
    mesh.apply_translation([0, 0, 0.05])
    rng = np.random.default_rng(0)
    cam = np.array([-0.5, 0.0, 0.5])
    pts, _ = trimesh.sample.sample_surface(mesh, 300, seed=1)
    pts = pts[pts[:, 0] < 0] + rng.normal(0, 0.002, (np.sum(pts[:, 0] < 0), 3))
    n = 60
    pos = np.c_[rng.normal(0, 0.02, (n, 2)), np.zeros(n)]
    q = quat_exp(np.c_[np.zeros((n, 2)), rng.uniform(-3, 3, n)])
    return mesh, cam, pts, pose_matrices(pos, q)


def test_field_matches_brute_force():
    mesh, cam, pts, T = setup()
    field = DistanceField.build(mesh, 0.04)
    # the paper's term alone (support 0): distances agree within the field's resolution
    fast, count = shape_log_likelihood(T, pts, cam, field, 0.01, 0.03, support=0.0)
    ref = shape_log_likelihood_reference(T, pts, cam, mesh, 0.01, 0.03, support=0.0)
    assert np.max(np.abs(fast - ref)) < 0.3
    assert np.corrcoef(fast, ref)[0, 1] > 0.99
    assert count.shape == (len(T),)
    # with the support term, a point flipping across the gate moves the score a little
    fast, _ = shape_log_likelihood(T, pts, cam, field, 0.01, 0.03)
    ref = shape_log_likelihood_reference(T, pts, cam, mesh, 0.01, 0.03)
    assert np.median(np.abs(fast - ref)) < 0.1 and np.corrcoef(fast, ref)[0, 1] > 0.99


def test_truth_scores_best():
    mesh, cam, pts, T = setup()
    field = DistanceField.build(mesh, 0.04)
    T[0] = np.eye(4)
    ll, _ = shape_log_likelihood(T, pts, cam, field, 0.01, 0.03)
    assert np.argmax(ll) == 0


def test_field_distances():
    mesh = trimesh.creation.box(extents=[0.2, 0.2, 0.2])
    field = DistanceField.build(mesh, 0.05, step=0.004)
    d, n = field.lookup(np.array([[0.13, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0, 0]]))
    assert abs(d[0] - 0.03) < 0.004 and abs(d[1] - 0.1) < 0.004 and np.isinf(d[2])
    np.testing.assert_allclose(n[0], [1, 0, 0], atol=1e-6)


def test_no_points_scores_the_worst():
    mesh, cam, _, T = setup()
    field = DistanceField.build(mesh, 0.04)
    ll, c = shape_log_likelihood(T, np.zeros((0, 3)), cam, field, 0.01, 0.03)
    assert np.all(ll == -0.03**2 / (2 * 0.01**2)) and np.all(c == 0)
