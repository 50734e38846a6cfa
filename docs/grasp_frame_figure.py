"""Draw docs/grasp_frame.png: a hand of a robot profile, its grasp frame and a handle.

The hand's link meshes come from the robot's URDF (as kbtool's planner sees
them), placed in the hand frame at the reference posture; the grasp frame is
the profile's ``grasp_offset``; the grey cylinder is a handle whose frame
coincides with the grasp frame at the grasp (its axis along the grasp z).

    python docs/grasp_frame_figure.py [robots/kbhumanoid.yaml] [docs/grasp_frame.png]
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402
import trimesh  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

from kbtool.knowledge.robot_files import load_robot  # noqa: E402
from kbtool.planning.robot_model import load_robot_model  # noqa: E402
from kbtool.reports.snapshots import robot_meshes  # noqa: E402


def main(profile: Path, out: Path, hand_name: str = "right") -> None:
    """Draw the grasp frame of ``hand_name`` of the robot profile at ``profile`` into ``out``."""
    rm = load_robot_model(load_robot(profile))
    hand = next(h for h in rm.robot.profile.hands if h.name == hand_name)
    data = rm.full.createData()
    q = rm.q_ref_full.copy()
    if hand.gripper is not None:  # closed round the handle
        j = rm.full.getJointId(hand.gripper.joint)
        q[rm.full.joints[j].idx_q] = hand.gripper.closed
    pin.framesForwardKinematics(rm.full, data, q)
    T_world_hand = data.oMf[rm.full.getFrameId(hand.frame)].homogeneous
    T_hand_world = np.linalg.inv(T_world_hand)
    hand_joint = rm.full.frames[rm.full.getFrameId(hand.frame)].parentJoint
    parts = []
    for name, mesh in robot_meshes(rm).items():  # the links at or below the hand's joint
        if not len(mesh.faces) or not rm.full.existFrame(name):
            continue
        j = rm.full.frames[rm.full.getFrameId(name)].parentJoint
        while j > hand_joint:
            j = rm.full.parents[j]
        if j == hand_joint:
            m = mesh.copy()
            m.apply_transform(T_hand_world @ data.oMf[rm.full.getFrameId(name)].homogeneous)
            parts.append(m)
    T_hand_grasp = hand.grasp_offset.matrix()
    handle = trimesh.creation.cylinder(radius=0.03, height=0.16, sections=32)
    handle.apply_transform(T_hand_grasp)

    fig = plt.figure(figsize=(6.4, 5.6), dpi=120)
    ax = fig.add_subplot(projection="3d")
    for m, color, alpha in [(p, (0.72, 0.75, 0.85), 0.9) for p in parts] + [
        (handle, (0.6, 0.6, 0.6), 0.35)
    ]:
        ax.add_collection3d(
            Poly3DCollection(m.triangles, facecolor=color, edgecolor="none", alpha=alpha)
        )
    o = T_hand_grasp[:3, 3]
    for k, (label, color) in enumerate(
        [
            ("x (approach)", "r"),
            ("y", "g"),
            ("z (handle axis)", "b"),
        ]
    ):
        d = T_hand_grasp[:3, k] * 0.12
        ax.quiver(*o, *d, color=color, linewidth=2.5, arrow_length_ratio=0.15)
        ax.text(*(o + d * 1.15), label, color=color, fontsize=8)
    ax.quiver(
        0, 0, 0, *(T_hand_grasp[:3, 3]), color="k", linestyle="dashed", arrow_length_ratio=0.1
    )
    ax.text(0, 0, 0.02, "hand frame", fontsize=7)
    fig.text(
        0.02,
        0.02,
        "x: the approach direction, out of the palm towards the object\n"
        "z: the object axis the fingers close round (a handle's free axis turns about it)\n"
        "dashed: grasp_offset.xyz from the hand frame; grey: a handle at the grasp",
        fontsize=8,
    )
    pts = np.concatenate([p.vertices for p in parts] + [handle.vertices, [o]])
    c, r = pts.mean(axis=0), np.ptp(pts, axis=0).max() / 2 + 0.03
    ax.set(xlim=(c[0] - r, c[0] + r), ylim=(c[1] - r, c[1] + r), zlim=(c[2] - r, c[2] + r))
    ax.set_xlabel("hand x [m]")
    ax.set_ylabel("hand y [m]")
    ax.set_zlabel("hand z [m]")
    ax.view_init(elev=20, azim=-60)
    ax.set_title(
        f"{rm.robot.profile.name}: {hand.name} hand, grasp frame = {hand.frame} x grasp_offset",
        fontsize=9,
    )
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)


if __name__ == "__main__":
    args = sys.argv[1:]
    main(
        Path(args[0]) if args else Path("robots/kbhumanoid.yaml"),
        Path(args[1]) if len(args) > 1 else Path("docs/grasp_frame.png"),
    )
