"""kbtool.planning.leg_model: the legs of a humanoid's reduced model."""

from __future__ import annotations

import numpy as np

from kbtool.planning.leg_model import leg_joints, legs_model, with_legs_of
from kbtool.planning.robot_model import load_robot_model
from kbtool.planning.stance import stand_configuration


def test_leg_joints_are_the_hips_knees_and_ankles(humanoid):
    rm = load_robot_model(humanoid)
    names = sorted(rm.model.names[j] for j in leg_joints(rm))
    expected = sorted(
        n for n in rm.model.names[2:] if any(p in n for p in ("hip", "knee", "ankle"))
    )
    assert names == expected and len(names) == 12


def test_the_legs_model_moves_only_the_legs_and_maps_back(humanoid):
    rm = load_robot_model(humanoid)
    q0 = stand_configuration(rm, (0.1, 0.2, 0.3))
    wm, to_walk, from_walk = legs_model(rm, q0, leg_joints(rm))
    assert wm.nq == 7 + 12
    np.testing.assert_array_equal(from_walk(to_walk(q0)), q0)


def test_with_legs_of_takes_the_base_and_the_legs_and_keeps_the_rest(humanoid):
    rm = load_robot_model(humanoid)
    rng = np.random.default_rng(3)
    q = stand_configuration(rm, (0.3, -0.2, 0.5))
    q[7:] += rng.uniform(-0.1, 0.1, len(q) - 7)
    q_legs = stand_configuration(rm, (0.0, 0.0, 0.0))
    out = with_legs_of(rm, q, q_legs)
    np.testing.assert_array_equal(out[:7], q_legs[:7])
    for j in range(2, rm.model.njoints):  # by name, not by the function's own chain walk
        i, name = rm.model.joints[j].idx_q, rm.model.names[j]
        leg = any(part in name for part in ("hip", "knee", "ankle"))
        expected = q_legs[i] if leg else q[i]
        assert out[i] == expected, name
    assert any(out[i] != q_legs[i] for i in range(7, len(q)))  # the arms stayed
