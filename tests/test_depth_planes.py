"""kbtool.vision.depth_planes: planes found in points, matched to a model, a camera correction."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from kbtool.geometry.transforms import make_transform, rotation_angle, rpy_to_matrix
from kbtool.vision.depth_planes import (
    Plane,
    fit_planes,
    match_planes,
    model_planes,
    plane_correction,
    plane_inlier_counts,
    plane_inlier_counts_reference,
)

TOP = 0.75
EYE = np.array([-0.8, 0.1, 1.3])


def _table_scene(rng: np.random.Generator, n: int = 4000) -> np.ndarray:
    """Points on a table top (z = TOP), a floor (z = 0) and a wall (x = 1.1), with clutter."""
    top = np.column_stack([rng.uniform(-0.5, 0.5, n), rng.uniform(-0.35, 0.35, n), np.full(n, TOP)])
    floor = np.column_stack(
        [rng.uniform(-1.5, -0.6, n // 3), rng.uniform(-1, 1, n // 3), np.zeros(n // 3)]
    )
    wall = np.column_stack(
        [np.full(n // 4, 1.1), rng.uniform(-1, 1, n // 4), rng.uniform(0.8, 2.0, n // 4)]
    )
    clutter = rng.uniform([-0.3, -0.3, TOP], [0.3, 0.3, TOP + 0.2], (n // 5, 3))
    pts = np.concatenate([top, floor, wall, clutter])
    return pts + rng.normal(0, 0.002, pts.shape)


def test_inlier_counts_match_the_plain_loop():
    rng = np.random.default_rng(3)
    pts = rng.normal(size=(200, 3))
    n = rng.normal(size=(7, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    d = rng.normal(size=7) * 0.3
    np.testing.assert_array_equal(
        plane_inlier_counts(pts, n, d, 0.2), plane_inlier_counts_reference(pts, n, d, 0.2)
    )


def test_the_table_top_is_the_largest_plane_and_faces_the_camera():
    rng = np.random.default_rng(1)
    planes = fit_planes(_table_scene(rng), np.random.default_rng(0), eye=EYE)
    assert len(planes) >= 2
    top = planes[0]
    assert rotation_angle_between(top.normal, np.array([0, 0, 1.0])) < np.radians(0.5)
    assert abs(top.offset - TOP) < 0.003
    # the floor and the wall are found too, each facing the camera
    normals = np.array([p.normal for p in planes])
    assert np.all(normals @ EYE - np.array([p.offset for p in planes]) > 0)


def rotation_angle_between(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.arccos(np.clip(a @ b, -1, 1)))


def test_too_few_points_give_no_plane():
    rng = np.random.default_rng(2)
    assert fit_planes(rng.normal(size=(100, 3)), rng) == []
    assert fit_planes(rng.uniform(-1, 1, (3000, 3)), rng) == []  # a cloud, not a plane


def test_model_planes_of_a_box_are_its_six_faces_in_the_world():
    box = trimesh.creation.box((1.0, 0.7, 0.75))
    T = make_transform(np.eye(3), [0.0, 0.0, 0.375])
    planes = model_planes(box, T)
    assert len(planes) == 6
    top = [p for p in planes if p.normal[2] > 0.99]
    assert len(top) == 1 and abs(top[0].offset - TOP) < 1e-9
    assert abs(top[0].support - 0.7) < 1e-9  # area [m^2]


def _moved(D: np.ndarray, pts: np.ndarray) -> np.ndarray:
    return pts @ D[:3, :3].T + D[:3, 3]


def test_a_wrong_camera_is_corrected_in_height_roll_and_pitch_only():
    rng = np.random.default_rng(4)
    true_pts = _table_scene(rng)
    # the camera prior is off: what it measures lands at E^-1 p in the world
    E = make_transform(rpy_to_matrix([0.03, -0.04, 0.05]), [0.03, -0.02, 0.04])
    E[:3, 3] += EYE - E[:3, :3] @ EYE  # turned about the camera centre, then moved
    seen = _moved(np.linalg.inv(E), true_pts)
    eye_prior = _moved(np.linalg.inv(E), EYE[None])[0]
    box = trimesh.creation.box((1.0, 0.7, 0.75))
    model = model_planes(box, make_transform(np.eye(3), [0.0, 0.0, 0.375]))
    measured = fit_planes(seen, np.random.default_rng(0), eye=eye_prior)
    pairs = match_planes(measured, model, eye_prior, (0.05, 0.05))
    assert len(pairs) == 1 and pairs[0][1].normal[2] > 0.99  # the top; not floor or wall
    corr = plane_correction(pairs, eye_prior)
    fixed = _moved(corr.D, seen)
    on_top = np.abs(true_pts[:, 2] - TOP) < 0.006  # the top's points (noise 2 mm)
    # the top is back at its height and level (it was 4 cm and 3 degrees off)
    assert abs(np.median(fixed[on_top, 2]) - TOP) < 0.002
    n = np.linalg.svd(fixed[on_top] - fixed[on_top].mean(0))[2][2]
    assert rotation_angle_between(n * np.sign(n[2]), np.array([0, 0, 1.0])) < 0.005
    # and nothing else moved: the camera's yaw and its slide in the plane stay the prior's
    yaw_prior = np.arctan2(E[1, 0], E[0, 0])
    R = corr.D[:3, :3]
    assert abs(np.arctan2(R[1, 0], R[0, 0])) < 0.1 * abs(yaw_prior) + 0.005
    assert np.linalg.norm(corr.D[:2, 3] - (eye_prior - R @ eye_prior)[:2]) < 1e-9


def test_two_plane_families_fix_the_rotation_and_no_match_changes_nothing():
    eye = np.array([0.0, 0.0, 1.0])
    R = rpy_to_matrix([0.02, 0.01, 0.03])
    top, side = Plane(np.array([0, 0, 1.0]), 0.5, 1000), Plane(np.array([-1.0, 0, 0]), -0.4, 900)
    # measured planes: the model planes seen by a camera turned by R about its centre
    measured = [
        Plane(
            R.T @ p.normal,
            float(R.T @ p.normal @ eye) - (float(p.normal @ eye) - p.offset),
            p.support,
        )
        for p in (top, side)
    ]
    corr = plane_correction(list(zip(measured, [top, side], strict=True)), eye)
    assert rotation_angle(corr.D[:3, :3].T @ R) < 1e-9
    assert np.allclose(plane_correction([], eye).D, np.eye(4))
    assert match_planes(measured, [Plane(np.array([0, 0, 1.0]), 0.0, 1.0)], eye, (0.05, 0.05)) == []


def _counter_planes(overhang: float, recess: float, clutter: int = 0):
    """Measured top and front planes of a counter (front face x = -0.25 modelled), matched."""
    from kbtool.vision.depth_planes import EXTENT_POINTS

    rng = np.random.default_rng(8)
    n = 3000
    top = np.column_stack(
        [rng.uniform(-0.25 - overhang, 0.25, n), rng.uniform(-0.5, 0.5, n), np.full(n, 0.9)]
    )
    front = np.column_stack(
        [np.full(n, -0.25 + recess), rng.uniform(-0.47, 0.47, n), rng.uniform(0.1, 0.87, n)]
    )
    # a slice of an object standing on the top, in the front's plane
    junk = np.column_stack(
        [
            np.full(clutter, -0.25 + recess),
            rng.uniform(-0.1, 0.1, clutter),
            rng.uniform(0.9, 1.0, clutter),
        ]
    )
    front = np.concatenate([front, junk])
    eye = np.array([-0.8, 0.0, 1.35])
    measured = [
        Plane(np.array([0, 0, 1.0]), 0.9, n, top.mean(0)[None], top[:: n // EXTENT_POINTS + 1]),
        Plane(np.array([-1.0, 0, 0]), 0.25 - recess, len(front), front.mean(0)[None], front),
    ]
    model = model_planes(
        trimesh.creation.box((0.5, 1.0, 0.9)), make_transform(np.eye(3), [0, 0, 0.45])
    )
    pairs = match_planes(measured, model, eye, (0.05, 0.05))
    assert len(pairs) == 2
    return pairs, eye


def _plane_reach_reference(pairs):
    """One pair and one point at a time: the share past, and the quantile by sorting."""
    from kbtool.vision.depth_planes import REACH_QUANTILE, REACH_SHARE, REACH_TOLERANCE

    gaps = {}
    for i, (mi, qi) in enumerate(pairs):
        for j, (mj, qj) in enumerate(pairs):
            if i == j or abs(float(qi.normal @ qj.normal)) > 0.5 or len(mi.inliers) == 0:
                continue
            if any(float(c @ qj.normal) - qj.offset > 1e-6 for c in qi.points):
                continue
            past = sorted(float(p @ mj.normal) - mj.offset for p in mi.inliers)
            if sum(d > REACH_TOLERANCE for d in past) >= REACH_SHARE * len(past):
                gaps[j] = max(gaps.get(j, 0.0), float(np.quantile(past, REACH_QUANTILE)))
    return gaps


def test_a_top_reaching_past_a_recessed_front_is_found_and_laid_halfway():
    from kbtool.vision.depth_planes import plane_reach

    pairs, eye = _counter_planes(overhang=0.04, recess=0.03)
    gaps = plane_reach(pairs)
    front = next(j for j, (_, q) in enumerate(pairs) if q.normal[0] < -0.9)
    # the reach is a high quantile of the top's points past the front: a little under
    # the 7 cm (overhang 4 cm + recess 3 cm), never over
    assert list(gaps) == [front] and 0.062 < gaps[front] <= 0.0705
    assert gaps == pytest.approx(_plane_reach_reference(pairs))
    corr = plane_correction(pairs, eye)
    # the front plane (3 cm behind the model's) is laid out by half the 7 cm reach: the
    # points move 0.2 cm along x (without the reach: 3 cm, the recess's pull)
    assert abs(corr.D[0, 3] - (0.5 * gaps[front] - 0.03)) < 1e-9 and abs(corr.D[2, 3]) < 1e-9
    assert abs(corr.D[0, 3]) < 0.0025
    assert len(corr.reach) == 1 and corr.reach[0][0][0] < -0.9


def test_a_flush_front_or_clutter_on_the_top_reaches_past_nothing():
    from kbtool.vision.depth_planes import plane_reach

    for pairs in (_counter_planes(0.0, 0.0)[0], _counter_planes(0.0, 0.0, clutter=120)[0]):
        assert plane_reach(pairs) == {} == _plane_reach_reference(pairs)
        assert plane_correction(pairs, np.array([-0.8, 0.0, 1.35])).reach == []
