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

from kbtool.errors import InputFileError, KnowledgeError
from kbtool.io.atomic_write import write_text_atomic
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.io.strict_model import Finite, StrictModel
from kbtool.io.yaml_source import located_error, read_yaml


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


def is_opencv_storage(path: Path) -> bool:
    """Whether a file is OpenCV FileStorage YAML (starts with ``%YAML:1.0``)."""
    with path.open("rb") as fh:
        head = fh.read(16)
    return head.lstrip().startswith(b"%YAML:1") or b"opencv-matrix" in path.read_bytes()[:4096]


def read_calibration(path: Path, limits: Limits = DEFAULT_LIMITS) -> CameraCalibration:
    """Read a camera calibration in ROS camera_info or OpenCV FileStorage form.

    Raises:
        InputFileError: missing, unreadable or not YAML.
        KnowledgeError: keys missing or matrices of the wrong size; the error's
            line, column and key point at the fault, ``diagnostics`` lists all.
    """
    if not path.is_file():
        raise InputFileError(
            f"calibration file '{path.name}' does not exist",
            path=path,
            hint="give the camera_info YAML written by camera_calibration",
        )
    if is_opencv_storage(path):
        return _read_opencv(path)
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
    return CameraCalibration(
        name=info.camera_name,
        width=info.image_width,
        height=info.image_height,
        K=info.camera_matrix.array(),
        D=info.distortion_coefficients.array().ravel(),
        R=info.rectification_matrix.array(),
        P=info.projection_matrix.array(),
        distortion_model=info.distortion_model,
    )


def _read_opencv(path: Path) -> CameraCalibration:
    import cv2

    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    try:
        if not fs.isOpened():
            raise InputFileError("OpenCV cannot open this FileStorage file", path=path)

        def mat(key: str) -> np.ndarray | None:
            node = fs.getNode(key)
            if node.empty():
                return None
            m = node.mat()
            return None if m is None else np.asarray(m, dtype=np.float64)

        def number(key: str) -> float | None:
            node = fs.getNode(key)
            return None if node.empty() else float(node.real())

        K = mat("camera_matrix")
        if K is None:
            K = mat("K")
        width, height = number("image_width"), number("image_height")
        if K is None or K.shape != (3, 3) or width is None or height is None:
            raise KnowledgeError(
                "OpenCV calibration needs camera_matrix (3x3), image_width and image_height",
                path=path,
                key="camera_matrix",
                hint="write them with cv2.FileStorage",
            )
        D = mat("distortion_coefficients")
        if D is None:
            D = mat("D")
        R = mat("rectification_matrix")
        P = mat("projection_matrix")
        name_node = fs.getNode("camera_name")
        name = "" if name_node.empty() else name_node.string()
        model_node = fs.getNode("distortion_model")
        model = "plumb_bob" if model_node.empty() else model_node.string()
    finally:
        fs.release()
    D = np.zeros(5) if D is None else D.ravel()
    R = np.eye(3) if R is None else R
    P = np.hstack([K, np.zeros((3, 1))]) if P is None else P
    return CameraCalibration(name, int(width), int(height), K, D, R, P, model)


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
