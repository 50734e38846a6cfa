"""Recognition of one in-memory frame: a numpy stereo pair, an RGB-D image or a depth image.

:func:`stereo_frame`, :func:`rgbd_frame` and :func:`depth_frame` check the
arrays (shapes, types, finite depth) and build the :class:`Frame` every reader
produces; :func:`recognize` runs the recogniser on it under the same frame
policy as a whole set (:func:`~kbtool.tasks.recognize_set.frame_policy`): a
single frame is an independent shot, searched afresh and seeded from
``(seed, im_id)`` exactly as ``recognize_set`` seeds it, so the two give the
same result on the same frame.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from kbtool.errors import UsageError
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.sensors.camera import PinholeCamera
from kbtool.sensors.image_sets import Frame
from kbtool.sensors.stereo_rig import StereoRig
from kbtool.tasks.recognize_batch import frame_seed
from kbtool.vision.cue_models import CueOverrides
from kbtool.vision.recognition import FrameResult, RecognitionOptions, Recognizer


def _color(a: np.ndarray, camera: PinholeCamera, what: str) -> np.ndarray:
    a = np.asarray(a)
    if a.shape != (camera.height, camera.width, 3) or a.dtype != np.uint8:
        raise UsageError(
            f"{what} is {a.dtype} {a.shape}, not uint8 ({camera.height}, {camera.width}, 3)",
            key=what,
            hint="pass the BGR image (OpenCV order) at the camera's resolution",
        )
    return a


def _depth(d: np.ndarray, camera: PinholeCamera) -> np.ndarray:
    d = np.asarray(d)
    if d.shape != (camera.height, camera.width) or not np.issubdtype(d.dtype, np.floating):
        raise UsageError(
            f"depth is {d.dtype} {d.shape}, not float ({camera.height}, {camera.width})",
            key="depth",
            hint="pass metres as float32 (divide a uint16 millimetre image by 1000)",
        )
    if not np.all(np.isfinite(d)) or np.any(d < 0):
        raise UsageError(
            "depth holds NaN, infinite or negative values",
            key="depth",
            hint="write 0 where the depth is unknown",
        )
    return d.astype(np.float32)


def _pose(T: np.ndarray | None) -> np.ndarray | None:
    if T is None:
        return None
    T = np.asarray(T, dtype=np.float64)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise UsageError("T_world_cam is not a finite (4, 4) transform", key="T_world_cam")
    return T


def stereo_frame(
    left: np.ndarray,
    right: np.ndarray,
    rig: StereoRig,
    *,
    T_world_cam: np.ndarray | None = None,
    im_id: int = 0,
) -> Frame:
    """A stereo frame from two raw (unrectified) BGR images.

    Args:
        left: (H, W, 3) uint8 left image, BGR.
        right: (H, W, 3) uint8 right image, BGR.
        rig: the pair's calibration.
        T_world_cam: (4, 4) the left camera's world pose [m] (None: see
            :class:`~kbtool.vision.recognition.RecognitionOptions` ``robot``/``spot``).
        im_id: the frame's id (it seeds the search).

    Raises:
        UsageError: an image of the wrong shape or type, or a bad pose.
    """
    camera = PinholeCamera.from_calibration(rig.left)
    return Frame(
        im_id,
        _color(left, camera, "left"),
        camera,
        right_bgr=_color(right, camera, "right"),
        stereo=rig,
        T_world_cam=_pose(T_world_cam),
    )


def rgbd_frame(
    bgr: np.ndarray,
    depth: np.ndarray,
    camera: PinholeCamera,
    *,
    T_world_cam: np.ndarray | None = None,
    im_id: int = 0,
) -> Frame:
    """An RGB-D frame: a BGR image and the depth registered to it.

    Args:
        bgr: (H, W, 3) uint8 colour image, BGR.
        depth: (H, W) float depth along the optical axis [m]; 0 where unknown.
        camera: the colour camera.
        T_world_cam: (4, 4) its world pose [m].
        im_id: the frame's id.

    Raises:
        UsageError: a wrong shape or type, non-finite or negative depth, or a bad pose.
    """
    return Frame(
        im_id,
        _color(bgr, camera, "bgr"),
        camera,
        depth=_depth(depth, camera),
        T_world_cam=_pose(T_world_cam),
    )


def depth_frame(
    depth: np.ndarray,
    camera: PinholeCamera,
    *,
    T_world_cam: np.ndarray | None = None,
    im_id: int = 0,
) -> Frame:
    """A depth-only frame (a range camera without colour): :func:`recognize` scores shape alone.

    Args:
        depth: (H, W) float depth [m]; 0 where unknown.
        camera: the depth camera.
        T_world_cam: (4, 4) its world pose [m].
        im_id: the frame's id.

    Raises:
        UsageError: a wrong shape or type, non-finite or negative depth, or a bad pose.
    """
    d = _depth(depth, camera)
    grey = np.zeros((camera.height, camera.width, 3), np.uint8)
    return Frame(im_id, grey, camera, depth=d, T_world_cam=_pose(T_world_cam), has_color=False)


def recognize(
    kb: KnowledgeBase, frame: Frame, options: RecognitionOptions | None = None
) -> FrameResult:
    """Recognise objects in one frame, as ``recognize_set`` does for each frame of a set.

    Args:
        kb: the knowledge base.
        frame: a frame from a reader or from :func:`stereo_frame`, :func:`rgbd_frame`
            or :func:`depth_frame`.
        options: recognition options (default: every movable instance, seed 0).
            A depth-only frame has its colour and edge cues switched off.

    Returns:
        The frame's result (objects with poses, confidence and reasons).

    Raises:
        LookupKbError: an unknown instance in ``options.objects``.
        UsageError: ``options.frames`` is ``sequence`` (one frame is one shot).
    """
    options = options or RecognitionOptions()
    if options.frames == "sequence":
        raise UsageError(
            "one frame cannot be a sequence",
            key="frames",
            hint="use recognize_set on an image set, or a Recognizer, to carry particles over",
        )
    options = replace(options, frames="independent")
    if not frame.has_color:
        off = {**options.overrides.enabled, "color": False, "edges": False}
        options = replace(options, overrides=CueOverrides(off, dict(options.overrides.sigma)))
    rec = Recognizer(kb, options)
    rec.reset(frame_seed(options.seed, None, frame.im_id))
    return rec.process(frame)
