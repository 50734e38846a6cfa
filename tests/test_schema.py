"""kbtool.knowledge.schema: the models themselves."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from kbtool.knowledge.schema import KINDS, ObjectKnowledge, Pose
from kbtool.knowledge.schema.object import Motion
from kbtool.knowledge.schema.visual import ColorCue, HistogramLayout


def test_kinds_table_is_sorted():
    assert list(KINDS) == sorted(KINDS)
    for kind, model in KINDS.items():
        assert model.model_fields["kind"].annotation.__args__ == (kind,)


def test_every_model_forbids_unknown_keys():
    seen = set()

    def walk(model):
        if model in seen:
            return
        seen.add(model)
        assert model.model_config.get("extra") == "forbid", model
        for f in model.model_fields.values():
            for sub in _models(f.annotation):
                walk(sub)

    def _models(ann):
        from pydantic import BaseModel

        out = []
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            out.append(ann)
        for a in getattr(ann, "__args__", ()) or ():
            out += _models(a)
        if hasattr(ann, "__origin__") and hasattr(ann, "__metadata__"):
            out += _models(ann.__origin__)
        return out

    for model in KINDS.values():
        walk(model)
    assert len(seen) > 20


def test_pose_forms():
    assert Pose().is_identity()
    p = Pose(xyz=[1, 2, 3], rpy=[0, 0, np.pi / 2])
    np.testing.assert_allclose(p.matrix()[:3, 3], [1, 2, 3])
    q = Pose(xyz=[1, 2, 3], quat=[0, 0, np.sqrt(0.5), np.sqrt(0.5)])
    np.testing.assert_allclose(p.matrix(), q.matrix(), atol=1e-12)
    back = Pose.from_matrix(p.matrix())
    np.testing.assert_allclose(back.matrix(), p.matrix(), atol=1e-12)
    np.testing.assert_allclose(
        Pose.from_matrix(p.matrix(), use_quat=True).matrix(), p.matrix(), atol=1e-12
    )


@pytest.mark.parametrize(
    "bad",
    [
        {"quat": [0, 0, 0, 0]},
        {"quat": [0, 0, 0.5, 0.5]},
        {"rpy": [0, 0, 0], "quat": [0, 0, 0, 1]},
        {"xyz": [0, 0]},
        {"xyz": [0, 0, float("nan")]},
        {"rpy": [0, 0, 0], "scale": 2},
    ],
)
def test_pose_rejects(bad):
    with pytest.raises(ValidationError):
        Pose.model_validate(bad)


def test_motion_times_must_increase():
    with pytest.raises(ValidationError, match="increase strictly"):
        Motion.model_validate(
            {"name": "m", "keyframes": [{"t": 1, "pose": {}}, {"t": 1, "pose": {}}]}
        )


def test_histogram_layout_size():
    assert HistogramLayout().size() == 16 * 4 * 4 + 2
    assert HistogramLayout.model_validate({"achromatic": {"enabled": False}}).size() == 256


def test_defaults_disable_color_and_edges():
    obj = ObjectKnowledge.model_validate(
        {
            "kind": "object",
            "name": "x",
            "mobility": "fixed",
            "shape": {"type": "sphere", "radius": 1},
        }
    )
    assert obj.visual.shape.enabled and not obj.visual.color.enabled
    assert not obj.visual.edges.enabled
    assert obj.recognition.state == "xy"


def test_color_condition_needs_one_source():
    with pytest.raises(ValidationError, match="exactly one"):
        ColorCue.model_validate({"conditions": [{"name": "n"}]})
