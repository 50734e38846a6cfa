"""kbtool.vision.particle_filter: resampling, state spaces and convergence."""

from __future__ import annotations

import numpy as np

from kbtool.geometry.transforms import make_transform, quat_to_matrix, rpy_to_matrix
from kbtool.vision.particle_filter import (
    FilterSettings,
    StateSpace,
    diffuse,
    effective_sample_size,
    init_gaussian,
    init_uniform,
    run_filter,
    systematic_resample,
)


def test_systematic_resampling_is_proportional():
    rng = np.random.default_rng(0)
    w = np.array([0.5, 0.25, 0.25, 0.0])
    idx = systematic_resample(w, rng)
    assert np.bincount(idx, minlength=4).tolist() == [2, 1, 1, 0]
    assert abs(effective_sample_size(np.full(10, 0.1)) - 10) < 1e-9


def test_xy_state_keeps_height_and_rotation():
    rng = np.random.default_rng(1)
    plane = make_transform(None, [1.0, 0.5, 0.9])
    T0 = make_transform(rpy_to_matrix([0, 0, 0.3]), [1.0, 0.5, 0.9])
    p = init_uniform(T0, StateSpace("xy", plane), np.array([0.5, 1.0]), 500, rng)
    diffuse(p, StateSpace("xy", plane), 0.05, 0.1, rng)
    assert np.allclose(p.positions[:, 2], 0.9)
    assert np.allclose(quat_to_matrix(p.quats), T0[:3, :3])
    assert np.all(np.abs(p.positions[:, 0] - 1.0) < 0.25 + 5 * 0.05)


def test_xy_yaw_turns_about_the_plane_normal():
    rng = np.random.default_rng(2)
    space = StateSpace("xy_yaw", np.eye(4))
    p = init_gaussian(np.eye(4), space, 200, 0.01, 0.5, rng)
    R = quat_to_matrix(p.quats)
    np.testing.assert_allclose(R[:, :, 2], np.tile([0, 0, 1.0], (200, 1)), atol=1e-12)


def test_converges_on_a_toy_likelihood():
    rng = np.random.default_rng(3)
    target = np.array([0.12, -0.07, 0.0])
    space = StateSpace("xy", np.eye(4))
    p = init_uniform(np.eye(4), space, np.array([0.6, 0.6]), 800, rng)

    def loglik(T):
        d = np.linalg.norm(T[:, :3, 3] - target, axis=1)
        return -(d**2) / (2 * 0.01**2)

    p, est = run_filter(
        p, space, loglik, FilterSettings(iterations=20, pos_sigma=0.03, max_std_position=0.005), rng
    )
    assert np.linalg.norm(est.T_world_object[:3, 3] - target) < 0.005
    assert np.all(est.std <= 0.01) and est.iterations <= 20


def test_6dof_rotation_estimate():
    rng = np.random.default_rng(4)
    R_true = rpy_to_matrix([0.4, -0.3, 1.2])
    space = StateSpace("6dof")
    p = init_gaussian(
        make_transform(rpy_to_matrix([0.2, -0.1, 1.0]), [0, 0, 0]), space, 1500, 0.005, 0.3, rng
    )

    def loglik(T):
        c = (np.trace(np.einsum("ji,njk->nik", R_true, T[:, :3, :3]), axis1=1, axis2=2) - 1) / 2
        ang = np.arccos(np.clip(c, -1, 1))
        return -(ang**2) / (2 * 0.03**2) - np.sum(T[:, :3, 3] ** 2, axis=1) / (2 * 0.01**2)

    p, est = run_filter(
        p,
        space,
        loglik,
        FilterSettings(iterations=25, pos_sigma=0.005, rot_sigma=0.15, max_std_rotation=0.03),
        rng,
    )
    c = (np.trace(R_true.T @ est.T_world_object[:3, :3]) - 1) / 2
    assert np.degrees(np.arccos(np.clip(c, -1, 1))) < 4
