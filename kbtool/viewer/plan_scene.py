"""A plan as viewer primitives: the robot along its trajectory and what it carries.

Pure: forward kinematics (pinocchio) of every trajectory sample gives each
link's world pose over time (``Mesh.track``); the carried object follows the
hand between key postures where the plan moves it; the centre of mass and the
support polygon of the feet are drawn per sample.  World frame, [m].
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kbtool.errors import InputFileError
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.schema.robot import HandProfile
from kbtool.knowledge.shapes import urdf_link_meshes
from kbtool.knowledge.urdf import parse_urdf
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.support_polygon import foot_corners
from kbtool.viewer.environment_scene import instance_mesh, srgb
from kbtool.viewer.plan_files import KeyInfo, PlanFiles
from kbtool.viewer.primitives import Label, Mesh, Primitive, Rgb, Segments, ViewerScene

ROBOT_COLOR = srgb([0.55, 0.58, 0.66])
COM_COLOR: Rgb = (230, 0, 0)
POLYGON_COLOR: Rgb = (0, 90, 220)
HAND_PATH_COLOR: Rgb = (255, 140, 0)

#: Most trajectory samples the viewer keeps (longer plans are decimated evenly).
MAX_SAMPLES = 600

#: Two key-posture object poses closer than this are "not moved" [m].
MOVED_TOL = 1e-4


def sample_indices(n: int, cap: int = MAX_SAMPLES) -> np.ndarray:
    """Indices of at most ``cap`` evenly spread samples of ``n``, first and last kept."""
    if n <= cap:
        return np.arange(n)
    return np.unique(np.rint(np.linspace(0, n - 1, cap)).astype(int))


def snap_to_keys(times: np.ndarray, key_times: list[float], tol: float = 1e-3) -> np.ndarray:
    """Sample times (T,) [s] with those within ``tol`` of a key time set to it.

    trajectory.csv rounds times to 0.1 ms, so a key posture's sample may sit
    just after the key's time; snapping puts every key on its own sample.
    """
    out = np.array(times, dtype=float)
    for t in key_times:
        i = int(np.argmin(np.abs(out - t)))
        if abs(out[i] - t) < tol:
            out[i] = t
    return out


def check_against_model(plan: PlanFiles, rm: RobotModel) -> None:
    """Refuse a plan whose joints are not the robot model's.

    Raises:
        InputFileError: another robot's plan, or joint columns in another order.
    """
    names = [rm.full.names[j] for j in range(2, rm.full.njoints)]
    if plan.joint_names != names or plan.q.shape[1] != rm.full.nq:
        raise InputFileError(
            f"the plan's joints are not those of robot '{rm.robot.profile.name}'",
            path=plan.folder / "trajectory.csv",
            line=1,
            hint=f"the plan is for '{plan.robot}': pass its profile with --robot",
        )


def link_tracks(rm: RobotModel, frames: list[str], q: np.ndarray) -> dict[str, np.ndarray]:
    """Frame name -> (T, 4, 4) world poses over the configurations ``q`` (T, nq)."""
    import pinocchio as pin

    data = rm.full.createData()
    ids = {f: rm.full.getFrameId(f) for f in frames if rm.full.existFrame(f)}
    out = {f: np.zeros((len(q), 4, 4)) for f in ids}
    for i, qi in enumerate(q):
        qn = qi.copy()
        qn[3:7] /= np.linalg.norm(qn[3:7])
        pin.framesForwardKinematics(rm.full, data, qn)
        for f, fid in ids.items():
            out[f][i] = data.oMf[fid].homogeneous
    return out


def com_track(rm: RobotModel, q: np.ndarray) -> np.ndarray:
    """(T, 3) centre of mass over the configurations ``q`` (T, nq) [m]."""
    import pinocchio as pin

    data = rm.full.createData()
    out = np.zeros((len(q), 3))
    for i, qi in enumerate(q):
        qn = qi.copy()
        qn[3:7] /= np.linalg.norm(qn[3:7])
        out[i] = pin.centerOfMass(rm.full, data, qn)
    return out


def _translation_track(p: np.ndarray) -> np.ndarray:
    T = np.tile(np.eye(4), (len(p), 1, 1))
    T[:, :3, 3] = p
    return T


def support_polygons(rm: RobotModel, q: np.ndarray) -> list[np.ndarray]:
    """Per configuration, the (K, 2) hull of the sole rectangles on the floor [m], CCW."""
    from scipy.spatial import ConvexHull

    feet = rm.robot.profile.feet
    tracks = link_tracks(rm, [f.frame for f in feet], q)
    out = []
    for i in range(len(q)):
        corners = np.concatenate(
            [
                foot_corners(tracks[f.frame][i], (f.size[0], f.size[1]), f.offset.matrix())
                for f in feet
                if f.frame in tracks
            ]
        )
        out.append(corners[ConvexHull(corners).vertices])
    return out


def polygon_primitives(times: np.ndarray, polygons: list[np.ndarray]) -> list[Primitive]:
    """The support polygon as floor outlines, one per run of samples where it stays put."""
    out: list[Primitive] = []
    start = 0
    for i in range(1, len(polygons) + 1):
        same = (
            i < len(polygons)
            and polygons[i].shape == polygons[start].shape
            and float(np.max(np.abs(polygons[i] - polygons[start]))) < 1e-3
        )
        if same:
            continue
        poly = polygons[start]
        ring = np.concatenate([poly, poly[:1]])
        segs = np.stack([ring[:-1], ring[1:]], axis=1)
        segs = np.concatenate([segs, np.full((*segs.shape[:2], 1), 0.004)], axis=-1)
        t1 = float(times[i]) if i < len(times) else math.inf
        out.append(
            Segments(
                f"/plan/support_polygon/{len(out)}",
                segs,
                POLYGON_COLOR,
                3.0,
                interval=(float(times[start]), t1),
            )
        )
        start = i
    return out


def blend_poses(A: np.ndarray, B: np.ndarray, u: float) -> np.ndarray:
    """(4, 4) pose a fraction ``u`` in [0, 1] from ``A`` to ``B`` (slerp, straight line)."""
    from scipy.spatial.transform import Rotation, Slerp

    rots = Rotation.from_matrix(np.stack([A[:3, :3], B[:3, :3]]))
    out = np.eye(4)
    out[:3, :3] = Slerp([0.0, 1.0], rots)(u).as_matrix()
    out[:3, 3] = (1 - u) * A[:3, 3] + u * B[:3, 3]
    return out


def object_track(
    plan: PlanFiles, times: np.ndarray, T_hand: np.ndarray, T_rest: np.ndarray
) -> np.ndarray:
    """(T, 4, 4) the manipulated object's pose over ``times``.

    Between two key postures whose object poses differ, the object moves with
    the hand: its pose in the hand frame goes from what it is at the first key
    to what it is at the second (for a rigid grasp the two agree; a free-axis
    grasp may turn the hand about the axis between keys), so it is exactly at
    the plan's pose at every key.  Where the poses agree it stays put.  Without
    object poses in the plan it stays at ``T_rest``.

    Args:
        plan: the plan.
        times: (T,) sample times [s], including the key times.
        T_hand: (T, 4, 4) the grasping hand's frame at the samples.
        T_rest: (4, 4) the object's pose before the plan.
    """
    out = np.tile(T_rest, (len(times), 1, 1))
    keys = [k for k in plan.keys if k.T_world_object is not None]
    if not keys:
        return out
    key_times = [k.t for k in keys]
    for i, t in enumerate(times):
        j = max(0, int(np.searchsorted(key_times, t, side="right")) - 1)
        a = keys[j]
        assert a.T_world_object is not None
        if t < a.t:
            continue
        b = keys[j + 1] if j + 1 < len(keys) else None
        if b is None or b.T_world_object is None or b.t <= a.t or not moved(a, b):
            out[i] = a.T_world_object
            continue
        ia = int(np.argmin(np.abs(times - a.t)))
        ib = int(np.argmin(np.abs(times - b.t)))
        in_hand_a = np.linalg.inv(T_hand[ia]) @ a.T_world_object
        in_hand_b = np.linalg.inv(T_hand[ib]) @ b.T_world_object
        out[i] = T_hand[i] @ blend_poses(in_hand_a, in_hand_b, (t - a.t) / (b.t - a.t))
    return out


def moved(a: KeyInfo, b: KeyInfo) -> bool:
    """Whether the object pose changes between two key postures (by more than MOVED_TOL)."""
    assert a.T_world_object is not None and b.T_world_object is not None
    return float(np.max(np.abs(b.T_world_object - a.T_world_object))) > MOVED_TOL


def plan_scene(kb: KnowledgeBase, rm: RobotModel, plan: PlanFiles, scene: ViewerScene) -> None:
    """Add the plan's robot, carried object, CoM, support polygon and key labels to ``scene``.

    Sets ``scene.times`` and ``scene.keys``.

    Raises:
        InputFileError: the plan does not fit the robot.
    """
    check_against_model(plan, rm)
    idx = sample_indices(len(plan.times))
    times, q = snap_to_keys(plan.times[idx], [k.t for k in plan.keys]), plan.q[idx]
    scene.times = times
    scene.keys = [(k.label, k.t) for k in plan.keys]
    meshes = urdf_link_meshes(parse_urdf(rm.robot.files.urdf), rm.robot.files.resolve_uri)
    hands: dict[str, HandProfile] = {h.name: h for h in rm.robot.profile.hands}
    hand = hands.get(plan.hand)
    frames = list(meshes) + ([hand.frame] if hand is not None else [])
    tracks = link_tracks(rm, frames, q)
    for name, m in meshes.items():
        if len(m.faces) == 0 or name not in tracks:
            continue
        scene.add(
            Mesh(
                f"/robot/{name}",
                np.asarray(m.vertices, dtype=np.float32),
                np.asarray(m.faces, dtype=np.uint32),
                ROBOT_COLOR,
                track=tracks[name],
            )
        )
    if hand is not None and hand.frame in tracks:
        T_grasp = tracks[hand.frame] @ hand.grasp_offset.matrix()
        path = T_grasp[:, :3, 3]
        scene.add(
            Segments(
                "/plan/hand_path", np.stack([path[:-1], path[1:]], axis=1), HAND_PATH_COLOR, 2.0
            )
        )
        if plan.instance in kb.instances:
            rest = kb.instance(plan.instance).T_world_object
            obj = instance_mesh(kb, plan.instance)
            T_obj = object_track(plan, times, T_grasp, rest)
            inv_rest = np.linalg.inv(rest)
            local = obj.vertices @ inv_rest[:3, :3].T.astype(np.float32) + inv_rest[:3, 3]
            scene.add(
                Mesh(
                    f"/plan/carried/{plan.instance}",
                    local.astype(np.float32),
                    obj.faces,
                    obj.color,
                    track=T_obj,
                )
            )
        for k, (label, t) in enumerate(scene.keys):
            i = int(np.argmin(np.abs(times - t)))
            t1 = scene.keys[k + 1][1] if k + 1 < len(scene.keys) else math.inf
            scene.add(
                Label(
                    f"/plan/keys/{k}",
                    f"{label}  t={t:.1f}s",
                    tuple(path[i] + [0, 0, 0.12]),
                    interval=(t, t1),
                )
            )
    com = com_track(rm, q)
    sphere = _sphere(0.025)
    scene.add(Mesh("/plan/com", *sphere, COM_COLOR, track=_translation_track(com)))
    floor = com * [1, 1, 0] + [0, 0, 0.005]
    scene.add(Mesh("/plan/com_floor", *_sphere(0.015), COM_COLOR, track=_translation_track(floor)))
    if rm.robot.profile.feet:
        for p in polygon_primitives(times, support_polygons(rm, q)):
            scene.add(p)
    base = q[0, :3]
    scene.look_at = (base + np.array([0.9, -2.1, 1.2]), base + np.array([0.4, 0.0, 0.7]))


def _sphere(radius: float) -> tuple[Any, Any]:
    import trimesh

    s = trimesh.creation.icosphere(subdivisions=2, radius=radius)
    return np.asarray(s.vertices, dtype=np.float32), np.asarray(s.faces, dtype=np.uint32)
