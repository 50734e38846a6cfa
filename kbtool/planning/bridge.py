"""Samples between two trajectory samples whose straight motion touches.

A controller moves the joints along the straight line between two samples; an
arm that swings fast (its joints at their per-sample limits) can sweep a
finger 20-80 mm between two samples and cut a corner the samples clear.  The
bridge tracks new samples from the first sample to the second with the
hands along the straight line (and shortest rotation) between their poses at
the two, the feet held and the collision barrier on, each no farther than
:data:`~kbtool.planning.swept_check.STEP` of hand travel from the last: a
straight hand path between two clear poses stays clear of a convex corner.
"""

from __future__ import annotations

import numpy as np

from kbtool.planning.barriers.collision_barrier import CollisionBarrier
from kbtool.planning.collision import CollisionChecker
from kbtool.planning.ik import IkSettings, grasp_frames
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.swept_check import STEP, Contact, first_swept_contact, sweeps
from kbtool.planning.tracker import Tracker


def bridge(
    rm: RobotModel,
    settings: IkSettings,
    barrier: CollisionBarrier | None,
    feet: list[np.ndarray],
    ends: tuple[np.ndarray, np.ndarray],
    count: int,
) -> list[np.ndarray]:
    """``count - 1`` full configurations tracked between ``ends`` (two (nq_full,) samples).

    Args:
        rm: the robot model.
        settings: IK settings.
        barrier: the collision barrier (None: off).
        feet: the stance's foot poses (4, 4 each), held.
        ends: the two samples, full configurations.
        count: the motion is split into this many steps.

    Returns:
        The configurations at ``1/count .. (count-1)/count`` of the way; the
        locked joints (grippers) interpolated linearly.
    """
    import pinocchio as pin

    qa_full, qb_full = ends
    tracker = Tracker(rm, settings, feet)
    q = qa_full[tracker.index]
    Fa, Fb = grasp_frames(rm, q), grasp_frames(rm, qb_full[tracker.index])
    from kbtool.planning.trajectory import interpolate_pose

    out = []
    for j in range(1, count):
        u = j / count
        targets = {h: interpolate_pose(Fa[h], Fb[h], u) for h in Fa}
        q_lin = pin.interpolate(rm.full, qa_full, qb_full, u)
        q = tracker.follow(q, targets, q_lin[tracker.index], barrier)
        q_full = q_lin.copy()
        q_full[tracker.index] = q
        out.append(q_full)
    return out


#: Rounds of bridging: a bridge's own motions are checked and bridged again.
ROUNDS = 3

#: Most samples one bridge inserts.
MOST = 40


def bridged(
    rm: RobotModel,
    settings: IkSettings,
    barrier: CollisionBarrier | None,
    feet: list[np.ndarray],
    samples: tuple[list[np.ndarray], list[float], np.ndarray],
    checker: CollisionChecker,
) -> tuple[list[np.ndarray], list[float], float, Contact | None]:
    """A segment's samples with bridges where the straight motion between two touches.

    Args:
        rm: the robot model.
        settings: IK settings.
        barrier: the collision barrier (None: off).
        feet: the stance's foot poses, held.
        samples: the segment's samples (full configurations, the last key
            posture left out), their fractions of the way (in [0, 1)) and the
            last key posture.
        checker: checks the motions between samples.

    Each bridged step is given the time of the interval it splits, so the
    segment gets longer (TOPP-RA's grid stays even; it fails on steps of a few
    milliseconds between tracked samples).

    Returns:
        The samples, their fractions of the way, the segment's new duration
        over its old, and the first contact still left (None: clear).
    """
    seg, us, q_end = list(samples[0]), list(samples[1]), samples[2]
    end = 1.0
    contact = first_swept_contact(checker, [*seg, q_end])
    for _ in range(ROUNDS):
        if contact is None:
            break
        k = contact[0]
        qs = [*seg, q_end]
        count = min(MOST, max(2, int(np.ceil(float(sweeps(checker, qs[k : k + 2])[0]) / STEP))))
        new = bridge(rm, settings, barrier, feet, (qs[k], qs[k + 1]), count)
        u0, u1 = us[k], us[k + 1] if k + 1 < len(us) else end
        h = u1 - u0  # each bridged step gets the interval's time: TOPP-RA's grid stays even
        seg[k + 1 : k + 1] = new
        us = [
            *us[: k + 1],
            *(u0 + h * j for j in range(1, count)),
            *(u + h * (count - 1) for u in us[k + 1 :]),
        ]
        end += h * (count - 1)
        contact = first_swept_contact(checker, [*seg, q_end])
    return seg, [u / end for u in us], end, contact


__all__ = ["MOST", "ROUNDS", "bridge", "bridged"]
