"""Camera calibration files: ROS camera_info YAML and OpenCV FileStorage YAML.

ROS's ``camera_calibration`` writes one YAML per camera with ``image_width``,
``image_height``, ``camera_name``, ``camera_matrix``, ``distortion_model``,
``distortion_coefficients``, ``rectification_matrix`` and ``projection_matrix``
(matrices as ``{rows, cols, data}``).  For a stereo pair the right camera's
projection matrix carries the baseline: ``P[0, 3] = -fx * B``.

OpenCV's FileStorage writes ``%YAML:1.0`` with ``!!opencv-matrix`` tags, which
PyYAML cannot read; such files are detected and read through ``cv2.FileStorage``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, ValidationError, model_validator

from kbtool.io.atomic_write import write_text_atomic
from kbtool.io.bounded_read import decode_utf8, read_bytes_bounded
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.io.strict_model import Finite, StrictModel
from kbtool.io.yaml_source import located_error, read_yaml
from kbtool.sensors.calibration_checks import check_calibration_arrays
from kbtool.sensors.opencv_storage import read_opencv_calibration


class MatrixYaml(StrictModel):
    """A matrix as ROS writes it: ``{rows, cols, data}`` with data row-major."""

    rows: int = Field(ge=1, le=16)
    cols: int = Field(ge=1, le=16)
    data: list[Finite]

    @model_validator(mode="after")
    def _size(self) -> MatrixYaml:
        if len(self.data) != self.rows * self.cols:
            raise ValueError(
                f"data has {len(self.data)} values, but rows x cols = {self.rows * self.cols}"
            )
        return self

    def array(self) -> np.ndarray:
        """(rows, cols) float64."""
        return np.asarray(self.data, dtype=np.float64).reshape(self.rows, self.cols)


class CameraInfoFile(StrictModel):
    """The ROS camera_info calibration YAML, key for key."""

    image_width: int = Field(ge=1, le=100_000)
    image_height: int = Field(ge=1, le=100_000)
    camera_name: str = ""
    camera_matrix: MatrixYaml
    distortion_model: Literal["plumb_bob", "rational_polynomial", "equidistant"] = "plumb_bob"
    distortion_coefficients: MatrixYaml
    rectification_matrix: MatrixYaml
    projection_matrix: MatrixYaml

    @model_validator(mode="after")
    def _shapes(self) -> CameraInfoFile:
        for name, shape in (
            ("camera_matrix", (3, 3)),
            ("rectification_matrix", (3, 3)),
            ("projection_matrix", (3, 4)),
        ):
            m = getattr(self, name)
            if (m.rows, m.cols) != shape:
                raise ValueError(f"{name} must be {shape[0]}x{shape[1]}, got {m.rows}x{m.cols}")
        if self.distortion_coefficients.rows != 1:
            raise ValueError("distortion_coefficients must have rows: 1")
        return self


@dataclass(frozen=True)
class CameraCalibration:
    """A pinhole camera with distortion, as calibrated.

    Attributes:
        name: camera name.
        width: image width [px].
        height: image height [px].
        K: (3, 3) intrinsic matrix [px].
        D: (N,) distortion coefficients (OpenCV order).
        R: (3, 3) rectification rotation.
        P: (3, 4) projection matrix of the rectified camera [px].
        distortion_model: ``plumb_bob``, ``rational_polynomial`` or ``equidistant``.
    """

    name: str
    width: int
    height: int
    K: np.ndarray
    D: np.ndarray
    R: np.ndarray
    P: np.ndarray
    distortion_model: str = "plumb_bob"

    @property
    def baseline(self) -> float:
        """Stereo baseline [m] from ``P[0, 3] = -fx * B`` (0 for a left or mono camera)."""
        return float(-self.P[0, 3] / self.P[0, 0])

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, CameraCalibration):
            return NotImplemented
        return (self.name, self.width, self.height, self.distortion_model) == (
            other.name,
            other.width,
            other.height,
            other.distortion_model,
        ) and all(np.array_equal(getattr(self, k), getattr(other, k)) for k in "KDRP")

    def __hash__(self) -> int:
        return hash((self.name, self.width, self.height))


def is_opencv_storage(path: Path, head: bytes | None = None) -> bool:
    """Whether a file is OpenCV FileStorage YAML (``%YAML:1.0`` or ``!!opencv-matrix`` early on).

    Args:
        path: the file.
        head: its first bytes, if already read (at least 4096 of them).
    """
    if head is None:
        with path.open("rb") as fh:
            head = fh.read(4096)
    return head.lstrip().startswith(b"%YAML:1") or b"opencv-matrix" in head[:4096]


def read_calibration(path: Path, limits: Limits = DEFAULT_LIMITS) -> CameraCalibration:
    """Read a camera calibration in ROS camera_info or OpenCV FileStorage form.

    The file is checked (a regular file, at most ``limits.max_calibration_bytes``)
    before anything is parsed, and the result is checked to be a usable
    pinhole camera (:func:`kbtool.sensors.calibration_checks.check_calibration_arrays`).

    Raises:
        InputFileError: missing, a folder/FIFO/device, unreadable, too large, not YAML.
        KnowledgeError: keys missing, matrices of the wrong size, non-finite
            numbers or a singular camera; the error's line, column, key and
            code point at the fault, ``diagnostics`` lists all.
    """
    data = read_bytes_bounded(path, limits.max_calibration_bytes, what="calibration file")
    if is_opencv_storage(path, data[:4096]):
        return _read_opencv(path, decode_utf8(data, path, "calibration file"))
    doc = read_yaml(path, limits)
    try:
        info = CameraInfoFile.model_validate(doc.data)
    except ValidationError as e:
        raise located_error(
            doc,
            e,
            "a ROS camera_info YAML has image_width, image_height, camera_name, "
            "camera_matrix, distortion_model, distortion_coefficients, rectification_matrix "
            "and projection_matrix",
        ) from e
    K, D, R, P = check_calibration_arrays(
        info.image_width,
        info.image_height,
        info.camera_matrix.array(),
        info.distortion_coefficients.array().ravel(),
        info.rectification_matrix.array(),
        info.projection_matrix.array(),
        path=path,
    )
    return CameraCalibration(
        info.camera_name, info.image_width, info.image_height, K, D, R, P, info.distortion_model
    )


def _read_opencv(path: Path, text: str) -> CameraCalibration:
    name, width, height, K, D, R, P, model = read_opencv_calibration(text, path)
    D = np.zeros(5) if D is None else D.ravel()
    R = np.eye(3) if R is None else R
    P = np.hstack([K, np.zeros((3, 1))]) if P is None else P
    K, D, R, P = check_calibration_arrays(width, height, K, D, R, P, path=path)
    return CameraCalibration(name, width, height, K, D, R, P, model)


def _fmt(values: np.ndarray) -> str:
    return "[" + ", ".join(repr(float(v)) for v in np.asarray(values).ravel()) + "]"


def calibration_yaml(cal: CameraCalibration) -> str:
    """The ROS camera_info YAML text of a calibration (floats written exactly)."""

    def block(name: str, m: np.ndarray) -> str:
        m = np.atleast_2d(m)
        return f"{name}:\n  rows: {m.shape[0]}\n  cols: {m.shape[1]}\n  data: {_fmt(m)}\n"

    return (
        f"image_width: {cal.width}\nimage_height: {cal.height}\n"
        f"camera_name: {cal.name}\n"
        + block("camera_matrix", cal.K)
        + f"distortion_model: {cal.distortion_model}\n"
        + block("distortion_coefficients", cal.D.reshape(1, -1))
        + block("rectification_matrix", cal.R)
        + block("projection_matrix", cal.P)
    )


def write_calibration(cal: CameraCalibration, path: Path) -> None:
    """Write a ROS camera_info YAML atomically (temporary file, then rename).

    Raises:
        WriteError: the file cannot be written; nothing is left half-written.
    """
    write_text_atomic(path, calibration_yaml(cal))
