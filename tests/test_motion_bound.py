"""kbtool.planning.motion_bound: no robot shape moves farther than the bound says."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.planning.collision import local_boxes
from kbtool.planning.motion_bound import displacement_bound, joint_reaches
from kbtool.planning.robot_model import load_robot_model


@pytest.fixture(scope="module")
def rm(humanoid):
    return load_robot_model(humanoid)


def _box_corners(rm, geom, centres, halves, q):
    """(G * 8, 3) every shape's bounding box corners in the world at ``q`` [m] (reference)."""
    import itertools

    import pinocchio as pin

    data, gdata = rm.full.createData(), geom.createData()
    pin.forwardKinematics(rm.full, data, q)
    pin.updateGeometryPlacements(rm.full, data, geom, gdata)
    signs = np.array(list(itertools.product((-1, 1), repeat=3)))
    out = []
    for g in range(len(geom.geometryObjects)):
        M = gdata.oMg[g]
        local = centres[g] + signs * halves[g]
        out.append(local @ M.rotation.T + M.translation)
    return np.concatenate(out)


def test_the_bound_holds_for_random_changes(rm):
    geom = rm.collision_model.geom
    centres, halves = local_boxes(geom)
    reaches = joint_reaches(rm, geom, centres, halves)
    assert np.all(reaches >= 0) and np.all(np.isfinite(reaches))
    rng = np.random.default_rng(7)
    qa = rm.q_ref_full.copy()
    pa = _box_corners(rm, geom, centres, halves, qa)
    for _ in range(20):
        qb = qa.copy()
        qb[:3] += rng.normal(0, 0.01, 3)
        qb[7:] += rng.normal(0, 0.05, len(qb) - 7)
        moved = np.max(np.linalg.norm(_box_corners(rm, geom, centres, halves, qb) - pa, axis=1))
        bound = displacement_bound(rm, reaches, qa, qb)
        assert moved <= bound + 1e-12
        assert bound < 20 * moved  # and not uselessly loose
    assert displacement_bound(rm, reaches, qa, qa) == 0.0
