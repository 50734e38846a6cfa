"""``render``: synthetic image sets with ground truth, straight from the knowledge base."""

from __future__ import annotations

import logging
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Literal, get_args

import numpy as np

from kbtool.errors import UsageError
from kbtool.io.seed import check_seed
from kbtool.io.staged_output import write_error
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.render_scene import build_scene
from kbtool.knowledge.robot_files import LoadedRobot
from kbtool.knowledge.spots import nearest_spot
from kbtool.knowledge.viewpoints import look_at, stereo_views
from kbtool.render.placement import distractors, random_placements
from kbtool.render.set_writer import DEPTH_SCALE, SetWriter
from kbtool.scene.raycast import render_view, silhouette
from kbtool.scene.shading import Lighting, Sensor, Texture
from kbtool.sensors.bop import CameraInfo, GtPose
from kbtool.sensors.calibration import read_calibration
from kbtool.sensors.camera import PinholeCamera
from kbtool.sensors.stereo_rig import StereoRig

log = logging.getLogger(__name__)

Layout = Literal["stereo", "rgbd", "mono"]
"""Image-set layouts ``render`` writes: stereo (with depth), rgbd (BOP) or mono."""
ImageFormat = Literal["png", "jpg"]
"""Colour image formats ``render`` writes."""


@dataclass
class RenderOptions:
    """What to render.

    Attributes:
        layout: stereo (with depth), rgbd (BOP) or mono.
        frames: number of frames.
        seed: seed of every random choice.
        spot: where the robot stands (an environment spot or ``instance/spot``);
            default: the spot nearest the target that faces it.
        look_at: instances the head looks at; default: the movable instances on
            the support surface that holds the most of them.
        randomize: place the movable objects at random on their surfaces, per frame.
        distractors: extra random objects per frame on the looked-at surfaces.
        hide: instances left out of the render.
        poses: instance name -> (4, 4) world pose overriding the knowledge.
        histogram_colors: texture objects with colours drawn from their histogram.
        image_format: png or jpg.
        depth: write depth for stereo sets too.
        eye_jitter: std of the head position per frame [m].
        target_jitter: std of the gaze target per frame [m].
    """

    layout: Layout = "stereo"
    frames: int = 10
    seed: int = 0
    spot: str | None = None
    look_at: list[str] | None = None
    randomize: bool = False
    distractors: int = 0
    hide: list[str] = field(default_factory=list)
    poses: dict[str, np.ndarray] = field(default_factory=dict)
    histogram_colors: bool = False
    image_format: ImageFormat = "png"
    depth: bool = True
    eye_jitter: float = 0.02
    target_jitter: float = 0.03
    lighting: Lighting = field(default_factory=Lighting)
    sensor: Sensor = field(default_factory=Sensor)
    texture: Texture = field(default_factory=Texture)

    def __post_init__(self) -> None:
        check_seed(self.seed)
        for key, value, allowed in (
            ("layout", self.layout, get_args(Layout)),
            ("image_format", self.image_format, get_args(ImageFormat)),
        ):
            if value not in allowed:
                raise UsageError(f"{key} must be {' or '.join(allowed)}, not '{value}'", key=key)


@dataclass
class RenderReport:
    """What was written.

    Attributes:
        out: the set's folder.
        frames: frames rendered.
        seconds: total time [s].
        seconds_per_frame: mean time per frame, rendering only [s].
    """

    out: Path
    frames: int
    seconds: float
    seconds_per_frame: float


def default_targets(kb: KnowledgeBase) -> list[str]:
    """The movable instances on the support surface that holds the most of them."""
    on = [
        (n, e.instance.rests_on)
        for n, e in kb.instances.items()
        if e.mobility == "movable" and e.instance.rests_on
    ]
    if not on:
        return [n for n, e in kb.instances.items() if e.mobility == "movable"][:1] or list(
            kb.instances
        )[:1]
    surface = Counter(s for _, s in on).most_common(1)[0][0]
    return [n for n, s in on if s == surface]


def render_image_set(
    kb: KnowledgeBase,
    robot: LoadedRobot,
    options: RenderOptions,
    out: Path | str,
    *,
    overwrite: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> RenderReport:
    """Render an image set with ground truth from the knowledge base.

    Args:
        kb: the knowledge base.
        robot: the robot whose head cameras see the scene.
        options: what to render.
        out: the set's folder (created; replaced only with ``overwrite``).
        overwrite: replace an existing folder.
        progress: called with (frames done, frames total).

    Raises:
        UsageError: bad options (unknown instances, stereo with one camera, ...).
        WriteError: the set cannot be written (nothing is left behind).
    """
    out = Path(out)
    t_start = time.perf_counter()
    rng = np.random.default_rng(options.seed)
    for name in list(options.hide) + list(options.look_at or []) + list(options.poses):
        kb.instance(name)
    cams = robot.profile.cameras
    if not cams:
        raise UsageError(f"robot '{robot.profile.name}' has no camera", path=robot.path)
    if options.layout == "stereo" and len(cams) < 2:
        raise UsageError(
            f"robot '{robot.profile.name}' has one camera; a stereo set needs two",
            path=robot.path,
            hint="use --layout rgbd or mono",
        )
    left_cal = read_calibration(robot.calibration_path(cams[0].name))
    right_cal = (
        read_calibration(robot.calibration_path(cams[1].name))
        if options.layout == "stereo"
        else None
    )
    rig = StereoRig(left_cal, right_cal) if right_cal is not None else None
    camera = PinholeCamera.from_calibration(left_cal)
    targets = options.look_at or default_targets(kb)
    poses = {n: kb.instance(n).T_world_object for n in kb.instances}
    poses.update(options.poses)
    target = np.mean([poses[n][:3, 3] for n in targets], axis=0)
    spot_name = options.spot or nearest_spot(kb, target)
    spot = kb.spot(spot_name)
    baseline = rig.baseline if rig is not None else 0.0
    views = stereo_views(
        robot,
        spot,
        target,
        baseline,
        rng,
        options.frames,
        options.eye_jitter,
        options.target_jitter,
    )
    writer = SetWriter(out, options.layout, options.image_format, overwrite)
    render_time = 0.0
    try:
        writer.calibrations(left_cal, right_cal)
        for i, T_wl in enumerate(views):
            t0 = time.perf_counter()
            frame_poses = dict(poses)
            taken: list = []
            if options.randomize:
                frame_poses.update(random_placements(kb, rng, taken=taken))
                # the head follows the objects to where they were put
                moved = np.mean([frame_poses[n][:3, 3] for n in targets], axis=0)
                T_wl = T_wl.copy()
                T_wl[:3, :3] = look_at(T_wl[:3, 3], moved)[:3, :3]
            extra = []
            if options.distractors:
                rests_on = (kb.instance(n).instance.rests_on for n in targets)
                surfaces = sorted({s for s in rests_on if s})
                extra = distractors(kb, rng, options.distractors, surfaces, taken)
            shown = {n: T for n, T in frame_poses.items() if n not in options.hide}
            scene = build_scene(kb, shown, extra, options.histogram_colors)
            left = render_view(
                scene, camera, T_wl, options.lighting, options.sensor, options.texture, rng
            )
            right_img = None
            if rig is not None:
                T_lr = np.eye(4)
                T_lr[0, 3] = rig.baseline
                right_img = render_view(
                    scene,
                    camera,
                    T_wl @ T_lr,
                    options.lighting,
                    options.sensor,
                    options.texture,
                    rng,
                ).bgr
            gt, masks = [], []
            T_cw = np.linalg.inv(T_wl)
            for idx, item in enumerate(scene.items):
                if item.obj_id <= 0:
                    continue
                full = silhouette(scene, idx, camera, T_wl)
                if not full.any():
                    continue
                T_m2c = T_cw @ item.T_world_object
                gt.append(GtPose(item.obj_id, T_m2c[:3, :3], T_m2c[:3, 3], item.name))
                masks.append((full, (left.owner == idx) & full))
            render_time += time.perf_counter() - t0
            depth = left.depth if (options.layout != "mono" and options.depth) else None
            info = CameraInfo(camera.K, DEPTH_SCALE if depth is not None else None, T_cw)
            writer.frame(i, left.bgr, right_img, depth, info, gt, masks)
            if progress is not None:
                progress(i + 1, len(views))
        meta = {
            "tool": "kbtool render",
            "environment": kb.environment.name,
            "knowledge": str(kb.root),
            "robot": robot.profile.name,
            "spot": spot_name,
            "look_at": targets,
            "options": _options_json(options),
        }
        writer.finish(meta)
    except OSError as e:  # a full or read-only disk: a clear error, no half-written set
        writer.abort()
        raise write_error(e, out) from e
    except BaseException:
        writer.abort()
        raise
    total = time.perf_counter() - t_start
    log.info("rendered %d %s frames to %s in %.1f s", len(views), options.layout, out, total)
    return RenderReport(out, len(views), total, render_time / max(len(views), 1))


def _options_json(options: RenderOptions) -> dict:
    d = asdict(options)
    d["poses"] = {k: np.asarray(v).tolist() for k, v in options.poses.items()}
    return d
