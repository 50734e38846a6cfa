"""Generate kbhumanoid.urdf, kbtool's own HRP-2-class humanoid.

Run from the repository root:  python robots/kbhumanoid/generate_urdf.py
A test regenerates the URDF and fails if the committed file is stale.

The robot: 1.45 m, about 58 kg, floating base at the waist; 6-DoF legs, a 2-DoF chest, a
2-DoF neck, 7-DoF arms and a parallel-jaw gripper per hand (one prismatic joint and its
mimic: 34 joints, 30 without the grippers). Frames follow REP-103 (x forward, y left, z
up); the head carries a stereo pair of optical frames (z forward, x right, y down) 7 cm
apart. Geometry is primitives only; inertias are those of the boxes.
"""

from __future__ import annotations

import sys
from pathlib import Path

OUT = Path(__file__).with_name("kbhumanoid.urdf")

THIGH = 0.30  # hip pitch -> knee [m]
SHANK = 0.30  # knee -> ankle [m]
ANKLE_H = 0.10  # ankle -> sole [m]
HIP_Y = 0.09  # lateral hip offset [m]
SHOULDER = (0.0, 0.21, 0.32)  # chest_pitch_link -> shoulder [m]
UPPER_ARM = 0.25
FOREARM = 0.25
HAND = 0.08  # wrist -> hand link origin
FINGER = (0.02, 0.01, 0.08)  # a gripper finger: across (x), thick (y), long (z) [m]
JAW_GAP = 0.005  # a finger's inner face from the hand's mid-plane at q = 0 [m]


def box_inertia(m: float, sx: float, sy: float, sz: float) -> str:
    ixx = m / 12.0 * (sy * sy + sz * sz)
    iyy = m / 12.0 * (sx * sx + sz * sz)
    izz = m / 12.0 * (sx * sx + sy * sy)
    return f'<inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>'


def link(
    name: str,
    mass: float,
    box: tuple[float, float, float] | None,
    center: tuple[float, float, float] = (0.0, 0.0, 0.0),
    color: str = "grey",
) -> str:
    if box is None:
        return f'  <link name="{name}"/>\n'
    c = " ".join(f"{v:.4g}" for v in center)
    s = " ".join(f"{v:.4g}" for v in box)
    geom = f'<geometry><box size="{s}"/></geometry>'
    return (
        f'  <link name="{name}">\n'
        f'    <inertial><origin xyz="{c}" rpy="0 0 0"/><mass value="{mass:.4g}"/>'
        f"{box_inertia(mass, *box)}</inertial>\n"
        f'    <visual><origin xyz="{c}" rpy="0 0 0"/>{geom}<material name="{color}"/></visual>\n'
        f'    <collision><origin xyz="{c}" rpy="0 0 0"/>{geom}</collision>\n'
        f"  </link>\n"
    )


def joint(
    name: str,
    parent: str,
    child: str,
    xyz: tuple[float, float, float],
    axis: tuple[int, int, int] | None = None,
    lower: float = 0.0,
    upper: float = 0.0,
    effort: float = 100.0,
    velocity: float = 4.0,
    rpy: tuple[float, float, float] = (0, 0, 0),
    jtype: str = "revolute",
) -> str:
    o = " ".join(f"{v:.6g}" for v in xyz)
    r = " ".join(f"{v:.10g}" for v in rpy)
    if axis is None:
        return (
            f'  <joint name="{name}" type="fixed"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="{o}" rpy="{r}"/></joint>\n'
        )
    a = " ".join(str(v) for v in axis)
    return (
        f'  <joint name="{name}" type="{jtype}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{o}" rpy="{r}"/><axis xyz="{a}"/>'
        f'<limit lower="{lower:.4g}" upper="{upper:.4g}" effort="{effort:.4g}" '
        f'velocity="{velocity:.4g}"/></joint>\n'
    )


def leg(side: str, sign: int) -> str:
    p = side[0]
    roll_lo, roll_hi = (-0.35, 0.60) if sign > 0 else (-0.60, 0.35)
    out = []
    out.append(
        joint(
            f"{p}_hip_yaw",
            "base_link",
            f"{p}_hip_yaw_link",
            (0, sign * HIP_Y, 0),
            (0, 0, 1),
            -0.8,
            0.8,
            150,
            4.0,
        )
    )
    out.append(link(f"{p}_hip_yaw_link", 0.5, (0.06, 0.06, 0.04), (0, 0, 0.0)))
    out.append(
        joint(
            f"{p}_hip_roll",
            f"{p}_hip_yaw_link",
            f"{p}_hip_roll_link",
            (0, 0, 0),
            (1, 0, 0),
            roll_lo,
            roll_hi,
            200,
            4.0,
        )
    )
    out.append(link(f"{p}_hip_roll_link", 0.5, (0.06, 0.06, 0.04)))
    out.append(
        joint(
            f"{p}_hip_pitch",
            f"{p}_hip_roll_link",
            f"{p}_thigh_link",
            (0, 0, 0),
            (0, 1, 0),
            -2.2,
            0.7,
            250,
            4.0,
        )
    )
    out.append(link(f"{p}_thigh_link", 4.5, (0.10, 0.09, THIGH - 0.04), (0, 0, -THIGH / 2)))
    out.append(
        joint(
            f"{p}_knee",
            f"{p}_thigh_link",
            f"{p}_shank_link",
            (0, 0, -THIGH),
            (0, 1, 0),
            0.0,
            2.6,
            300,
            4.0,
        )
    )
    out.append(link(f"{p}_shank_link", 3.0, (0.09, 0.08, SHANK - 0.04), (0, 0, -SHANK / 2)))
    out.append(
        joint(
            f"{p}_ankle_pitch",
            f"{p}_shank_link",
            f"{p}_ankle_link",
            (0, 0, -SHANK),
            (0, 1, 0),
            -1.3,
            0.7,
            200,
            4.0,
        )
    )
    out.append(link(f"{p}_ankle_link", 0.4, (0.05, 0.05, 0.04)))
    out.append(
        joint(
            f"{p}_ankle_roll",
            f"{p}_ankle_link",
            f"{p}_foot_link",
            (0, 0, 0),
            (1, 0, 0),
            -0.6,
            0.6,
            150,
            4.0,
        )
    )
    out.append(link(f"{p}_foot_link", 1.4, (0.22, 0.13, 0.03), (0.02, 0, -ANKLE_H + 0.015)))
    out.append(joint(f"{p}_sole_fixed", f"{p}_foot_link", f"{p}_sole", (0, 0, -ANKLE_H)))
    out.append(link(f"{p}_sole", 0.0, None))
    return "".join(out)


def arm(side: str, sign: int) -> str:
    p = side[0]
    parent = "chest_pitch_link"
    roll_lo, roll_hi = (-0.5, 1.6) if sign > 0 else (-1.6, 0.5)
    out = []
    sx, sy, sz = SHOULDER
    chain = [
        (
            "shoulder_pitch",
            (sx, sign * sy, sz),
            (0, 1, 0),
            -3.1,
            1.0,
            0.6,
            (0.08, 0.08, 0.08),
            (0, 0, 0),
        ),
        (
            "shoulder_roll",
            (0, 0, 0),
            (1, 0, 0),
            roll_lo,
            roll_hi,
            0.6,
            (0.07, 0.07, 0.07),
            (0, 0, 0),
        ),
        (
            "shoulder_yaw",
            (0, 0, 0),
            (0, 0, 1),
            -1.6,
            1.6,
            1.8,
            (0.07, 0.07, UPPER_ARM - 0.06),
            (0, 0, -UPPER_ARM / 2),
        ),
        ("elbow", (0, 0, -UPPER_ARM), (0, 1, 0), -2.4, 0.0, 0.6, (0.07, 0.07, 0.06), (0, 0, 0)),
        (
            "wrist_yaw",
            (0, 0, 0),
            (0, 0, 1),
            -1.6,
            1.6,
            1.2,
            (0.06, 0.06, FOREARM - 0.06),
            (0, 0, -FOREARM / 2),
        ),
        ("wrist_pitch", (0, 0, -FOREARM), (0, 1, 0), -1.2, 1.2, 0.3, (0.05, 0.05, 0.05), (0, 0, 0)),
        ("wrist_roll", (0, 0, 0), (1, 0, 0), -1.6, 1.6, 0.3, (0.04, 0.04, 0.04), (0, 0, 0)),
    ]
    for name, xyz, axis, lo, hi, mass, box, center in chain:
        child = f"{p}_{name}_link"
        out.append(joint(f"{p}_{name}", parent, child, xyz, axis, lo, hi, 80, 5.0))
        out.append(link(child, mass, box, center))
        parent = child
    out.append(joint(f"{p}_hand_fixed", parent, f"{p}_hand_link", (0, 0, -HAND)))
    # a parallel-jaw gripper: the palm, and two fingers that slide apart along y,
    # the second mimicking the first, so the jaws are 2 * (q + JAW_GAP) apart
    out.append(link(f"{p}_hand_link", 0.6, (0.04, 0.08, 0.03), (0, 0, -0.005)))
    for finger, axis, extra in (
        ("finger", (0, 1, 0), ""),
        ("finger2", (0, -1, 0), f'<mimic joint="{p}_gripper" multiplier="1" offset="0"/>'),
    ):
        name = f"{p}_gripper" if finger == "finger" else f"{p}_gripper_mimic"
        j = joint(
            name,
            f"{p}_hand_link",
            f"{p}_{finger}_link",
            (0.0, 0.0, -0.02),
            axis,
            -0.004,
            0.05,
            10,
            0.2,
            jtype="prismatic",
        )
        out.append(j.replace("</joint>", f"{extra}</joint>"))
        side = axis[1]
        centre = (0.0, side * (JAW_GAP + FINGER[1] / 2), -FINGER[2] / 2)
        out.append(link(f"{p}_{finger}_link", 0.1, FINGER, centre))
    return "".join(out)


def urdf() -> str:
    parts = [
        '<?xml version="1.0"?>\n',
        "<!-- Generated by robots/kbhumanoid/generate_urdf.py; do not edit by hand. -->\n",
        '<robot name="kbhumanoid">\n',
        '  <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>\n',
        '  <material name="dark"><color rgba="0.2 0.2 0.25 1"/></material>\n',
    ]
    parts.append(link("base_link", 10.0, (0.16, 0.26, 0.14), (0, 0, 0.04)))
    parts.append(leg("left", 1))
    parts.append(leg("right", -1))
    parts.append(
        joint(
            "chest_yaw",
            "base_link",
            "chest_yaw_link",
            (0, 0, 0.12),
            (0, 0, 1),
            -0.78,
            0.78,
            200,
            3.0,
        )
    )
    parts.append(link("chest_yaw_link", 1.5, (0.10, 0.10, 0.06)))
    parts.append(
        joint(
            "chest_pitch",
            "chest_yaw_link",
            "chest_pitch_link",
            (0, 0, 0),
            (0, 1, 0),
            -0.1,
            1.0,
            300,
            3.0,
        )
    )
    parts.append(link("chest_pitch_link", 13.0, (0.20, 0.26, 0.26), (0, 0, 0.15)))
    parts.append(
        joint(
            "neck_yaw",
            "chest_pitch_link",
            "neck_yaw_link",
            (0, 0, 0.38),
            (0, 0, 1),
            -0.8,
            0.8,
            20,
            4.0,
        )
    )
    parts.append(link("neck_yaw_link", 0.4, (0.05, 0.05, 0.05)))
    parts.append(
        joint(
            "neck_pitch", "neck_yaw_link", "head_link", (0, 0, 0.03), (0, 1, 0), -0.5, 0.8, 20, 4.0
        )
    )
    parts.append(link("head_link", 2.4, (0.18, 0.16, 0.18), (0.0, 0, 0.09), "dark"))
    optical = (-1.5707963267948966, 0.0, -1.5707963267948966)
    for side, sign in (("left", 1), ("right", -1)):
        parts.append(
            joint(
                f"{side}_camera_fixed",
                "head_link",
                f"{side}_camera_optical_frame",
                (0.09, sign * 0.035, 0.10),
                rpy=optical,
            )
        )
        parts.append(link(f"{side}_camera_optical_frame", 0.0, None))
    parts.append(arm("left", 1))
    parts.append(arm("right", -1))
    parts.append("</robot>\n")
    return "".join(parts)


if __name__ == "__main__":
    text = urdf()
    if "--check" in sys.argv:
        ok = OUT.exists() and OUT.read_text() == text
        print("up to date" if ok else f"{OUT} is stale; run {__file__}")
        sys.exit(0 if ok else 1)
    OUT.write_text(text)
    print(f"wrote {OUT}")
