"""Where a hand's finger pads are, and the grasp frame they imply, from the URDF alone.

A profile declares a hand by its frame, its gripper (the joint that closes it,
its open and closed values, the joints that follow it) and its ``contacts``
(the finger pads).  This module places the pads' URDF geometry (collision
shapes, or the visual ones of a link that has none) by the URDF's own
kinematics, open and closed, in the hand frame, and from that:

- splits the pads into the two sides that close on each other (by the way
  each pad moves as the gripper closes: the closing axis is the main direction
  of those moves);
- derives the grasp frame the planner expects: origin between the two sides,
  where the palm faces the gap, ``+y`` the closing axis, ``+x`` out of the palm
  towards the pads (the approach), ``+z = x × y``;
- tells whether a declared grasp frame lies between the pads.

Nothing here needs pinocchio; the planner fits each grasp on the exact meshes
(:mod:`kbtool.planning.hand_fit`).  Poses are (4, 4) transforms, points (N, 3)
in metres.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from kbtool.errors import KbError
from kbtool.knowledge.mesh_files import load_mesh_file
from kbtool.knowledge.robot_files import expand_patterns
from kbtool.knowledge.schema.base import Pose

if TYPE_CHECKING:
    from kbtool.knowledge.robot_files import RobotFiles
    from kbtool.knowledge.schema.robot import HandProfile
    from kbtool.knowledge.urdf import UrdfInfo

#: A pad that moves less than this when the gripper closes is a fixed jaw [m].
STILL = 1e-3

#: At most this many points per geometry (mesh vertices are subsampled).
MAX_POINTS = 400


@dataclass(frozen=True)
class HandPads:
    """A hand's finger pads in its frame, gripper open.

    Attributes:
        hand: the hand's name.
        pads: pad link -> (N, 3) points of its geometry in the hand frame, gripper open [m].
        palm: (M, 3) points of the hand's other links (palm, wrist) in the hand frame [m].
        sides: pad link -> -1 or +1: the side of the closing axis it closes from.
        axis: (3,) the closing axis in the hand frame (unit; side -1 moves along +axis).
    """

    hand: str
    pads: dict[str, np.ndarray]
    palm: np.ndarray
    sides: dict[str, int]
    axis: np.ndarray

    def swapped(self) -> bool:
        """Whether the sides move apart when closing (the gripper's open and closed swapped)."""
        a, b = self.side_points(-1), self.side_points(1)
        if not len(a) or not len(b):
            return False
        return bool(np.dot(a.mean(axis=0), self.axis) > np.dot(b.mean(axis=0), self.axis))

    def side_points(self, side: int) -> np.ndarray:
        """(K, 3) the points of the pads on one side (-1 or +1)."""
        pts = [p for name, p in self.pads.items() if self.sides[name] == side]
        return np.concatenate(pts) if pts else np.zeros((0, 3))


def _frame_link(info: UrdfInfo, frame: str) -> str:
    """The link a frame name stands for (a joint's frame is its child link)."""
    if frame in info.links:
        return frame
    return info.joints[frame].child


def hand_links(info: UrdfInfo, frame: str) -> list[str]:
    """The links that move with a hand: from its frame's rigid body down.

    The hand frame's link is walked up through fixed joints to the link its
    last moving joint carries; every link below that one belongs to the hand.
    """
    link = _frame_link(info, frame)
    parent = {j.child: j for j in info.joints.values()}
    while link in parent and parent[link].type == "fixed":
        link = parent[link].parent
    children: dict[str, list[str]] = {}
    for j in info.joints.values():
        children.setdefault(j.parent, []).append(j.child)
    out, queue = [link], deque([link])
    while queue:
        for child in children.get(queue.popleft(), []):
            out.append(child)
            queue.append(child)
    return out


def _moved_links(info: UrdfInfo, joints: list[str]) -> set[str]:
    """The links below any of ``joints``."""
    children: dict[str, list[str]] = {}
    for j in info.joints.values():
        children.setdefault(j.parent, []).append(j.child)
    out: set[str] = set()
    queue = deque(info.joints[n].child for n in joints if n in info.joints)
    while queue:
        link = queue.popleft()
        if link not in out:
            out.add(link)
            queue.extend(children.get(link, []))
    return out


def gripper_joints(hand: HandProfile, info: UrdfInfo, value: float) -> dict[str, float]:
    """The gripper joint and its followers at gripper position ``value``.

    URDF mimic joints follow by the URDF's own kinematics; the profile's
    ``gripper.follow`` joints move linearly from their open to their closed
    value as the gripper joint does.
    """
    g = hand.gripper
    if g is None:
        return {}
    out = {g.joint: value}
    span = g.closed - g.open
    s = 0.0 if span == 0 else (value - g.open) / span
    for name, (lo, hi) in g.follow.items():
        out[name] = lo + s * (hi - lo)
    return out


def _link_points(robot: Any, link: str, files: RobotFiles) -> list[np.ndarray]:
    """(N, 3) point sets of a link's collision geometry (visual when it has none), link frame."""
    import trimesh

    entry = next((k for k in robot.links if k.name == link), None)
    if entry is None:
        return []
    out = []
    for el in entry.collisions or entry.visuals:
        g = el.geometry
        if g.box is not None:
            m = trimesh.creation.box(extents=g.box.size)
        elif g.cylinder is not None:
            m = trimesh.creation.cylinder(radius=g.cylinder.radius, height=g.cylinder.length)
        elif g.sphere is not None:
            m = trimesh.creation.icosphere(subdivisions=1, radius=g.sphere.radius)
        elif g.mesh is not None:
            try:
                m = load_mesh_file(files.resolve_uri(g.mesh.filename))
            except (KbError, ValueError):  # a missing or unreadable mesh: check_meshes reports it
                continue
            if g.mesh.scale is not None:
                m.apply_scale(np.broadcast_to(np.asarray(g.mesh.scale, dtype=float), (3,)))
        else:
            continue
        pts = np.asarray(m.vertices, dtype=float)
        if len(pts) > MAX_POINTS:
            pts = pts[np.linspace(0, len(pts) - 1, MAX_POINTS).astype(int)]
        T = el.origin if el.origin is not None else np.eye(4)
        out.append(pts @ T[:3, :3].T + T[:3, 3])
    return out


def hand_pads(
    hand: HandProfile, info: UrdfInfo, files: RobotFiles, joints: dict[str, float]
) -> HandPads | None:
    """Place a hand's pads (open and closed) and split them into their two sides.

    Args:
        hand: the hand's profile (it needs a gripper).
        info: the parsed URDF.
        files: the robot's files (to resolve mesh URIs).
        joints: the reference posture's joint positions (the arm's pose does not matter).

    Returns:
        The pads, or None when the hand has no gripper or no pad has geometry.
    """
    g = hand.gripper
    if g is None:
        return None
    links = hand_links(info, hand.frame)
    if hand.contacts:
        pads = expand_patterns(hand.contacts, links)
    else:
        moved = [g.joint, *g.follow]
        moved += [j.name for j in info.joints.values() if j.mimic and j.mimic[0] == g.joint]
        pads = sorted(_moved_links(info, moved) & set(links))
    robot = info.robot()
    local = {name: _link_points(robot, name, files) for name in links}
    poses = {}
    for value in (g.open, g.closed):
        T = info.link_transforms({**joints, **gripper_joints(hand, info, value)})
        hand_link = _frame_link(info, hand.frame)
        T_hand = np.linalg.inv(T[hand_link])
        poses[value] = {name: T_hand @ T[name] for name in links if name in T}

    def placed(name: str, value: float) -> np.ndarray:
        pts = local[name]
        if not pts or name not in poses[value]:
            return np.zeros((0, 3))
        T = poses[value][name]
        return np.concatenate(pts) @ T[:3, :3].T + T[:3, 3]

    opened = {name: placed(name, g.open) for name in pads}
    opened = {name: p for name, p in opened.items() if len(p)}
    if not opened:
        return None
    moves = {
        name: placed(name, g.closed).mean(axis=0) - p.mean(axis=0) for name, p in opened.items()
    }
    moving = [d for d in moves.values() if np.linalg.norm(d) > STILL]
    if moving:
        D = np.asarray(moving)
        axis = np.linalg.eigh(D.T @ D)[1][:, -1]
    else:
        axis = np.array([0.0, 1.0, 0.0])
    signs = {name: float(np.dot(d, axis)) for name, d in moves.items()}
    if sum(np.sign(v) for v in signs.values() if abs(v) > STILL) < 0:
        axis = -axis
        signs = {n: -v for n, v in signs.items()}
    # a pad moving along +axis closes from the -axis side; a still pad is the fixed jaw
    # facing the moving ones
    sides = {n: (-1 if v > STILL else 1 if v < -STILL else 0) for n, v in signs.items()}
    if all(s != 1 for s in sides.values()):
        sides = {n: (1 if s == 0 else s) for n, s in sides.items()}
    sides = {n: (-1 if s == 0 else s) for n, s in sides.items()}
    palm_sets = [placed(name, g.open) for name in links if name not in opened]
    palm = np.concatenate([p for p in palm_sets if len(p)] or [np.zeros((0, 3))])
    return HandPads(hand.name, opened, palm, sides, axis)


def _approach(pads: HandPads) -> np.ndarray | None:
    """(3,) unit: out of the palm towards the pads, across the closing axis (hand frame)."""
    pts = [p for p in pads.pads.values()]
    centre = np.concatenate(pts).mean(axis=0)
    palm_centre = pads.palm.mean(axis=0) if len(pads.palm) else np.zeros(3)
    x = centre - palm_centre
    x -= np.dot(x, pads.axis) * pads.axis
    n = float(np.linalg.norm(x))
    return x / n if n > 1e-9 else None


def derived_grasp_offset(pads: HandPads) -> np.ndarray | None:
    """(4, 4) the grasp frame between the pads in the hand frame (see the module doc).

    Returns None when the pads do not close from two sides.
    """
    a_pts, b_pts = pads.side_points(-1), pads.side_points(1)
    if not len(a_pts) or not len(b_pts):
        return None
    y = pads.axis
    inner_a, inner_b = float((a_pts @ y).max()), float((b_pts @ y).min())
    all_pts = np.concatenate([a_pts, b_pts])
    x = _approach(pads)
    if x is None:
        return None
    z = np.cross(x, y)
    R = np.column_stack([x, y, z])
    zs = all_pts @ z
    origin_z = 0.5 * (zs.min() + zs.max())
    origin_y = 0.5 * (inner_a + inner_b)
    # along the approach: the palm's face between the pads, else the pads' inner ends
    lo, hi = sorted((inner_a, inner_b))
    palm = pads.palm
    facing = (
        palm[
            ((palm @ y) >= lo)
            & ((palm @ y) <= hi)
            & ((palm @ z) >= zs.min())
            & ((palm @ z) <= zs.max())
        ]
        if len(palm)
        else palm
    )
    origin_x = float((facing @ x).max()) if len(facing) else float((all_pts @ x).min())
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = origin_x * x + origin_y * y + origin_z * z
    return T


def grasp_frame_problem(pads: HandPads, T_hand_grasp: np.ndarray) -> str | None:
    """Why a declared grasp frame is not between the pads, or None when it is.

    The grasp frame's y axis must be the closing axis (within 30 deg), its x
    axis out of the palm towards the pads (within 60 deg), the two sides' pads
    on either side of its origin along y, and the pads must reach at least as
    far out along its x axis as its origin.
    """
    if pads.swapped():
        return (
            "its pads move apart as the gripper goes from open to closed: its open and closed "
            "values look swapped"
        )
    inv = np.linalg.inv(T_hand_grasp)
    y_in_hand = T_hand_grasp[:3, 1]
    where = {}
    for side in (-1, 1):
        pts = pads.side_points(side)
        where[side] = pts @ inv[:3, :3].T + inv[:3, 3]
    if not len(where[-1]) or not len(where[1]):
        return "its pads close from one side only"
    angle = np.degrees(np.arccos(min(1.0, abs(float(np.dot(y_in_hand, pads.axis))))))
    ya, yb = float(where[-1][:, 1].mean()), float(where[1][:, 1].mean())
    reach = float(np.concatenate([where[-1], where[1]])[:, 0].max())
    text = (
        f"its pads (open) are at y = {ya * 1000:+.0f} and {yb * 1000:+.0f} mm and reach "
        f"x = {reach * 1000:+.0f} mm in the grasp frame"
    )
    if angle > 30.0:
        return (
            f"the grasp frame's y axis is {angle:.0f} deg from the fingers' closing axis ({text})"
        )
    x = _approach(pads)
    off = (
        0.0 if x is None else float(np.degrees(np.arccos(np.clip(T_hand_grasp[:3, 0] @ x, -1, 1))))
    )
    if off > 60.0:
        return (
            f"the grasp frame's x axis is {off:.0f} deg from the direction out of the palm "
            f"towards the pads ({text})"
        )
    if ya * yb > 0:
        return f"the grasp frame's origin is not between the fingers ({text})"
    if reach < 0:
        return f"the grasp frame's origin is beyond the fingertips ({text})"
    return None


def offset_yaml(T: np.ndarray) -> str:
    """A pose as a profile's ``{xyz: [...], rpy: [...]}`` (rpy: fixed-axis roll, pitch, yaw)."""
    pose = Pose.from_matrix(T)
    rpy = pose.rpy or [0.0, 0.0, 0.0]
    xyz = ", ".join(f"{v:.4f}" for v in pose.xyz)
    return "{xyz: [" + xyz + "], rpy: [" + ", ".join(f"{v:.4f}" for v in rpy) + "]}"


__all__ = [
    "HandPads",
    "derived_grasp_offset",
    "grasp_frame_problem",
    "gripper_joints",
    "hand_links",
    "hand_pads",
    "offset_yaml",
]
