"""Camera poses for synthetic sets: the robot's head cameras at a spot, looking at a target."""

from __future__ import annotations

import numpy as np

from kbtool.geometry.transforms import make_transform, rpy_to_matrix
from kbtool.knowledge.robot_files import LoadedRobot
from kbtool.knowledge.urdf import parse_urdf


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray | None = None) -> np.ndarray:
    """An optical frame at ``eye`` looking at ``target`` (z forward, x right, y down).

    Args:
        eye: (3,) camera centre, world [m].
        target: (3,) point to look at, world [m].
        up: (3,) world up (default +z).

    Returns:
        (4, 4) ``T_world_cam``.
    """
    up = np.array([0.0, 0.0, 1.0]) if up is None else np.asarray(up, dtype=float)
    z = np.asarray(target, dtype=float) - np.asarray(eye, dtype=float)
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:
        x = np.cross(z, [1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return make_transform(np.stack([x, y, z], axis=1), eye)


def base_pose(spot: tuple[float, float, float], height: float) -> np.ndarray:
    """``T_world_base`` of a robot standing at a spot ``(x, y, yaw)`` [m, rad]."""
    x, y, yaw = spot
    return make_transform(rpy_to_matrix([0.0, 0.0, yaw]), [x, y, height])


def head_camera_offsets(robot: LoadedRobot) -> dict[str, np.ndarray]:
    """Each profile camera's pose in the base frame at the reference posture.

    Returns:
        camera name -> (4, 4) ``T_base_cam``.
    """
    info = parse_urdf(robot.files.urdf)
    links = info.link_transforms(robot.reference_joints())
    base = links[robot.profile.base_link]
    out = {}
    for cam in robot.profile.cameras:
        if cam.frame in links:
            out[cam.name] = np.linalg.inv(base) @ links[cam.frame]
        else:  # a joint name used as frame: its child link
            child = info.joints[cam.frame].child
            out[cam.name] = np.linalg.inv(base) @ links[child]
    return out


def stereo_views(
    robot: LoadedRobot,
    spot: tuple[float, float, float],
    target: np.ndarray,
    baseline: float,
    rng: np.random.Generator,
    n: int,
    eye_jitter: float = 0.02,
    target_jitter: float = 0.03,
) -> list[np.ndarray]:
    """Left-camera poses of ``n`` frames from the robot's head at a spot.

    The eye is the left head camera at the reference posture, jittered; the
    camera looks at the target, jittered (the head turns towards it).

    Returns:
        ``n`` (4, 4) ``T_world_left`` transforms.
    """
    offsets = head_camera_offsets(robot)
    if not offsets:
        raise ValueError("the robot profile names no camera")
    first = next(iter(offsets.values()))
    T_wb = base_pose(spot, robot.base_height())
    # The centre between the stereo cameras, so the pair straddles it.
    centre = (T_wb @ first)[:3, 3]
    views = []
    for _ in range(n):
        eye = centre + rng.normal(0.0, eye_jitter, 3)
        tgt = np.asarray(target, dtype=float) + rng.normal(0.0, target_jitter, 3)
        T = look_at(eye, tgt)
        views.append(T)
    return views
