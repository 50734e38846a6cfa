"""Reading a camera calibration from OpenCV FileStorage YAML text, defensively.

``cv2.FileStorage`` has sharp edges on hostile input: deep nesting raises a
``SystemError``, a matrix header of 100000 x 100000 makes it allocate 80 GB,
a text where a number belongs reads as 1.8e308, and garbage opens as an
empty storage.  This module nests-checks the text first, reads every node
with its type checked, refuses matrices over 16 x 16 *before* asking OpenCV
to build them, and turns every OpenCV exception into a located
:class:`~kbtool.errors.KnowledgeError`.  It does not check that the camera
is usable; :mod:`kbtool.sensors.calibration_checks` does.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from kbtool.errors import InputFileError, KnowledgeError

#: Flow brackets and block indentation levels allowed in a FileStorage text.
MAX_DEPTH = 16
#: Rows or columns of a matrix node.
MAX_MATRIX_SIDE = 16

_INDENT = re.compile(r"^( *)\S", re.MULTILINE)


def _check_nesting(text: str, path: Path) -> None:
    depth = deepest = 0
    line = 1
    for ch in text:
        if ch in "[{":
            depth += 1
            if depth > deepest:
                deepest = depth
                if deepest > MAX_DEPTH:
                    break
        elif ch in "]}":
            depth -= 1
        elif ch == "\n":
            line += 1
    indents = sorted({len(m.group(1)) for m in _INDENT.finditer(text)})
    if deepest > MAX_DEPTH or len(indents) > MAX_DEPTH:
        raise InputFileError(
            f"OpenCV FileStorage nested deeper than {MAX_DEPTH} levels",
            path=path,
            line=line if deepest > MAX_DEPTH else None,
            code="too-deep",
            hint="a calibration file is a flat list of matrices and numbers",
        )


def _error(problem: str, path: Path, key: str, code: str, hint: str = "") -> KnowledgeError:
    return KnowledgeError(problem, path=path, key=key, code=code, hint=hint)


def _mat(fs: Any, key: str, path: Path) -> np.ndarray | None:
    node = fs.getNode(key)
    if node.empty() or node.isNone():
        return None
    if node.isMap():
        sides = []
        for side in ("rows", "cols"):
            s = node.getNode(side)
            if not s.isInt() or not 1 <= int(s.real()) <= MAX_MATRIX_SIDE:
                raise _error(
                    f"{key}.{side} must be an integer in 1..{MAX_MATRIX_SIDE}",
                    path,
                    f"{key}.{side}",
                    "bad-shape",
                    "write the matrix with cv2.FileStorage",
                )
            sides.append(int(s.real()))
        m = node.mat()
    elif node.isSeq():
        if node.size() > MAX_MATRIX_SIDE**2:
            raise _error(f"{key} has {node.size()} values", path, key, "bad-shape")
        values = []
        for i in range(node.size()):
            item = node.at(i)
            if not (item.isInt() or item.isReal()):
                raise _error(f"{key}[{i}] is not a number", path, f"{key}[{i}]", "not-a-number")
            values.append(item.real())
        m = np.asarray(values, dtype=np.float64)
    else:
        raise _error(
            f"{key} is not a matrix",
            path,
            key,
            "not-a-matrix",
            "write it with cv2.FileStorage (!!opencv-matrix)",
        )
    if m is None:
        raise _error(f"{key} cannot be read as a matrix", path, key, "not-a-matrix")
    return np.asarray(m, dtype=np.float64)


def _int(fs: Any, key: str, path: Path) -> int:
    node = fs.getNode(key)
    if node.empty():
        raise _error(
            f"missing {key}",
            path,
            key,
            "missing-key",
            "OpenCV calibration needs camera_matrix, image_width and image_height",
        )
    if not node.isInt():
        raise _error(f"{key} must be an integer", path, key, "not-a-number")
    return int(node.real())


def _string(fs: Any, key: str, default: str) -> str:
    node = fs.getNode(key)
    return node.string() if node.isString() else default


Calibration = tuple[
    str, int, int, np.ndarray, np.ndarray | None, np.ndarray | None, np.ndarray | None, str
]


def read_opencv_calibration(text: str, path: Path) -> Calibration:
    """The parts of a calibration in OpenCV FileStorage YAML text.

    Args:
        text: the file's text (already size-capped and decoded).
        path: the file, for errors.

    Returns:
        ``(name, width, height, K, D, R, P, distortion_model)``; ``D``, ``R``
        and ``P`` are ``None`` when absent.  Nothing is checked for being a
        usable camera.

    Raises:
        InputFileError: nested too deeply (``too-deep``) or not FileStorage
            (``opencv-syntax``).
        KnowledgeError: a key missing or of the wrong type or size.
    """
    import cv2

    _check_nesting(text, path)
    try:
        fs = cv2.FileStorage(text, cv2.FILE_STORAGE_READ | cv2.FILE_STORAGE_MEMORY)
    except (cv2.error, SystemError) as e:
        raise InputFileError(
            f"OpenCV cannot parse this FileStorage file: {str(e).strip().splitlines()[-1][:200]}",
            path=path,
            code="opencv-syntax",
            hint="write it with cv2.FileStorage, or use the ROS camera_info YAML form",
        ) from e
    try:
        if not fs.isOpened():
            raise InputFileError(
                "OpenCV cannot open this FileStorage file", path=path, code="opencv-syntax"
            )
        K = _mat(fs, "camera_matrix", path)
        if K is None:
            K = _mat(fs, "K", path)
        if K is None:
            raise _error(
                "missing camera_matrix",
                path,
                "camera_matrix",
                "missing-key",
                "OpenCV calibration needs camera_matrix (3x3), image_width and "
                "image_height; write them with cv2.FileStorage",
            )
        width, height = _int(fs, "image_width", path), _int(fs, "image_height", path)
        D = _mat(fs, "distortion_coefficients", path)
        if D is None:
            D = _mat(fs, "D", path)
        R = _mat(fs, "rectification_matrix", path)
        P = _mat(fs, "projection_matrix", path)
        name = _string(fs, "camera_name", "")
        model = _string(fs, "distortion_model", "plumb_bob")
    except cv2.error as e:
        raise InputFileError(
            f"OpenCV cannot read this FileStorage file: {str(e).strip().splitlines()[-1][:200]}",
            path=path,
            code="opencv-syntax",
        ) from e
    finally:
        fs.release()
    if model not in ("plumb_bob", "rational_polynomial", "equidistant"):
        raise _error(
            f"unknown distortion_model '{model[:40]}'",
            path,
            "distortion_model",
            "bad-distortion",
            "plumb_bob, rational_polynomial or equidistant",
        )
    return name, width, height, K, D, R, P, model


__all__ = ["MAX_DEPTH", "MAX_MATRIX_SIDE", "read_opencv_calibration"]
