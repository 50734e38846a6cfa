"""Collision distances between the robot and the environment's fixed objects, with coal.

The robot's collision geometry comes from its URDF through pinocchio's
geometry model; the obstacles are the knowledge shapes of the fixed instances
as coal BVH models.  A BVH only has a surface, so a robot part whose centre
lies inside an obstacle's volume counts as a collision too.

Self-collision is checked between the robot's own parts, except the pairs
that cannot or must touch: parts at most :data:`SELF_SKIP_HOPS` joints apart, and pairs
closer than :data:`SELF_CONTACT_AT_REFERENCE` in the reference posture (they
are in contact by design, e.g. a hip inside the pelvis).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from itertools import product
from typing import TYPE_CHECKING, Any

import numpy as np

from kbtool.errors import KbError, KnowledgeError
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.robot_files import RobotFiles

if TYPE_CHECKING:  # robot_model builds its collision model here; only the type comes back
    from kbtool.planning.robot_model import RobotModel

SELF_CONTACT_AT_REFERENCE = 0.005
"""Robot part pairs closer than this in the reference posture are not checked [m]."""

SELF_SKIP_HOPS = 2
"""Parts whose joints are this few joints apart are not checked (a wrist's links)."""


def _hops(model: object, a: int, b: int) -> int:
    """Number of joints between joints ``a`` and ``b`` along the kinematic tree."""
    up = {}
    j, n = a, 0
    while True:
        up[j] = n
        if j == 0:
            break
        j, n = model.parents[j], n + 1  # type: ignore[attr-defined]
    j, n = b, 0
    while j not in up:
        j, n = model.parents[j], n + 1  # type: ignore[attr-defined]
    return up[j] + n


@dataclass(frozen=True)
class Clearance:
    """The closest robot-obstacle pair.

    Attributes:
        distance: smallest distance [m]; negative when a part is inside an obstacle.
        robot_part: the robot's collision geometry.
        obstacle: the environment instance, or the other robot part when
            ``self_collision``.
        self_collision: the robot touches itself.
    """

    distance: float
    robot_part: str
    obstacle: str
    self_collision: bool = False


@dataclass(frozen=True)
class RobotCollisionModel:
    """A robot's collision geometry with the self-collision pairs to check.

    Attributes:
        geom: pinocchio GeometryModel of the URDF's collision shapes, with
            only the checked pairs registered.
        self_pairs: the checked pairs as geometry indices, in registration order.
    """

    geom: Any
    self_pairs: list[tuple[int, int]]


def robot_collision_model(rm: RobotModel) -> RobotCollisionModel:
    """Build a robot's collision geometry and choose its self-collision pairs.

    Use ``rm.collision_model``, which builds this once per robot model.
    """
    import pinocchio as pin

    files = rm.robot.files
    xml = urdf_with_absolute_meshes(files)
    try:  # mesh paths made absolute first: pinocchio finds neither relative nor unknown packages
        geom = pin.buildGeomFromUrdfString(rm.full, xml, pin.COLLISION)
        visual = pin.buildGeomFromUrdfString(rm.full, xml, pin.VISUAL)
    except (RuntimeError, ValueError) as e:
        raise KnowledgeError(
            f"pinocchio cannot read the URDF's geometry: {e}",
            path=files.urdf,
            hint="check the mesh paths with kbtool validate; give package_dirs in the robot "
            "profile for package:// meshes",
        ) from e
    # a link with only visual geometry is checked with its visual mesh (validate warns)
    with_collision = {o.parentFrame for o in geom.geometryObjects}
    for obj in visual.geometryObjects:
        if obj.parentFrame not in with_collision:
            geom.addGeometryObject(obj)
    model = rm.full
    geom.addAllCollisionPairs()
    gdata = geom.createData()
    pin.computeDistances(model, model.createData(), geom, gdata, rm.q_ref_full)
    keep = []
    for k, cp in enumerate(geom.collisionPairs):
        ja = geom.geometryObjects[cp.first].parentJoint
        jb = geom.geometryObjects[cp.second].parentJoint
        if _hops(model, ja, jb) <= SELF_SKIP_HOPS:
            continue
        if gdata.distanceResults[k].min_distance < SELF_CONTACT_AT_REFERENCE:
            continue
        keep.append((cp.first, cp.second))
    geom.removeAllCollisionPairs()
    for a, b in keep:
        geom.addCollisionPair(pin.CollisionPair(a, b))
    return RobotCollisionModel(geom, keep)


def urdf_with_absolute_meshes(files: RobotFiles) -> str:
    """The URDF's text with every ``<mesh filename>`` (relative or ``package://``) made absolute."""
    text = files.urdf.read_text(encoding="utf-8")

    def absolute(m: re.Match[str]) -> str:
        try:
            path = files.resolve_uri(m.group(2))
        except KbError:
            return m.group(0)  # left as written: pinocchio reports it
        return f"{m.group(1)}{path.resolve()}{m.group(3)}"

    return re.sub(r'(<mesh\b[^>]*?\bfilename=")([^"]+)(")', absolute, text)


def local_boxes(geom: Any) -> tuple[np.ndarray, np.ndarray]:
    """(G, 3) centres and (G, 3) half extents of every shape's box, in its own frame [m]."""
    centres, halves = [], []
    for obj in geom.geometryObjects:
        obj.geometry.computeLocalAABB()
        box = obj.geometry.aabb_local
        lo, hi = np.asarray(box.min_), np.asarray(box.max_)
        centres.append((lo + hi) / 2)
        halves.append((hi - lo) / 2)
    return np.asarray(centres), np.asarray(halves)


def mesh_bvh(mesh: Any) -> Any:
    """A coal BVH of a trimesh mesh (its exact triangles), in the mesh's own frame."""
    import coal

    bvh = coal.BVHModelOBBRSS()
    bvh.beginModel(len(mesh.faces), len(mesh.vertices))
    for t in np.asarray(mesh.triangles):
        bvh.addTriangle(t[0], t[1], t[2])
    bvh.endModel()
    return bvh


def _merged(parts: list) -> tuple[np.ndarray, np.ndarray]:
    """(V, 3) vertices and (F, 3) faces of meshes put together."""
    verts, faces, n = [], [], 0
    for m in parts:
        verts.append(np.asarray(m.vertices))
        faces.append(np.asarray(m.faces) + n)
        n += len(m.vertices)
    return np.vstack(verts), np.vstack(faces)


def hand_geometries(rm: RobotModel, hand: str) -> set[int]:
    """Indices of the collision geometries of a hand: every link from its frame's joint down."""
    full, geom = rm.full, rm.collision_model.geom
    h = next(h for h in rm.robot.profile.hands if h.name == hand)
    sub = set(full.subtrees[full.frames[full.getFrameId(h.frame)].parentJoint])
    return {i for i, o in enumerate(geom.geometryObjects) if o.parentJoint in sub}


class CollisionChecker:
    """Distances from robot configurations to the objects of a knowledge base.

    Every solid instance is an obstacle where it stands (fixed and movable
    alike), articulated ones at their joints now, except those ignored.

    Args:
        rm: the robot model.
        kb: the knowledge base.
        ignore: instances not to treat as obstacles.
        configurations: instance -> joint values of articulated obstacles now
            (default: their configurations).
        attached: instance -> the hand that holds it: an obstacle to every robot
            part but that hand's (the hand's grasp is fitted to it,
            :mod:`kbtool.planning.hand_fit`).
        skip_links: instance -> its links that are no obstacle (the lever a
            hand moves); the instance's other links are.
        margins: instance -> how far it may be from its believed pose [m] (the
            perception margin): a carried object's clearance is reported less it.
    """

    def __init__(
        self,
        rm: RobotModel,
        kb: KnowledgeBase,
        ignore: set[str] | None = None,
        configurations: Mapping[str, Mapping[str, float]] | None = None,
        attached: Mapping[str, str] | None = None,
        skip_links: Mapping[str, set[str]] | None = None,
        margins: Mapping[str, float] | None = None,
    ) -> None:
        import coal
        import trimesh

        self.rm = rm
        robot = rm.collision_model
        self.geom = robot.geom
        self.self_pairs = robot.self_pairs
        self.data = rm.full.createData()
        self.gdata = self.geom.createData()
        self.obstacles = []
        #: per obstacle: the robot geometries it is not checked against
        self.exempt: list[set[int]] = []
        for name, entry in kb.instances.items():
            if not entry.knowledge.solid or name in (ignore or set()):
                continue
            cfg = (configurations or {}).get(name)
            geometry = kb.geometry(name, dict(cfg) if cfg else None)
            mesh = geometry.mesh.copy()
            skip = (skip_links or {}).get(name, set())
            if skip:
                parts = [
                    m.copy().apply_transform(geometry.link_poses[link])
                    for link, m in geometry.links.items()
                    if link not in skip and len(m.faces)
                ]
                if not parts:
                    continue
                mesh = trimesh.Trimesh(*_merged(parts))
            if len(mesh.faces) == 0:
                continue
            mesh.apply_transform(entry.T_world_object)
            self.obstacles.append((name, mesh_bvh(mesh), mesh))
            holder = (attached or {}).get(name)
            self.exempt.append(hand_geometries(rm, holder) if holder else set())
        self.margins = dict(margins or {})
        self._coal = coal
        self._carried: dict[str, Any] = {}  # instance name -> BVH of its mesh
        #: (G, 3) centres and half extents of the robot shapes' boxes, own frames [m]
        self.box_centres, self.box_halves = local_boxes(self.geom)

    def object_clearance(self, name: str, mesh, T_world_obj: np.ndarray) -> Clearance:
        """The closest obstacle to a carried object.

        Args:
            name: the object's instance name (for messages; its BVH is kept under it).
            mesh: its mesh, object frame [m].
            T_world_obj: (4, 4) its pose.

        Returns:
            The clearance less the object's perception margin; ``robot_part`` is
            the object's name, and the distance is -1 when the object's centre
            is inside an obstacle (the first such obstacle).  Obstacles are
            measured nearest bounding boxes first, as in :meth:`clearance`.
        """
        coal = self._coal
        if name not in self._carried:
            self._carried[name] = mesh_bvh(mesh)
        bvh = self._carried[name]
        pose = coal.Transform3s(T_world_obj[:3, :3], T_world_obj[:3, 3])
        centre = T_world_obj[:3, :3] @ mesh.centroid + T_world_obj[:3, 3]
        corners = np.array(list(product(*np.asarray(mesh.bounds).T)))  # (8, 3), object frame
        corners = corners @ T_world_obj[:3, :3].T + T_world_obj[:3, 3]
        lo_obj, hi_obj = corners.min(axis=0), corners.max(axis=0)
        gaps = []
        for k, (obstacle, _, o_mesh) in enumerate(self.obstacles):
            if obstacle == name:  # not against itself where it stood
                continue
            lo, hi = o_mesh.bounds
            if (
                o_mesh.is_watertight
                and np.all((centre >= lo) & (centre <= hi))  # outside its box: not inside
                and o_mesh.contains(centre[None])[0]
            ):
                return Clearance(-1.0, name, obstacle)
            gaps.append(
                (float(np.linalg.norm(np.maximum(np.maximum(lo - hi_obj, lo_obj - hi), 0))), k)
            )
        best = Clearance(np.inf, name, "")
        for gap, k in sorted(gaps):
            if 0 < best.distance <= gap:  # boxes that touch are always measured
                break
            obstacle, o_bvh, _ = self.obstacles[k]
            res = coal.DistanceResult()
            d = coal.distance(bvh, pose, o_bvh, coal.Transform3s(), coal.DistanceRequest(), res)
            if d < best.distance:
                best = Clearance(float(d), name, obstacle)
        if np.isfinite(best.distance):
            best = Clearance(best.distance - self.margins.get(name, 0.0), name, best.obstacle)
        return best

    def _place(self, q_full: np.ndarray) -> None:
        """Forward kinematics and the collision shapes' world placements at ``q_full``."""
        import pinocchio as pin

        pin.forwardKinematics(self.rm.full, self.data, q_full)
        pin.updateGeometryPlacements(self.rm.full, self.data, self.geom, self.gdata)

    def _self_contact(self) -> Clearance | None:
        """The first checked pair in contact at the current placements, if any."""
        import pinocchio as pin

        if not self.self_pairs or not pin.computeCollisions(self.geom, self.gdata, True):
            return None
        for k, res in enumerate(self.gdata.collisionResults):
            if res.isCollision():
                a, b = self.self_pairs[k]
                names = self.geom.geometryObjects
                return Clearance(0.0, names[a].name, names[b].name, self_collision=True)
        return None  # pragma: no cover - computeCollisions said there was one

    def self_collision(self, q_full: np.ndarray) -> Clearance | None:
        """The first pair of robot parts in contact at a full configuration, if any."""
        self._place(q_full)
        return self._self_contact()

    def clearance(self, q_full: np.ndarray) -> Clearance:
        """The closest robot-obstacle pair at a full configuration.

        A self-collision is reported first, with distance 0.  Pairs are measured
        nearest bounding boxes first, and a pair whose boxes are farther apart
        than the closest distance found so far is not measured (the gap between
        two boxes is a lower bound of the distance between what they hold); see
        :meth:`clearance_reference` for the plain loop over every pair.
        """
        self._place(q_full)
        touching = self._self_contact()
        if touching is not None:
            return touching
        n = self.geom.ngeoms
        R = np.array([self.gdata.oMg[i].rotation for i in range(n)])
        centres = np.array([self.gdata.oMg[i].translation for i in range(n)])
        c = np.einsum("nij,nj->ni", R, self.box_centres) + centres
        h = np.einsum("nij,nj->ni", np.abs(R), self.box_halves)
        best = Clearance(np.inf, "", "")
        names = self.geom.geometryObjects
        for k, (name, bvh, mesh) in enumerate(self.obstacles):
            exempt = self.exempt[k]
            lo, hi = mesh.bounds
            boxed = np.all((centres >= lo) & (centres <= hi), axis=1)
            if exempt:
                boxed[list(exempt)] = False
            if mesh.is_watertight and boxed.any():  # a part's centre inside the volume
                idx = np.flatnonzero(boxed)
                inside = mesh.contains(centres[idx])
                if inside.any():
                    return Clearance(-1.0, names[int(idx[np.argmax(inside)])].name, name)
            gaps = np.linalg.norm(
                np.maximum(np.abs(c - (lo + hi) / 2) - h - (hi - lo) / 2, 0.0), axis=1
            )
            for i in np.argsort(gaps, kind="stable"):
                if 0 < best.distance <= gaps[i]:  # boxes that touch are always measured
                    break
                if int(i) in exempt:
                    continue
                d = self._part_distance(int(i), bvh)
                if d < best.distance:
                    best = Clearance(float(d), names[int(i)].name, name)
        return best

    def _part_distance(self, i: int, bvh: Any) -> float:
        """Distance [m] from robot shape ``i`` (as placed now) to an obstacle's BVH."""
        coal = self._coal
        M = self.gdata.oMg[i]
        res = coal.DistanceResult()
        pose = coal.Transform3s(M.rotation, M.translation)
        shape = self.geom.geometryObjects[i].geometry
        return float(
            coal.distance(shape, pose, bvh, coal.Transform3s(), coal.DistanceRequest(), res)
        )

    def clearance_reference(self, q_full: np.ndarray) -> Clearance:
        """:meth:`clearance` the plain way: every robot part against every obstacle."""
        self._place(q_full)
        touching = self._self_contact()
        if touching is not None:
            return touching
        best = Clearance(np.inf, "", "")
        centres = np.array([self.gdata.oMg[i].translation for i in range(self.geom.ngeoms)])
        for k, (name, bvh, mesh) in enumerate(self.obstacles):
            inside = mesh.contains(centres) if mesh.is_watertight else np.zeros(len(centres), bool)
            for i, obj in enumerate(self.geom.geometryObjects):
                if i in self.exempt[k]:
                    continue
                if inside[i]:
                    return Clearance(-1.0, obj.name, name)
                d = self._part_distance(i, bvh)
                if d < best.distance:
                    best = Clearance(float(d), obj.name, name)
        return best
