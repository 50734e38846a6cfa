"""kbtool.planning.trajectory: every sample a posture with the soles held, checked by FK."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kbtool.knowledge.robot_loading import load_robot
from kbtool.planning.plan_output import interpolate, write_plan
from kbtool.planning.plan_request import PlanRequest
from kbtool.planning.planner import plan
from kbtool.planning.robot_model import load_robot_model
from kbtool.planning.trajectory import interpolate_pose, reduced_configuration

from .between_checks import played_dynamics
from .conftest import ROBOTS, erd_available
from .dynamics_checks import RobotDynamics, assert_executable, check_plan_folder
from .fk_checks import read_trajectory_csv, sole_drift

PLANS = [  # the bundled plans: the README's and the scenario's single motions
    ("tea_bottle", "pour", {}),
    ("tea_bottle", "pour", {"hold": "cup"}),
    ("cup", "wash", {}),
    ("water_outlet", "open", {}),
    ("water_outlet", "close", {}),
]


def _check_soles(rm, p, tmp_path):
    write_plan(rm, p, tmp_path, 20.0)
    times, qs, names = read_trajectory_csv(tmp_path / "trajectory.csv")
    assert names == p.joint_names and qs.shape[1] == rm.full.nq
    assert np.all(np.diff(times) > 0)
    standing, height = sole_drift(rm, times, qs, [k.t for k in p.keys])
    assert standing <= 1e-3, standing
    assert height <= 1e-3, height
    data = json.loads((tmp_path / "plan.json").read_text())["trajectory"]
    assert data["dense"] and data["min_com_margin_m"] >= 0.015 - 2e-3
    # and within the planner's speed, 0.9 of the velocity limits (kbhumanoid's reach to
    # the water outlet ran at 2.1x: a hand the collision barrier held back caught up)
    assert data["max_velocity_ratio"] <= 0.9 + 1e-6, data["max_velocity_ratio"]
    # dynamically feasible by the independent checker (pinocchio on the files alone):
    # the ZMP 1 cm inside the soles, joint accelerations within the profile's limits
    figures = check_plan_folder(RobotDynamics(rm.robot.path), tmp_path)
    assert_executable(figures)
    assert data["min_zmp_margin_m"] == pytest.approx(figures.zmp_margin, abs=5e-4)
    assert data["max_acceleration_ratio"] == pytest.approx(
        figures.peak_acceleration_ratio, rel=0.02
    )
    # and as played between the rows (PCHIP at 100 Hz, as kbtool simulate plays them)
    played = played_dynamics(RobotDynamics(rm.robot.path), tmp_path)
    assert_executable(played)
    assert data["played"]["min_zmp_margin_m"] == pytest.approx(played.zmp_margin, abs=1e-3)
    assert data["played"]["max_acceleration_ratio"] == pytest.approx(
        played.peak_acceleration_ratio, rel=0.02
    )
    return standing


@pytest.mark.parametrize(
    ("instance", "motion", "kw"), PLANS, ids=[f"{i}-{m}-{len(k)}" for i, m, k in PLANS]
)
def test_soles_hold_at_every_sample_kbhumanoid(
    kitchen_kb, humanoid, tmp_path, instance, motion, kw
):
    rm = load_robot_model(humanoid)
    p = plan(kitchen_kb, rm, PlanRequest(instance=instance, motion=motion, **kw))
    _check_soles(rm, p, tmp_path)


def test_joint_interpolation_would_slide_the_feet(kitchen_kb, humanoid, tmp_path):
    """The reference the dense trajectory replaces: joints interpolated, soles not held."""
    rm = load_robot_model(humanoid)
    p = plan(kitchen_kb, rm, PlanRequest(instance="tea_bottle", motion="pour"))
    dense = _check_soles(rm, p, tmp_path)
    times, qs = interpolate(rm, p, 20.0)
    loose, _ = sole_drift(rm, times, qs, [k.t for k in p.keys])
    assert loose > 5 * dense  # measured: 0.9 mm against 0.08 mm (the keys hold 0.1 mm)


@pytest.mark.robots
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
@pytest.mark.parametrize(
    ("instance", "motion", "kw"),
    PLANS,
    ids=[f"{i}-{m}-{len(k)}" for i, m, k in PLANS],
)
def test_soles_hold_at_every_sample_talos(kitchen_kb, tmp_path, instance, motion, kw):
    rm = load_robot_model(load_robot(ROBOTS / "talos.yaml"))
    p = plan(kitchen_kb, rm, PlanRequest(instance=instance, motion=motion, **kw))
    _check_soles(rm, p, tmp_path)


def test_interpolate_pose_ends_and_middle():
    from kbtool.geometry.transforms import make_transform, rpy_to_matrix

    A = make_transform(rpy_to_matrix(np.array([0.0, 0.0, 0.0])), np.array([0.0, 0.0, 0.0]))
    B = make_transform(rpy_to_matrix(np.array([0.0, 0.0, 1.0])), np.array([1.0, 2.0, 0.0]))
    np.testing.assert_allclose(interpolate_pose(A, B, 0.0), A, atol=1e-12)
    np.testing.assert_allclose(interpolate_pose(A, B, 1.0), B, atol=1e-12)
    M = interpolate_pose(A, B, 0.5)
    np.testing.assert_allclose(M[:3, 3], [0.5, 1.0, 0.0])
    np.testing.assert_allclose(M[:3, :3], rpy_to_matrix(np.array([0.0, 0.0, 0.5])), atol=1e-12)


def test_reduced_configuration_inverts_full_configuration(humanoid):
    rm = load_robot_model(humanoid)
    q = rm.q_ref.copy()
    q[7:] += np.random.default_rng(0).uniform(-0.1, 0.1, len(q) - 7)
    np.testing.assert_allclose(reduced_configuration(rm, rm.full_configuration(q)), q)
