"""kbtool.simulation.mjcf_robot: robots from their URDFs stand on their own feet in MuJoCo."""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
mujoco = pytest.importorskip("mujoco")

from kbtool.knowledge.knowledge_base import load_knowledge  # noqa: E402
from kbtool.knowledge.robot_loading import load_robot  # noqa: E402
from kbtool.simulation.measures import floor_contacts, hull_margin  # noqa: E402
from kbtool.simulation.mjcf_robot import MIN_MASS, joint_hops, resting_self_contacts  # noqa: E402
from kbtool.simulation.sim_model import build_simulation  # noqa: E402

from .conftest import KITCHEN, ROBOTS, erd_available  # noqa: E402

CHAIN = """<mujoco><worldbody>
  <body name="a"><freejoint/><geom size="0.1"/>
    <body name="b"><joint type="hinge"/><geom size="0.1"/>
      <body name="b_fixed"><geom size="0.05"/>
        <body name="c"><joint type="hinge"/><geom size="0.1"/>
          <body name="d"><joint type="hinge"/><geom size="0.1"/></body>
        </body>
      </body>
    </body>
  </body>
</worldbody></mujoco>"""


def test_joint_hops_count_moving_joints_not_fixed_links():
    m = mujoco.MjModel.from_xml_string(CHAIN)
    hops = {(x, y): joint_hops(m, m.body(x).id, m.body(y).id) for x in "ab" for y in "bcd"}
    assert joint_hops(m, m.body("b").id, m.body("b_fixed").id) == 0
    assert hops[("b", "d")] == 2  # the fixed link between them is no joint
    assert joint_hops(m, m.body("b_fixed").id, m.body("d").id) == 2
    assert hops[("a", "d")] == 3 and hops[("a", "b")] == 1


def stand(robot_file, tmp_path, seconds: float = 3.0) -> dict[str, float]:
    """The robot put in its reference posture on the floor, left to stand: what it did."""
    robot = load_robot(robot_file)
    sim = build_simulation(load_knowledge(KITCHEN), robot, tmp_path)
    names = [s.joint for s in sim.servos]
    ref = robot.reference_joints()
    q = np.array(
        [0.0, 0.0, robot.base_height(), 0.0, 0.0, 0.0, 1.0, *(ref.get(n, 0.0) for n in names)]
    )
    sim.set_configuration(names, q)
    z0 = sim.base_pose()[2, 3]
    tilt, margin = 0.0, np.inf
    for _ in range(int(seconds / 0.5)):
        sim.settle(0.5)
        base = sim.base_pose()
        tilt = max(tilt, float(np.arccos(np.clip(base[2, 2], -1.0, 1.0))))
        pts, _ = floor_contacts(sim)
        margin = min(
            margin, hull_margin(pts, sim.data.subtree_com[sim.body_id(robot.profile.base_link)][:2])
        )
    error = np.abs(sim.data.ctrl - sim.data.qpos[sim.joint_qpos])
    legs = [i for i, s in enumerate(sim.servos) if s.joint.startswith(("leg_", "torso_"))]
    return {
        "tilt": tilt,
        "drop": z0 - sim.base_pose()[2, 3],
        "margin": margin,
        "leg_error": float(error[legs].max()) if legs else 0.0,
        "t": float(sim.data.time),
    }


@pytest.mark.slow
def test_kbhumanoid_stands(tmp_path):
    got = stand(ROBOTS / "kbhumanoid.yaml", tmp_path)
    assert got["t"] >= 2.99 and got["tilt"] < np.radians(1.0) and abs(got["drop"]) < 0.01
    assert got["margin"] > 0.03


@pytest.mark.slow
@pytest.mark.robots
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
@pytest.mark.parametrize("name", ["talos", "romeo", "g1"])
def test_real_robots_stand_in_their_reference_posture(name, tmp_path):
    got = stand(ROBOTS / f"{name}.yaml", tmp_path)
    assert got["t"] >= 2.99 and got["tilt"] < np.radians(1.0) and abs(got["drop"]) < 0.01
    assert got["margin"] > 0.02  # the CoM well inside the feet's floor contacts
    if name == "talos":  # stiff leg and torso servos: the posture hardly sags
        assert got["leg_error"] < 0.005


@pytest.mark.robots
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
def test_a_massless_floating_base_gets_a_least_mass(tmp_path):
    robot = load_robot(ROBOTS / "romeo.yaml")  # Romeo's base_link has no <inertial>
    sim = build_simulation(load_knowledge(KITCHEN), robot, tmp_path)
    assert sim.model.body_mass[sim.body_id("base_link")] == pytest.approx(MIN_MASS)


@pytest.mark.robots
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
def test_talos_wrist_sensor_link_never_pushes_its_forearm(tmp_path):
    from kbtool.simulation.mjcf_robot import robot_spec

    robot = load_robot(ROBOTS / "talos.yaml")
    rs = robot_spec(robot, tmp_path)
    pairs = set(resting_self_contacts(robot, rs.spec))
    # two moving joints apart, with a fixed link between: the planner does not check them either
    assert ("arm_right_5_link", "wrist_right_ft_link") in pairs
    assert ("arm_right_4_link", "wrist_right_ft_link") not in pairs


def test_finger_pads_resist_twisting_and_other_links_keep_point_friction(tmp_path):
    from kbtool.simulation.mjcf_robot import PAD_CONDIM, PAD_TORSION

    robot = load_robot(ROBOTS / "kbhumanoid.yaml")
    m = build_simulation(load_knowledge(KITCHEN), robot, tmp_path).model
    pads = {n for h in robot.profile.hands for n in h.contacts}
    colliding = [g for g in range(m.ngeom) if m.geom_contype[g] or m.geom_conaffinity[g]]
    by_body = {m.body(int(m.geom_bodyid[g])).name: g for g in colliding}
    assert pads <= set(by_body)
    for name, g in by_body.items():
        if name in pads:
            assert m.geom_condim[g] == PAD_CONDIM and m.geom_friction[g][1] == PAD_TORSION
        elif name.startswith(("l_", "r_", "base")):
            assert m.geom_condim[g] == 3, name
