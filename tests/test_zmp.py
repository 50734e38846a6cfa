"""kbtool.planning.zmp: finite-difference accelerations, the support, the cart-table ZMP."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.planning.plan_types import PlannedStep
from kbtool.planning.robot_model import load_robot_model
from kbtool.planning.zmp import (
    GRAVITY,
    dynamics_figures,
    finite_accelerations,
    polygon_margins,
    sample_support,
)

from .dynamics_checks import RobotDynamics, check_dynamics


@pytest.fixture(scope="module")
def rm(humanoid):
    return load_robot_model(humanoid)


def _accelerations_reference(times, x):
    """One sample at a time: the change of the mean velocity over the half intervals."""
    out = []
    n = len(times)
    for i in range(n):
        v_after = (x[i + 1] - x[i]) / (times[i + 1] - times[i]) if i < n - 1 else 0 * x[0]
        v_before = (x[i] - x[i - 1]) / (times[i] - times[i - 1]) if i > 0 else 0 * x[0]
        h_after = times[i + 1] - times[i] if i < n - 1 else times[i] - times[i - 1]
        h_before = times[i] - times[i - 1] if i > 0 else times[1] - times[0]
        out.append((v_after - v_before) / ((h_after + h_before) / 2))
    return np.array(out)


def test_finite_accelerations_match_the_reference():
    rng = np.random.default_rng(3)
    times = np.cumsum(rng.uniform(0.01, 0.2, 30))
    x = rng.normal(size=(30, 4))
    np.testing.assert_allclose(
        finite_accelerations(times, np.diff(x, axis=0)), _accelerations_reference(times, x)
    )


def test_finite_accelerations_of_a_parabola_are_its_acceleration():
    times = np.linspace(0.0, 2.0, 41)
    x = (0.5 * 3.0 * times**2)[:, None]
    acc = finite_accelerations(times, np.diff(x, axis=0))
    np.testing.assert_allclose(acc[1:-1, 0], 3.0, rtol=1e-9)


def _arm_swing(rm, n=41, duration=2.0, amplitude=1.0):
    """The reference posture with both shoulders swinging forward and back."""
    times = np.linspace(0.0, duration, n)
    qs = np.repeat(rm.q_ref_full[None], n, axis=0)
    for name in ("l_shoulder_pitch", "r_shoulder_pitch"):
        i = rm.full.joints[rm.full.getJointId(name)].idx_q
        qs[:, i] += -amplitude * np.sin(np.pi * times / duration) ** 2
    return times, qs


def test_still_samples_have_the_com_as_zmp(rm):
    times, qs = _arm_swing(rm, amplitude=0.0)
    support = sample_support(rm, times, qs)
    fig = dynamics_figures(rm, times, qs, support, np.full(rm.full.nv - 6, 10.0))
    np.testing.assert_allclose(fig.zmp_margins, fig.static_margins, atol=1e-12)
    assert fig.peak_acceleration == 0.0 and np.all(fig.velocity_ratios == 0.0)


def test_a_lifted_foot_leaves_the_support(rm):
    times, qs = _arm_swing(rm, n=3, amplitude=0.0)
    both = sample_support(rm, times, qs)
    step = PlannedStep("walk", "left", np.eye(4), 0.5, 1.5)  # the middle sample is on one foot
    one = sample_support(rm, times, qs, [step])
    m_both = polygon_margins(both.planes, both.com[:, :2])
    m_one = polygon_margins(one.planes, one.com[:, :2])
    assert m_one[0] == pytest.approx(m_both[0]) and m_one[2] == pytest.approx(m_both[2])
    assert m_one[1] < 0 < m_both[1]  # the CoM between the feet is off the right sole


def test_zmp_moves_against_the_com_acceleration(rm):
    """A forward arm swing pushes the body back: the ZMP leaves the CoM, as the checker says."""
    times, qs = _arm_swing(rm, amplitude=1.2, duration=1.0)
    support = sample_support(rm, times, qs)
    fig = dynamics_figures(rm, times, qs, support, np.full(rm.full.nv - 6, 10.0))
    assert np.max(fig.zmp_offsets) > 0.005
    ddc = finite_accelerations(times, np.diff(support.com, axis=0))
    z = support.com[:, 2] - support.floor
    expected = z / (GRAVITY + ddc[:, 2]) * np.linalg.norm(ddc[:, :2], axis=1)
    np.testing.assert_allclose(fig.zmp_offsets, expected, atol=1e-12)
    independent = check_dynamics(RobotDynamics(rm.robot.path), times, qs)  # cart-table only
    cart = support.com[:, :2] - (z / (GRAVITY + ddc[:, 2]))[:, None] * ddc[:, :2]
    cart_margin = float(np.min(polygon_margins(support.planes, cart)))
    assert independent.zmp_margin == pytest.approx(cart_margin, abs=1e-9)
    assert independent.zmp_margin == pytest.approx(fig.zmp_margin, abs=1e-9)
    assert independent.peak_acceleration == pytest.approx(fig.peak_acceleration, rel=1e-9)


def test_centroidal_turns_match_pinocchios_angular_momentum(rm):
    """Reference: pinocchio's centroidal momentum at each interval's first sample, with the
    interval's mean velocity; the arm swing's angular momentum moves the ZMP."""
    import pinocchio as pin

    from kbtool.planning.zmp import centroidal_turns

    times, qs = _arm_swing(rm, amplitude=1.2, duration=1.0)
    turns, mass = centroidal_turns(rm, qs)
    data = rm.full.createData()
    for i in range(len(times) - 1):
        h = times[i + 1] - times[i]
        v = pin.difference(rm.full, qs[i], qs[i + 1]) / h
        L = pin.computeCentroidalMomentum(rm.full, data, qs[i], v).angular
        np.testing.assert_allclose(turns[i] / h, L, atol=1e-9)
    assert mass == pytest.approx(pin.computeTotalMass(rm.full))
    assert np.max(np.abs(turns)) > 1e-3
    support = sample_support(rm, times, qs)
    fig = dynamics_figures(rm, times, qs, support, np.full(rm.full.nv - 6, 10.0))
    ddc = finite_accelerations(times, np.diff(support.com, axis=0))
    z = support.com[:, 2] - support.floor
    cart = support.com[:, :2] - (z / (GRAVITY + ddc[:, 2]))[:, None] * ddc[:, :2]
    np.testing.assert_allclose(fig.zmp_margins, polygon_margins(support.planes, cart))
    assert np.any(fig.spin_zmp_margins < fig.zmp_margins - 1e-4)


def test_the_floor_is_the_soles_height_where_the_foot_frames_sit_above_them(rm):
    """A profile whose foot frames are the ankles (G1's) has its soles an offset below them:
    the cart-table height is the CoM's above the soles, as the independent checker takes it."""
    from dataclasses import replace

    times, qs = _arm_swing(rm, n=3, amplitude=0.0)
    flat = sample_support(rm, times, qs)
    feet = [
        f.model_copy(
            update={"offset": f.offset.model_copy(update={"xyz": [*f.offset.xyz[:2], -0.035]})}
        )
        for f in rm.robot.profile.feet
    ]
    ankles = replace(
        rm, robot=replace(rm.robot, profile=rm.robot.profile.model_copy(update={"feet": feet}))
    )
    raised = sample_support(ankles, times, qs)
    np.testing.assert_allclose(raised.floor, flat.floor - 0.035, atol=1e-12)
