"""kbtool.vision.recognition: the cup and the bottle on the sample set, and bad input."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.errors import KnowledgeError, UsageError
from kbtool.sensors.image_sets import open_image_set
from kbtool.vision.cue_models import CueOverrides
from kbtool.vision.recognition import RecognitionOptions, Recognizer

from .conftest import SAMPLE


@pytest.fixture(scope="module")
def frames():
    return list(open_image_set(SAMPLE))[:4]


def test_cup_and_bottle_found_on_the_sample(kitchen_kb, frames):
    rec = Recognizer(kitchen_kb, RecognitionOptions(objects=["cup", "tea_bottle"], seed=3))
    errors = []
    for f in frames:
        r = rec.process(f)
        gt = {g.instance: f.T_world_cam @ g.T_m2c for g in f.gt}
        for o in r.objects:
            errors.append(np.linalg.norm(o.T_world_object[:2, 3] - gt[o.instance][:2, 3]))
            assert set(o.likelihoods) == {"shape", "color"}
            np.testing.assert_allclose(
                o.T_cam_object, np.linalg.inv(f.T_world_cam) @ o.T_world_object
            )
    assert np.median(errors) < 0.02


def test_wrong_prior_is_recovered(kitchen_kb, frames):
    T = kitchen_kb.instance("cup").T_world_object.copy()
    T[:2, 3] += [0.06, -0.05]  # 8 cm off
    rec = Recognizer(kitchen_kb, RecognitionOptions(objects=["cup"], priors={"cup": T}, seed=1))
    f = frames[1]
    o = rec.process(f).objects[0]
    gt = next(f.T_world_cam @ g.T_m2c for g in f.gt if g.instance == "cup")
    assert np.linalg.norm(o.T_world_object[:2, 3] - gt[:2, 3]) < 0.02


def test_hidden_cup_is_not_recognised(kitchen_kb, frames, tmp_path, humanoid):
    from kbtool.tasks.render_set import RenderOptions, render_image_set

    out = render_image_set(
        kitchen_kb,
        humanoid,
        RenderOptions(frames=1, seed=5, hide=["cup"], look_at=["cup", "tea_bottle"]),
        tmp_path / "hidden",
    ).out
    f = next(iter(open_image_set(out)))
    o = Recognizer(kitchen_kb, RecognitionOptions(objects=["cup"], seed=2)).process(f).objects[0]
    assert not o.recognized and o.reason


def test_no_usable_cue_names_the_object(kitchen_kb):
    with pytest.raises(KnowledgeError) as e:
        Recognizer(
            kitchen_kb,
            RecognitionOptions(
                objects=["cup"],
                overrides=CueOverrides(enabled={"shape": False, "color": False, "edges": False}),
            ),
        )
    assert "no usable visual cue" in e.value.problem and e.value.path.name == "cup.yaml"


def test_unknown_object_and_movable_localisation(kitchen_kb):
    from kbtool.errors import LookupKbError

    with pytest.raises(LookupKbError):
        Recognizer(kitchen_kb, RecognitionOptions(objects=["mug"]))
    with pytest.raises(UsageError, match="fixed object"):
        Recognizer(kitchen_kb, RecognitionOptions(objects=[], localize=["cup"]))


@pytest.mark.slow
def test_self_localisation_from_edges_corrects_a_wrong_camera_pose(kitchen_kb, humanoid, tmp_path):
    """The paper's Fig. 6: the kitchen counter, fixed, localises the camera."""
    from kbtool.tasks.render_set import RenderOptions, render_image_set

    out = render_image_set(
        kitchen_kb,
        humanoid,
        RenderOptions(frames=2, seed=7, spot="home", look_at=["kitchen_counter"]),
        tmp_path / "selfloc",
    ).out
    edges_only = CueOverrides(enabled={"shape": False, "color": False, "edges": True})
    for f, error in zip(
        open_image_set(out), [(0.05, -0.03, 0.035), (-0.04, 0.05, -0.03)], strict=True
    ):
        rec = Recognizer(
            kitchen_kb,
            RecognitionOptions(
                objects=[],
                localize=["kitchen_counter"],
                overrides=edges_only,
                seed=1,
                camera_prior_error=error,
            ),
        )
        r = rec.process(f)
        loc = r.localization[0]
        assert loc.recognized and r.objects[0].likelihoods.keys() == {"edges"}
        assert loc.error_position < 0.02 and np.degrees(loc.error_rotation) < 2.0
        assert loc.error_position < 0.5 * np.hypot(error[0], error[1])  # corrected


def test_offset_camera_moves_the_centre_and_turns_about_it():
    from kbtool.geometry.transforms import make_transform, rotation_angle, rpy_to_matrix
    from kbtool.vision.recognition import offset_camera

    T = make_transform(rpy_to_matrix(np.array([-1.9, 0.1, 0.4])), np.array([0.2, -0.1, 1.3]))
    W = offset_camera(T, (0.03, -0.01, 0.02, 0.0, np.radians(2.0), 0.0))
    np.testing.assert_allclose(W[:3, 3] - T[:3, 3], [0.03, -0.01, 0.02])
    assert np.degrees(rotation_angle(W[:3, :3].T @ T[:3, :3])) == pytest.approx(2.0)
    with pytest.raises(UsageError, match="3 or 6 values"):
        offset_camera(T, (0.1, 0.2))


def test_footprint_radius_is_the_reach_from_the_vertical_axis(kitchen_kb):
    from kbtool.vision.cue_models import build_models

    m = build_models(kitchen_kb, "cup")
    v = np.asarray(kitchen_kb.geometry("cup").mesh.vertices)
    assert m.footprint_radius == pytest.approx(float(np.max(np.hypot(v[:, 0], v[:, 1]))))
    assert 0 < m.footprint_radius < m.radius  # the bounding sphere also counts the height
