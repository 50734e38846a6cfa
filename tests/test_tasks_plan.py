"""kbtool.tasks.plan: with vision the bottle, the cup it pours into and a held object are all
recognised; the pour follows the cup where the images show it, and refuses when it is unseen."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.geometry.transforms import make_transform, rpy_to_matrix
from kbtool.knowledge.knowledge_base import load_knowledge
from kbtool.planning.robot_model import load_robot_model
from kbtool.tasks.plan import LowConfidenceError, plan
from kbtool.tasks.plan_request import PlanRequest
from kbtool.tasks.render_set import RenderOptions, render_image_set

from .conftest import KITCHEN, SAMPLE
from .test_motion_targets import check_pour_into_cup
from .test_scenario import true_poses


def _mouth_at_full_tilt(kb, rm, p, truth):
    tilt, off, above = check_pour_into_cup(
        kb, rm, p, T_bottle0=truth["tea_bottle"], T_cup=truth["cup"]
    )
    return int(np.argmax(tilt))


@pytest.mark.slow
def test_moving_the_cup_10_cm_in_the_images_moves_the_pour(humanoid, tmp_path):
    truth = true_poses(SAMPLE)
    shifted = {
        "cup": truth["cup"] @ make_transform(rpy_to_matrix(np.zeros(3)), np.array([0, -0.10, 0])),
        "tea_bottle": truth["tea_bottle"],
    }
    out = render_image_set(
        load_knowledge(KITCHEN),
        humanoid,
        RenderOptions(frames=2, seed=11, poses=shifted, look_at=["cup", "tea_bottle"]),
        tmp_path / "shifted",
    ).out
    rm = load_robot_model(humanoid)
    here = plan(
        load_knowledge(KITCHEN),
        rm,
        PlanRequest(instance="tea_bottle", motion="pour", images=SAMPLE),
    )
    there = plan(
        load_knowledge(KITCHEN),
        rm,
        PlanRequest(instance="tea_bottle", motion="pour", images=out, target="cup"),
    )
    assert set(here.seen) == set(there.seen) == {"tea_bottle", "cup"}  # the default target too
    seen = there.seen["cup"].T_world_object[:3, 3]
    assert np.linalg.norm(seen[:2] - shifted["cup"][:2, 3]) < 0.02  # recognised where it is
    kb = load_knowledge(KITCHEN)
    _mouth_at_full_tilt(kb, rm, here.plan, truth)  # over the real cup, each time
    _mouth_at_full_tilt(kb, rm, there.plan, shifted)
    full = lambda p: max(p.keys, key=lambda k: np.arccos(np.clip(k.T_world_object[2, 2], -1, 1)))  # noqa: E731
    moved = full(there.plan).T_world_object[:3, 3] - full(here.plan).T_world_object[:3, 3]
    assert abs(moved[1] + 0.10) < 0.02 and abs(moved[0]) < 0.02  # the pour moved with the cup


@pytest.mark.slow
def test_an_unseen_target_refuses_the_pour(kitchen_kb, humanoid, tmp_path):
    out = render_image_set(
        kitchen_kb,
        humanoid,
        RenderOptions(frames=1, seed=4, hide=["cup"], look_at=["cup", "tea_bottle"]),
        tmp_path / "hidden",
    ).out
    with pytest.raises(LowConfidenceError) as e:
        plan(
            load_knowledge(KITCHEN),
            load_robot_model(humanoid),
            PlanRequest(instance="tea_bottle", motion="pour", images=out, target="cup"),
        )
    assert e.value.instance == "cup" and "was not recognised confidently" in e.value.problem
