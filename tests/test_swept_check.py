"""The straight motion between two trajectory samples, checked for contacts."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.planning.collision import CollisionChecker
from kbtool.planning.robot_model import load_robot_model
from kbtool.planning.swept_check import first_swept_contact, placements, shape_radii, sweeps


def _set(rm, q, name, value):
    q[rm.full.joints[rm.full.getJointId(name)].idx_q] = value


@pytest.fixture(scope="module")
def checker(kitchen_kb, humanoid):
    return CollisionChecker(load_robot_model(humanoid), kitchen_kb)


def _corners(checker, q):
    """(G, 8, 3) every shape's box corners in the world at q (the slow reference)."""
    origins, rotations = placements(checker, q)
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    local = checker.box_centres[:, None, :] + signs[None] * checker.box_halves[:, None, :]
    return np.einsum("gij,gkj->gki", rotations, local) + origins[:, None, :]


def test_the_sweep_bounds_every_box_corner_along_the_straight_motion(checker):
    import pinocchio as pin

    rng = np.random.default_rng(3)
    rm = checker.rm
    for _ in range(5):
        qa = rm.q_ref_full.copy()
        qa[7:] += rng.normal(0.0, 0.3, rm.full.nq - 7)
        qb = qa.copy()
        qb[7:] += rng.normal(0.0, 0.05, rm.full.nq - 7)
        bound = float(sweeps(checker, [qa, qb])[0])
        start = _corners(checker, qa)
        moved = max(
            float(
                np.max(
                    np.linalg.norm(
                        _corners(checker, pin.interpolate(rm.full, qa, qb, u)) - start, axis=2
                    )
                )
            )
            for u in np.linspace(0.0, 1.0, 21)
        )
        assert 0 < moved <= bound + 1e-9
    assert np.all(shape_radii(checker) > 0)


def test_a_contact_half_way_between_two_clear_samples_is_found(checker):
    rm = checker.rm
    middle = rm.q_ref_full.copy()
    _set(rm, middle, "l_shoulder_roll", -0.5)  # the left arm in the chest, half-way
    assert checker.clearance(middle).distance <= 0
    qa, qb = middle.copy(), rm.q_ref_full.copy()
    _set(rm, qa, "l_shoulder_roll", -1.0)
    _set(rm, qa, "l_shoulder_pitch", -1.6)  # raised forward over the chest: clear
    _set(rm, qb, "l_shoulder_roll", 0.0)
    _set(rm, qb, "l_shoulder_pitch", 1.6)  # the mirror: the midpoint is ``middle``
    if checker.clearance(qa).distance <= 0 or checker.clearance(qb).distance <= 0:
        pytest.skip("the ends touch on this robot")  # pragma: no cover - kbhumanoid's are clear
    found = first_swept_contact(checker, [qa, qb])
    assert found is not None
    k, u, distance, part, obstacle = found
    assert k == 0 and 0 < u < 1 and distance <= 0
    assert first_swept_contact(checker, [rm.q_ref_full, rm.q_ref_full]) is None
