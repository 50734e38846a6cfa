"""Collision distances between the robot and the environment's fixed objects, with coal.

The robot's collision geometry comes from its URDF through pinocchio's
geometry model; the obstacles are the knowledge shapes of the fixed instances
as coal BVH models.  A BVH only has a surface, so a robot part whose centre
lies inside an obstacle's volume counts as a collision too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.planning.robot_model import RobotModel


@dataclass(frozen=True)
class Clearance:
    """The closest robot-obstacle pair.

    Attributes:
        distance: smallest distance [m]; negative when a part is inside an obstacle.
        robot_part: the robot's collision geometry.
        obstacle: the environment instance.
    """

    distance: float
    robot_part: str
    obstacle: str


class CollisionChecker:
    """Distances from robot configurations to the fixed objects of a knowledge base.

    Args:
        rm: the robot model.
        kb: the knowledge base.
        ignore: instances not to treat as obstacles.
    """

    def __init__(self, rm: RobotModel, kb: KnowledgeBase, ignore: set[str] | None = None) -> None:
        import coal
        import pinocchio as pin

        self.rm = rm
        self.geom = pin.buildGeomFromUrdf(
            rm.full,
            str(rm.robot.files.urdf),
            pin.COLLISION,
            package_dirs=[str(p.parent) for p in rm.robot.files.packages.values()],
        )
        self.gdata = self.geom.createData()
        self.data = rm.full.createData()
        self.obstacles = []
        for name, entry in kb.instances.items():
            if entry.mobility != "fixed" or name in (ignore or set()):
                continue
            mesh = kb.geometry(name).mesh.copy()
            mesh.apply_transform(entry.T_world_object)
            bvh = coal.BVHModelOBBRSS()
            bvh.beginModel(len(mesh.faces), len(mesh.vertices))
            for t in np.asarray(mesh.triangles):
                bvh.addTriangle(t[0], t[1], t[2])
            bvh.endModel()
            self.obstacles.append((name, bvh, mesh))
        self._coal = coal

    def clearance(self, q_full: np.ndarray) -> Clearance:
        """The closest robot-obstacle pair at a full configuration."""
        import pinocchio as pin

        coal = self._coal
        pin.forwardKinematics(self.rm.full, self.data, q_full)
        pin.updateGeometryPlacements(self.rm.full, self.data, self.geom, self.gdata)
        best = Clearance(np.inf, "", "")
        identity = coal.Transform3s()
        centres = np.array([self.gdata.oMg[i].translation for i in range(self.geom.ngeoms)])
        for name, bvh, mesh in self.obstacles:
            inside = mesh.contains(centres) if mesh.is_watertight else np.zeros(len(centres), bool)
            for i, obj in enumerate(self.geom.geometryObjects):
                if inside[i]:
                    return Clearance(-1.0, obj.name, name)
                M = self.gdata.oMg[i]
                res = coal.DistanceResult()
                d = coal.distance(
                    obj.geometry,
                    coal.Transform3s(M.rotation, M.translation),
                    bvh,
                    identity,
                    coal.DistanceRequest(),
                    res,
                )
                if d < best.distance:
                    best = Clearance(float(d), obj.name, name)
        return best
