"""Is a calibration a usable pinhole camera?  Checks every reader applies before use.

A calibration read from any format goes through :func:`check_calibration`:
every number finite, image size positive, ``K`` upper-triangular with
positive focal lengths and ``K[2] = [0, 0, 1]``, ``R`` a rotation, ``P``'s
left 3x3 a valid intrinsic matrix, and a sane number of distortion
coefficients.  A singular calibration (zero focal length, all-zero ``K``,
``R`` or ``P``) would otherwise divide by zero deep inside recognition; a
negative focal length would mirror the image silently.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from kbtool.errors import KnowledgeError
from kbtool.io.finite import finite_array

#: Distortion coefficient counts OpenCV knows (0 for none).
DISTORTION_LENGTHS = (0, 4, 5, 8, 12, 14)

#: Largest image side accepted [px].
MAX_SIDE = 100_000


def _fail(problem: str, path: Path | None, key: str, code: str, hint: str) -> KnowledgeError:
    return KnowledgeError(problem, path=path, key=key, code=code, hint=hint)


def check_intrinsics(
    K: np.ndarray, *, path: Path | None = None, key: str = "camera_matrix"
) -> np.ndarray:
    """Check a (3, 3) intrinsic matrix; return it as float64.

    Raises:
        KnowledgeError: not 3x3 finite numbers (``not-finite``, ``bad-shape``),
            a zero or negative focal length (``singular-calibration``,
            ``negative-focal-length``), or a last row other than [0, 0, 1]
            (``bad-intrinsics``).
    """
    K = finite_array(K, what=key, shape=(3, 3), path=path, key=key, error=KnowledgeError)
    fx, fy = K[0, 0], K[1, 1]
    if fx == 0 or fy == 0:
        raise _fail(
            f"{key} has a zero focal length (fx={fx:g}, fy={fy:g}): the camera is singular",
            path,
            key,
            "singular-calibration",
            "the calibration failed or the file is a placeholder; calibrate the camera again",
        )
    if fx < 0 or fy < 0:
        raise _fail(
            f"{key} has a negative focal length (fx={fx:g}, fy={fy:g})",
            path,
            key,
            "negative-focal-length",
            "focal lengths are positive in pixels; a mirrored image is not supported",
        )
    if not np.allclose(K[2], [0.0, 0.0, 1.0]) or K[1, 0] != 0:
        raise _fail(
            f"{key} is not an intrinsic matrix (its last row is {K[2].tolist()})",
            path,
            key,
            "bad-intrinsics",
            "K is [[fx, s, cx], [0, fy, cy], [0, 0, 1]]",
        )
    return K


def check_rotation(
    R: np.ndarray, *, path: Path | None = None, key: str = "rectification_matrix"
) -> np.ndarray:
    """Check a (3, 3) rotation (orthonormal, determinant +1, to 1e-4); return it.

    Raises:
        KnowledgeError: not finite, wrong shape, or not a rotation
            (``singular-calibration`` for an all-zero matrix, else ``not-a-rotation``).
    """
    R = finite_array(R, what=key, shape=(3, 3), path=path, key=key, error=KnowledgeError)
    if not np.any(R):
        raise _fail(
            f"{key} is all zeros",
            path,
            key,
            "singular-calibration",
            "an unrectified camera has the identity here",
        )
    with np.errstate(all="ignore"):  # huge entries overflow: not a rotation either way
        ok = np.allclose(R @ R.T, np.eye(3), atol=1e-4) and np.linalg.det(R) > 0
    if not ok:
        raise _fail(
            f"{key} is not a rotation matrix",
            path,
            key,
            "not-a-rotation",
            "it must be orthonormal with determinant +1",
        )
    return R


def check_calibration_arrays(
    width: int,
    height: int,
    K: np.ndarray,
    D: np.ndarray,
    R: np.ndarray,
    P: np.ndarray,
    *,
    path: Path | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Check all parts of a calibration; return ``(K, D, R, P)`` as float64 arrays.

    Args:
        width: image width [px].
        height: image height [px].
        K: (3, 3) intrinsics [px].
        D: (N,) distortion coefficients.
        R: (3, 3) rectification rotation.
        P: (3, 4) projection matrix [px].
        path: the calibration file, for errors.

    Raises:
        KnowledgeError: the first problem found, with its key and a code.
    """
    for name, v in (("image_width", width), ("image_height", height)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 0 < v <= MAX_SIDE:
            raise _fail(
                f"{name} must be an integer in 1..{MAX_SIDE}, not {v!r}",
                path,
                name,
                "bad-image-size",
                "give the calibrated image's size in pixels",
            )
    K = check_intrinsics(K, path=path)
    D = finite_array(
        D,
        what="distortion_coefficients",
        path=path,
        key="distortion_coefficients",
        error=KnowledgeError,
    ).ravel()
    if D.size not in DISTORTION_LENGTHS:
        raise _fail(
            f"distortion_coefficients has {D.size} values",
            path,
            "distortion_coefficients",
            "bad-distortion",
            f"OpenCV uses {', '.join(map(str, DISTORTION_LENGTHS[1:]))}",
        )
    R = check_rotation(R, path=path)
    P = finite_array(
        P,
        what="projection_matrix",
        shape=(3, 4),
        path=path,
        key="projection_matrix",
        error=KnowledgeError,
    )
    if not np.any(P):
        raise _fail(
            "projection_matrix is all zeros",
            path,
            "projection_matrix",
            "singular-calibration",
            "for a mono camera P is [K | 0]",
        )
    check_intrinsics(P[:, :3], path=path, key="projection_matrix")
    return K, D, R, P


__all__ = ["check_calibration_arrays", "check_intrinsics", "check_rotation"]
