"""kbtool.planning.barriers.support_polygon_barrier: h(q) and its Jacobian against plain ways."""

from __future__ import annotations

import numpy as np

from kbtool.planning.barriers import SupportPolygonBarrier
from kbtool.planning.robot_model import load_robot_model
from kbtool.planning.support_polygon import com_margin, foot_corners, support_polygon


def test_barrier_is_the_margin_less_the_required_one_and_its_jacobian_matches(humanoid):
    import pink
    import pinocchio as pin

    rm = load_robot_model(humanoid)
    data = rm.model.createData()
    pin.framesForwardKinematics(rm.model, data, rm.q_ref)
    corners = [
        foot_corners(
            data.oMf[rm.model.getFrameId(f.frame)].homogeneous, tuple(f.size), f.offset.matrix()
        )
        for f in rm.robot.profile.feet
    ]
    planes = support_polygon(np.concatenate(corners))
    barrier = SupportPolygonBarrier(planes, margin=0.015)
    q = pin.integrate(rm.model, rm.q_ref, np.random.default_rng(0).normal(0, 0.05, rm.model.nv))
    config = pink.Configuration(rm.model, rm.model.createData(), q)
    h = barrier.compute_barrier(config)
    com = pin.centerOfMass(rm.model, rm.model.createData(), q)
    assert np.isclose(h.min(), com_margin(planes, com[:2]) - 0.015)
    J = barrier.compute_jacobian(config)
    eps = 1e-6
    for i in (0, 1, 6, 10):  # base x, base y and two leg joints
        dv = np.zeros(rm.model.nv)
        dv[i] = eps
        q2 = pin.integrate(rm.model, q, dv)
        h2 = barrier.compute_barrier(pink.Configuration(rm.model, rm.model.createData(), q2))
        np.testing.assert_allclose((h2 - h) / eps, J[:, i], atol=1e-4)
