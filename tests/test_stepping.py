"""Stepped walks: every sample keeps the support soles fixed and the CoM over the support."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.knowledge.robot_loading import load_robot
from kbtool.planning.robot_model import load_robot_model
from kbtool.planning.stance import stand_configuration
from kbtool.planning.stepping import walk_steps
from kbtool.planning.support_polygon import com_margin, foot_corners, support_polygon

from .conftest import ROBOTS, erd_available


def _walk(profile: str, end: tuple[float, float, float]):
    import pinocchio as pin

    rm = load_robot_model(load_robot(ROBOTS / profile))
    q0 = stand_configuration(rm, (0.0, 0.0, 0.0))
    data = rm.model.createData()
    pin.framesForwardKinematics(rm.model, data, q0)
    feet0 = [data.oMf[rm.model.getFrameId(f.frame)].homogeneous for f in rm.robot.profile.feet]
    return rm, feet0, walk_steps(rm, q0, feet0, (0.0, 0.0, 0.0), end)


def _check_by_fk(rm, feet0, walk) -> None:
    """Independently of the walk's own bookkeeping: each foot is down except between its
    lift and landing, a foot that is down stays within 1 mm of where it stood or landed,
    and the CoM's floor projection is inside the polygon of the feet that are down."""
    import pinocchio as pin

    prof = rm.robot.profile.feet
    where = [T[:3, 3].copy() for T in feet0]
    data = rm.model.createData()
    singles = 0
    for t, q in zip(walk.times, walk.qs, strict=True):
        pin.framesForwardKinematics(rm.model, data, q)
        pin.centerOfMass(rm.model, data, q)
        poses = [data.oMf[rm.model.getFrameId(f.frame)].homogeneous for f in prof]
        up = set()
        for st in walk.steps:
            if st.t_lift < t < st.t_land:
                up.add(st.step.foot)
            elif t >= st.t_land:
                where[st.step.foot] = st.step.T_world_foot[:3, 3]
        down = [i for i in range(len(prof)) if i not in up]
        singles += len(down) == 1
        for i in down:
            assert np.linalg.norm(poses[i][:3, 3] - where[i]) <= 1e-3, (t, prof[i].name)
        corners = [
            foot_corners(poses[i], tuple(prof[i].size), prof[i].offset.matrix()) for i in down
        ]
        assert com_margin(support_polygon(np.concatenate(corners)), data.com[0][:2]) > 0, t
    assert singles > 0  # the walk really stands on one foot at times


def test_kbhumanoid_steps_forward_with_fixed_soles_and_the_com_over_the_support():
    rm, feet0, walk = _walk("kbhumanoid.yaml", (0.4, 0.0, 0.0))
    feet = [st.step.foot for st in walk.steps]
    assert all(a != b for a, b in zip(feet, feet[1:], strict=False))
    _check_by_fk(rm, feet0, walk)
    assert walk.sole_error < 5e-4
    assert np.all(np.diff(walk.times) > 0)


def test_kbhumanoid_turns_on_the_spot():
    rm, feet0, walk = _walk("kbhumanoid.yaml", (0.0, 0.0, np.pi / 2))
    _check_by_fk(rm, feet0, walk)
    yaw = [np.arctan2(T[1, 0], T[0, 0]) for T in walk.feet]
    np.testing.assert_allclose(yaw, np.pi / 2, atol=1e-9)


def test_the_walk_keeps_to_the_joint_velocity_limits():
    import pinocchio as pin

    rm, _, walk = _walk("kbhumanoid.yaml", (-0.25, 0.0, 0.0))
    lim = rm.model.velocityLimit[6:]
    for t0, t1, a, b in zip(walk.times, walk.times[1:], walk.qs, walk.qs[1:], strict=False):
        v = pin.difference(rm.model, a, b)[6:] / (t1 - t0)
        assert np.all(np.abs(v) <= lim * 0.9 + 1e-9)


@pytest.mark.robots
@pytest.mark.slow
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
def test_talos_steps_back_with_fixed_soles_and_the_com_over_the_support():
    rm, feet0, walk = _walk("talos.yaml", (-0.25, 0.0, 0.0))
    _check_by_fk(rm, feet0, walk)


def test_the_weight_is_on_the_stance_foot_and_at_rest_before_a_foot_lifts():
    """By FK: over the dwell before each lift the CoM stands still over the stance sole,
    well inside it, and each swing foot leaves and touches the floor at rest."""
    import pinocchio as pin

    from kbtool.planning.stepping import DWELL

    rm, _, walk = _walk("kbhumanoid.yaml", (-0.25, 0.0, 0.0))
    model, data = rm.model, rm.model.createData()
    prof = rm.robot.profile.feet
    fids = [model.getFrameId(f.frame) for f in prof]

    def state(t: float):
        i = int(np.argmin(np.abs(walk.times - t)))
        pin.framesForwardKinematics(model, data, walk.qs[i])
        com = pin.centerOfMass(model, data, walk.qs[i])
        return com.copy(), [data.oMf[f].homogeneous.copy() for f in fids]

    for st in walk.steps:
        stance = next(i for i in range(len(prof)) if i != st.step.foot)
        (c0, _), (c1, feet) = state(st.t_lift - DWELL + 1e-6), state(st.t_lift)
        assert np.linalg.norm(c1[:2] - c0[:2]) < 2e-3  # at rest through the dwell
        corners = foot_corners(feet[stance], tuple(prof[stance].size), prof[stance].offset.matrix())
        assert com_margin(support_polygon(corners), c1[:2]) > 0.04  # well inside the sole
        for t in (st.t_lift, st.t_land):
            i = int(np.argmin(np.abs(walk.times - t)))
            z = []
            for q in walk.qs[i - 1 : i + 2]:
                pin.framesForwardKinematics(model, data, q)
                z.append(data.oMf[fids[st.step.foot]].translation[2])
            dt = walk.times[i + 1] - walk.times[i - 1]
            assert abs(z[2] - z[0]) / dt < 0.05  # [m/s]: the sine it replaced landed at 0.15


def test_a_quintic_shift_of_shift_duration_keeps_its_zmp_within_the_offset():
    from kbtool.planning.stepping import SHIFT_ZMP_OFFSET, shift_duration

    d, h = 0.09, 0.69
    T = shift_duration(d, h, least=0.1)
    t = np.linspace(0.0, T, 20001)
    u = t / T
    c = d * u**3 * (10 - 15 * u + 6 * u**2)
    acc = np.gradient(np.gradient(c, t), t)
    assert np.max(np.abs(h / 9.81 * acc[5:-5])) == pytest.approx(SHIFT_ZMP_OFFSET, rel=1e-3)
    assert shift_duration(0.001, h, least=0.5) == 0.5
