"""Where a robot profile's frames are in its reference posture, by the URDF's kinematics.

Validation uses these to catch profiles that parse but are physically wrong
(soles off the floor, cameras that are not optical frames), and the loader to
derive the base height from the soles.  Poses are in the base link's frame;
nothing here needs pinocchio.
"""

from __future__ import annotations

import numpy as np

from kbtool.knowledge.schema.robot import RobotProfile
from kbtool.knowledge.urdf import UrdfInfo


def frame_transforms(info: UrdfInfo, joints: dict[str, float], base: str) -> dict[str, np.ndarray]:
    """Every link and joint frame in the ``base`` link's frame at a joint configuration.

    A joint's frame is its child link's frame (as in pinocchio).

    Args:
        info: the parsed URDF.
        joints: joint name -> position [rad] or [m]; unlisted joints at zero.
        base: the link the poses are expressed in.

    Returns:
        frame name -> (4, 4) ``T_base_frame``.
    """
    links = info.link_transforms(joints)
    T_inv = np.linalg.inv(links[base]) if base in links else np.eye(4)
    out = {name: T_inv @ T for name, T in links.items()}
    for name, joint in info.joints.items():
        if joint.child in out and name not in out:
            out[name] = out[joint.child]
    return out


def sole_poses(
    profile: RobotProfile, info: UrdfInfo, joints: dict[str, float]
) -> dict[str, np.ndarray]:
    """Foot name -> (4, 4) ``T_base_sole``: the foot frame times its ``offset``.

    Feet whose frame the URDF lacks are left out (validation reports them).
    """
    frames = frame_transforms(info, joints, profile.base_link)
    return {f.name: frames[f.frame] @ f.offset.matrix() for f in profile.feet if f.frame in frames}


def sole_heights(
    profile: RobotProfile, info: UrdfInfo, joints: dict[str, float]
) -> dict[str, float]:
    """Foot name -> height of the sole centre above the base link's origin [m] (negative)."""
    return {name: float(T[2, 3]) for name, T in sole_poses(profile, info, joints).items()}


def camera_poses(
    profile: RobotProfile, info: UrdfInfo, joints: dict[str, float]
) -> dict[str, np.ndarray]:
    """Camera name -> (4, 4) ``T_base_optical``: the camera frame times its optical offset."""
    frames = frame_transforms(info, joints, profile.base_link)
    return {
        c.name: frames[c.frame] @ c.optical_in_frame().matrix()
        for c in profile.cameras
        if c.frame in frames
    }


def optical_axes_problem(T_base_optical: np.ndarray) -> str | None:
    """Why a camera pose is not an optical frame, or None when it is one.

    An optical frame (REP-103) looks along its +z, with +x to the right and
    +y down.  In the reference posture the robot looks ahead, so in the base
    frame +z must point forward-ish (+x of the base) and +y downward.

    Args:
        T_base_optical: (4, 4) the camera's pose in the base frame.
    """
    R = T_base_optical[:3, :3]
    z_fwd = float(R[0, 2])  # base x component of the camera's z axis
    y_down = -float(R[2, 1])  # base -z component of the camera's y axis
    if z_fwd > 0.5 and y_down > 0.5:
        return None
    z, y = np.round(R[:, 2], 2) + 0.0, np.round(R[:, 1], 2) + 0.0
    return (
        f"in the base frame its z axis points {z.tolist()} and its y axis {y.tolist()}; "
        "an optical frame looks forward along +z with +y down"
    )


__all__ = [
    "camera_poses",
    "frame_transforms",
    "optical_axes_problem",
    "sole_heights",
    "sole_poses",
]
