"""An independent per-sample contact checker for written plans (no kbtool planning code).

The robot comes from its URDF through pinocchio (collision geometry; a link
with only visual geometry is checked with its visual mesh), the objects from
the knowledge base's exact meshes and primitives; distances are coal's
BVH-BVH distances and a penetration's depth is measured by trimesh: the
deepest surface point of either shape inside the other (both ways), so a
finger that goes 40 mm into a cup reads 40 mm.

Where the objects are at each sample is reconstructed here, not read from the
planner: every object stands where the knowledge (or the previous step) put it
until a hand grasps it (the key posture ``grasp``, or ``hold:close`` for the
other hand); from then until the hand lets go (``release``, ``hold:release``)
the grasped body (the handle's link) is rigid in the hand, and it stays where
the hand left it.  What is reported, per (moving part, obstacle): the deepest
penetration over the trajectory and when.  The moving parts are every hand
link (the links from the hand frame's joint down) and every grasped body; the
obstacles are every solid object, and for a grasped body also the robot's
links outside the holding hand.  Only the hand's declared contact links
(``hands[].contacts``) may touch the body it grasps, from when its gripper
starts to close (``reach:grasp``, ``hold:grasp``); their depth is reported
apart.
"""

from __future__ import annotations

import fnmatch
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

SAMPLE_POINTS = 300  # surface samples per shape, besides its vertices


@dataclass
class Deepest:
    """The deepest penetration of one pair over a trajectory (depth > 0 is inside)."""

    depth: float = -np.inf  # [m]; negative: the smallest clearance
    t: float = 0.0


@dataclass
class ContactReport:
    """Per (part, obstacle): the deepest penetration; ``pads``: the allowed grasp contacts."""

    pairs: dict[tuple[str, str], Deepest] = field(default_factory=dict)
    pads: dict[tuple[str, str], Deepest] = field(default_factory=dict)

    def note(self, table: dict, key: tuple[str, str], depth: float, t: float) -> None:
        d = table.setdefault(key, Deepest())
        if depth > d.depth:
            d.depth, d.t = depth, t

    def worst(self) -> tuple[float, tuple[str, str] | None, float]:
        """(depth [m], pair, t) of the deepest penetration outside the allowed contacts."""
        if not self.pairs:
            return -np.inf, None, 0.0
        key = max(self.pairs, key=lambda k: self.pairs[k].depth)
        return self.pairs[key].depth, key, self.pairs[key].t

    def deep(self, limit: float = 1e-3) -> dict[tuple[str, str], Deepest]:
        """The pairs deeper than ``limit`` [m]."""
        return {k: v for k, v in self.pairs.items() if v.depth > limit}


class _Shape:
    """A trimesh mesh in a local frame with its coal BVH and surface samples."""

    def __init__(self, mesh) -> None:
        import coal
        import trimesh

        self.mesh = mesh
        self.solid = mesh if mesh.is_watertight else mesh.convex_hull
        bvh = coal.BVHModelOBBRSS()
        bvh.beginModel(len(mesh.faces), len(mesh.vertices))
        for tri in np.asarray(mesh.triangles):
            bvh.addTriangle(tri[0], tri[1], tri[2])
        bvh.endModel()
        self.bvh = bvh
        pts, _ = trimesh.sample.sample_surface(mesh, SAMPLE_POINTS, seed=0)
        self.points = np.vstack([np.asarray(mesh.vertices), pts])
        self.centre = np.asarray(mesh.bounds).mean(axis=0)
        self.radius = float(np.linalg.norm(self.points - self.centre, axis=1).max())


def _depth(a: _Shape, Ta: np.ndarray, b: _Shape, Tb: np.ndarray) -> float:
    """Signed penetration of two placed shapes [m]: > 0 inside, < 0 their clearance."""
    import coal
    import trimesh

    ca, cb = Ta[:3, :3] @ a.centre + Ta[:3, 3], Tb[:3, :3] @ b.centre + Tb[:3, 3]
    gap = float(np.linalg.norm(ca - cb)) - a.radius - b.radius
    if gap > 0:  # bounding spheres apart: the gap is a lower bound of the clearance
        return -gap
    res = coal.DistanceResult()
    d = coal.distance(
        a.bvh,
        coal.Transform3s(Ta[:3, :3], Ta[:3, 3]),
        b.bvh,
        coal.Transform3s(Tb[:3, :3], Tb[:3, 3]),
        coal.DistanceRequest(),
        res,
    )
    A_in_b = np.linalg.inv(Tb) @ Ta
    pa = a.points @ A_in_b[:3, :3].T + A_in_b[:3, 3]
    pb = (b.points - A_in_b[:3, 3]) @ A_in_b[:3, :3]  # b's points in a's frame
    if d > 1e-6 and not b.solid.contains(pa[:1])[0] and not a.solid.contains(pb[:1])[0]:
        return -float(d)
    depth = 0.0
    for mesh, pts in ((b.solid, pa), (a.solid, pb)):
        lo, hi = mesh.bounds
        near = pts[np.all((pts >= lo - 1e-9) & (pts <= hi + 1e-9), axis=1)]
        if len(near):
            depth = max(depth, float(np.max(trimesh.proximity.signed_distance(mesh, near))))
    return depth


def _geometry_mesh(obj):
    """A pinocchio geometry object's shape as a trimesh mesh in its own frame."""
    import coal
    import trimesh

    g = obj.geometry
    if isinstance(g, coal.Box):
        return trimesh.creation.box(extents=2 * np.asarray(g.halfSide))
    if isinstance(g, coal.Cylinder):
        return trimesh.creation.cylinder(radius=g.radius, height=2 * g.halfLength, sections=48)
    if isinstance(g, coal.Sphere):
        return trimesh.creation.icosphere(subdivisions=3, radius=g.radius)
    if isinstance(g, coal.Capsule):
        return trimesh.creation.capsule(height=2 * g.halfLength, radius=g.radius)
    mesh = trimesh.load(obj.meshPath, force="mesh")
    mesh.apply_scale(np.asarray(obj.meshScale))
    return mesh


class RobotShapes:
    """A robot's links as the checker sees them: pinocchio FK and exact meshes.

    Args:
        robot: a loaded robot profile (``kbtool.knowledge.robot_loading.load_robot``).
    """

    def __init__(self, robot) -> None:
        import pinocchio as pin

        urdf = str(robot.files.urdf)
        dirs = [str(p.parent) for p in robot.files.packages.values()]
        self.robot = robot
        self.model = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
        self.data = self.model.createData()
        coll = pin.buildGeomFromUrdf(self.model, urdf, pin.COLLISION, package_dirs=dirs)
        vis = pin.buildGeomFromUrdf(self.model, urdf, pin.VISUAL, package_dirs=dirs)
        with_collision = {o.parentFrame for o in coll.geometryObjects}
        objs = list(coll.geometryObjects)
        objs += [o for o in vis.geometryObjects if o.parentFrame not in with_collision]
        self.objects = objs
        self.shapes = [_Shape(_geometry_mesh(o)) for o in objs]
        self.hands: dict[str, set[int]] = {}  # hand -> its geometry indices
        self.pads: dict[str, set[int]] = {}
        for hand in robot.profile.hands:
            j = self.model.frames[self.model.getFrameId(hand.frame)].parentJoint
            sub = set(self.model.subtrees[j])
            self.hands[hand.name] = {i for i, o in enumerate(objs) if o.parentJoint in sub}
            pads = list(getattr(hand, "contacts", None) or [])
            self.pads[hand.name] = {
                i
                for i in self.hands[hand.name]
                if any(
                    fnmatch.fnmatchcase(self.model.frames[objs[i].parentFrame].name, p)
                    for p in pads
                )
            }

    def configuration(self, names: list[str], q_file: np.ndarray) -> np.ndarray:
        """The model's q from a plan's (base xyz quat, joints in ``names`` order) row."""
        q = np.zeros(self.model.nq)
        q[:7] = q_file[:7]
        for name, v in zip(names, q_file[7:], strict=True):
            j = self.model.joints[self.model.getJointId(name)]
            if j.nq == 2:  # continuous joint: (cos, sin)
                q[j.idx_q : j.idx_q + 2] = [np.cos(v), np.sin(v)]
            else:
                q[j.idx_q] = v
        return q

    def place(self, q: np.ndarray) -> list[np.ndarray]:
        """(4, 4) world pose of every geometry at ``q``."""
        import pinocchio as pin

        pin.framesForwardKinematics(self.model, self.data, q)
        out = []
        for o in self.objects:  # a geometry's placement is in its parent joint's frame
            out.append(self.data.oMi[o.parentJoint].homogeneous @ o.placement.homogeneous)
        return out

    def hand_pose(self, hand: str) -> np.ndarray:
        """(4, 4) the hand frame's world pose at the last :meth:`place`."""
        h = next(h for h in self.robot.profile.hands if h.name == hand)
        return self.data.oMf[self.model.getFrameId(h.frame)].homogeneous


@dataclass
class _Body:
    """A solid object link: its shape, pose now, and who holds it."""

    name: str
    shape: _Shape
    T: np.ndarray
    T_obj_link: np.ndarray
    held_by: str | None = None
    in_hand: np.ndarray | None = None


def _bodies(kb, poses, joints, not_solid) -> dict[str, list[_Body]]:
    out: dict[str, list[_Body]] = {}
    for name, entry in kb.instances.items():
        if name in not_solid:
            continue
        cfg = joints.get(name)
        geom = kb.geometry(name, dict(cfg) if cfg else None)
        T = poses.get(name, entry.T_world_object)
        out[name] = [
            _Body(f"{name}/{link}", _Shape(mesh), T @ geom.link_poses[link], geom.link_poses[link])
            for link, mesh in geom.links.items()
            if len(mesh.faces)
        ]
    return out


def _centred(robot, kb, data, hand, body, T_hand) -> np.ndarray:
    """The body's pose once closing jaws have pushed its handle onto the grasp frame's y."""
    h = next(h for h in robot.robot.profile.hands if h.name == hand)
    inst, link = body.name.split("/")
    key = "handle" if inst == data["instance"] else "held_handle"
    handle = next(x for x in kb.instance(inst).knowledge.handles if x.name == data[key])
    shift = np.asarray(data.get("grasps", {}).get(hand, {}).get("shift_m", [0.0, 0.0, 0.0]))
    T_tcp = T_hand @ h.grasp_offset.matrix()
    T_tcp[:3, 3] += T_tcp[:3, :3] @ shift
    p = (np.linalg.inv(T_tcp) @ body.T @ handle.pose.matrix())[:3, 3]
    out = body.T.copy()
    out[:3, 3] -= T_tcp[:3, 1] * (p[1] - 0.0)
    return out


def check_plan_contacts(
    robot: RobotShapes,
    kb,
    plan_json: Path,
    poses: dict[str, np.ndarray] | None = None,
    joints: dict[str, dict[str, float]] | None = None,
    not_solid: frozenset[str] = frozenset(),
    every: int = 1,
    centre: bool = False,
    trajectory: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[ContactReport, dict[str, np.ndarray]]:
    """Check every ``every``-th trajectory sample of a written plan.

    Args:
        robot: the robot's shapes.
        kb: the knowledge base (objects, their meshes and poses).
        plan_json: the plan's ``plan.json``.
        poses: instance -> (4, 4) world pose where a previous step left it.
        joints: articulated instance -> its joints now.
        not_solid: instances nothing can hit (a water stream).
        every: check every n-th sample (1: all).
        centre: when the gripper closes, the object slides along the closing
            direction until it sits between the jaws as the plan meant (a real
            parallel gripper pushes it so); use where the objects' true poses
            differ from what the planner believed (vision).
        trajectory: ``(times (T,), rows (T, 7 + J))`` to check instead of the
            plan's own (its rows as a controller plays them: ``tests.between_checks``).

    Returns:
        The report, and instance -> (4, 4) where each grasped object was left.
    """
    data = json.loads(Path(plan_json).read_text())
    names = data["joint_names"]
    keys = {k["label"]: k["t"] for k in data["keyframes"]}
    bodies = _bodies(kb, poses or {}, joints or {}, not_solid)
    grasps = []  # (hand, instance, handle, t_grasp, t_release)
    closing = {}  # body -> (hand, when its gripper starts to close on it)
    for inst, handle, reach, close, release, hand in (
        (data["instance"], data["handle"], "reach:grasp", "grasp", "release", data["hand"]),
        (
            data.get("held"),
            data.get("held_handle"),
            "hold:grasp",
            "hold:close",
            "hold:release",
            None,
        ),
    ):
        if inst is None or close not in keys:
            continue
        if hand is None:
            hand = next(h.name for h in robot.robot.profile.hands if h.name != data["hand"])
        link = next(h.link for h in kb.instance(inst).knowledge.handles if h.name == handle)
        grasps.append((hand, f"{inst}/{link}", keys[close], keys.get(release, np.inf)))
        closing[f"{inst}/{link}"] = (hand, keys.get(reach, keys[close]))
    report = ContactReport()
    times, rows = trajectory or (data["trajectory"]["times"], data["trajectory"]["q"])
    for s, (t, row) in enumerate(zip(times, rows, strict=True)):
        if s % every and s != len(times) - 1:
            continue
        Tg = robot.place(robot.configuration(names, np.asarray(row)))
        held: dict[str, str] = {}  # body -> hand
        for hand, body_name, t0, t1 in grasps:
            body = next(b for bs in bodies.values() for b in bs if b.name == body_name)
            T_hand = robot.hand_pose(hand)
            if t0 - 1e-9 <= t <= t1 + 1e-9:
                if body.in_hand is None:
                    if centre:  # the closing jaws push it between them
                        body.T = _centred(robot, kb, data, hand, body, T_hand)
                    body.in_hand = np.linalg.inv(T_hand) @ body.T
                body.T = T_hand @ body.in_hand
                held[body_name] = hand
            elif t > t1 and body.in_hand is not None and body.held_by is None:
                body.held_by = "released"  # stays where the hand left it
        all_bodies = [b for bs in bodies.values() for b in bs]
        for hand, idx in robot.hands.items():
            for i in idx:
                part = robot.objects[i].name
                for b in all_bodies:
                    depth = _depth(robot.shapes[i], Tg[i], b.shape, b.T)
                    pushing = b.name in closing and closing[b.name][0] == hand
                    pushing = pushing and closing[b.name][1] - 1e-9 <= t
                    allowed = (held.get(b.name) == hand or pushing) and i in robot.pads[hand]
                    report.note(report.pads if allowed else report.pairs, (part, b.name), depth, t)
        for body_name, hand in held.items():
            body = next(b for b in all_bodies if b.name == body_name)
            inst = body_name.split("/")[0]
            for b in all_bodies:
                if b.name.split("/")[0] != inst:
                    report.note(
                        report.pairs,
                        (body_name, b.name),
                        _depth(body.shape, body.T, b.shape, b.T),
                        t,
                    )
            for i, o in enumerate(robot.objects):
                if i in robot.hands[hand]:
                    continue
                depth = _depth(body.shape, body.T, robot.shapes[i], Tg[i])
                report.note(report.pairs, (body_name, o.name), depth, t)
    left = {}
    for bs in bodies.values():
        for b in bs:
            inst = b.name.split("/")[0]
            if b.in_hand is not None and kb.instance(inst).mobility == "movable":
                left[inst] = b.T @ np.linalg.inv(b.T_obj_link)
    return report, left


def truth_poses(args: list[str]) -> tuple[dict[str, np.ndarray], list[str]]:
    """``args`` that may start ``--truth render_info.json``: (the objects' true poses, the rest).

    The poses are where an image set's renderer put the objects (empty without
    ``--truth``: the knowledge's poses).
    """
    if not args or args[0] != "--truth":
        return {}, args
    info = json.loads(Path(args[1]).read_text())
    return {n: np.asarray(T) for n, T in info["options"]["poses"].items()}, args[2:]


def main(argv: list[str] | None = None) -> int:
    """``python -m tests.physical_checks ROBOT.yaml [--truth render_info.json] PLAN_DIR...``.

    Checks the plans in order (a scenario's steps: each starts where the last left
    the objects) against knowledge/kitchen and prints each plan's deepest penetrations.
    """
    import sys

    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.knowledge.robot_loading import load_robot

    args = list(sys.argv[1:] if argv is None else argv)
    robot = RobotShapes(load_robot(Path(args.pop(0))))
    kb = load_knowledge(Path("knowledge/kitchen"))
    joints: dict[str, dict[str, float]] = {}
    truth = bool(args) and args[0] == "--truth"
    poses, args = truth_poses(args)
    for folder in args:
        plan_json = Path(folder) / "plan.json"
        report, left = check_plan_contacts(
            robot, kb, plan_json, poses, joints, frozenset({"water_flow"}), centre=truth
        )
        data = json.loads(plan_json.read_text())
        if data["object_joints"]:
            joints[data["instance"]] = data["object_joints"]
        poses.update(left)
        depth, pair, t = report.worst()
        pad = max((d.depth for d in report.pads.values()), default=-np.inf)
        print(
            f"{folder}: deepest {depth * 1000:.1f} mm {pair} at t = {t:.2f} s; "
            f"pads {pad * 1000:.1f} mm"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
