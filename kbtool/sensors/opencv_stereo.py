"""OpenCV stereo calibration pairs: ``intrinsics.yml`` and ``extrinsics.yml``.

OpenCV's ``samples/cpp/stereo_calib.cpp`` writes, through ``cv::FileStorage``:

- ``intrinsics.yml``: ``M1`` and ``M2`` (3x3 camera matrices [px]), ``D1`` and ``D2``
  (distortion, OpenCV order);
- ``extrinsics.yml``: ``R`` (3x3) and ``T`` (3x1) taking left-camera points to the
  right camera, the rectification rotations ``R1``/``R2``, the rectified
  projections ``P1``/``P2`` (3x4, ``P2[0, 3] = -fx * B``) and ``Q`` (4x4).

The files do not hold the image size, so the reader takes it from the images.
``T`` is in the unit the calibration board's square size was given in: kbtool
needs metres (a square size in metres).  Only the pinhole model (``plumb_bob`` /
``rational_polynomial`` by the number of coefficients) is written this way.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from kbtool.errors import InputFileError, KnowledgeError
from kbtool.io.finite import finite_array
from kbtool.sensors.calibration import CameraCalibration
from kbtool.sensors.calibration_checks import (
    Where,
    check_baseline,
    check_calibration_arrays,
    check_rotation,
)
from kbtool.sensors.stereo_rig import StereoRig

INTRINSICS = "intrinsics.yml"
EXTRINSICS = "extrinsics.yml"

_SHAPES = {
    "M1": (3, 3),
    "M2": (3, 3),
    "R": (3, 3),
    "T": (3, 1),
    "R1": (3, 3),
    "R2": (3, 3),
    "P1": (3, 4),
    "P2": (3, 4),
}
_HINT = (
    "OpenCV's stereo_calib writes M1 D1 M2 D2 to intrinsics.yml and R T R1 R2 P1 P2 Q to "
    "extrinsics.yml"
)


def _read(path: Path, keys: tuple[str, ...]) -> dict[str, np.ndarray]:
    import cv2

    if not path.is_file():
        raise InputFileError(f"'{path.name}' does not exist", path=path, hint=_HINT)
    try:
        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    except cv2.error as e:
        raise InputFileError(
            "OpenCV cannot parse this FileStorage file", path=path, hint=_HINT
        ) from e
    out = {}
    try:
        if not fs.isOpened():
            raise InputFileError("OpenCV cannot open this FileStorage file", path=path, hint=_HINT)
        for key in keys:
            node = fs.getNode(key)
            m = None if node.empty() else node.mat()
            if m is None:
                raise KnowledgeError(
                    f"missing matrix '{key}'",
                    path=path,
                    key=key,
                    expected=f"a {'x'.join(map(str, _SHAPES.get(key, ('N',))))} matrix",
                    hint=_HINT,
                )
            a = finite_array(
                m,
                what=f"'{key}'",
                hint="calibrate again; " + _HINT,
                error=KnowledgeError,
                path=path,
                key=key,
            )
            shape = _SHAPES.get(key)
            if key == "T":
                a = a.reshape(-1, 1) if a.size == 3 else a
            if shape is not None and a.shape != shape:
                raise KnowledgeError(
                    f"'{key}' is {a.shape[0]}x{a.shape[1]}, expected {shape[0]}x{shape[1]}",
                    path=path,
                    key=key,
                    expected=f"a {shape[0]}x{shape[1]} matrix",
                    hint=_HINT,
                )
            out[key] = a
    finally:
        fs.release()
    return out


def _model(D: np.ndarray) -> str:
    return "rational_polynomial" if D.size > 5 else "plumb_bob"


def read_opencv_stereo(intrinsics: Path, extrinsics: Path, size: tuple[int, int]) -> StereoRig:
    """A stereo rig from ``stereo_calib``'s two files.

    Args:
        intrinsics: ``intrinsics.yml``.
        extrinsics: ``extrinsics.yml``.
        size: (width, height) of the images [px].

    Raises:
        InputFileError: a file is missing or not FileStorage.
        KnowledgeError: a matrix is missing, of the wrong shape or not finite,
            a camera is singular (zero or negative focal length, a rotation that
            is not one), or the rig has no positive baseline; the error's file
            and key name the matrix (``M1`` in ``intrinsics.yml``...).
    """
    intr = _read(intrinsics, ("M1", "D1", "M2", "D2"))
    ext = _read(extrinsics, ("R", "T", "R1", "R2", "P1", "P2"))
    w, h = size
    cams = []
    for n, name in (("1", "left"), ("2", "right")):
        where = {
            "camera_matrix": Where(intrinsics, f"M{n}"),
            "distortion_coefficients": Where(intrinsics, f"D{n}"),
            "rectification_matrix": Where(extrinsics, f"R{n}"),
            "projection_matrix": Where(extrinsics, f"P{n}"),
        }
        K, D, R, P = check_calibration_arrays(
            w, h, intr[f"M{n}"], intr[f"D{n}"].ravel(), ext[f"R{n}"], ext[f"P{n}"], where=where
        )
        cams.append(CameraCalibration(name, w, h, K, D, R, P, _model(D)))
    left, right = cams
    check_rotation(ext["R"], path=extrinsics, key="R")
    with np.errstate(over="ignore"):
        baseline = float(np.linalg.norm(ext["T"]))
    check_baseline(baseline, Where(extrinsics, "T"))
    try:
        rig = StereoRig(left, right)
    except KnowledgeError as e:
        raise KnowledgeError(
            e.problem, path=extrinsics, key="P2", code=e.code, expected=e.expected, hint=e.hint
        ) from e
    if abs(rig.baseline - baseline) > 0.01 * baseline:
        raise KnowledgeError(
            f"P2 gives a baseline of {rig.baseline:.4f} but |T| is {baseline:.4f}",
            path=extrinsics,
            key="P2",
            hint="P1/P2 must come from cv2.stereoRectify with this R and T",
        )
    return rig


def write_opencv_stereo(rig: StereoRig, folder: Path) -> tuple[Path, Path]:
    """Write a rig as ``stereo_calib`` does (``R``/``T`` recovered from the rectification).

    Returns:
        The intrinsics and extrinsics files.
    """
    import cv2

    R, T = rig_extrinsics(rig)
    paths = (folder / INTRINSICS, folder / EXTRINSICS)
    fs = cv2.FileStorage(str(paths[0]), cv2.FILE_STORAGE_WRITE)
    for k, v in (("M1", rig.left.K), ("D1", rig.left.D), ("M2", rig.right.K), ("D2", rig.right.D)):
        fs.write(k, np.asarray(v, dtype=np.float64).reshape(1, -1) if k[0] == "D" else v)
    fs.release()
    Q = np.eye(4)
    fs = cv2.FileStorage(str(paths[1]), cv2.FILE_STORAGE_WRITE)
    for k, v in (
        ("R", R),
        ("T", T.reshape(3, 1)),
        ("R1", rig.left.R),
        ("R2", rig.right.R),
        ("P1", rig.left.P),
        ("P2", rig.right.P),
        ("Q", Q),
    ):
        fs.write(k, np.asarray(v, dtype=np.float64))
    fs.release()
    return paths


def rig_extrinsics(rig: StereoRig) -> tuple[np.ndarray, np.ndarray]:
    """``R`` (3, 3) and ``T`` (3,) [m] taking left-camera points to the right camera.

    Rectified frames differ by the baseline only: ``R2 x_r = R1 x_l - (B, 0, 0)``.
    """
    R = rig.right.R.T @ rig.left.R
    T = rig.right.R.T @ (
        rig.right.P[:, 3] / rig.right.P[0, 0] - rig.left.P[:, 3] / rig.left.P[0, 0]
    )
    return R, T
