"""kbtool.simulation.simulator: the servos' targets along a plan."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("mujoco")

from kbtool.simulation.mjcf_robot import JointServo
from kbtool.simulation.simulator import servo_targets
from kbtool.simulation.step_plan import StepPlan


def plan(times: np.ndarray, joints: np.ndarray) -> StepPlan:
    q = np.zeros((len(times), 7 + joints.shape[1]))
    q[:, 6] = 1.0
    q[:, 7:] = joints
    names = [f"j{i}" for i in range(joints.shape[1])]
    return StepPlan("s", times, q, names, "right", "cup", "wash")


def fake_sim(n: int, kd_time: float = 0.05, extra: float = 0.3) -> SimpleNamespace:
    """Servos j0.. with kd = kd_time kp, and one joint the plan does not drive, at ``extra``."""
    servos = [
        JointServo(f"j{i}", 1000.0 * (i + 1), kd_time * 1000.0 * (i + 1), 10.0) for i in range(n)
    ]
    servos.append(JointServo("free", 100.0, 1.0, 10.0))
    qpos = np.r_[np.zeros(n), extra]
    return SimpleNamespace(
        servos=servos, data=SimpleNamespace(qpos=qpos), joint_qpos=np.arange(n + 1)
    )


def test_targets_pass_through_the_samples_and_hold_after_the_plan():
    times = np.array([0.0, 0.1, 0.25, 0.3, 0.6])
    joints = np.c_[[0.0, 0.1, 0.3, 0.3, -0.2], [1.0, 1.0, 1.0, 1.0, 1.0]]
    sim = fake_sim(2)
    targets, lead = servo_targets(sim, plan(times, joints), np.r_[times, 0.8, 1.0])
    np.testing.assert_allclose(targets[:5, :2], joints, atol=1e-12)
    np.testing.assert_allclose(targets[5:, :2], joints[[-1, -1]], atol=1e-12)
    assert np.all(targets[:, 2] == 0.3)  # the joint the plan does not drive holds
    assert np.all(lead[:, 1:] == 0.0)  # at rest (j1) or undriven: no lead
    assert lead[0, 0] == 0.0 and np.all(lead[5:, 0] == 0.0)  # the plan starts and ends at rest


@settings(max_examples=30, deadline=None)
@given(
    st.lists(st.floats(0.02, 0.3), min_size=3, max_size=11),
    st.lists(st.floats(-2.0, 2.0, allow_nan=False), min_size=12, max_size=12),
    st.floats(0.0, 0.2),
)
def test_the_lead_is_kd_over_kp_times_the_targets_velocity(steps, values, kd_time):
    times = np.r_[0.0, np.cumsum(steps)]
    joints = np.array(values[: len(times)])[:, None]
    sim = fake_sim(1, kd_time)
    t = np.linspace(0.0, times[-1], 400)[1:-1]
    h = 1e-6
    targets, lead = servo_targets(sim, plan(times, joints), t)
    ahead, _ = servo_targets(sim, plan(times, joints), t + h)
    behind, _ = servo_targets(sim, plan(times, joints), t - h)
    velocity = (ahead[:, 0] - behind[:, 0]) / (2 * h)  # the slow obvious derivative
    np.testing.assert_allclose(
        lead[:, 0], kd_time * velocity, atol=1e-5 * (1 + np.abs(velocity).max())
    )
    assert np.all(np.isfinite(targets))


def test_a_single_sample_holds_still():
    sim = fake_sim(1)
    targets, lead = servo_targets(
        sim, plan(np.array([0.0]), np.array([[0.4]])), np.array([0.0, 0.5])
    )
    assert np.all(targets[:, 0] == 0.4) and np.all(lead == 0.0)
