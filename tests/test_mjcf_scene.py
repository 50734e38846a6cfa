"""kbtool.simulation: the knowledge's scene and the robot as one MuJoCo model."""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
mujoco = pytest.importorskip("mujoco")

from kbtool.knowledge.knowledge_base import load_knowledge  # noqa: E402
from kbtool.knowledge.robot_loading import load_robot  # noqa: E402
from kbtool.knowledge.schema.object import DEFAULT_DENSITY  # noqa: E402
from kbtool.knowledge.schema.robot import Servo, ServoGain  # noqa: E402
from kbtool.simulation.mjcf_robot import FREE_JOINT, servo_gains  # noqa: E402
from kbtool.simulation.mjcf_scene import object_mass  # noqa: E402
from kbtool.simulation.sim_model import build_simulation  # noqa: E402

from .conftest import KITCHEN, ROBOTS  # noqa: E402


@pytest.fixture(scope="module")
def sim(tmp_path_factory):
    kb = load_knowledge(KITCHEN)
    return build_simulation(
        kb, load_robot(ROBOTS / "kbhumanoid.yaml"), tmp_path_factory.mktemp("w")
    )


def test_movable_objects_are_free_bodies_with_the_knowledges_mass(sim):
    m = sim.model
    for name, mass in (("cup", 0.20), ("tea_bottle", 0.53), ("kettle", 0.9)):
        body = m.body(sim.scene[name].body)
        assert sim.scene[name].kind == "free"
        assert m.body_mass[body.id] == pytest.approx(mass)
        assert m.jnt_type[m.body_jntadr[body.id]] == mujoco.mjtJoint.mjJNT_FREE
    assert sim.scene["bar_counter"].kind == "fixed"
    assert m.body_jntnum[m.body(sim.scene["bar_counter"].body).id] == 0


def test_without_a_mass_the_density_gives_it(tmp_path):
    kb = load_knowledge(KITCHEN)
    mesh = kb.geometry("cup").mesh
    data = kb.instance("cup").knowledge.model_copy(update={"mass": None})
    entry = kb.instance("cup")
    object.__setattr__(entry, "knowledge", data)  # the entry is frozen; this copy is the test's
    mass, com, inertia = object_mass(kb, "cup")
    assert mass == pytest.approx(DEFAULT_DENSITY * mesh.volume)
    # the open cup's material: the outer cylinder less its hollow (wall 4 mm, bottom 6 mm)
    R, L, r, b = 0.04, 0.10, 0.036, 0.006
    outer, hollow = R * R * L, r * r * (L - b)
    want = (outer * L / 2 - hollow * (b + L) / 2) / (outer - hollow)
    assert com[2] == pytest.approx(want, abs=1e-3)
    assert np.all(np.linalg.eigvalsh(inertia) > 0)


def test_water_is_drawn_never_touched(sim):
    assert sim.scene["water_flow"].kind == "visual" and sim.scene["water_flow"].body is None
    m = sim.model
    static = [g for g in range(m.ngeom) if m.body(m.geom_bodyid[g]).name == "obj/water_flow"]
    assert static and all(m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0 for g in static)


def test_the_lever_keeps_its_joint_limits_and_damping(sim):
    m = sim.model
    j = m.joint(sim.scene["water_outlet"].joints["lever_joint"])
    assert list(m.jnt_range[j.id]) == pytest.approx([0.0, 0.7])
    assert m.dof_damping[j.dofadr[0]] == pytest.approx(0.05)
    assert m.dof_frictionloss[j.dofadr[0]] == pytest.approx(0.05)


def test_the_sinks_counter_is_split_into_convex_parts(sim):
    m = sim.model
    body = m.body(sim.scene["kitchen_counter"].body).id
    colliding = [g for g in range(m.ngeom) if m.geom_bodyid[g] == body and m.geom_contype[g]]
    assert len(colliding) > 4


def test_the_robot_stands_free_with_capped_servos_and_no_weld(sim):
    m = sim.model
    assert m.joint(FREE_JOINT).type == mujoco.mjtJoint.mjJNT_FREE
    # both hands have fingers: no weld grasp (a URDF mimic joint is a joint equality)
    welds = [i for i in range(m.neq) if m.eq_type[i] == mujoco.mjtEq.mjEQ_WELD]
    assert welds == []
    assert m.nu == len(sim.servos) == 34  # 30 DoF, 2 grippers and their 2 mimic fingers
    knee = next(i for i, s in enumerate(sim.servos) if s.joint == "l_knee")
    assert m.actuator_forcerange[knee] == pytest.approx([-300.0, 300.0])
    assert sim.servos[knee].kp == pytest.approx(20.0 * 300.0)
    assert set(sim.cameras) == {"left", "right"}


def test_servo_gains_from_effort_and_patterns():
    servo = Servo(gains={"*gripper": ServoGain(kp=50.0, kd=1.0)})
    got = {s.joint: s for s in servo_gains(servo, {"knee": 300.0, "l_gripper": 10.0, "x": 0.0})}
    assert got["knee"].kp == 6000.0 and got["knee"].kd == pytest.approx(300.0)
    assert (got["l_gripper"].kp, got["l_gripper"].kd, got["l_gripper"].effort) == (50.0, 1.0, 10.0)
    assert got["x"].effort == 100.0  # no effort in the URDF: an assumed cap


def test_a_fingerless_hand_gets_a_declared_weld(tmp_path):
    import shutil

    import yaml

    shutil.copytree(ROBOTS / "kbhumanoid", tmp_path / "kbhumanoid")
    doc = yaml.safe_load((ROBOTS / "kbhumanoid.yaml").read_text())
    del doc["hands"][1]["gripper"]
    (tmp_path / "r.yaml").write_text(yaml.safe_dump(doc))
    s = build_simulation(load_knowledge(KITCHEN), load_robot(tmp_path / "r.yaml"), tmp_path)
    assert ("right", "cup") in s.welds and ("left", "cup") not in s.welds
    assert not s.data.eq_active[s.welds[("right", "cup")]]


def test_the_rendered_cameras_agree_with_the_calibration_given_to_recognition(sim):
    # every depth pixel is where a ray cast through K^-1 (u, v, 1) from the optical
    # frame hits first (REP-103 axes, fovy from fy, cx, cy at the centre); the right
    # camera sits at the baseline the calibration's P gives
    from kbtool.sensors.calibration import read_calibration
    from kbtool.simulation.pictures import Pictures

    cal = read_calibration(sim.robot.calibration_path("left"))
    right = read_calibration(sim.robot.calibration_path("right"))
    mujoco.mj_forward(sim.model, sim.data)
    pictures = Pictures(sim)
    try:
        left_image = pictures.camera("left", cal.width, cal.height)
        right_image = pictures.camera("right", right.width, right.height)
    finally:
        pictures.close()
    K = np.asarray(cal.K)
    rng = np.random.default_rng(2)
    uv = np.stack([rng.integers(0, cal.width, 60), rng.integers(0, cal.height, 60)], axis=1)
    T = left_image.T_world_cam
    groups = np.array([1, 1, 1, 0, 1, 1], dtype=np.uint8)  # what pictures show
    head = int(sim.model.body(sim.robot.profile.head_frame).id)  # the cameras sit inside it
    checked = 0
    for u, v in uv:
        ray = T[:3, :3] @ np.linalg.solve(K, [u, v, 1.0])  # pixel centres at integers (OpenCV)
        gid = np.zeros(1, dtype=np.int32)
        t = mujoco.mj_ray(sim.model, sim.data, T[:3, 3], ray, groups, 1, head, gid)
        depth = float(left_image.depth[v, u])
        if t < 0 or depth > 20.0:
            continue
        checked += 1
        assert depth == pytest.approx(t, abs=0.01, rel=0.01)  # ray's z component is 1
    assert checked > 30
    T_left_right = np.linalg.inv(T) @ right_image.T_world_cam
    np.testing.assert_allclose(T_left_right[:3, :3], np.eye(3), atol=1e-6)
    np.testing.assert_allclose(T_left_right[:3, 3], [right.baseline, 0.0, 0.0], atol=1e-6)
