"""Invariants of the bundled robots: the humanoid URDF, its generator and the profiles."""

from __future__ import annotations

import importlib.util
import subprocess
import sys

import numpy as np
import pytest

from kbtool.io.yaml_source import read_yaml
from kbtool.knowledge.knowledge_base import load_knowledge  # noqa: F401  (import check)
from kbtool.knowledge.schema import RobotProfile
from kbtool.knowledge.validate import validate
from kbtool.planning.plan_request import PlanRequest

from .conftest import ROBOTS, erd_available

URDF = ROBOTS / "kbhumanoid" / "kbhumanoid.urdf"


def _generator():
    spec = importlib.util.spec_from_file_location("gen", ROBOTS / "kbhumanoid" / "generate_urdf.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_urdf_is_not_stale():
    assert URDF.read_text() == _generator().urdf(), "run python robots/kbhumanoid/generate_urdf.py"


def test_generator_check_flag():
    out = subprocess.run(
        [sys.executable, str(ROBOTS / "kbhumanoid" / "generate_urdf.py"), "--check"],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stdout


@pytest.fixture(scope="module")
def humanoid():
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(URDF), pin.JointModelFreeFlyer())
    profile = RobotProfile.model_validate(read_yaml(ROBOTS / "kbhumanoid.yaml").data)
    return pin, model, profile


def test_humanoid_is_hrp2_class(humanoid):
    pin, model, _ = humanoid
    assert model.nv - 6 == 34  # 30 DoF + 2 grippers of a joint and its mimic
    mass = sum(inertia.mass for inertia in model.inertias)
    assert 50 < mass < 70
    for i in range(1, model.njoints):
        assert model.inertias[i].mass >= 0
    lo, hi = model.lowerPositionLimit[7:], model.upperPositionLimit[7:]
    assert np.all(lo < hi) and np.all(model.velocityLimit[6:] > 0)


def test_half_sitting_puts_the_soles_on_the_floor(humanoid):
    pin, model, profile = humanoid
    q = pin.neutral(model)
    q[2] = profile.reference_posture.base_height
    for name, value in profile.reference_posture.joints.items():
        j = model.getJointId(name)
        q[model.joints[j].idx_q] = value
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    for foot in profile.feet:
        T = data.oMf[model.getFrameId(foot.frame)]
        assert abs(T.translation[2]) < 1e-4
        np.testing.assert_allclose(T.rotation, np.eye(3), atol=1e-9)
    assert np.all(q[7:] >= model.lowerPositionLimit[7:]) and np.all(
        q[7:] <= model.upperPositionLimit[7:]
    )


def test_stereo_cameras_7cm_apart_and_optical(humanoid):
    pin, model, profile = humanoid
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    left, right = (data.oMf[model.getFrameId(c.frame)] for c in profile.cameras)
    assert np.linalg.norm(left.translation - right.translation) == pytest.approx(0.07)
    # optical: z forward (+x of the robot), x right (-y), y down (-z)
    np.testing.assert_allclose(left.rotation[:, 2], [1, 0, 0], atol=1e-9)
    np.testing.assert_allclose(left.rotation[:, 0], [0, -1, 0], atol=1e-9)


def test_bundled_profiles_validate():
    report = validate(ROBOTS)
    # example-robot-data's Talos and G1 give a few links visual meshes only, and iCub's
    # hands have no gripper (both warned of)
    found = [d for d in report.diagnostics if d.code not in ("visual-only-link", "no-gripper")]
    assert found == [] or (not erd_available() and {d.code for d in found} == {"missing-extra"})


@pytest.mark.robots
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra (example-robot-data)")
def test_talos_profile_against_example_robot_data():
    report = validate(ROBOTS / "talos.yaml", root=ROBOTS)
    # talos_full_v2's imu_link has a visual mesh only (warned of)
    assert [d.code for d in report.diagnostics] in ([], ["visual-only-link"]), [
        d.format() for d in report.diagnostics
    ]
    from kbtool.knowledge.robot_files import robot_files
    from kbtool.knowledge.srdf import srdf_group_states

    profile = RobotProfile.model_validate(read_yaml(ROBOTS / "talos.yaml").data)
    files = robot_files(profile, ROBOTS / "talos.yaml", ROBOTS)
    assert files.urdf.name == "talos_full_v2.urdf"  # its fingers mimic the gripper joint
    states = srdf_group_states(files.srdf)
    assert states["half_sitting"]["leg_left_4_joint"] == [0.859395]
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(files.urdf), pin.JointModelFreeFlyer())
    for frame in [h.frame for h in profile.hands] + [f.frame for f in profile.feet]:
        assert model.existFrame(frame)
    mesh = files.resolve_uri(
        "package://example-robot-data/robots/talos_data/meshes/torso/torso_2.STL"
    )
    assert mesh.is_file()
    # talos_full_v2 writes package:///example-robot-data/... (an empty host): the same file
    assert (
        files.resolve_uri(
            "package:///example-robot-data/robots/talos_data/meshes/torso/torso_2.STL"
        )
        == mesh
    )


def test_posture_weights(tmp_path):
    import dataclasses
    import shutil

    from kbtool.knowledge.robot_loading import load_robot
    from kbtool.planning.ik import posture_costs
    from kbtool.planning.robot_model import load_robot_model

    rm = load_robot_model(load_robot(ROBOTS / "kbhumanoid.yaml"))
    profile = rm.robot.profile  # frozen: the changed weights make a new profile
    weights = {**profile.posture_weights, "*_knee": 4.0, "l_*": 2.0}
    robot = dataclasses.replace(
        rm.robot, profile=profile.model_copy(update={"posture_weights": weights})
    )
    cost = posture_costs(dataclasses.replace(rm, robot=robot), 1e-3)
    by_name = {
        rm.model.names[j]: cost[rm.model.joints[j].idx_v - 6] for j in range(2, rm.model.njoints)
    }
    assert by_name["r_knee"] == pytest.approx(4e-3)
    assert by_name["l_knee"] == pytest.approx(2e-3)  # the last matching pattern wins
    assert by_name["r_elbow"] == pytest.approx(1e-3)
    # a pattern that matches no joint is an error at its line
    shutil.copytree(ROBOTS / "kbhumanoid", tmp_path / "kbhumanoid")
    text = (ROBOTS / "kbhumanoid.yaml").read_text()
    line = 'posture_weights: {"?_shoulder_roll": 3.0}'
    assert line in text
    (tmp_path / "kbhumanoid.yaml").write_text(text.replace(line, 'posture_weights: {"leg_*": 3.0}'))
    report = validate(tmp_path / "kbhumanoid.yaml", root=tmp_path)
    [d] = report.diagnostics
    assert d.code == "unknown-joint" and "'leg_*' matches no joint" in d.problem
    assert d.line == text[: text.index(line)].count("\n") + 1


NEW_HUMANOIDS = ["romeo.yaml", "g1.yaml"]


@pytest.mark.robots
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
@pytest.mark.parametrize("profile", NEW_HUMANOIDS)
def test_the_other_humanoids_validate_clean(profile):
    report = validate(ROBOTS / profile)
    # G1's URDF gives some links (the waist, the hands' palms) visual meshes only: the
    # planner checks them with those, and validate says so
    others = [d for d in report.diagnostics if d.code != "visual-only-link"]
    assert not others, "\n".join(d.format() for d in others)


_POUR_FAILS = pytest.mark.xfail(
    strict=True,
    reason="Romeo: held the knowledge's way up, its whole-body IK reaches the bottle's "
    "pregrasp by folding at the hips (HipPitch at its -1.71 rad limit) and its torso goes "
    "into the bar counter (reach:pregrasp, collision), also stepped in 3.3 cm; turned over "
    "(thumb down) it stops 1-15 cm short on balance at manipulate[0], or its body touches "
    "the right elbow.  Open",
)


@pytest.mark.robots
@pytest.mark.slow
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
@pytest.mark.parametrize(
    ("profile", "instance", "motion"),
    [
        pytest.param("romeo.yaml", "tea_bottle", "pour", marks=_POUR_FAILS),
        ("g1.yaml", "tea_bottle", "pour"),  # thumb down: the handle turned over
        ("romeo.yaml", "cup", "wash"),
        ("g1.yaml", "cup", "wash"),
    ],
)
def test_the_other_humanoids_pour_into_the_cup_and_wash_it_from_their_profiles_only(
    kitchen_kb, tmp_path, profile, instance, motion
):
    from kbtool.knowledge.robot_loading import load_robot
    from kbtool.planning.plan_output import plan_json, write_plan
    from kbtool.planning.planner import plan
    from kbtool.planning.robot_model import load_robot_model

    from .fk_checks import check_plan_by_fk, read_trajectory_csv, sole_drift

    rm = load_robot_model(load_robot(ROBOTS / profile))
    p = plan(
        kitchen_kb,
        rm,
        PlanRequest(instance=instance, motion=motion, target="cup" if motion == "pour" else None),
    )
    check_plan_by_fk(rm, p)
    if motion == "pour":  # into the cup: its mouth over the cup's opening, by FK
        from .test_motion_targets import check_pour_into_cup

        check_pour_into_cup(kitchen_kb, rm, p)
    assert p.trajectory is not None and len(p.trajectory.times) > len(p.keys)
    assert plan_json(rm, p, 20.0)["footsteps"] == []  # it stands at one spot
    # like kbhumanoid's and Talos's plans: the soles by FK at every sample of
    # trajectory.csv hold within 1 mm (G1's reach from its hanging arms slid them
    # by 6-10 cm before the tracker's feet Newton steps: README, "Robot profiles")
    write_plan(rm, p, tmp_path, 20.0)
    times, qs, _ = read_trajectory_csv(tmp_path / "trajectory.csv")
    standing, height = sole_drift(rm, times, qs, [k.t for k in p.keys])
    assert standing < 1e-3 and height < 1e-3, (standing, height)
    # and the independent checkers: no hand or held object 1 mm into anything, the
    # fingers on what they hold; ZMP, accelerations and continuity
    from .dynamics_checks import RobotDynamics, assert_executable, check_plan_folder
    from .physical_checks import RobotShapes, check_plan_contacts

    report, _ = check_plan_contacts(
        RobotShapes(rm.robot),
        kitchen_kb,
        tmp_path / "plan.json",
        not_solid=frozenset({"water_flow"}),
    )
    depth, pair, t = report.worst()
    assert depth <= 1e-3, f"{pair} {depth * 1000:.1f} mm deep at t = {t:.2f} s"
    assert report.pads and max(d.depth for d in report.pads.values()) <= 1e-3
    assert_executable(check_plan_folder(RobotDynamics(rm.robot.path), tmp_path))


@pytest.mark.robots
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
def test_a_humanoid_with_rigid_hands_refuses_to_grasp(kitchen_kb):
    """iCub's URDF has no finger joints: validate warns, and the planner says why it cannot."""
    from kbtool.knowledge.robot_loading import load_robot
    from kbtool.planning.feasibility import PlanningError
    from kbtool.planning.planner import plan
    from kbtool.planning.robot_model import load_robot_model

    report = validate(ROBOTS / "icub.yaml")
    assert report.ok and {d.code for d in report.diagnostics} <= {"no-gripper", "visual-only-link"}
    assert sum(d.code == "no-gripper" for d in report.diagnostics) == 2
    rm = load_robot_model(load_robot(ROBOTS / "icub.yaml"))
    with pytest.raises(PlanningError) as e:
        plan(kitchen_kb, rm, PlanRequest(instance="cup", motion="wash"))
    assert e.value.reason == "grasp" and "the right hand of icub has no gripper" in e.value.problem
