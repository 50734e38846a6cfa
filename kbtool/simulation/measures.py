"""What is measured at each sample of a simulated step, from the MuJoCo state.

Each function reads the simulation (never changes it) and returns plain
numbers in SI units; :class:`Sample` gathers one sample's measures.  The pass
or fail limits live in :mod:`kbtool.simulation.verdict`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from kbtool.simulation.sim_model import Simulation


@dataclass
class Sample:
    """The measures at one instant.

    Attributes:
        t: plan time [s].
        base_tilt: the base's z axis from the world's z [rad].
        planned_tilt: the plan's base tilt there [rad].
        base_error: distance of the base from the plan's [m].
        com_margin: signed distance of the CoM's floor projection inside the
            convex hull of the robot's floor contacts [m] (-inf: no foot on the floor).
        foot_slip: largest horizontal slide of a foot since it touched down [m].
        penetration: deepest contact penetration [m] (0: none).
        penetration_bodies: the two bodies of that contact.
        torque_ratio: largest servo torque needed over its joint's effort limit (the
            grippers' joints left out: closed on an object they squeeze at their cap).
        torque_joint: the joint of ``torque_ratio``.
        tracking_error: largest joint error against the plan [rad] or [m].
        held: instance -> (position drift [m], rotation drift [rad]) of its pose
            in the hand since the fingers closed.
        moved: instance -> (distance [m], rotation [rad]) from its pose at the step's start.
        joints: instance -> its joints' values [rad] or [m].
        pour: (horizontal distance of the mouth from the opening's axis [m],
            height of the mouth over the opening [m], tilt [rad]), during a pour.
    """

    t: float
    base_tilt: float = 0.0
    planned_tilt: float = 0.0
    base_error: float = 0.0
    com_margin: float = 0.0
    foot_slip: float = 0.0
    penetration: float = 0.0
    penetration_bodies: tuple[str, str] = ("", "")
    torque_ratio: float = 0.0
    torque_joint: str = ""
    tracking_error: float = 0.0
    held: dict[str, tuple[float, float]] = field(default_factory=dict)
    moved: dict[str, tuple[float, float]] = field(default_factory=dict)
    joints: dict[str, dict[str, float]] = field(default_factory=dict)
    pour: tuple[float, float, float] | None = None


def quat_xyzw_tilt(q: np.ndarray) -> float:
    """Tilt of a frame's z axis from the world's z [rad], for a quaternion (4,) xyzw."""
    x, y, _, _ = q / max(float(np.linalg.norm(q)), 1e-12)
    return float(np.arccos(np.clip(1.0 - 2.0 * (x * x + y * y), -1.0, 1.0)))


def hull_margin(points: np.ndarray, p: np.ndarray) -> float:
    """Signed distance of ``p`` (2,) inside the convex hull of ``points`` (N, 2) [m].

    Positive inside.  With fewer than three points (or collinear ones) the
    margin is minus the distance to the points' segment or point.
    """
    if len(points) == 0:
        return -np.inf
    pts = np.unique(np.round(points, 6), axis=0)
    if len(pts) >= 3 and np.linalg.matrix_rank(pts - pts.mean(axis=0), tol=1e-6) == 2:
        from scipy.spatial import ConvexHull

        hull = ConvexHull(pts)
        # hull.equations: n . x + d <= 0 inside, n unit
        return float(-np.max(hull.equations[:, :2] @ p + hull.equations[:, 2]))
    if len(pts) == 1:
        return -float(np.linalg.norm(p - pts[0]))
    a, b = pts[np.argmin(pts @ (pts[-1] - pts[0]))], pts[np.argmax(pts @ (pts[-1] - pts[0]))]
    u = np.clip(np.dot(p - a, b - a) / max(float(np.dot(b - a, b - a)), 1e-12), 0.0, 1.0)
    return -float(np.linalg.norm(p - (a + u * (b - a))))


def floor_contacts(sim: Simulation) -> tuple[np.ndarray, set[int]]:
    """(N, 2) xy of the robot's contacts with the floor [m], and the bodies touching it."""
    m, d = sim.model, sim.data
    floor = m.geom("floor").id
    pts, bodies = [], set()
    for c in d.contact[: d.ncon]:
        g = {int(c.geom1), int(c.geom2)}
        if floor in g:
            other = (g - {floor}).pop() if len(g) == 2 else floor
            body = int(m.geom_bodyid[other])
            if body in sim.robot_bodies:
                pts.append(c.pos[:2].copy())
                bodies.add(body)
    return (np.asarray(pts) if pts else np.zeros((0, 2))), bodies


#: A collision vertex this close to the floor is part of a foot's footprint [m].
FOOTPRINT_HEIGHT = 0.003


def collision_vertices(sim: Simulation, bodies: set[int]) -> dict[int, np.ndarray]:
    """Geom id -> (V, 3) vertices (geom frame) of the bodies' box and mesh collision geoms."""
    m = sim.model
    mujoco_box, mujoco_mesh = 6, 7  # mjGEOM_BOX, mjGEOM_MESH
    out = {}
    for g in range(m.ngeom):
        if int(m.geom_bodyid[g]) not in bodies or not (m.geom_contype[g] or m.geom_conaffinity[g]):
            continue
        if m.geom_type[g] == mujoco_box:
            signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
            out[g] = signs * m.geom_size[g]
        elif m.geom_type[g] == mujoco_mesh:
            mesh = int(m.geom_dataid[g])
            a, n = int(m.mesh_vertadr[mesh]), int(m.mesh_vertnum[mesh])
            out[g] = np.asarray(m.mesh_vert[a : a + n], dtype=float)
    return out


def footprint(sim: Simulation, vertices: dict[int, np.ndarray], bodies: set[int]) -> np.ndarray:
    """(N, 2) xy of the collision vertices of ``bodies`` within a few mm of the floor [m].

    MuJoCo reports a few contact points per convex pair (the deepest ones), so
    their hull can be a sliver of a flat sole; the sole's own vertices on the
    floor give the whole support polygon.
    """
    m, d = sim.model, sim.data
    pts = []
    for g, v in vertices.items():
        if int(m.geom_bodyid[g]) in bodies:
            w = v @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g]
            pts.append(w[w[:, 2] < FOOTPRINT_HEIGHT, :2])
    return np.concatenate(pts) if pts else np.zeros((0, 2))


def deepest_contact(sim: Simulation) -> tuple[float, tuple[str, str]]:
    """The deepest penetration among all contacts [m] and its two bodies' names."""
    m, d = sim.model, sim.data
    best, pair = 0.0, ("", "")
    for c in d.contact[: d.ncon]:
        if -c.dist > best:
            best = float(-c.dist)
            b1, b2 = m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]
            pair = (m.body(b1).name or "world", m.body(b2).name or "world")
    return best, pair


def servo_torques(sim: Simulation) -> np.ndarray:
    """(nu,) the torque each servo asks for, before its cap [N m] or [N]."""
    d = sim.data
    kp = np.array([s.kp for s in sim.servos])
    kd = np.array([s.kd for s in sim.servos])
    return kp * (d.ctrl - d.qpos[sim.joint_qpos]) - kd * d.qvel[sim.joint_dof]


def rotation_angle(R: np.ndarray) -> float:
    """The angle of a (3, 3) rotation [rad]."""
    return float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))


def pose_change(T0: np.ndarray, T1: np.ndarray) -> tuple[float, float]:
    """(distance [m], rotation angle [rad]) between two (4, 4) poses."""
    return (
        float(np.linalg.norm(T1[:3, 3] - T0[:3, 3])),
        float(rotation_angle(T0[:3, :3].T @ T1[:3, :3])),
    )
