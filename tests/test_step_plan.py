"""kbtool.simulation.step_plan: grasp windows, placed poses and the pour from a plan's data."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.errors import InputFileError
from kbtool.simulation.step_plan import step_plan, tilt


def _T(tilt_rad: float = 0.0, x: float = 0.0) -> list[list[float]]:
    c, s = np.cos(tilt_rad), np.sin(tilt_rad)
    return [[c, 0, s, x], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1]]


DATA = {
    "instance": "tea_bottle",
    "hand": "left",
    "motion": "pour",
    "held": "cup",
    "target": "cup",
    "object_joints": {},
    "keyframes": [
        {"label": "stand", "t": 0.0, "T_world_object": _T()},
        {"label": "hold:close", "t": 1.0},
        {"label": "grasp", "t": 2.0, "T_world_object": _T()},
        {"label": "manipulate[0]", "t": 3.0, "T_world_object": _T(0.3)},
        {"label": "manipulate[1]", "t": 4.0, "T_world_object": _T(1.2)},
        {"label": "manipulate[2]", "t": 5.0, "T_world_object": _T(1.15)},
        {"label": "manipulate[3]", "t": 6.0, "T_world_object": _T(0.0)},
        {"label": "release", "t": 7.0, "T_world_object": _T(0.0, x=0.01)},
        {"label": "hold:release", "t": 8.0},
    ],
}


def test_grasps_placing_and_the_pour_window():
    times = np.linspace(0.0, 8.0, 9)
    q = np.zeros((9, 8))
    cup = np.eye(4)
    sp = step_plan("pour", DATA, ["j"], times, q, {"tea_bottle", "cup"}, {"cup": cup}, "mouth")
    assert [(g.hand, g.instance, g.t_close, g.t_open) for g in sp.grasps] == [
        ("right", "cup", 1.0, 8.0),
        ("left", "tea_bottle", 2.0, 7.0),
    ]
    assert sp.placed["tea_bottle"][0, 3] == pytest.approx(0.01)
    assert sp.placed["cup"] is cup
    assert sp.pour is not None and (sp.pour.t0, sp.pour.t1) == (4.0, 5.0)
    assert sp.pour.tilt == pytest.approx(1.2)
    assert sp.duration == 8.0


def test_a_lever_plan_has_joint_targets_and_no_placing():
    data = {**DATA, "instance": "water_outlet", "motion": "open", "held": None}
    data["object_joints"] = {"lever_joint": 0.5}
    sp = step_plan("open", data, ["j"], np.array([0.0, 8.0]), np.zeros((2, 8)), set(), {})
    assert sp.joint_targets == {"water_outlet": {"lever_joint": 0.5}}
    assert sp.placed == {} and sp.pour is None


def test_a_trajectory_that_does_not_fit_is_refused():
    with pytest.raises(InputFileError):
        step_plan("x", DATA, ["a", "b"], np.array([0.0, 1.0]), np.zeros((2, 8)), set(), {})


def test_tilt():
    assert tilt(np.asarray(_T(0.4))) == pytest.approx(0.4)
