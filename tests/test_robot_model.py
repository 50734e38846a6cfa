"""kbtool.planning.robot_model: pinocchio models from the profiles."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.knowledge.robot_loading import load_robot
from kbtool.planning.robot_model import load_robot_model

from .conftest import ROBOTS, erd_available


def test_kbhumanoid_model(humanoid):
    rm = load_robot_model(humanoid)
    assert rm.full.nv - 6 == 34 and rm.model.nv - 6 == 30
    assert rm.locked == {
        "l_gripper": 0.05,
        "l_gripper_mimic": 0.05,
        "r_gripper": 0.05,
        "r_gripper_mimic": 0.05,
    }
    assert rm.mimics["r_gripper"] == [("r_gripper_mimic", 1.0, 0.0)]
    qf = rm.full_configuration(rm.q_ref, {"r_gripper": 0.02})
    np.testing.assert_allclose(qf[:7], rm.q_ref[:7])
    assert qf[rm.full.joints[rm.full.getJointId("r_gripper")].idx_q] == 0.02
    # the mimic finger follows its gripper joint (the URDF's <mimic>)
    assert qf[rm.full.joints[rm.full.getJointId("r_gripper_mimic")].idx_q] == 0.02
    assert len(rm.joint_names()) == 30


@pytest.mark.robots
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
def test_talos_model_stands_on_its_soles():
    import pinocchio as pin

    rm = load_robot_model(load_robot(ROBOTS / "talos.yaml"))
    data = rm.model.createData()
    pin.framesForwardKinematics(rm.model, data, rm.q_ref)
    for foot in rm.robot.profile.feet:
        assert abs(data.oMf[rm.model.getFrameId(foot.frame)].translation[2]) < 1e-3
