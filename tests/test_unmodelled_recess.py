"""Self-localisation on a counter the knowledge models as a plain box.

kbtool renders a counter whose top overhangs the modelled box by 4 cm at the
front and sides, over a body recessed 3 cm behind the box's faces (two fixed
boxes), and localises the camera against knowledge that describes the counter
as that one box.  The depth's front plane (the recessed body) and the top's
front edge then each fit tightly, 7 cm apart along the counter's normal: the
camera may be pulled onto neither (it was pulled onto the recess, 3 cm off),
and the result may not be confident.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from tests.test_self_localization import BOX, _frame, _localize

SIZE = (0.5, 1.0, 0.9)  # the modelled box [m]
OVERHANG, RECESS, TOP = 0.04, 0.03, 0.03  # the unmodelled detail [m]

SCENE = """kind: environment
name: recess_test
description: A counter top overhanging a recessed body, both fixed.
spots:
  - {{name: home, xy: [-1.0, 0.0], yaw: 0.0}}
instances:
  - name: top
    object: objects/top.yaml
    pose: {{xyz: [{top_x}, 0.0, {top_z}]}}
  - name: block
    object: objects/body.yaml
    pose: {{xyz: [{body_x}, 0.0, 0.0]}}
"""

MODEL = """kind: environment
name: recess_test
description: The counter as the knowledge models it, one box.
spots:
  - {name: home, xy: [-1.0, 0.0], yaw: 0.0}
instances:
  - name: block
    object: objects/block.yaml
    pose: {xyz: [0.0, 0.0, 0.0]}
"""


def _write(root: Path, env: str, boxes: dict[str, tuple[float, float, float, float]]):
    from kbtool.knowledge.knowledge_base import load_knowledge

    (root / "objects").mkdir(parents=True)
    for name, (sx, sy, sz, hz) in boxes.items():
        text = BOX.format(name=name, sx=sx, sy=sy, sz=sz, hz=hz)
        (root / "objects" / f"{name}.yaml").write_text(text)
    (root / "environment.yaml").write_text(env)
    return load_knowledge(root)


def _kbs(tmp_path: Path):
    sx, sy, sz = SIZE
    body = (sx - RECESS, sy - 2 * RECESS, sz - TOP)
    top = (sx + OVERHANG, sy + 2 * OVERHANG, TOP)
    scene = SCENE.format(top_x=-OVERHANG / 2, top_z=sz - TOP, body_x=RECESS / 2)
    real = _write(
        tmp_path / "real",
        scene,
        {"top": (*top, TOP / 2), "body": (*body, body[2] / 2)},
    )
    model = _write(tmp_path / "model", MODEL, {"block": (sx, sy, sz, sz / 2)})
    return real, model


@pytest.mark.slow
def test_an_overhang_over_a_recess_pulls_the_camera_onto_neither(tmp_path):
    real, model = _kbs(tmp_path)
    frame = _frame(real, [-0.95, 0.05, 1.4], [0.0, 0.0, 0.7])
    error = (-0.049, -0.003, -0.011, np.radians(0.29), np.radians(0.38), np.radians(-2.96))
    loc, obj = _localize(model, frame, error)
    assert not loc.recognized
    # the depth alone shows it: the top reaches 7 cm past the front's plane
    gap = re.search(
        r"reaches ([0-9.]+) cm past another's plane along \[1.0, 0.0, 0.0\]", obj.reason
    )
    assert gap is not None and abs(float(gap.group(1)) - 100 * (OVERHANG + RECESS)) < 0.5
    assert "an overhang or a recess it does not model" in obj.reason
    # along the counter's normal (x): halfway between the recess and the overhang,
    # so within half their gap of either, and nearer the truth than the recess
    dx = float(loc.T_world_cam[0, 3] - frame.T_world_cam[0, 3])
    assert abs(dx) < 0.5 * (OVERHANG + RECESS) and abs(dx) < RECESS - 0.015
    assert loc.std[0] >= 0.5 * 0.05  # the camera keeps half the 7 cm gap as its spread
    # height and tilt: the top plane's, measured
    assert abs(float(loc.T_world_cam[2, 3] - frame.T_world_cam[2, 3])) < 0.005
    # the objects are searched from that camera along x too, and judged with the spread
    from kbtool.vision.recognition import RecognitionOptions, Recognizer

    rec = Recognizer(
        model, RecognitionOptions(objects=[], localize=["block"], seed=1, camera_prior_error=error)
    )
    r = rec.process(frame)
    assert abs(float(r.T_world_cam[0, 3] - frame.T_world_cam[0, 3])) < RECESS - 0.015
    assert rec._camera_spread[0] >= 0.025
