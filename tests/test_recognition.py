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


def test_a_wrong_carried_posterior_is_not_made_confident(kitchen_kb, frames):
    """Sequences: a posterior carried over onto a wrong pose is re-checked against the frame.

    The cup's particles are set, as if carried from an earlier frame, tightly
    round a pose 15 cm from the cup on the counter.  The fresh evidence (a
    fresh start's hypotheses) finds the cup; the frame is then not marked
    recognised on the carried pose: either the tracking loss is reported and
    the frame searched afresh, or the estimate is the cup itself.
    """
    from kbtool.geometry.transforms import matrix_to_quat
    from kbtool.vision.particle_filter import Particles

    f = frames[1]
    gt = next(f.T_world_cam @ g.T_m2c for g in f.gt if g.instance == "cup")
    wrong = gt[:3, 3] + [0.0, -0.15, 0.0]
    rec = Recognizer(kitchen_kb, RecognitionOptions(objects=["cup"], seed=4, frames="sequence"))
    rng = np.random.default_rng(0)
    n = kitchen_kb.instance("cup").knowledge.recognition.particles
    q = np.repeat(matrix_to_quat(gt[:3, :3])[None], n, axis=0)
    rec.particles["cup"] = Particles(wrong + rng.normal(0, 0.002, (n, 3)), q, np.zeros(n))
    o = rec.process(f).objects[0]
    off = float(np.linalg.norm(o.T_world_object[:2, 3] - gt[:2, 3]))
    assert not (o.recognized and off > 0.03), (off, o.reason)
    assert "tracking lost" in o.reason or off < 0.02, (off, o.reason)
    # the carried particles are gone: the next frame starts from the fresh search
    assert np.linalg.norm(rec.particles["cup"].positions.mean(axis=0) - wrong) > 0.05


def test_a_carried_filter_stuck_on_a_wrong_pose_is_caught(kitchen_kb, frames, monkeypatch):
    """The tracking-loss detector: a carried answer that a fresh search contradicts.

    The carried search is made to answer a confident wrong pose 15 cm off (as a
    filter stuck on a wrong mode would, e.g. under a wrong camera prior); the
    fresh search of the same frame finds the cup, so the frame keeps the fresh
    answer, says the tracking was lost and is not marked recognised.
    """
    f = frames[1]
    gt = next(f.T_world_cam @ g.T_m2c for g in f.gt if g.instance == "cup")
    wrong = gt.copy()
    wrong[1, 3] -= 0.15
    original = Recognizer._search

    def stuck(self, name, ctx, fixed, carried):
        obj = original(self, name, ctx, fixed, carried)
        if carried is not None:
            obj.T_world_object, obj.recognized, obj.reason = wrong, True, ""
        return obj

    monkeypatch.setattr(Recognizer, "_search", stuck)
    rec = Recognizer(kitchen_kb, RecognitionOptions(objects=["cup"], seed=4, frames="sequence"))
    first = rec.process(f).objects[0]  # nothing carried yet: an ordinary search
    assert first.recognized, first.reason
    o = rec.process(f).objects[0]
    assert not o.recognized and "tracking lost" in o.reason, o.reason
    assert np.linalg.norm(o.T_world_object[:2, 3] - gt[:2, 3]) < 0.02


def test_carry_over_is_never_surer_than_the_fresh_evidence(kitchen_kb, frames, monkeypatch):
    """A carried answer that agrees with a fresh search that is not confident is not confident."""
    original = Recognizer._search

    def doubtful(self, name, ctx, fixed, carried):
        obj = original(self, name, ctx, fixed, carried)
        if carried is None and name in self.particles and self._seen:
            obj.recognized, obj.reason = False, "made doubtful"
        return obj

    monkeypatch.setattr(Recognizer, "_search", doubtful)
    rec = Recognizer(kitchen_kb, RecognitionOptions(objects=["cup"], seed=4, frames="sequence"))
    rec._seen = False
    rec.process(frames[1])
    rec._seen = True
    o = rec.process(frames[1]).objects[0]
    assert not o.recognized and "fresh search: made doubtful" in o.reason, o.reason
