"""kbtool.vision.six_dof_start: when the global start is chosen, and what it needs."""

from __future__ import annotations

import re

import numpy as np
import pytest

from kbtool.errors import UsageError
from kbtool.knowledge.knowledge_base import load_knowledge
from kbtool.vision.six_dof_start import ROTATION_REACH, prior_too_wide, wants_global


def _cells(pos: float, rot: float, reach: float) -> float:
    """The plain count: cubes of side ``reach`` x rotation cells, each axis at least one."""
    n = 1.0
    for spread, step in ((pos, reach), (rot, ROTATION_REACH)):
        n *= max(spread / step, 1.0) ** 3
    return n


@pytest.mark.parametrize(
    ("pos", "rot", "particles"),
    [(0.04, 0.35, 1000), (0.05, np.pi, 200), (0.05, np.pi, 10**6), (0.0, 0.0, 10), (0.3, 0.1, 500)],
)
def test_too_wide_means_more_cells_than_particles(pos, rot, particles):
    assert prior_too_wide(pos, rot, particles, 0.03) == (_cells(pos, rot, 0.03) > particles)


def test_a_random_rotation_is_too_wide_and_a_tilt_is_not():
    assert prior_too_wide(0.05, np.pi, 1000, 0.03)
    assert not prior_too_wide(0.04, 0.35, 1000, 0.03)  # the lying tea bottle's prior


class _Features:
    def __init__(self, dense: bool) -> None:
        self.dense = dense


class _Ctx:
    def __init__(self, dense: bool) -> None:
        self.features = _Features(dense)


def _six_dof_copy(kitchen_copy, spread: str):
    p = kitchen_copy / "objects" / "kettle.yaml"
    text = re.sub(r"state: \w+", "state: 6dof", p.read_text(), count=1)
    text = re.sub(r"iterations: 15", f"iterations: 15\n  spread: {spread}", text, count=1)
    p.write_text(text)
    return load_knowledge(kitchen_copy)


def test_auto_chooses_the_global_start_only_for_a_wide_6dof_prior(kitchen_copy):
    from kbtool.vision.cue_models import build_models
    from kbtool.vision.recognition_types import RecognitionOptions

    kb = _six_dof_copy(kitchen_copy, "{position: 0.05, rotation: 3.14}")
    models = build_models(kb, "kettle")
    prior = {"kettle": kb.instance("kettle").T_world_object}
    wide = RecognitionOptions(objects=["kettle"], priors=prior)
    assert wants_global(kb, "kettle", wide, models, _Ctx(True))
    assert not wants_global(kb, "kettle", wide, models, _Ctx(False))  # sparse: from the prior
    prior_only = RecognitionOptions(objects=["kettle"], priors=prior, init="prior")
    assert not wants_global(kb, "kettle", prior_only, models, _Ctx(True))
    # no world-state pose and a support surface: auto starts uniformly there
    assert not wants_global(
        kb, "kettle", RecognitionOptions(objects=["kettle"]), models, _Ctx(True)
    )
    cup = build_models(kb, "cup")
    assert not wants_global(kb, "cup", RecognitionOptions(objects=["cup"]), cup, _Ctx(True))


def test_auto_keeps_the_filter_for_a_narrow_6dof_prior(kitchen_copy):
    from kbtool.vision.cue_models import build_models
    from kbtool.vision.recognition_types import RecognitionOptions

    kb = _six_dof_copy(kitchen_copy, "{position: 0.03, rotation: 0.3}")
    prior = {"kettle": kb.instance("kettle").T_world_object}
    opts = RecognitionOptions(objects=["kettle"], priors=prior)
    assert not wants_global(kb, "kettle", opts, build_models(kb, "kettle"), _Ctx(True))


def test_init_global_without_dense_depth_is_refused(kitchen_copy):
    from kbtool.vision.cue_models import build_models
    from kbtool.vision.recognition_types import RecognitionOptions

    kb = _six_dof_copy(kitchen_copy, "{position: 0.05, rotation: 3.14}")
    opts = RecognitionOptions(objects=["kettle"], init="global")
    with pytest.raises(UsageError, match="dense depth") as e:
        wants_global(kb, "kettle", opts, build_models(kb, "kettle"), _Ctx(False))
    assert e.value.key == "--init"


def test_depth_points_are_the_depth_image_less_what_known_objects_explain():
    from kbtool.geometry.transforms import make_transform
    from kbtool.sensors.camera import PinholeCamera
    from kbtool.vision.features import FrameFeatures
    from kbtool.vision.frame_context import FrameContext
    from kbtool.vision.six_dof_start import depth_points_world

    w, h = 16, 12
    cam = PinholeCamera(np.array([[20.0, 0, w / 2], [0, 20.0, h / 2], [0, 0, 1]]), w, h)
    depth = np.full((h, w), 0.5, dtype=np.float32)
    depth[:, : w // 2] = 0.0  # no depth on the left half
    occ = np.zeros((h, w))
    occ[: h // 2, w // 2 :] = 0.5  # a known object explains the top right quarter
    z = np.zeros((0, 3))
    feats = FrameFeatures(
        z, np.zeros((0, 2)), np.zeros((h, w, 3)), np.zeros((h, w)), z, dense=True, depth=depth
    )
    T = make_transform(np.eye(3), [1.0, 2.0, 3.0])
    pts = depth_points_world(FrameContext(feats, cam, T, occ), 1)
    assert len(pts) == (h // 2) * (w // 2)  # the bottom right quarter only
    np.testing.assert_allclose(pts[:, 2], 3.5)
    # the points are not thinned: every pixel at stride 1, every second at stride 2
    assert len(depth_points_world(FrameContext(feats, cam, T, None), 2)) == (h // 2) * (w // 4)
