"""Image sets: RGB-D scenes in BOP layout, stereo sets and plain folders, read lazily.

Layouts (see the README for details):

- **rgbd**: ``rgb/``, ``depth/`` and ``scene_camera.json`` (BOP scene layout).
- **stereo**: ``left/``, ``right/``, ``left.yaml`` and ``right.yaml``; optionally
  ``depth/`` and ``scene_camera.json`` (depth scale, per-frame camera poses).
- **mono**: image files (at the top or in ``images/``) plus ``camera.yaml``.

Any layout may carry ``scene_gt.json`` (BOP form).  Frames are decoded only when
iterated; a bad frame becomes a :class:`FrameError` and the others go on.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from kbtool.errors import InputFileError, KbError, KnowledgeError
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.sensors.bop import CameraInfo, GtPose, read_scene_camera, read_scene_gt
from kbtool.sensors.calibration import CameraCalibration
from kbtool.sensors.calibration_checks import Where, check_principal_point
from kbtool.sensors.calibration_files import read_camera_calibration as read_calibration
from kbtool.sensors.camera import PinholeCamera
from kbtool.sensors.images import IMAGE_SUFFIXES, image_size, read_color, read_depth
from kbtool.sensors.stereo_calibration import read_stereo_calibration
from kbtool.sensors.stereo_rig import StereoRig

Layout = Literal["rgbd", "stereo", "mono"]
FrameMode = Literal["independent", "sequence"]

#: How frames of each layout relate by default: ``independent`` shots (each frame is
#: searched afresh, with its own seed) or a ``sequence`` (particles carry over).
#: Folder sets and BOP datasets hold shots; a bag is a recording.
LAYOUT_FRAMES: dict[str, FrameMode] = {
    "bag": "sequence",
    "bop": "independent",
    "mono": "independent",
    "rgbd": "independent",
    "stereo": "independent",
}


@dataclass
class Frame:
    """One decoded frame.

    Attributes:
        im_id: the image id.
        bgr: (H, W, 3) uint8 colour image (the left one for stereo), raw.
        camera: the camera of ``bgr`` (raw, with its distortion).
        right_bgr: (H, W, 3) uint8 right image of a stereo pair, raw.
        stereo: the stereo rig, for stereo sets.
        depth: (H, W) float32 depth registered to ``bgr`` [m]; 0 where unknown.
        T_world_cam: (4, 4) camera pose in the world, when the set records it.
        gt: ground-truth poses in this image.
        path: the colour image file.
        stamp: the capture time [s] (ROS header stamp), when the set records it.
        has_color: False for a depth-only frame (``bgr`` is a placeholder).
    """

    im_id: int
    bgr: np.ndarray
    camera: PinholeCamera
    right_bgr: np.ndarray | None = None
    stereo: StereoRig | None = None
    depth: np.ndarray | None = None
    T_world_cam: np.ndarray | None = None
    gt: list[GtPose] = field(default_factory=list)
    path: Path | None = None
    stamp: float | None = None
    has_color: bool = True


@dataclass(frozen=True)
class FrameError:
    """A frame that could not be read: its id, the file and the error."""

    im_id: int
    path: Path
    error: KbError


@dataclass(frozen=True)
class _Entry:
    im_id: int
    color: Path
    right: Path | None = None
    depth: Path | None = None


def _images(folder: Path) -> list[Path]:
    # every entry named like an image is a frame: a folder or FIFO called 000001.png
    # becomes a frame error that says what it is, instead of a silently missing frame
    return sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)


def _numbered(folder: Path) -> dict[int, Path]:
    out = {}
    for p in _images(folder):
        try:
            out[int(p.stem)] = p
        except ValueError:
            continue
    return out


def _calibration(root: Path, name: str, limits: Limits) -> CameraCalibration:
    path = root / name
    if not os.path.lexists(path):  # a folder or FIFO by that name: read_calibration says so
        raise KnowledgeError(
            f"missing calibration '{name}' in image set {root}",
            path=path,
            hint="put the camera's ROS camera_info YAML there (camera_calibration writes it)",
        )
    return read_calibration(path, limits)


@dataclass
class ImageSet:
    """A lazily read image set.

    Attributes:
        root: the set's folder.
        layout: rgbd, stereo or mono.
        entries: the frames, by image id.
        camera: the colour camera when it is the same for every frame.
        stereo: the stereo rig of a stereo set.
        cameras: ``scene_camera.json`` entries, if any.
        gt: ``scene_gt.json`` entries, if any.
        limits: caps applied when decoding.
    """

    root: Path
    layout: Layout
    entries: list[_Entry]
    camera: PinholeCamera | None = None
    stereo: StereoRig | None = None
    cameras: dict[int, CameraInfo] = field(default_factory=dict)
    gt: dict[int, list[GtPose]] | None = None
    limits: Limits = DEFAULT_LIMITS

    def __len__(self) -> int:
        return len(self.entries)

    @property
    def default_frames(self) -> FrameMode:
        """Whether this layout's frames are independent shots or a sequence."""
        return LAYOUT_FRAMES[self.layout]

    @property
    def im_ids(self) -> list[int]:
        """Image ids in order."""
        return [e.im_id for e in self.entries]

    def camera_of(self, im_id: int) -> PinholeCamera:
        """The colour camera of one frame.

        Raises:
            KnowledgeError: its ``cam_K`` puts the principal point far outside
                the image (``principal-point-out-of-range``).
        """
        if self.camera is not None:
            return self.camera
        info = self.cameras[im_id]
        w, h = self._size(im_id)
        where = Where(self.root / "scene_camera.json", f"{im_id}.cam_K")
        check_principal_point(info.K, w, h, where)  # the image size is known only now
        return PinholeCamera(info.K, w, h)

    def _size(self, im_id: int) -> tuple[int, int]:
        entry = next(e for e in self.entries if e.im_id == im_id)
        return image_size(entry.color, self.limits.max_image_pixels)

    def load(self, entry: _Entry) -> Frame:
        """Decode one frame.

        Raises:
            ImageReadError: an image of the frame is missing, truncated or unreadable.
            FileTooLargeError: an image is over the pixel cap.
            InputFileError: an image's size disagrees with the calibration.
        """
        cap = self.limits.max_image_pixels
        camera = self.camera_of(entry.im_id)
        # the size is compared from the header, before any pixel is decoded
        bgr = read_color(entry.color, cap, (camera.width, camera.height))
        frame = Frame(
            entry.im_id,
            bgr,
            camera,
            stereo=self.stereo,
            path=entry.color,
            gt=list((self.gt or {}).get(entry.im_id, [])),
        )
        if entry.right is not None:
            frame.right_bgr = read_color(entry.right, cap, (camera.width, camera.height))
        info = self.cameras.get(entry.im_id)
        if entry.depth is not None:
            raw = read_depth(entry.depth, cap, (camera.width, camera.height))
            scale = info.depth_scale if info is not None and info.depth_scale else 1.0
            frame.depth = raw.astype(np.float32) * np.float32(scale / 1000.0)
        if info is not None and info.T_cam_world is not None:
            frame.T_world_cam = np.linalg.inv(info.T_cam_world)
        return frame

    def __iter__(self) -> Iterator[Frame | FrameError]:
        for entry in self.entries:
            try:
                yield self.load(entry)
            except KbError as e:
                yield FrameError(entry.im_id, e.path or entry.color, e)


def detect_layout(root: Path) -> Layout:
    """Which layout a folder has.

    Raises:
        InputFileError: the folder is none of the known layouts.
    """
    if (root / "rgb").is_dir():
        return "rgbd"
    if (root / "left").is_dir() or (root / "right").is_dir():
        return "stereo"
    if _images(root) or (root / "images").is_dir():
        return "mono"
    raise InputFileError(
        f"'{root}' is not an image set",
        path=root,
        hint="expected rgb/ + depth/ + scene_camera.json, left/ + right/ + left.yaml + right.yaml, "
        "or images plus camera.yaml",
    )


def open_image_set(
    path: Path | str, limits: Limits = DEFAULT_LIMITS, camera_defaults: dict | None = None
) -> ImageSet:
    """Open an image set without decoding any image.

    ``camera_defaults`` fills ``cam_K``/``depth_scale`` missing from ``scene_camera.json``
    (a BOP dataset's ``camera.json``).

    Raises:
        InputFileError: not an image set, or a JSON file is unreadable.
        KnowledgeError: a calibration is missing or invalid, or a BOP file is malformed.
    """
    root = Path(path)
    if not root.is_dir():
        raise InputFileError(f"image set '{root}' is not a folder", path=root)
    layout = detect_layout(root)
    # lexists: a folder, FIFO or dangling link by that name is reported for what it is
    cams = (
        read_scene_camera(root / "scene_camera.json", limits, camera_defaults)
        if os.path.lexists(root / "scene_camera.json")
        else {}
    )
    gt = (
        read_scene_gt(root / "scene_gt.json", limits)
        if os.path.lexists(root / "scene_gt.json")
        else None
    )
    if layout == "rgbd":
        if not cams:
            raise KnowledgeError(
                "RGB-D set has no scene_camera.json",
                path=root / "scene_camera.json",
                hint="BOP scene_camera.json gives cam_K and depth_scale per image",
            )
        colors = _numbered(root / "rgb")
        depths = _numbered(root / "depth") if (root / "depth").is_dir() else {}
        entries = [
            _Entry(i, p, depth=depths.get(i, root / "depth" / f"{i:06d}.png"))
            for i, p in sorted(colors.items())
        ]
        missing = [i for i in colors if i not in cams]
        if missing:
            raise KnowledgeError(
                f"scene_camera.json has no entry for image {missing[0]}",
                path=root / "scene_camera.json",
                key=str(missing[0]),
            )
        return ImageSet(root, layout, entries, None, None, cams, gt, limits)
    if layout == "stereo":
        lefts = _numbered(root / "left")

        def size() -> tuple[int, int]:
            if not lefts:
                raise InputFileError("the stereo set has no left images", path=root / "left")
            return image_size(next(iter(lefts.values())), limits.max_image_pixels)

        rig = read_stereo_calibration(root, size, limits)
        rights = _numbered(root / "right") if (root / "right").is_dir() else {}
        depths = _numbered(root / "depth") if (root / "depth").is_dir() else {}
        entries = [
            _Entry(
                i,
                p,
                right=rights.get(i, root / "right" / p.name),
                depth=depths.get(i) if depths else None,
            )
            for i, p in sorted(lefts.items())
        ]
        camera = PinholeCamera.from_calibration(rig.left)
        return ImageSet(root, layout, entries, camera, rig, cams, gt, limits)
    folder = root / "images" if (root / "images").is_dir() else root
    cal = _calibration(root, "camera.yaml", limits)
    files = _images(folder)
    numbered = _numbered(folder)
    if len(numbered) == len(files):
        entries = [_Entry(i, p) for i, p in sorted(numbered.items())]
    else:
        entries = [_Entry(i, p) for i, p in enumerate(files)]
    return ImageSet(
        root, layout, entries, PinholeCamera.from_calibration(cal), None, cams, gt, limits
    )
