"""Pictures of a plan: PNG snapshots of the key postures and a glTF (GLB) scene per posture.

The robot's link geometry (collision, else visual, from its URDF) is placed by
forward kinematics and rendered together with the environment by kbtool's own
ray caster; the same meshes go into one GLB per key posture for any glTF viewer.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import trimesh

from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.render_scene import build_scene
from kbtool.knowledge.shapes import urdf_link_meshes
from kbtool.knowledge.urdf import parse_urdf
from kbtool.knowledge.viewpoints import look_at
from kbtool.planning.plan_types import KeyPosture, Plan
from kbtool.planning.robot_model import RobotModel
from kbtool.reports.scenes import write_glb
from kbtool.scene.raycast import render_view
from kbtool.scene.renderables import Renderable, RenderScene
from kbtool.scene.shading import Lighting, Sensor, Texture
from kbtool.sensors.camera import PinholeCamera
from kbtool.sensors.images import write_color

ROBOT_COLOR = np.array([0.75, 0.78, 0.85])


def robot_meshes(rm: RobotModel) -> dict[str, trimesh.Trimesh]:
    """Each URDF link's geometry in its own frame."""
    info = parse_urdf(rm.robot.files.urdf)
    return urdf_link_meshes(info, rm.robot.files.resolve_uri)


def placed_robot(
    rm: RobotModel, meshes: dict[str, trimesh.Trimesh], q_full: np.ndarray
) -> list[trimesh.Trimesh]:
    """The robot's link meshes placed in the world at a full configuration."""
    import pinocchio as pin

    data = rm.full.createData()
    pin.framesForwardKinematics(rm.full, data, q_full)
    out = []
    for name, mesh in meshes.items():
        if len(mesh.faces) == 0 or not rm.full.existFrame(name):
            continue
        m = mesh.copy()
        m.apply_transform(data.oMf[rm.full.getFrameId(name)].homogeneous)
        out.append(m)
    return out


def _scene(
    kb: KnowledgeBase, plan: Plan, key: KeyPosture, robot: list[trimesh.Trimesh]
) -> RenderScene:

    poses = {n: e.T_world_object for n, e in kb.instances.items()}
    if key.T_world_object is not None:
        poses[plan.instance] = key.T_world_object
    extra = [Renderable(f"robot_{i}", m, ROBOT_COLOR, np.eye(4)) for i, m in enumerate(robot)]
    return build_scene(kb, poses, extra)


def snapshot_camera(rm: RobotModel | None, q_full: np.ndarray) -> tuple[PinholeCamera, np.ndarray]:
    """An observer's camera three quarters in front of the robot, looking at its chest (wide).

    ``rm`` is not used (the view depends on the base pose only).
    """
    base = q_full[:3]
    yaw = 2 * np.arctan2(q_full[5], q_full[6])
    fwd = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    side = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    eye = base + 1.1 * fwd - 1.6 * side + np.array([0, 0, 0.9])
    target = base + 0.3 * fwd + np.array([0, 0, 0.15])
    K = np.array([[420.0, 0, 319.5], [0, 420.0, 239.5], [0, 0, 1]])
    return PinholeCamera(K, 640, 480), look_at(eye, target)


def framing_camera(
    points: np.ndarray, q_full: np.ndarray, margin: float = 0.08
) -> tuple[PinholeCamera, np.ndarray]:
    """A close-up camera that frames ``points`` (the hands and the objects they handle).

    It looks from the same side as :func:`snapshot_camera` (three quarters in
    front of the robot, from above) at the points' centre, as close as keeps
    every point, plus ``margin``, in view.

    Args:
        points: (N, 3) world points to frame [m].
        q_full: (nq_full,) the robot's configuration (its heading sets the side).
        margin: room around the points [m].

    Returns:
        The camera and its (4, 4) ``T_world_cam``.
    """
    camera, _ = snapshot_camera(rm=None, q_full=q_full)
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    centre = pts.mean(axis=0)
    radius = float(np.max(np.linalg.norm(pts - centre, axis=1))) + margin
    yaw = 2 * np.arctan2(q_full[5], q_full[6])
    fwd = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    side = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    view = 0.8 * fwd - 1.1 * side + np.array([0.0, 0.0, 0.7])  # eye direction from the centre
    view /= np.linalg.norm(view)
    half_fov = np.arctan2(min(camera.width, camera.height) / 2, camera.K[0, 0])
    distance = max(radius / np.sin(half_fov), 0.35)
    return camera, look_at(centre + distance * view, centre)


def focus_points(kb: KnowledgeBase, plan: Plan, key: KeyPosture) -> np.ndarray:
    """(N, 3) what a key posture's close-up shows: the hands' targets and the objects [m]."""
    pts = [T[:3, 3] for T in key.targets.values()]
    if key.T_world_object is not None:
        pts.append(key.T_world_object[:3, 3])
    for name in (plan.target, plan.held):
        if name is not None and name in kb.instances:
            pts.append(kb.instance(name).T_world_object[:3, 3])
    if not pts:
        pts.append(kb.instance(plan.instance).T_world_object[:3, 3])
    return np.asarray(pts)


def write_pictures(
    kb: KnowledgeBase,
    rm: RobotModel,
    plan: Plan,
    out: Path,
    labels: list[str] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[Path]:
    """Write the key postures' snapshots and ``scenes/<label>.glb``.

    Each key posture gets ``snapshots/<label>.png``, a close-up framed on the
    hands and the objects they handle (:func:`framing_camera`), and
    ``snapshots/<label>_wide.png``, the whole robot from a steady viewpoint.
    ``progress`` is called with (key postures done, key postures total).
    """
    meshes = robot_meshes(rm)
    rng = np.random.default_rng(0)
    written = []
    view_from = plan.keys[0].q  # a steady view per spot: it follows the robot's walks
    for done, key in enumerate(plan.keys, start=1):
        if key.label.endswith(":walk"):
            view_from = key.q
        if labels is not None and key.label not in labels:
            continue
        robot = placed_robot(rm, meshes, key.q)
        scene = _scene(kb, plan, key, robot)
        safe = key.label.replace(":", "_").replace("[", "_").replace("]", "")
        views = {
            f"{safe}.png": framing_camera(focus_points(kb, plan, key), key.q),
            f"{safe}_wide.png": snapshot_camera(rm, view_from),
        }
        for name, (camera, T) in views.items():
            view = render_view(
                scene,
                camera,
                T,
                Lighting(),
                Sensor(noise=0.0, blur=0.0),
                Texture(amplitude=0.15),
                rng,
            )
            png = out / "snapshots" / name
            write_color(png, _titled(view.bgr.copy(), plan, key))
            written.append(png)
        glb = out / "scenes" / f"{safe}.glb"
        write_glb(glb, scene)
        written.append(glb)
        if progress is not None:
            progress(done, len(plan.keys))
    return written


def _titled(img: np.ndarray, plan: Plan, key: KeyPosture) -> np.ndarray:
    import cv2

    cv2.putText(
        img,
        f"{plan.robot}: {plan.motion} / {key.label}  t={key.t:.1f}s",
        (10, 24),
        cv2.FONT_HERSHEY_SIMPLEX,
        0.6,
        (20, 20, 20),
        2,
        cv2.LINE_AA,
    )
    return img
