"""Samples bridged between two samples: the hands along the straight line between them."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.planning.bridge import bridge, bridged
from kbtool.planning.collision import CollisionChecker
from kbtool.planning.ik import IkSettings, grasp_frames
from kbtool.planning.robot_model import load_robot_model
from kbtool.planning.stance import foot_poses


@pytest.fixture(scope="module")
def setup(kitchen_kb, humanoid):
    rm = load_robot_model(humanoid)
    return rm, CollisionChecker(rm, kitchen_kb)


def _ends(rm):
    qa = rm.q_ref_full.copy()
    qb = qa.copy()
    j = rm.full.joints[rm.full.getJointId("r_elbow")].idx_q
    qb[j] -= 0.6  # the right forearm swings up
    return qa, qb


def test_bridged_hands_follow_the_straight_line_and_the_feet_stay(setup):
    rm, _ = setup
    qa, qb = _ends(rm)
    red = rm.reduced_index
    feet = foot_poses(rm, qa[red])
    new = bridge(rm, IkSettings(), None, feet, (qa, qb), 8)
    assert len(new) == 7
    Fa, Fb = grasp_frames(rm, qa[red]), grasp_frames(rm, qb[red])
    for j, q in enumerate(new, start=1):
        u = j / 8
        F = grasp_frames(rm, q[red])
        line = (1 - u) * Fa["right"][:3, 3] + u * Fb["right"][:3, 3]
        assert np.linalg.norm(F["right"][:3, 3] - line) < 0.01
        for A, B in zip(foot_poses(rm, q[red]), feet, strict=True):
            assert np.linalg.norm(A[:3, 3] - B[:3, 3]) < 1e-3


def test_a_clear_segment_is_left_as_it_is(setup):
    rm, checker = setup
    qa, qb = _ends(rm)
    feet = foot_poses(rm, qa[rm.reduced_index])
    seg, us, longer, contact = bridged(rm, IkSettings(), None, feet, ([qa], [0.0], qb), checker)
    assert contact is None and longer == 1.0 and us == [0.0] and len(seg) == 1
