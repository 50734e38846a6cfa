"""What recognition takes and gives: its options and its per-frame, per-object results."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, get_args

import numpy as np

from kbtool.errors import UsageError
from kbtool.io.seed import check_seed
from kbtool.knowledge.robot_files import LoadedRobot
from kbtool.sensors.camera import PinholeCamera
from kbtool.vision.cue_models import CueOverrides
from kbtool.vision.features import FeatureParams
from kbtool.vision.frame_context import FrameContext
from kbtool.vision.particle_filter import Particles

InitMode = Literal["auto", "uniform", "prior", "global"]
"""How the particles start: see :attr:`RecognitionOptions.init`."""
INIT_MODES: tuple[str, ...] = get_args(InitMode)

#: Feature points this close in depth to a known object's surface belong to it [m].
EXPLAINED = 0.012


@dataclass
class RecognitionOptions:
    """How to recognise.

    Attributes:
        objects: instances to recognise (default: every movable instance, or none
            when localising).
        localize: fixed instances to localise the camera against (empty: none).
        overrides: cue overrides (on/off, sigma).
        particles: particle count override.
        iterations: iteration cap override.
        init: ``auto`` (world-state pose with a spread, else uniform on the support
            surface; a ``6dof`` object whose prior is wider than the filter can
            cover, in a frame with dense depth, gets the global start),
            ``uniform``, ``prior``, or ``global`` (``6dof`` objects in frames with
            dense depth only: ``recognize-scan``'s pipeline on the depth points,
            see :mod:`kbtool.vision.six_dof_start`; needs the ``global`` extra).
            Self-localisation always starts from the camera prior.
        priors: instance -> (4, 4) prior world pose overriding the knowledge's.
        seed: seed of the filter.
        features: feature extraction settings.
        robot: robot profile, for the base pose and frames without camera poses.
        spot: where the robot stands, for frames without camera poses.
        camera_prior_error: ``(dx, dy, dyaw)`` or ``(dx, dy, dz, droll, dpitch,
            dyaw)`` [m, rad] applied to the set's camera poses before
            self-localisation (to rehearse a wrong prior; see ``offset_camera``).
        frames: ``independent`` (every frame starts afresh: separate shots),
            ``sequence`` (particles carry over from frame to frame: video), or None:
            ``recognize_set`` takes the image set's layout's default (bags are
            sequences; folder sets and BOP datasets independent shots), and a
            ``Recognizer`` used directly carries particles over.
        disparity: (min, max) stereo search range [px] overriding the knowledge's
            (None: the union of the searched objects' ``recognition.disparity``, else 0-128).
    """

    objects: list[str] | None = None
    localize: list[str] = field(default_factory=list)
    overrides: CueOverrides = field(default_factory=CueOverrides)
    particles: int | None = None
    iterations: int | None = None
    init: InitMode = "auto"
    priors: dict[str, np.ndarray] = field(default_factory=dict)
    seed: int = 0
    features: FeatureParams = field(default_factory=FeatureParams)
    robot: LoadedRobot | None = None
    spot: str | None = None
    camera_prior_error: tuple[float, ...] = (0.0, 0.0, 0.0)
    frames: str | None = None
    disparity: tuple[int | None, int | None] = (None, None)

    def __post_init__(self) -> None:
        check_seed(self.seed)
        if self.init not in INIT_MODES:
            raise UsageError(
                f"init must be {', '.join(INIT_MODES)}, not '{self.init}'",
                key="init",
                hint="auto: the world state's pose, else uniform on the support surface",
            )
        if self.frames not in (None, "independent", "sequence"):
            raise UsageError(
                f"frames must be independent, sequence or None, not '{self.frames}'",
                key="frames",
                hint="independent: separate shots; sequence: video",
            )


@dataclass
class ObjectResult:
    """One object in one frame.

    Attributes:
        instance: instance name.
        object: object name.
        obj_id: BOP object id (None if the knowledge gives none).
        recognized: confident by the knowledge's thresholds.
        reason: why it is not recognised ('' when it is).
        T_world_object: (4, 4) estimated pose [m].
        T_cam_object: (4, 4) the same in the camera frame.
        std: posterior standard deviations per state axis.
        top_weight: largest normalised particle weight.
        score: the best particle's likelihood p(z|x) (product of the cue likelihoods),
            its weight before normalisation; checked against ``min_top_weight``.
        likelihoods: cue -> likelihood at the best particle.
        iterations: filter iterations run.
        seconds: time spent on this object.
    """

    instance: str
    object: str
    obj_id: int | None
    recognized: bool
    reason: str
    T_world_object: np.ndarray
    T_cam_object: np.ndarray
    std: np.ndarray
    top_weight: float
    score: float
    likelihoods: dict[str, float]
    iterations: int
    seconds: float


@dataclass
class Localization:
    """Self-localisation against one fixed object.

    Attributes:
        instance: the fixed instance used.
        recognized: confident by its thresholds.
        T_world_cam: (4, 4) corrected camera pose.
        T_world_base: (4, 4) robot base pose (with a robot profile), else None.
        error_position: distance to the set's camera pose [m], when it has one.
        error_rotation: rotation to the set's camera pose [rad], when it has one.
        correction_position: how far the camera was moved from its prior [m].
        correction_rotation: how far it was turned [rad].
        reason: why it is not confident ('' when it is).
        std: (6,) posterior standard deviations of the correction, translation
            then rotation (world axes, about the camera centre) [m, rad]; zero for
            axes the state space holds fixed.
    """

    instance: str
    recognized: bool
    T_world_cam: np.ndarray
    T_world_base: np.ndarray | None = None
    error_position: float | None = None
    error_rotation: float | None = None
    correction_position: float = 0.0
    correction_rotation: float = 0.0
    reason: str = ""
    std: np.ndarray = field(default_factory=lambda: np.zeros(6))


@dataclass
class FrameResult:
    """Everything found in one frame."""

    im_id: int
    objects: list[ObjectResult] = field(default_factory=list)
    localization: list[Localization] = field(default_factory=list)
    seconds: float = 0.0
    feature_seconds: float = 0.0
    particles: dict[str, Particles] = field(default_factory=dict)
    context: FrameContext | None = None
    stamp: float | None = None
    scene_id: int | None = None
    #: (4, 4) the camera pose the frame was scored with (after self-localisation) [m].
    T_world_cam: np.ndarray | None = None
    camera: PinholeCamera | None = None
