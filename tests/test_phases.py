"""kbtool.planning.phases: key targets as data, timed by a PhaseTiming."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.planning.ik import HandTarget
from kbtool.planning.phases import (
    PhaseTiming,
    TaskHands,
    arrival_keys,
    grasp_keys,
    hold_keys,
    hold_release_keys,
    release_keys,
    rests,
)


def _T(x=0.0, y=0.0, z=0.0):
    T = np.eye(4)
    T[:3, 3] = [x, y, z]
    return T


def test_grasp_keys_are_timed_by_the_phase_timing():
    timing = PhaseTiming(reach=2.0, approach=0.5, close=0.25)
    keys = grasp_keys(timing, 1.0, TaskHands("left"), _T(1, 0, 1), np.array([1.0, 0, 0]), 0.1, _T())
    assert [k.label for k in keys] == ["reach:pregrasp", "reach:grasp", "grasp"]
    assert [k.t for k in keys] == pytest.approx([3.0, 3.5, 3.75])
    np.testing.assert_allclose(keys[0].hands[0].T_world_grasp[:3, 3], [0.9, 0, 1])
    assert [k.grippers for k in keys] == [(("left", False),), (("left", False),), (("left", True),)]
    assert all(k.resting for k in keys)


def test_the_other_hand_stays_closed_while_it_holds_and_lets_go_last():
    held = HandTarget("right", _T(0, -0.3, 1))
    hands = TaskHands("left", None, "right", (held,))
    rel = release_keys(
        PhaseTiming(), 5.0, hands, _T(0, 0.2, 1), np.array([-1.0, 0, 0]), 0.08, _T(), True
    )
    assert [k.label for k in rel] == ["release", "retreat"] and rel[1].t == pytest.approx(6.5)
    assert rel[0].grippers == (("left", False), ("right", True))
    np.testing.assert_allclose(rel[1].hands[0].T_world_grasp[:3, 3], [-0.08, 0.2, 1])
    back = HandTarget("right", _T(0, -0.3, 0.9))
    last = hold_release_keys(
        PhaseTiming(), 6.5, hands, rel[1].hands[0].T_world_grasp, back, _T(), True
    )
    assert [k.label for k in last] == ["hold:release", "hold:retreat"]
    assert all(k.grippers[1] == ("right", False) for k in last)
    assert last[1].hands[1] is back


def test_hold_keys_keep_the_task_hand_hanging_softly():
    hanging = HandTarget("left", _T(0, 0.3, 0.8), soft=True)
    keys = hold_keys(
        PhaseTiming(),
        0.0,
        HandTarget("right", _T(0.5, -0.2, 1)),
        np.array([1.0, 0, 0]),
        0.1,
        hanging,
    )
    assert [k.t for k in keys] == pytest.approx([1.0, 2.0, 2.5])
    assert all(k.soft == (hanging,) and k.hands[0].hand == "right" for k in keys)


def test_putting_down_comes_from_above_and_rests_only_at_the_end():
    keys = arrival_keys(
        PhaseTiming(), 0.0, TaskHands("left"), np.eye(4), _T(1, 1, 1), "place", put_down=True
    )
    assert [k.label for k in keys] == ["place:above", "place:down"]
    assert keys[0].T_obj[2, 3] == pytest.approx(1.05) and not keys[0].resting and keys[1].resting
    assert rests(_T(1, 1, 1), [_T(1, 1, 1)]) and not rests(_T(1, 1, 1.01), [_T(1, 1, 1)])
