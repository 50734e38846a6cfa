"""The issue's check of a plan, by forward kinematics on its output joint angles."""

from __future__ import annotations

import numpy as np

from kbtool.planning.ik import grasp_error
from kbtool.planning.plan_output import within_limits


def check_plan_by_fk(rm, p):
    """Every key posture: each hand's fitted grasp frame with a target within 1 mm and
    1 deg of it (free axes exempt), the CoM at least 1 cm inside the support polygon, every joint
    within its limits and a positive clearance."""
    import pinocchio as pin

    data = rm.full.createData()
    hands = {h.name: h for h in rm.robot.profile.hands}
    axes = {p.hand: p.free_axis}
    for k in p.keys:
        assert within_limits(rm, k.q), k.label
        assert k.com_margin >= 0.01, (k.label, k.com_margin)
        assert k.clearance > 0, (k.label, k.clearance)
        pin.framesForwardKinematics(rm.full, data, k.q)
        for name, target in k.targets.items():
            h = hands[name]
            T = data.oMf[rm.full.getFrameId(h.frame)].homogeneous @ h.grasp_offset.matrix()
            # the grasp fitted to the handle holds it off the profile's grasp frame
            T[:3, 3] += T[:3, :3] @ np.asarray(p.grasps.get(name, {}).get("shift_m", [0, 0, 0]))
            axis = axes[name] if name == p.hand else p.held_free_axis
            pos, rot = grasp_error(T, target, axis)
            assert pos < 1e-3 and np.degrees(rot) < 1.0, (k.label, name, pos, np.degrees(rot))


def pour_geometry(rm, data, T_bottle0, T_bottle_mouth, T_cup, T_cup_mouth):
    """The pour as forward kinematics sees it in a plan's output (``plan.json`` data).

    The bottle is taken rigidly in the hand at the ``grasp`` key posture, where it
    stands at ``T_bottle0``; at every trajectory sample after that its mouth
    (``T_bottle_mouth`` in the bottle frame) is compared with the cup's axis and
    rim (``T_cup_mouth`` in the cup frame at ``T_cup``).  Nothing of the
    planner's own report is used.

    Returns:
        (S,) tilt of the bottle's axis from vertical [deg], (S,) horizontal
        distance of its mouth from the cup's axis [m], (S,) height of its mouth
        above the rim [m], for the samples after the grasp.
    """
    import pinocchio as pin

    hand = next(h for h in rm.robot.profile.hands if h.name == data["hand"])
    fid = rm.full.getFrameId(hand.frame)
    fdata = rm.full.createData()

    def hand_pose(q):
        pin.framesForwardKinematics(rm.full, fdata, np.asarray(q))
        return fdata.oMf[fid].homogeneous

    grasp = next(k for k in data["keyframes"] if k["label"] == "grasp")
    q_grasp = np.array(
        grasp["base"]["xyz"] + grasp["base"]["quat"] + list(grasp["joints"].values())
    )
    T_hand_bottle = np.linalg.inv(hand_pose(q_grasp)) @ T_bottle0
    rim = T_cup @ T_cup_mouth
    times = np.asarray(data["trajectory"]["times"])
    tilt, off, above = [], [], []
    for t, q in zip(times, data["trajectory"]["q"], strict=True):
        if t < grasp["t"]:
            continue
        T_b = hand_pose(q) @ T_hand_bottle
        mouth = (T_b @ T_bottle_mouth)[:3, 3]
        tilt.append(np.degrees(np.arccos(np.clip(T_b[2, 2], -1, 1))))
        d = mouth - rim[:3, 3]
        axis = rim[:3, 2]
        off.append(float(np.linalg.norm(d - (d @ axis) * axis)))
        above.append(float(d @ axis))
    return np.array(tilt), np.array(off), np.array(above)


def read_trajectory_csv(path):
    """``(times (T,), q (T, nq_full), joint names)`` from a ``trajectory.csv``."""
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    rows = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    return rows[:, 0], rows[:, 1:], header[8:]


def sole_drift(rm, times, qs, key_times):
    """Soles by FK at every sample of a trajectory, against the key postures they stand between.

    Between two key times whose soles are within 1 mm of each other (standing),
    every sample's soles are compared with those at the first, and their height
    with the floor's; the others are walks, whose steps lift the feet (see
    ``tests/walk_checks.py`` for their soles).

    Returns:
        (largest sole displacement while standing [m], largest sole height off the
        floor while standing [m]).
    """
    import pinocchio as pin

    data = rm.full.createData()
    fids = [rm.full.getFrameId(f.frame) for f in rm.robot.profile.feet]

    def soles(q):
        pin.framesForwardKinematics(rm.full, data, q)
        return np.array([data.oMf[f].translation for f in fids])

    at = {float(t): soles(q) for t, q in zip(times, qs, strict=True)}
    floor = soles(qs[0])[:, 2]
    key_soles = [at[min(at, key=lambda s: abs(s - k))] for k in key_times]
    standing, height = 0.0, 0.0
    for (t0, t1), S0, S1 in zip(
        zip(key_times, key_times[1:], strict=False), key_soles, key_soles[1:], strict=False
    ):
        walk = np.abs(S1 - S0).max() > 1e-3
        for t, S in at.items():
            if t0 - 1e-9 <= t <= t1 + 1e-9 and not walk:
                height = max(height, float(np.abs(S[:, 2] - floor).max()))
                standing = max(standing, float(np.linalg.norm(S - S0, axis=1).max()))
    return standing, height


def hold_drift(rm, data, hand=None, start="grasp", end="release"):
    """How far a held object moves in the hand over a plan's trajectory, by FK.

    From the key posture ``start`` to ``end`` (``data`` is ``plan.json``) the
    object's pose at each trajectory sample is its key-frame motion: the key
    postures' ``T_world_object`` interpolated at the sample's time (position
    linearly, orientation along the shortest rotation).  The transform from the
    hand's grasp frame (FK on the sample's joint angles) to that pose is
    compared with the one at ``start``.

    Returns:
        (largest position change [m], largest rotation change [deg]) of the
        hand-to-object transform over the hold.
    """
    import pinocchio as pin

    hand = hand or data["hand"]
    h = next(h for h in rm.robot.profile.hands if h.name == hand)
    fid = rm.full.getFrameId(h.frame)
    fdata = rm.full.createData()
    offset = h.grasp_offset.matrix()
    keys = data["keyframes"]
    # the object's key-frame motion is interpolated in the planned time, the path's
    # parameter (the dynamic retiming moves the samples' times along it, not linearly)
    tkey = "t_planned" if "t_planned" in keys[0] else "t"
    samples = data["trajectory"].get("planned_times") or data["trajectory"]["times"]
    t0 = next(k[tkey] for k in keys if k["label"] == start)
    t1 = next(k[tkey] for k in keys if k["label"] == end)
    posed = [(k[tkey], np.asarray(k["T_world_object"])) for k in keys if "T_world_object" in k]
    key_t = np.array([t for t, _ in posed])

    def object_at(t):
        j = int(np.clip(np.searchsorted(key_t, t, side="right") - 1, 0, len(posed) - 2))
        (ta, A), (tb, B) = posed[j], posed[j + 1]
        u = 0.0 if tb <= ta else float(np.clip((t - ta) / (tb - ta), 0.0, 1.0))
        out = np.eye(4)
        out[:3, 3] = (1 - u) * A[:3, 3] + u * B[:3, 3]
        out[:3, :3] = A[:3, :3] @ pin.exp3(u * pin.log3(A[:3, :3].T @ B[:3, :3]))
        return out

    ref, pos, rot = None, 0.0, 0.0
    for t, q in zip(samples, data["trajectory"]["q"], strict=True):
        if not t0 - 1e-9 <= t <= t1 + 1e-9:
            continue
        pin.framesForwardKinematics(rm.full, fdata, np.asarray(q))
        X = np.linalg.inv(fdata.oMf[fid].homogeneous @ offset) @ object_at(t)
        if ref is None:
            ref = X
        pos = max(pos, float(np.linalg.norm(X[:3, 3] - ref[:3, 3])))
        rot = max(rot, float(np.degrees(np.linalg.norm(pin.log3(ref[:3, :3].T @ X[:3, :3])))))
    return pos, rot
