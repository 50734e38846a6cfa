"""kbtool.vision.camera_localization: camera prior, landmark planes, verdict and spread."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.errors import UsageError
from kbtool.geometry.transforms import make_transform, rotation_angle, rpy_to_matrix
from kbtool.knowledge.viewpoints import look_at
from kbtool.sensors.camera import PinholeCamera
from kbtool.sensors.image_sets import Frame
from kbtool.vision.camera_localization import (
    camera_prior,
    camera_spread,
    head_camera,
    landmark_planes,
    landmark_verdict,
    out_of_view,
)
from kbtool.vision.pose_information import Observability
from kbtool.vision.recognition_types import Localization, ObjectResult
from kbtool.vision.self_localization import Correction
from tests.test_self_localization import _kb
from tests.test_self_localization import _plane_ctx as _ctx

CAM = PinholeCamera(np.array([[300.0, 0, 159.5], [0, 300.0, 119.5], [0, 0, 1]]), 320, 240)


def _frame(T_world_cam: np.ndarray | None) -> Frame:
    return Frame(3, np.zeros((240, 320, 3), np.uint8), CAM, T_world_cam=T_world_cam)


def _object(T_world: np.ndarray, recognized: bool = True, reason: str = "") -> ObjectResult:
    return ObjectResult(
        "block",
        "block",
        None,
        recognized,
        reason,
        T_world,
        T_world,
        np.zeros(6),
        0.5,
        1.0,
        {},
        1,
        0,
    )


def _correction(T_world_cam: np.ndarray, reasons: list[str]) -> Correction:
    z3 = np.zeros(3)
    obs = Observability(np.zeros((6, 6)), np.zeros(6), z3, 0.0, z3, 0.0, reasons)
    return Correction(T_world_cam, np.eye(4), np.zeros(6), obs, 1)


def test_camera_prior_is_the_frames_pose_or_the_world_frame(tmp_path):
    kb = _kb(tmp_path, (0.5, 0.4, 0.4))
    T = look_at(np.array([-0.7, -0.45, 1.05]), np.zeros(3))
    np.testing.assert_array_equal(camera_prior(_frame(T), kb, None, "home"), T)
    np.testing.assert_array_equal(camera_prior(_frame(None), kb, None, None), np.eye(4))
    with pytest.raises(UsageError, match="--robot and --spot go together"):
        camera_prior(_frame(None), kb, None, "home")
    assert head_camera(None) is None


def test_a_fixed_boxs_planes_are_its_six_faces_in_the_world(tmp_path):
    kb = _kb(tmp_path, (0.5, 0.4, 0.4))  # fixed, on the floor at the origin
    planes = landmark_planes(kb)
    faces = sorted((tuple(np.round(p.normal, 6) + 0.0), round(p.offset + 0.0, 6)) for p in planes)
    expected = [
        ((-1.0, 0.0, 0.0), 0.25),
        ((0.0, -1.0, 0.0), 0.2),
        ((0.0, 0.0, -1.0), 0.0),
        ((0.0, 0.0, 1.0), 0.4),
        ((0.0, 1.0, 0.0), 0.2),
        ((1.0, 0.0, 0.0), 0.25),
    ]
    assert faces == expected
    top = next(p for p in planes if p.normal[2] > 0.5)
    assert top.support == pytest.approx(0.5 * 0.4)


def test_out_of_view_behind_outside_tiny_and_in_view():
    T_cam = np.eye(4)  # looking along +z
    ctx = _ctx(T_cam)
    at = lambda xyz: make_transform(np.eye(3), xyz)  # noqa: E731
    assert out_of_view(ctx, at([0.0, 0.0, 1.0]), 0.1) is None
    assert "behind the camera" in out_of_view(ctx, at([0.0, 0.0, -1.0]), 0.1)
    assert "outside the image" in out_of_view(ctx, at([5.0, 0.0, 1.0]), 0.1)
    assert "under 2 px" in out_of_view(ctx, at([0.0, 0.0, 5000.0]), 0.1)
    assert out_of_view(ctx, at([0.3, 0.0, 0.05]), 0.1) is None  # beside: the images tell


def test_the_landmark_verdict_keeps_confidence_only_when_seen_and_observed():
    T_world_cam = look_at(np.array([-1.0, 0.0, 1.0]), np.zeros(3))
    known = make_transform(rpy_to_matrix([0.0, 0.0, 0.3]), [0.0, 0.0, 0.2])
    moved = make_transform(np.eye(3), [0.01, 0.0, 0.0]) @ T_world_cam
    ok = landmark_verdict(_object(known), _correction(moved, []), _ctx(T_world_cam), 0.3)
    assert ok.recognized and ok.reason == ""
    np.testing.assert_allclose(ok.T_cam_object, np.linalg.inv(moved) @ known, atol=1e-12)
    slide = landmark_verdict(
        _object(known, True, "spread"), _correction(moved, ["a slide"]), _ctx(T_world_cam), 0.3
    )
    assert not slide.recognized and slide.reason == "spread; a slide"
    away = look_at(np.array([-1.0, 0.0, 1.0]), np.array([-3.0, 0.0, 1.0]))  # facing away
    unseen = landmark_verdict(_object(known), _correction(away, ["a slide"]), _ctx(away), 0.3)
    assert not unseen.recognized and "not in view" in unseen.reason


def test_camera_spread_is_zero_when_confident_else_the_largest_std():
    std = np.array([0.01, 0.04, 0.02, 0.003, 0.001, 0.002])
    assert camera_spread(Localization("block", True, np.eye(4), std=std)) == (0.0, 0.0)
    assert camera_spread(Localization("block", False, np.eye(4), std=std)) == (0.04, 0.003)


def _planes(normals: list[list[float]]):
    from kbtool.vision.depth_planes import PlaneCorrection

    return PlaneCorrection(np.eye(4), [], np.array(normals, dtype=float))


def _observed_correction(T_world_cam: np.ndarray) -> Correction:
    z3 = np.zeros(3)
    std = np.full(6, 0.004)
    obs = Observability(np.zeros((6, 6)), std, z3, 0.0, z3, 0.0, [])
    return Correction(T_world_cam, np.eye(4), np.zeros(6), obs, 1)


def test_the_camera_is_held_to_the_planes_along_their_normals():
    from kbtool.vision.camera_localization import plane_check

    T_planes = look_at(np.array([-0.6, 0.1, 1.4]), np.array([0.3, 0.1, 0.9]))
    # the refinement slid 5 mm along the counter's front (y, free) and 8 mm up (the top's normal)
    T_edges = make_transform(np.eye(3), [0.0, 0.005, 0.008]) @ T_planes
    out = plane_check(_observed_correction(T_edges), T_planes, _planes([[0, 0, 1]]), (0.02, 0.05))
    np.testing.assert_allclose(out.T_world_cam[:3, 3], T_planes[:3, 3] + [0, 0.005, 0], atol=1e-12)
    np.testing.assert_allclose(out.T_world_cam[:3, :3], T_edges[:3, :3], atol=1e-12)
    assert out.observability.reasons == [] and out.observability.std[0] == 0.004
    # no plane matched: the correction itself
    same = _observed_correction(T_edges)
    assert plane_check(same, T_planes, _planes(np.zeros((0, 3)).tolist()), (0.02, 0.05)) is same


def test_edges_that_disagree_with_the_planes_leave_the_camera_halfway_not_confident():
    """Two tight answers 7 cm apart: at most one fits, so halfway, with half the gap as spread."""
    from kbtool.vision.camera_localization import plane_check

    T_planes = look_at(np.array([-0.6, 0.1, 1.4]), np.array([0.3, 0.1, 0.9]))
    turn = make_transform(rpy_to_matrix([0.0, 0.0, 0.08]), np.zeros(3))
    T_edges = make_transform(np.eye(3), [0.07, 0.0, 0.0]) @ T_planes
    T_edges[:3, :3] = turn[:3, :3] @ T_edges[:3, :3]  # and 4.6 deg of yaw
    planes = _planes([[0, 0, 1], [-1, 0, 0]])  # the top and the front: two families
    out = plane_check(_observed_correction(T_edges), T_planes, planes, (0.02, 0.05))
    # x (the front's normal, 7 cm apart): halfway; z (the top's, agreeing): the planes'
    np.testing.assert_allclose(out.T_world_cam[:3, 3], T_planes[:3, 3] + [0.035, 0, 0], atol=1e-12)
    half = rpy_to_matrix([0.0, 0.0, 0.04]) @ T_planes[:3, :3]  # the halfway yaw
    np.testing.assert_allclose(out.T_world_cam[:3, :3], half, atol=1e-12)
    reasons = out.observability.reasons
    assert len(reasons) == 2
    assert reasons[0].startswith("the edges put the camera 7.0 cm from where the depth's planes")
    assert "along [1.0, 0.0, 0.0]" in reasons[0] and "halfway" in reasons[0]
    assert reasons[1].startswith("the edges turn the camera 4.6 deg")
    np.testing.assert_allclose(out.observability.std[:3], 0.035)
    np.testing.assert_allclose(out.observability.std[3:], 0.04, atol=1e-12)


def test_halfway_is_never_farther_than_half_the_gap_from_either_answer():
    """Whichever of the planes' and the edges' camera is right, halfway is half the gap off."""
    from kbtool.vision.camera_localization import plane_check

    rng = np.random.default_rng(3)
    T_planes = look_at(np.array([-0.6, 0.1, 1.4]), np.array([0.3, 0.1, 0.9]))
    planes = _planes([[0, 0, 1], [-1, 0, 0]])
    for _ in range(20):
        d = rng.uniform(-0.1, 0.1, 3)
        T_edges = make_transform(rpy_to_matrix(rng.uniform(-0.1, 0.1, 3)), d) @ T_planes
        out = plane_check(_observed_correction(T_edges), T_planes, planes, (0.02, 0.05))
        p = out.T_world_cam[:3, 3]
        gap = np.abs(T_edges[:3, 3] - T_planes[:3, 3])[[0, 2]]  # the fixed directions
        for ref in (T_planes, T_edges):
            off = np.abs(p - ref[:3, 3])[[0, 2]]
            assert np.all((off <= 0.5 * gap + 1e-12) | (gap <= 0.02))
        assert abs(p[1] - T_edges[1, 3]) < 1e-12  # y: no plane fixes it, the refinement's
        dr = rotation_angle(T_edges[:3, :3].T @ T_planes[:3, :3])
        for ref in (T_planes, T_edges):
            turn = rotation_angle(out.T_world_cam[:3, :3].T @ ref[:3, :3])
            assert turn <= 0.5 * dr + 1e-9 or dr <= 0.05


def test_objects_are_searched_from_the_planes_camera_moved_only_along_what_they_fix():
    from kbtool.vision.camera_localization import objects_camera, plane_check

    T_planes = look_at(np.array([-0.6, 0.1, 1.4]), np.array([0.3, 0.1, 0.9]))
    T_edges = make_transform(np.eye(3), [0.07, 0.04, 0.0]) @ T_planes
    T_edges[:3, :3] = rpy_to_matrix([0.0, 0.0, 0.02]) @ T_edges[:3, :3]  # turned about its centre
    # one plane family (the front, x): the halfway x; y (a slide) and the turn: the planes'
    front = _planes([[-1, 0, 0]])
    held = plane_check(_observed_correction(T_edges), T_planes, front, (0.02, 0.05))
    T = objects_camera(held.T_world_cam, T_planes, front)
    np.testing.assert_allclose(T[:3, 3], T_planes[:3, 3] + [0.035, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(T[:3, :3], T_planes[:3, :3], atol=1e-12)
    # two families: the rotation the check kept too (here the planes', within 3 deg)
    both = _planes([[0, 0, 1], [-1, 0, 0]])
    held = plane_check(_observed_correction(T_edges), T_planes, both, (0.02, 0.05))
    T = objects_camera(held.T_world_cam, T_planes, both)
    np.testing.assert_allclose(T[:3, :3], held.T_world_cam[:3, :3], atol=1e-12)
    np.testing.assert_allclose(T[1, 3], T_planes[1, 3], atol=1e-12)
    # no plane: the planes' (the prior's) camera itself
    none = _planes(np.zeros((0, 3)).tolist())
    np.testing.assert_allclose(objects_camera(T_edges, T_planes, none), T_planes)


def test_planes_that_give_an_interval_keep_its_middle_or_the_middle_of_all_answers():
    from kbtool.vision.camera_localization import plane_check

    T_planes = look_at(np.array([-0.6, 0.1, 1.4]), np.array([0.3, 0.1, 0.9]))
    both = _planes([[0, 0, 1], [-1, 0, 0]])
    both.reach = [(np.array([-1.0, 0.0, 0.0]), 0.07)]  # the top reaches 7 cm past the front
    # the edges inside the planes' interval (3 cm forward): the interval's middle
    T_in = make_transform(np.eye(3), [0.03, 0.0, 0.0]) @ T_planes
    out = plane_check(_observed_correction(T_in), T_planes, both, (0.02, 0.05))
    np.testing.assert_allclose(out.T_world_cam[:3, 3], T_planes[:3, 3], atol=1e-12)
    reasons = out.observability.reasons
    assert (
        len(reasons) == 1
        and "reaches 7.0 cm past another's plane along [1.0, 0.0, 0.0]" in (reasons[0])
    )
    np.testing.assert_allclose(out.observability.std[:3], 0.035)
    # the edges 9.5 cm back, outside it: the middle of [-9.5, +3.5] cm, with its half width
    T_out = make_transform(np.eye(3), [-0.095, 0.0, 0.0]) @ T_planes
    out = plane_check(_observed_correction(T_out), T_planes, both, (0.02, 0.05))
    np.testing.assert_allclose(out.T_world_cam[:3, 3], T_planes[:3, 3] + [-0.03, 0, 0], atol=1e-12)
    assert len(out.observability.reasons) == 2
    np.testing.assert_allclose(out.observability.std[:3], 0.065)
