"""Flat box soles for a robot's feet in simulation (the profile's ``simulation.soles: box``).

A foot whose collision mesh is not flat underneath (a crown of a millimetre
or two is common in low-polygon collision meshes) stands in MuJoCo on the few
vertices that reach lowest: its support is a small triangle inside the sole,
and a posture whose CoM is well inside the real sole tips over.
:func:`add_box_soles` gives each foot a box instead: the bounding rectangle,
in the sole frame, of the foot's collision vertices near its lowest one, with
its bottom face on the sole plane.  The foot's URDF shapes stay for every
other contact (the other leg, the furniture) but no longer touch the floor.
It changes nothing else of the robot (see :mod:`kbtool.simulation.mjcf_robot`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from kbtool.errors import KnowledgeError
from kbtool.knowledge.robot_files import LoadedRobot
from kbtool.knowledge.schema.robot import FootProfile
from kbtool.simulation.mujoco_import import import_mujoco

#: MuJoCo's geom types used here (mjGEOM_BOX, mjGEOM_MESH).
_BOX, _MESH = 6, 7
#: The name of the floor body in MuJoCo (geoms attached to the world, the floor among them).
WORLD = "world"


@dataclass(frozen=True)
class SoleBox:
    """One foot's box sole, in its sole frame.

    Attributes:
        foot: the profile's foot name.
        centre: (2,) centre of the sole rectangle in the sole frame [m].
        size: (2,) length (x) and width (y) [m].
        thickness: [m]; the box spans z = 0 .. thickness in the sole frame.
        bodies: the foot's bodies whose URDF shapes no longer touch the floor.
    """

    foot: str
    centre: np.ndarray
    size: np.ndarray
    thickness: float
    bodies: tuple[str, ...]


def foot_chain(model: Any, body: int) -> list[int]:
    """The foot's bodies: ``body`` and its ancestors up to the first that moves (has a joint)."""
    out = [body]
    while body > 0 and int(model.body_jntnum[body]) == 0:
        body = int(model.body_parentid[body])
        out.append(body)
    return [b for b in out if b > 0]


def geom_points(model: Any, data: Any, geom: int) -> np.ndarray:
    """(V, 3) points of a collision geom in the world [m]: a mesh's vertices, else its box corners.

    Spheres, capsules and cylinders are taken by the corners of their bounding box.
    """
    if int(model.geom_type[geom]) == _MESH:
        mesh = int(model.geom_dataid[geom])
        a, n = int(model.mesh_vertadr[mesh]), int(model.mesh_vertnum[mesh])
        local = np.asarray(model.mesh_vert[a : a + n], dtype=float)
    else:
        centre, half = model.geom_aabb[geom][:3], model.geom_aabb[geom][3:]
        signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
        local = centre + signs * half
    return local @ data.geom_xmat[geom].reshape(3, 3).T + data.geom_xpos[geom]


def sole_rectangle(points: np.ndarray, band: float) -> tuple[np.ndarray, np.ndarray]:
    """Centre (2,) and size (2,) of the xy bounds of the points within ``band`` of the lowest.

    Args:
        points: (N, 3) a foot's collision points in its sole frame [m], N >= 1.
        band: height above the lowest point that still counts as sole [m].
    """
    low = points[points[:, 2] <= points[:, 2].min() + band, :2]
    lo, hi = low.min(axis=0), low.max(axis=0)
    return (lo + hi) / 2.0, hi - lo


def _sole_box(model: Any, data: Any, robot: LoadedRobot, foot: FootProfile) -> SoleBox:
    settings = robot.profile.simulation
    body = int(model.body(foot.frame).id)
    chain = foot_chain(model, body)
    geoms = [
        g
        for g in range(model.ngeom)
        if int(model.geom_bodyid[g]) in chain
        and (model.geom_contype[g] or model.geom_conaffinity[g])
    ]
    if not geoms:
        raise KnowledgeError(
            f"foot '{foot.name}': its links have no collision geometry to shape a box sole from",
            path=robot.path,
            key="simulation.soles",
            hint="give the foot's link a <collision> in the URDF, or use soles: urdf",
        )
    if any(int(model.geom_bodyid[g]) == body for g in geoms):
        raise KnowledgeError(
            f"foot '{foot.name}': its frame '{foot.frame}' has collision shapes of its own, "
            "which a box sole on it cannot keep off the floor",
            path=robot.path,
            key="simulation.soles",
            hint="give the foot a frame fixed to its link without shapes (a sole link), "
            "or use soles: urdf",
        )
    T_world_sole = np.eye(4)
    T_world_sole[:3, :3] = data.xmat[body].reshape(3, 3)
    T_world_sole[:3, 3] = data.xpos[body]
    T_world_sole = T_world_sole @ foot.offset.matrix()
    pts = np.concatenate([geom_points(model, data, g) for g in geoms])
    local = (pts - T_world_sole[:3, 3]) @ T_world_sole[:3, :3]
    centre, size = sole_rectangle(local, settings.sole_band)
    if min(size) <= 0.0:
        raise KnowledgeError(
            f"foot '{foot.name}': its lowest collision points are a line, not a sole",
            path=robot.path,
            key="simulation.sole_band",
            hint="raise sole_band, or use soles: urdf",
        )
    names = tuple(
        model.body(b).name for b in chain if any(model.geom_bodyid[g] == b for g in geoms)
    )
    return SoleBox(foot.name, centre, size, settings.sole_thickness, names)


def add_box_soles(spec: Any, robot: LoadedRobot, group: int) -> list[SoleBox]:
    """Give each profile foot a box sole in ``spec``; the feet's URDF shapes skip the floor.

    The box is a collision geom of the foot frame's body, in geom ``group``
    (the other collision shapes' group).  Nothing is changed when the
    profile's ``simulation.soles`` is ``urdf``.

    Raises:
        KnowledgeError: a foot has no collision geometry (or only a line of it), or
            its frame's own link has collision shapes.
    """
    if robot.profile.simulation.soles != "box":
        return []
    mujoco = import_mujoco()
    model = spec.copy().compile()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    bodies = {b.name: b for b in spec.bodies}
    template = next(g for g in spec.geoms if g.contype or g.conaffinity)
    out = []
    for foot in robot.profile.feet:
        box = _sole_box(model, data, robot, foot)
        T_frame_sole = foot.offset.matrix()
        centre = T_frame_sole @ np.array([*box.centre, box.thickness / 2.0, 1.0])
        geom = bodies[foot.frame].add_geom(name=f"sole/{foot.name}")
        geom.type = mujoco.mjtGeom.mjGEOM_BOX
        geom.size = [box.size[0] / 2.0, box.size[1] / 2.0, box.thickness / 2.0]
        geom.pos = [float(v) for v in centre[:3]]
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, np.ascontiguousarray(T_frame_sole[:3, :3]).reshape(9))
        geom.quat = [float(v) for v in quat]
        geom.group = group
        geom.friction = list(template.friction)
        for name in box.bodies:
            spec.add_exclude(bodyname1=name, bodyname2=WORLD)
        out.append(box)
    return out
