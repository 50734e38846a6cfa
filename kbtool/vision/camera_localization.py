"""The recogniser's self-localisation step: camera prior, landmark planes and verdict.

:class:`kbtool.vision.recognition.Recognizer` localises the camera against a
fixed instance (a landmark) before it searches the targets.  This module holds
the pieces of that step that need no particle filter:

* :func:`camera_prior`: the camera pose a frame is scored with (its own pose,
  or the robot's head camera standing at a spot);
* :func:`landmark_planes`: every fixed instance's large flat faces, which the
  measured planes are matched to;
* :func:`correct_camera`: the camera correction from the filter's hypotheses
  (:func:`kbtool.vision.self_localization.localize_camera` with the
  landmark's knowledge);
* :func:`landmark_verdict`: whether the correction is confident (the landmark
  in view, every direction observed);
* :func:`plane_check`: whether the edges' camera agrees with the depth
  planes' along the directions the planes fix (a counter whose top overhangs
  the modelled box, or whose front is recessed, fits both, each at another
  camera: the knowledge does not describe the scene well enough to trust
  either, and the camera is taken halfway, not confident);
* :func:`objects_camera`: the camera the objects are searched from when the
  localisation is not confident (the planes', moved halfway where they and the
  edges disagree);
* :func:`camera_spread`: the spread a failed localisation leaves the camera,
  by which the targets' priors are widened and their confidence judged.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from kbtool.errors import UsageError
from kbtool.geometry.transforms import rotation_angle
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.robot_files import LoadedRobot
from kbtool.knowledge.viewpoints import base_pose, head_camera_offsets
from kbtool.sensors.image_sets import Frame
from kbtool.vision.cue_models import ObjectModels
from kbtool.vision.depth_planes import Plane, PlaneCorrection, fixed_planes
from kbtool.vision.frame_context import FrameContext
from kbtool.vision.particle_start import state_space
from kbtool.vision.recognition_types import Localization, ObjectResult
from kbtool.vision.self_localization import Correction, localize_camera


def camera_prior(
    frame: Frame, kb: KnowledgeBase, robot: LoadedRobot | None, spot: str | None
) -> np.ndarray:
    """The (4, 4) camera pose ``T_world_cam`` [m] a frame is scored with.

    The frame's own pose when it has one; else the robot's first head camera
    with the robot standing at ``spot``; else (no robot, no spot) the identity:
    the camera frame is the world frame.

    Args:
        frame: the frame.
        kb: the knowledge base (for the spot).
        robot: the robot profile, or None.
        spot: the spot's name, or None.

    Raises:
        UsageError: a frame without a pose and only one of ``robot``, ``spot``.
    """
    if frame.T_world_cam is not None:
        return frame.T_world_cam
    if robot is None and spot is None:
        return np.eye(4)  # no pose and no robot: the camera frame is the world frame
    if robot is None or spot is None:
        raise UsageError(
            f"frame {frame.im_id} has no camera pose: --robot and --spot go together",
            hint="pass both, or neither (then the camera frame is the world frame)",
        )
    T_base_cam = next(iter(head_camera_offsets(robot).values()))
    return base_pose(kb.spot(spot), robot.base_height()) @ T_base_cam


def landmark_planes(kb: KnowledgeBase) -> list[Plane]:
    """Every fixed instance's large flat faces, world frame (matched jointly)."""
    fixed = [n for n, e in kb.instances.items() if e.mobility == "fixed"]
    return fixed_planes([(kb.geometry(n).mesh, kb.instance(n).T_world_object) for n in fixed])


def correct_camera(
    kb: KnowledgeBase,
    name: str,
    models: ObjectModels,
    ctx: FrameContext,
    starts: list[np.ndarray],
    points_world: np.ndarray,
    log_likelihood: Callable[[np.ndarray], np.ndarray],
) -> Correction:
    """The camera correction a fixed instance's apparent pose implies.

    Args:
        kb: the knowledge base (the instance's pose, mesh and confidence limits).
        name: the fixed instance localised against.
        models: its cue models.
        ctx: the frame, scored with the (plane-corrected) camera prior.
        starts: (4, 4) poses where the object appears [m]: the filter's
            estimate, then its second mode if any.
        points_world: (P, 3) the measured points it was scored on, world frame [m].
        log_likelihood: (N, 4, 4) poses -> (N,) summed cue log-likelihoods.
    """
    entry = kb.instance(name)
    rec = entry.knowledge.recognition
    return localize_camera(
        models,
        kb.geometry(name).mesh,
        ctx,
        entry.T_world_object,
        starts,
        points_world,
        log_likelihood,
        state_space(kb, name, fixed=True)[0].kind,
        (rec.spread.position, rec.spread.rotation),
        (rec.confidence.max_std_position, rec.confidence.max_std_rotation),
        rec.confidence.max_second_ratio,
    )


def landmark_verdict(
    obj: ObjectResult, corr: Correction, ctx: FrameContext, radius: float
) -> ObjectResult:
    """The landmark's result once the camera is corrected (``obj`` is updated in place).

    Not confident when the landmark is out of view (the filter's spreads then
    say nothing), or when the correction leaves a direction unobserved.  Its
    camera-frame pose is taken from the corrected camera.

    Args:
        obj: the landmark's result from the filter; its ``T_world_object`` is
            the known (fixed) pose [m].
        corr: the camera correction.
        ctx: the frame the filter scored.
        radius: the landmark's bounding radius [m].
    """
    known = obj.T_world_object
    unseen = out_of_view(ctx, known, radius)
    if unseen:  # no landmark in view: the filter's spreads say nothing more
        obj.recognized, obj.reason = False, unseen
    elif corr.observability.reasons:
        obj.recognized = False
        obj.reason = "; ".join([r for r in [obj.reason] if r] + corr.observability.reasons)
    obj.T_cam_object = np.linalg.inv(corr.T_world_cam) @ known
    return obj


def plane_check(
    corr: Correction, T_planes: np.ndarray, planes: PlaneCorrection, limits: tuple[float, float]
) -> Correction:
    """The correction held to the depth planes, halfway where the two disagree.

    The planes (:func:`kbtool.vision.self_localization.with_plane_correction`)
    fix the camera along their normals (a counter top: the height; its front:
    the distance) and, with two plane families, its whole rotation: thousands of
    depth points on large faces, the strongest constraint a depth frame gives.
    The edge and depth refinement starts from there and may move the camera
    along those directions again.  Along each direction the planes fix, the
    corrected camera keeps the planes' position when the refinement agrees
    with it within the confident ``limits`` (and their rotation, with two
    families).

    Where the refinement moved it farther than the limits, the knowledge's
    faces and edges do not both describe the scene (a top that overhangs the
    modelled box puts its edge in front of the box's; a recessed front puts
    the front plane behind it).  Each answer is then tight and they are
    mutually inconsistent: at most one of them describes the scene, and the
    frame does not say which.  The camera takes the midpoint of the two along
    that direction (and the halfway rotation), the answer whose error is
    smallest whichever of the two is right (at most half their gap; less when
    the truth lies between them), and keeps half the gap as its spread, the
    standard deviation of the two answers taken as equally likely.

    When the planes themselves contradict the knowledge (a matched face
    reaching past another's plane: ``planes.reach``,
    :func:`.depth_planes.plane_reach`), they are an interval along that face's
    normal, and the plane correction already put the camera at its middle.
    The camera stays there while the edges lie within the interval, and
    otherwise takes the middle of all the answers (the interval and the
    edges'), keeping half their extent as its spread.  Either way the
    correction is not confident, and the objects are judged with that spread.

    Args:
        corr: the refined correction.
        T_planes: (4, 4) the plane-corrected camera ``T_world_cam`` [m].
        planes: the plane correction (its ``fixed`` world directions).
        limits: (position [m], rotation [rad]) the most a confident camera may be off.

    Returns:
        ``corr`` itself when no plane matched, else a copy whose ``T_world_cam``
        is held to the planes (its ``T_seen`` and ``twist`` stay the refinement's),
        with the reason added and its spread widened when the two disagree.
    """
    if len(planes.fixed) == 0:
        return corr
    T = corr.T_world_cam.copy()
    Q = fixed_directions(planes)
    along = Q @ (T[:3, 3] - T_planes[:3, 3])  # the refinement's camera, from the planes'
    # the planes' own interval along each direction (a face reaching past another's plane)
    slack = np.zeros(len(Q))
    for n, gap in planes.reach:
        slack = np.maximum(slack, 0.5 * gap * np.abs(Q @ n))
    # agreeing: the planes' position; else the middle of all the answers (halfway)
    doubt = (slack > 0) | (np.abs(along) > limits[0])
    lo, hi = np.minimum(-slack, along), np.maximum(slack, along)
    target = np.where(doubt, 0.5 * (lo + hi), 0.0)
    T[:3, 3] += Q.T @ (target - along)
    outside = np.abs(along) - slack
    k = int(np.argmax(outside))
    dp = float(abs(along[k]))
    dr = 0.0
    if len(Q) >= 2:  # two plane families: the whole rotation
        R_rel = T_planes[:3, :3].T @ T[:3, :3]  # the refinement's turn from the planes'
        dr = float(rotation_angle(R_rel))
        half = 0.5 if dr > limits[1] else 0.0
        T[:3, :3] = T_planes[:3, :3] @ _rotation_power(R_rel, half)
    reasons = [
        f"the depth's planes do not fit the knowledge's faces: one reaches {gap * 100:.1f} cm "
        f"past another's plane along {_rounded(n)} (an overhang or a recess it does not "
        "model; the camera is put halfway)"
        for n, gap in planes.reach
    ]
    if outside[k] > limits[0]:
        reasons.append(
            f"the edges put the camera {dp * 100:.1f} cm from where the depth's planes put it "
            f"along {_rounded(Q[k])} (> {limits[0]} m): the knowledge's edges and faces do "
            "not both fit the scene (the camera is taken halfway)"
        )
    if dr > limits[1]:
        reasons.append(
            f"the edges turn the camera {np.degrees(dr):.1f} deg from the depth planes' "
            f"(> {np.degrees(limits[1]):.1f} deg; the camera is turned halfway)"
        )
    obs = corr.observability
    if reasons:
        std = obs.std.copy()
        std[:3] = np.maximum(std[:3], float(np.max(np.where(doubt, 0.5 * (hi - lo), 0.0))))
        std[3:] = np.maximum(std[3:], 0.5 * dr if dr > limits[1] else 0.0)
        obs = replace(obs, std=std, reasons=[*obs.reasons, *reasons])
    return replace(corr, T_world_cam=T, observability=obs)


def _rounded(n: np.ndarray) -> list[float]:
    """A unit direction (3,) for a reason: sign-fixed (largest part positive), 2 decimals."""
    return (np.round(n * np.sign(n[np.argmax(np.abs(n))]), 2) + 0.0).tolist()


def fixed_directions(planes: PlaneCorrection) -> np.ndarray:
    """(K, 3) orthonormal world directions along which the matched planes fix the camera."""
    if len(planes.fixed) == 0:
        return np.zeros((0, 3))
    _, sv, vt = np.linalg.svd(planes.fixed, full_matrices=False)
    return vt[sv > 0.2 * sv[0]]


def objects_camera(
    T_localized: np.ndarray, T_planes: np.ndarray, planes: PlaneCorrection
) -> np.ndarray:
    """The (4, 4) camera ``T_world_cam`` [m] to search objects from after a doubtful localisation.

    The plane-corrected camera ``T_planes``, taking the localisation's
    ``T_localized`` (:func:`plane_check`'s) only along what the planes fix: its
    position along their normals, and its rotation with two plane families.
    Along those directions :func:`plane_check` kept the planes' value or went
    halfway to the edges'; along the rest a doubtful localisation may have slid,
    and the planes' camera (the prior there) is kept.
    """
    Q = fixed_directions(planes)
    T = T_planes.copy()
    T[:3, 3] += Q.T @ (Q @ (T_localized[:3, 3] - T_planes[:3, 3]))
    if len(Q) >= 2:
        T[:3, :3] = T_localized[:3, :3]
    return T


def _rotation_power(R: np.ndarray, t: float) -> np.ndarray:
    """(3, 3) the rotation ``R`` (3, 3) scaled to the share ``t`` of its angle (same axis)."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_rotvec(t * Rotation.from_matrix(R).as_rotvec()).as_matrix()


def head_camera(robot: LoadedRobot | None) -> np.ndarray | None:
    """The (4, 4) robot base -> head camera ``T_base_cam`` [m], or None without a robot."""
    return None if robot is None else next(iter(head_camera_offsets(robot).values()))


def camera_spread(loc: Localization) -> tuple[float, float]:
    """The camera's spread a localisation leaves: (position [m], rotation [rad]).

    Zero when it is confident; else its largest position and rotation std.
    """
    if loc.recognized:
        return (0.0, 0.0)
    return (float(np.max(loc.std[:3])), float(np.max(loc.std[3:])))


def out_of_view(ctx: FrameContext, T_world_object: np.ndarray, radius: float) -> str | None:
    """Why an object at ``T_world_object`` is not in the camera's view, or None.

    Not in view: its centre is behind the camera or outside the image, or it
    would be under 2 px across (a camera kilometres away, a map/UTM frame).

    Args:
        ctx: the frame (camera and its pose).
        T_world_object: (4, 4) the object's pose [m].
        radius: the object's bounding radius [m].
    """
    p = (ctx.T_cam_world @ T_world_object)[:3, 3]
    dist = float(np.linalg.norm(p))
    cam = ctx.camera
    if p[2] < -radius:
        return f"the landmark is not in view (behind the camera, {dist:.1f} m away)"
    if p[2] <= max(radius, 1e-6):
        return None  # beside the camera: only the images can tell
    u, v = cam.K[0, 0] * p[0] / p[2] + cam.K[0, 2], cam.K[1, 1] * p[1] / p[2] + cam.K[1, 2]
    r_px = radius * cam.K[0, 0] / p[2]  # the bounding sphere's image, about
    if u + r_px < 0 or u - r_px > cam.width or v + r_px < 0 or v - r_px > cam.height:
        return f"the landmark is not in view (outside the image, {dist:.1f} m away)"
    if 2 * r_px < 2.0:
        return f"the landmark is not in view (under 2 px across at {dist:.1f} m)"
    return None


__all__ = [
    "camera_prior",
    "camera_spread",
    "correct_camera",
    "fixed_directions",
    "head_camera",
    "landmark_planes",
    "landmark_verdict",
    "objects_camera",
    "out_of_view",
    "plane_check",
]
