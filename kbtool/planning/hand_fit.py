"""A grasp fitted to the handle's geometry: how far out to hold it, and how far to close.

The profile's grasp frame is where the hand holds a handle by default; the
object decides the rest.  With the object placed in the grasp frame as the
handle target puts it (its exact mesh, from the knowledge), the hand's
collision shapes (placed by forward kinematics, gripper open) are measured
against it with coal:

1. the *depth*: the object is moved out along the grasp frame's x axis (away
   from the palm), and if need be sideways along y, until the open hand clears
   it by :data:`OPEN_CLEARANCE`; the smallest such move is the grasp's shift;
2. the *closing*: the gripper joint (and its mimic joints) is closed from open
   towards closed, by bisection, until a contact link (finger pad) is within
   :data:`TOUCH` of the object; the grasp holds when contacts touch it from
   both sides of the handle and no other hand link is closer than
   :data:`OPEN_CLEARANCE`;
3. the *pre-shape*: before the grasp the gripper opens only until the pads
   are :data:`PRESHAPE` off the object (a wide-open jaw would hit what is
   beside a lever), and the whole hand must clear the object there.

So the closing width is the object's own width where the fingers are, and
the hand is never inside what it holds.  Nothing here solves IK; the planner
applies the shift with :meth:`~kbtool.planning.robot_model.RobotModel.grasp_shift`
and closes the gripper to :attr:`GraspFit.close`.
"""

from __future__ import annotations

import fnmatch
from collections import Counter
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from kbtool.knowledge.schema.object import DEFAULT_FRICTION
from kbtool.planning.collision import mesh_bvh
from kbtool.planning.feasibility import PlanningError
from kbtool.planning.grip import Grip, spun_grip

if TYPE_CHECKING:
    import trimesh

    from kbtool.knowledge.schema.robot import HandProfile
    from kbtool.knowledge.shapes import ObjectGeometry
    from kbtool.planning.robot_model import RobotModel

#: The open hand clears the object by this much at the grasp; other links stay this clear [m].
OPEN_CLEARANCE = 0.002

#: A contact link this close to the object touches it [m].
TOUCH = 5e-4

#: Before the grasp the gripper opens only until its contacts are this far from the object [m].
PRESHAPE = 0.01

#: The fingers on the far side may stop this far off when one side touches [m].
OTHER_SIDE = 0.0025

#: The fingers touch the object at most this far along the approach from the handle [m].
ON_HANDLE = 0.01

#: Friction coefficient of a grasp when the object gives none (the knowledge's
#: default): fingers touching further from the handle than :data:`ON_HANDLE` still
#: hold when every contact's normal is within the friction cone (``atan(friction)``)
#: of the closing axis.
FRICTION = DEFAULT_FRICTION

#: Steps of the search for the shift [m]: along the approach, and sideways.
DEPTH_STEP, DEPTH_MAX = 0.002, 0.10
SIDE_STEP, SIDE_MAX = 0.002, 0.02


@dataclass(frozen=True)
class GraspFit:
    """A grasp fitted to a handle.

    Attributes:
        hand: the hand.
        shift: (3,) the handle in the profile's grasp frame at the grasp [m]
            (x: out from the palm, y: sideways).
        close: the gripper joint's value when the contacts touch [rad] or [m].
        open: its value before the grasp: open only as wide as the object needs.
        contacts: the links that touch the object at ``close``.
        clearance: the smallest distance of the other hand links to the object at ``close`` [m].
    """

    hand: str
    shift: np.ndarray
    close: float
    open: float
    contacts: tuple[str, ...]
    clearance: float

    def as_json(self) -> dict[str, Any]:
        """The fit as plan.json reports it."""
        return {
            "shift_m": [float(v) for v in self.shift],
            "gripper_closed_at": self.close,
            "gripper_open_at": self.open,
            "contacts": list(self.contacts),
            "clearance_m": self.clearance,
        }


class _Hand:
    """One hand's collision shapes as functions of its gripper value, in its grasp frame."""

    def __init__(self, rm: RobotModel, hand: HandProfile) -> None:
        import pinocchio as pin

        assert hand.gripper is not None
        self.rm, self.hand, self.gripper = rm, hand, hand.gripper
        full, geom = rm.full, rm.collision_model.geom
        fid = full.getFrameId(hand.frame)
        sub = set(full.subtrees[full.frames[fid].parentJoint])
        self.idx = [i for i, o in enumerate(geom.geometryObjects) if o.parentJoint in sub]
        moved = {hand.gripper.joint, *(f for f, _, _ in rm.mimics.get(hand.gripper.joint, []))}
        moving = set()
        for name in moved:
            moving |= set(full.subtrees[full.getJointId(name)])
        links = {i: full.frames[geom.geometryObjects[i].parentFrame].name for i in self.idx}
        if hand.contacts:
            self.pads = [
                i for i in self.idx if any(fnmatch.fnmatchcase(links[i], p) for p in hand.contacts)
            ]
        else:
            self.pads = [i for i in self.idx if geom.geometryObjects[i].parentJoint in moving]
        self.names = {i: geom.geometryObjects[i].name for i in self.idx}
        self.links = links
        self._data = full.createData()
        self._pin = pin
        self._cache: dict[float, dict[int, Any]] = {}

    def placed(self, value: float) -> dict[int, Any]:
        """Geometry index -> its coal transform in the grasp frame, the gripper at ``value``."""
        import coal

        key = round(float(value), 9)
        if key in self._cache:
            return self._cache[key]
        pin, rm = self._pin, self.rm
        q = rm.full_configuration(rm.q_ref, {self.gripper.joint: value})
        pin.framesForwardKinematics(rm.full, self._data, q)
        T_G = (
            self._data.oMf[rm.full.getFrameId(self.hand.frame)].homogeneous
            @ self.hand.grasp_offset.matrix()
        )
        inv = np.linalg.inv(T_G)
        geom = rm.collision_model.geom
        out = {}
        for i in self.idx:
            o = geom.geometryObjects[i]
            T = inv @ self._data.oMi[o.parentJoint].homogeneous @ o.placement.homogeneous
            out[i] = coal.Transform3s(T[:3, :3], T[:3, 3])
        self._cache[key] = out
        return out


def links_beside(geom: ObjectGeometry, link: str) -> trimesh.Trimesh | None:
    """An object's links other than ``link`` as one mesh, object frame (None: it has none)."""
    import trimesh

    meshes = [
        m.copy().apply_transform(geom.link_poses[n])
        for n, m in geom.links.items()
        if n != link and len(m.faces)
    ]
    return cast("trimesh.Trimesh", trimesh.util.concatenate(meshes)) if meshes else None


def fit_grasp(
    rm: RobotModel,
    hand: str,
    mesh: trimesh.Trimesh,
    T_world_obj: np.ndarray,
    T_world_handle: np.ndarray,
    what: str,
    handle_mesh: trimesh.Trimesh | None = None,
    margin: float = 0.0,
    friction: float | None = None,
    beside: trimesh.Trimesh | None = None,
) -> GraspFit:
    """Fit a hand's grasp to a handle (see the module doc).

    Args:
        rm: the robot model.
        hand: ``left`` or ``right``.
        mesh: the object's mesh in its object frame (every link) [m].
        T_world_obj: (4, 4) the object's pose.
        T_world_handle: (4, 4) where the grasp frame goes (the handle, turned).
        what: the object and handle, for messages (``"cup 'body'"``).
        handle_mesh: the handle's link mesh, object frame (default: ``mesh``): what
            the fingers close on; the whole ``mesh`` is what the hand must clear.
        margin: how far the object may be from where it is believed [m] (the
            perception margin): the open hand clears it, and the open fingers
            the handle, by this much more.
        friction: the object's friction coefficient: a squeeze along the
            closing axis holds where the contact normals are within
            ``atan(friction)`` of it (a hand that wraps rather than pinches
            touches a wide object off its handle); default :data:`FRICTION`.
        beside: the object's links other than the handle's, object frame, or
            None: the closed fingers, which touch only the handle, clear them
            too (a lever's fingertips over the spout under it).

    Raises:
        PlanningError: reason ``grasp``: the hand has no gripper, or no shift
            lets the open hand clear the object and close on it from both sides.
    """
    import coal

    profile = next(h for h in rm.robot.profile.hands if h.name == hand)
    if profile.gripper is None:
        raise PlanningError(
            f"the {hand} hand of {rm.robot.profile.name} has no gripper: it cannot grasp {what}",
            keyframe="grasp",
            reason="grasp",
            residual=0.0,
            path=rm.robot.path,
            key="hands",
            hint="give the hand a gripper {joint, open, closed} in the robot profile",
        )
    h = _Hand(rm, profile)
    geom = rm.collision_model.geom
    shapes = {i: geom.geometryObjects[i].geometry for i in h.idx}
    centres = {}  # each shape's box centre in its own frame
    for i, shape in shapes.items():
        shape.computeLocalAABB()
        box = shape.aabb_local
        centres[i] = (np.asarray(box.min_) + np.asarray(box.max_)) / 2
    bvh = mesh_bvh(mesh)
    grasped = mesh_bvh(handle_mesh) if handle_mesh is not None else bvh
    rest = mesh_bvh(beside) if beside is not None and len(beside.faces) else None
    T_h_obj = np.linalg.inv(T_world_handle) @ T_world_obj
    request = coal.DistanceRequest()
    g = profile.gripper

    def distances(
        value: float, shift: np.ndarray, pads_only: bool = False
    ) -> dict[int, tuple[float, np.ndarray, np.ndarray]]:
        """Hand shape -> (distance [m], nearest point on it, the object's outward normal there).

        Pads (``pads_only``) are measured to the handle's link.
        """
        T = T_h_obj.copy()
        T[:3, 3] += shift
        pose = coal.Transform3s(T[:3, :3], T[:3, 3])
        out = {}
        target = handle_mesh if pads_only and handle_mesh is not None else mesh
        inv = np.linalg.inv(T)
        for i, tf in h.placed(value).items():
            if pads_only and i not in h.pads:
                continue
            res = coal.DistanceResult()
            d = coal.distance(shapes[i], tf, grasped if pads_only else bvh, pose, request, res)
            if d > 0:  # a BVH is a surface: a shape wholly inside it is inside
                c = tf.getRotation() @ centres[i] + tf.getTranslation()
                c_obj = inv[:3, :3] @ c + inv[:3, 3]
                lo, hi = target.bounds
                if np.all(c_obj >= lo) and np.all(c_obj <= hi) and target.contains([c_obj])[0]:
                    d = -1.0
            out[i] = (
                float(d),
                np.asarray(res.getNearestPoint1()),
                np.asarray(res.getNearestPoint2()),
            )
        return out

    def beside_clear(value: float, shift: np.ndarray) -> float:
        """The pads' distance to the links beside the handle [m] (inf without them)."""
        if rest is None:
            return float("inf")
        T = T_h_obj.copy()
        T[:3, 3] += shift
        pose = coal.Transform3s(T[:3, :3], T[:3, 3])
        placed = h.placed(value)
        return min(
            coal.distance(shapes[i], placed[i], rest, pose, request, coal.DistanceResult())
            for i in h.pads
        )

    def pads_clear(value: float, shift: np.ndarray) -> float:
        return min(v[0] for v in distances(value, shift, True).values())

    def bisect(lo: float, hi: float, shift: np.ndarray, gap: float) -> float:
        """The gripper value between lo (pads beyond gap) and hi (not) where they reach gap."""
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            if pads_clear(mid, shift) > gap:
                lo = mid
            else:
                hi = mid
            if abs(hi - lo) < 1e-5:
                break
        return lo if gap > TOUCH else hi

    sides = [0.0]
    for k in range(1, int(round(SIDE_MAX / SIDE_STEP)) + 1):
        sides += [k * SIDE_STEP, -k * SIDE_STEP]
    reasons: list[str] = []  # why each shift failed, the smallest shifts first
    for sy in sides:
        for sx in np.arange(0.0, DEPTH_MAX + 1e-9, DEPTH_STEP):
            shift = np.array([sx, sy, 0.0])
            if pads_clear(g.closed, shift) > TOUCH:
                reasons.append("the fingers close without touching it (too thin for the gripper)")
                continue
            if pads_clear(g.open, shift) <= TOUCH:
                reasons.append("it is wider than the open gripper where the fingers are")
                continue
            close = bisect(g.open, g.closed, shift, TOUCH)
            # open only as wide as needed: the pads PRESHAPE (and the margin) off it
            wide = PRESHAPE + margin
            pre = bisect(g.open, close, shift, wide) if pads_clear(g.open, shift) > wide else g.open
            if min(v[0] for v in distances(pre, shift).values()) < OPEN_CLEARANCE + margin:
                reasons.append("the open hand does not clear it")
                continue
            at = distances(close, shift)
            at.update(distances(close, shift, True))
            touching = [i for i in h.pads if at[i][0] <= OTHER_SIDE]
            side = {int(np.sign(at[i][1][1] - shift[1])) for i in touching}
            clearance = min((at[i][0] for i in h.idx if i not in h.pads), default=np.inf)
            near_x = np.mean([at[i][1][0] for i in touching]) if touching else np.inf
            if abs(near_x - shift[0]) > ON_HANDLE and not _in_cone(
                _normals(handle_mesh if handle_mesh is not None else mesh, T_h_obj, shift,
                         [at[i][2] for i in touching]),
                FRICTION if friction is None else friction,
            ):  # fmt: skip
                reasons.append("the fingers reach only its edge, not round the handle")
                continue
            if not ({-1, 1} <= side):
                reasons.append("the fingers touch it from one side only")
                continue
            if clearance < OPEN_CLEARANCE + margin:
                reasons.append("closing, the palm or wrist touches it")
                continue
            if beside_clear(close, shift) < OPEN_CLEARANCE + margin:
                reasons.append("closed, the fingers touch it beside the handle")
                continue
            links = tuple(sorted({h.links[i] for i in touching}))
            return GraspFit(hand, shift, float(close), float(pre), links, float(clearance))
    raise PlanningError(
        f"the {hand} hand of {rm.robot.profile.name} cannot grasp {what}: " + _why(reasons),
        keyframe="grasp",
        reason="grasp",
        residual=0.0,
        path=rm.robot.path,
        key="hands",
        hint=f"run kbtool validate {rm.robot.path}: it shows where the finger pads are "
        "against the grasp frame (grasp-frame); check the hand's gripper range and contacts, "
        "or grasp another handle",
    )


#: Turns [rad] about a free grasp axis tried, in order, when the grasp does not fit
#: where it faces: a round handle's mesh is faceted (the bottle's 32 sides are
#: 11.25 deg apart), and whether the pads meet a corner or a flat (0.2 mm apart on
#: the bottle) decides a fit within :data:`TOUCH`; half a facet either way covers it.
FREE_TURNS = tuple(np.radians([3.0, -3.0, 6.0, -6.0, 9.0, -9.0]))


def fit_free_grasp(
    rm: RobotModel,
    hand: str,
    mesh: trimesh.Trimesh,
    T_world_obj: np.ndarray,
    g: Grip,
    what: str,
    handle_mesh: trimesh.Trimesh | None = None,
    margin: float = 0.0,
    friction: float | None = None,
    beside: trimesh.Trimesh | None = None,
) -> tuple[GraspFit, Grip]:
    """:func:`fit_grasp` at ``g``'s grasp target, or turned about its free axis if need be.

    A grip free about an axis may be held at any angle about it; when it does
    not fit where :func:`~kbtool.planning.grip.grip` faced it, it is fitted
    turned by each of :data:`FREE_TURNS` in turn, and the grip returned is the
    one that fits (still free about the axis).  The arguments are
    :func:`fit_grasp`'s, with the grip in place of its target.

    Raises:
        PlanningError: as :func:`fit_grasp`, the error of the untouched grip.
    """
    args = (handle_mesh, margin, friction, beside)
    try:
        return fit_grasp(rm, hand, mesh, T_world_obj, g.T_grasp, what, *args), g
    except PlanningError as first:
        if g.free_axis is None:
            raise
        for angle in FREE_TURNS:
            turned = spun_grip(g, angle)
            try:
                return fit_grasp(rm, hand, mesh, T_world_obj, turned.T_grasp, what, *args), turned
            except PlanningError:
                continue
        raise first from None


def _normals(
    mesh: trimesh.Trimesh, T_h_obj: np.ndarray, shift: np.ndarray, points: list[np.ndarray]
) -> list[np.ndarray]:
    """(3,) the mesh's outward face normals nearest to grasp-frame points, in the grasp frame."""
    if not points:
        return []
    T = T_h_obj.copy()
    T[:3, 3] += shift
    inv = np.linalg.inv(T)
    local = np.asarray(points) @ inv[:3, :3].T + inv[:3, 3]
    _, _, faces = mesh.nearest.on_surface(local)
    return list(np.asarray(mesh.face_normals)[faces] @ T[:3, :3].T)


def _in_cone(normals: list[np.ndarray], friction: float) -> bool:
    """Whether every contact normal ((3,), grasp frame) is in the friction cone of the y axis."""
    if not normals:
        return False
    cos_cone = 1.0 / np.sqrt(1.0 + friction**2)
    for n in normals:
        norm = float(np.linalg.norm(n))
        if norm < 1e-9 or abs(float(n[1])) / norm < cos_cone:
            return False
    return True


def _why(reasons: list[str]) -> str:
    """The failures of every shift tried, the most frequent first, with their counts."""
    if not reasons:
        return "the handle is never between the open fingers"
    counts = Counter(reasons)
    return "; ".join(
        f"{why} ({n} of {len(reasons)} positions tried)" for why, n in counts.most_common()
    )


__all__ = [
    "DEPTH_STEP",
    "FREE_TURNS",
    "OPEN_CLEARANCE",
    "TOUCH",
    "GraspFit",
    "fit_free_grasp",
    "fit_grasp",
    "links_beside",
]
