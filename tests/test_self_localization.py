"""kbtool.vision.self_localization: the camera correction, and a slide flagged not confident."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from kbtool.geometry.transforms import make_transform, rotation_angle, rpy_to_matrix
from kbtool.vision.pose_information import apparent_twist, twist_matrix
from kbtool.vision.self_localization import offset_camera

BOX = """kind: object
name: {name}
description: A fixed box with straight edges, for self-localisation tests.
mobility: fixed
shape:
  type: box
  size: [{sx}, {sy}, {sz}]
  origin: {{xyz: [0.0, 0.0, {hz}]}}
appearance:
  color: [0.62, 0.48, 0.33]
visual:
  shape: {{enabled: true, sigma: 0.01, gate: 0.03}}
  color: {{enabled: false}}
  edges: {{enabled: true, sigma: 6.0, segments: auto, feature_angle: 0.52}}
recognition:
  state: 6dof
  particles: 400
  iterations: 12
  spread: {{position: 0.05, rotation: 0.05}}
  confidence: {{max_std_position: 0.02, max_std_rotation: 0.05}}
"""

ENV = """kind: environment
name: localisation_test
description: One fixed box on the floor.
spots:
  - {{name: home, xy: [-1.0, 0.0], yaw: 0.0}}
instances:
  - name: block
    object: objects/{name}.yaml
    pose: {{xyz: [0.0, 0.0, 0.0]}}
"""


def _kb(tmp_path: Path, size: tuple[float, float, float]):
    from kbtool.knowledge.knowledge_base import load_knowledge

    root = tmp_path / "kb"
    (root / "objects").mkdir(parents=True)
    (root / "objects" / "block.yaml").write_text(
        BOX.format(name="block", sx=size[0], sy=size[1], sz=size[2], hz=size[2] / 2)
    )
    (root / "environment.yaml").write_text(ENV.format(name="block"))
    return load_knowledge(root)


def _frame(kb, eye, target):
    """One RGB-D frame of the knowledge's scene, rendered by kbtool, with its true pose."""
    from kbtool.knowledge.render_scene import build_scene
    from kbtool.knowledge.viewpoints import look_at
    from kbtool.scene.raycast import render_view
    from kbtool.scene.shading import Lighting, Sensor, Texture
    from kbtool.sensors.camera import PinholeCamera
    from kbtool.sensors.image_sets import Frame

    cam = PinholeCamera(np.array([[300.0, 0, 159.5], [0, 300.0, 119.5], [0, 0, 1]]), 320, 240)
    T = look_at(np.asarray(eye), np.asarray(target))
    view = render_view(
        build_scene(kb),
        cam,
        T,
        Lighting(),
        Sensor(depth_noise=0.001),
        Texture(),
        np.random.default_rng(0),
    )
    return Frame(0, view.bgr, cam, depth=view.depth, T_world_cam=T)


def _localize(kb, frame, error, seed=1):
    from kbtool.vision.recognition import RecognitionOptions, Recognizer

    rec = Recognizer(
        kb, RecognitionOptions(objects=[], localize=["block"], seed=seed, camera_prior_error=error)
    )
    r = rec.process(frame)
    return r.localization[0], r.objects[0]


def test_twist_round_trip():
    c = np.array([0.3, -0.2, 1.2])
    T_known = make_transform(rpy_to_matrix([0.1, -0.2, 0.3]), [0.5, 0.1, 0.0])
    D = make_transform(rpy_to_matrix([0.01, 0.02, -0.03]), [0.02, -0.01, 0.03])
    delta = apparent_twist(T_known, D @ T_known, c)
    np.testing.assert_allclose(twist_matrix(delta, c), D, atol=1e-12)


def test_offset_camera_is_re_exported_by_recognition():
    from kbtool.vision import recognition

    assert recognition.offset_camera is offset_camera


@pytest.mark.slow
def test_a_box_in_full_view_localises_the_camera_confidently(tmp_path):
    kb = _kb(tmp_path, (0.5, 0.4, 0.4))
    frame = _frame(kb, [-0.7, -0.45, 1.05], [0.0, 0.0, 0.3])
    error = (0.03, -0.02, 0.02, 0.0, np.radians(1.5), np.radians(-1.5))
    loc, obj = _localize(kb, frame, error)
    assert loc.recognized, obj.reason
    assert loc.error_position is not None and loc.error_rotation is not None
    assert loc.error_position < 0.01 and np.degrees(loc.error_rotation) < 0.5
    assert loc.correction_position > 0.02  # the prior was corrected, not kept
    assert np.all(loc.std < 0.01)


@pytest.mark.slow
def test_a_slide_along_one_long_edge_is_flagged(tmp_path):
    """A 4 m bar seen from 0.7 m at its middle: nothing fixes the camera along the bar."""
    kb = _kb(tmp_path, (0.4, 4.0, 0.4))
    frame = _frame(kb, [-0.7, 0.0, 0.9], [0.0, 0.0, 0.35])
    error = (0.0, 0.04, 0.0, 0.0, 0.0, 0.0)  # 4 cm along the bar
    loc, obj = _localize(kb, frame, error)
    assert not loc.recognized
    assert "slide" in obj.reason and "[0.0, 1.0, 0.0]" in obj.reason.replace("-0.0", "0.0")
    assert loc.std[1] > 0.02  # y: the prior's spread remains
    assert loc.std[0] < 0.01 and loc.std[2] < 0.01  # x and z are measured
    # the objects searched after it start from a prior widened by what the camera keeps
    from kbtool.vision.recognition import RecognitionOptions, Recognizer

    rec = Recognizer(
        kb, RecognitionOptions(objects=[], localize=["block"], seed=1, camera_prior_error=error)
    )
    rec.process(frame)
    assert rec._camera_spread[0] == pytest.approx(float(np.max(loc.std[:3])))
    assert rec._camera_spread[0] > 0.02
    # the camera stays at its prior along the bar instead of wandering off
    T_prior = offset_camera(frame.T_world_cam, error)
    assert abs(loc.T_world_cam[1, 3] - T_prior[1, 3]) < 0.01
    assert np.degrees(rotation_angle(loc.T_world_cam[:3, :3].T @ frame.T_world_cam[:3, :3])) < 1


def _camera(dx: float, dyaw_deg: float) -> np.ndarray:
    return make_transform(rpy_to_matrix([0.0, 0.0, np.radians(dyaw_deg)]), [dx, 0.0, 1.2])


def test_a_distinct_alignment_nearly_as_likely_is_reported():
    from kbtool.vision.self_localization import competing_alignments

    cams = np.array([_camera(0.0, 0.0), _camera(0.07, 2.0)])  # 7 cm and 2 deg apart
    reasons = competing_alignments(np.array([-20.0, -20.6]), cams, 0, 0.1, (0.02, 0.025))
    assert len(reasons) == 1 and "7.0 cm" in reasons[0] and "0.55" in reasons[0]


def test_the_same_answer_twice_or_a_much_worse_one_is_no_competitor():
    from kbtool.vision.self_localization import competing_alignments

    same = np.array([_camera(0.0, 0.0), _camera(0.005, 0.3)])  # within the confident spread
    assert competing_alignments(np.array([-20.0, -20.1]), same, 0, 0.1, (0.02, 0.025)) == []
    far = np.array([_camera(0.0, 0.0), _camera(0.19, 0.7)])  # 19 cm off, 16 log units worse
    assert competing_alignments(np.array([7.0, -9.2]), far, 0, 0.1, (0.02, 0.025)) == []
    # a rotation alone beyond the spread counts; a ratio under the bound does not
    turned = np.array([_camera(0.0, 0.0), _camera(0.0, 3.0)])
    assert competing_alignments(np.array([0.0, np.log(0.2)]), turned, 0, 0.1, (0.02, 0.025))
    assert not competing_alignments(np.array([0.0, np.log(0.09)]), turned, 0, 0.1, (0.02, 0.025))


def test_the_filter_scores_an_even_share_of_the_points():
    from kbtool.vision.self_localization import filter_points

    rng = np.random.default_rng(5)
    pts = rng.normal(size=(15_001, 3))
    few = filter_points(pts, 2000)
    assert 1800 < len(few) <= 2000
    np.testing.assert_array_equal(few, pts[::8])  # every 8th: spread over the image order
    # the shape cue's mean squared distance is estimated alike
    assert np.mean(few[:, 2] ** 2) == pytest.approx(np.mean(pts[:, 2] ** 2), rel=0.1)
    assert len(filter_points(pts[:500], 2000)) == 500  # fewer than the cap: all of them


@pytest.mark.parametrize("km", [1.0, 100.0])
def test_camera_kilometres_from_the_knowledge_is_not_confident_not_an_internal_error(tmp_path, km):
    """A map/UTM-like camera pose: the box is far off; no landmark in view, the frame survives."""
    kb = _kb(tmp_path, (0.5, 0.4, 0.4))
    for eye, target in (
        ([km * 1000, 0.0, 1.0], [km * 1000 + 1.0, 0.0, 0.5]),  # looking away from it
        ([-km * 1000, 0.0, 1.0], [0.0, 0.0, 0.3]),  # looking at it, far under a pixel
    ):
        loc, obj = _localize(kb, _frame(kb, eye, target), (0.0,) * 6)
        assert not loc.recognized and not obj.recognized
        assert "not in view" in obj.reason


def test_edge_model_without_pieces_projects_to_nothing():
    from kbtool.sensors.camera import PinholeCamera
    from kbtool.vision.edge_cue import EdgeModel, project_pieces

    model = EdgeModel.from_segments(np.array([[0, 0, 0, 1e-5, 0, 0]]), None, 1.0)
    cam = PinholeCamera(np.array([[300.0, 0, 159.5], [0, 300.0, 119.5], [0, 0, 1]]), 320, 240)
    T = np.tile(np.eye(4), (5, 1, 1))
    p0, p1, use = project_pieces(model, T, cam)
    assert p0.shape == p1.shape == (5, 0, 2) and use.shape == (5, 0)


def _plane_ctx(T_world_cam):
    from kbtool.sensors.camera import PinholeCamera
    from kbtool.vision.features import FrameFeatures
    from kbtool.vision.frame_context import FrameContext

    cam = PinholeCamera(np.array([[300.0, 0, 159.5], [0, 300.0, 119.5], [0, 0, 1]]), 320, 240)
    f = FrameFeatures(
        np.zeros((0, 3)),
        np.zeros((0, 2)),
        np.zeros((1, 1, 3), np.uint8),
        np.zeros((1, 1), np.uint8),
        np.zeros((0, 4)),
    )
    return FrameContext(f, cam, T_world_cam)


def test_the_depth_plane_corrects_height_and_tilt_and_a_far_match_is_refused():
    import trimesh

    from kbtool.vision.depth_planes import model_planes
    from kbtool.vision.self_localization import with_plane_correction

    rng = np.random.default_rng(6)
    T_true = make_transform(rpy_to_matrix([-2.3, 0.0, -1.6]), [-0.9, 0.0, 1.4])
    xy = rng.uniform([-0.5, -0.35], [0.5, 0.35], (3000, 2))
    top = np.column_stack([xy, np.full(3000, 0.75)])  # the table top, world
    pts_cam = (top - T_true[:3, 3]) @ T_true[:3, :3]
    model = model_planes(
        trimesh.creation.box((1.0, 0.7, 0.75)), make_transform(np.eye(3), [0, 0, 0.375])
    )
    # the prior: 4 cm too high and tilted 2 deg
    T_prior = offset_camera(T_true, (0.01, 0.0, 0.04, np.radians(2.0), 0.0, 0.0))
    ctx, corr = with_plane_correction(_plane_ctx(T_prior), pts_cam, model, (0.05, 0.05), rng)
    assert len(corr.matches) == 1
    T = ctx.T_world_cam
    assert abs(T[2, 3] - T_true[2, 3]) < 0.002  # the height is measured
    # roll and pitch too: the camera's optical axis tilts as the true one does
    assert np.degrees(np.arccos(T[:3, 2] @ T_true[:3, 2])) < 0.2
    assert abs(T[0, 3] - T_prior[0, 3]) < 0.01  # the slide across the top stays the prior's
    # a prior so far off (20 cm) that the match would move it beyond three spreads
    far = offset_camera(T_true, (0.0, 0.0, 0.2, 0.0, 0.0, 0.0))
    ctx2, corr2 = with_plane_correction(_plane_ctx(far), pts_cam, model, (0.05, 0.05), rng)
    assert not corr2.matches and np.allclose(ctx2.T_world_cam, far)
