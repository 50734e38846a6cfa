"""Which stereo calibration a set folder holds, and reading it: a table of formats.

=====================================  ====================================
files in the set folder                format
=====================================  ====================================
``left.yaml`` + ``right.yaml``         ROS ``camera_calibration`` YAML, or CameraInfo
                                       message dumps (``K``/``k``...), or OpenCV
                                       single-camera FileStorage
``intrinsics.yml`` + ``extrinsics.yml``  OpenCV ``stereo_calib`` pair
``camchain.yaml``                      Kalibr camchain (``cam0``, ``cam1``)
=====================================  ====================================

The first row whose files exist is used; adding a format is one row.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from kbtool.errors import KnowledgeError
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.sensors.calibration_files import read_camera_calibration as read_calibration
from kbtool.sensors.kalibr import read_camchain
from kbtool.sensors.opencv_stereo import EXTRINSICS, INTRINSICS, read_opencv_stereo
from kbtool.sensors.stereo_rig import StereoRig

#: Reads a rig: (folder, image size (w, h) or None, limits) -> rig.
Reader = Callable[[Path, Callable[[], tuple[int, int]], Limits], StereoRig]


def _ros(root: Path, size: Callable[[], tuple[int, int]], limits: Limits) -> StereoRig:

    left = read_calibration(root / "left.yaml", limits)
    right = read_calibration(root / "right.yaml", limits)
    try:
        return StereoRig(left, right)
    except KnowledgeError as e:  # the pair is wrong: say so at the right camera's file
        raise KnowledgeError(
            e.problem,
            path=root / "right.yaml",
            key=e.key,
            code=e.code,
            expected=e.expected,
            hint=e.hint,
        ) from e


def _opencv(root: Path, size: Callable[[], tuple[int, int]], limits: Limits) -> StereoRig:

    return read_opencv_stereo(root / INTRINSICS, root / EXTRINSICS, size())


def _kalibr(root: Path, size: Callable[[], tuple[int, int]], limits: Limits) -> StereoRig:

    return read_camchain(root / "camchain.yaml", limits)


@dataclass(frozen=True)
class StereoFormat:
    """One way a set can carry its stereo calibration."""

    name: str
    files: tuple[str, ...]
    read: Reader


#: Formats in the order they are tried.
FORMATS = (
    StereoFormat("ros", ("left.yaml", "right.yaml"), _ros),
    StereoFormat("opencv-stereo", ("intrinsics.yml", "extrinsics.yml"), _opencv),
    StereoFormat("kalibr", ("camchain.yaml",), _kalibr),
)


def read_stereo_calibration(
    root: Path, size: Callable[[], tuple[int, int]], limits: Limits = DEFAULT_LIMITS
) -> StereoRig:
    """The stereo rig of a set folder, in whichever format it is written.

    Args:
        root: the set folder.
        size: gives the image (width, height) [px] for formats that do not hold it.
        limits: size caps.

    Raises:
        KnowledgeError: no known calibration files, or they are invalid.
    """
    for fmt in FORMATS:
        if all((root / f).is_file() for f in fmt.files):
            return fmt.read(root, size, limits)
    partial = next((f for fmt in FORMATS for f in fmt.files if (root / f).is_file()), None)
    missing = (
        next(f for fmt in FORMATS if partial in fmt.files for f in fmt.files if f != partial)
        if partial
        else "left.yaml"
    )
    raise KnowledgeError(
        f"missing calibration '{missing}' in image set {root}",
        path=root / missing,
        hint="give left.yaml + right.yaml (ROS camera_info), intrinsics.yml + extrinsics.yml "
        "(OpenCV stereo_calib) or camchain.yaml (Kalibr)",
    )
