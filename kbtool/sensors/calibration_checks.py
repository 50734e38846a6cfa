"""Is a calibration a usable pinhole camera?  Checks every reader applies before use.

A calibration read from any format goes through :func:`check_calibration`:
every number finite, image size positive, ``K`` upper-triangular with
positive focal lengths and ``K[2] = [0, 0, 1]``, ``R`` a rotation, ``P``'s
left 3x3 a valid intrinsic matrix, and a sane number of distortion
coefficients; focal lengths within :data:`FOCAL_RANGE`, the principal
point near the image, baselines within :data:`BASELINE_RANGE` and depth
scales within :data:`DEPTH_SCALE_RANGE` (an absurd but finite number, such
as fx = 1e308, would overflow inside recognition).  A singular calibration
(zero focal length, all-zero ``K``, ``R`` or ``P``) would otherwise divide
by zero deep inside recognition; a negative focal length would mirror the
image silently.

Every format's reader calls it (ROS camera_info YAML, OpenCV FileStorage,
CameraInfo message dumps, Kalibr camchains, OpenCV ``stereo_calib`` pairs),
passing :class:`Where` entries so that a refusal names the file, line and key
as that format spells them (``K`` or ``k``, ``cam0.intrinsics``, ``M1``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kbtool.errors import KnowledgeError
from kbtool.io.finite import finite_array

#: Distortion coefficient counts OpenCV knows (0 for none).
DISTORTION_LENGTHS = (0, 4, 5, 8, 12, 14)

#: Largest image side accepted [px].
MAX_SIDE = 100_000

#: Focal lengths accepted [px]: below 1 px an image of a few pixels spans ~180 deg,
#: above 1e6 px a 100,000-px image spans under 6 deg (1e308 would overflow).
FOCAL_RANGE = (1.0, 1e6)

#: Largest |cx|, |cy| or skew accepted where the image size is unknown [px].
MAX_PRINCIPAL = 1e7

#: Stereo baselines accepted, every format alike [m].
BASELINE_RANGE = (1e-6, 1e6)

#: BOP ``depth_scale`` accepted (depth image unit -> millimetres).
DEPTH_SCALE_RANGE = (1e-6, 1e6)

#: Largest translation of a camera pose or a TF transform accepted [m].
MAX_TRANSLATION = 1e6

#: Smallest share of a rectified image that must come from inside the raw image.
MIN_RECTIFIED_COVERAGE = 0.1


#: The parts of a calibration, as ROS camera_info YAML names them.
PARTS = (
    "image_width",
    "image_height",
    "camera_matrix",
    "distortion_coefficients",
    "rectification_matrix",
    "projection_matrix",
)


@dataclass(frozen=True)
class Where:
    """Where one part of a calibration was read.

    Attributes:
        path: the file (None: not from a file).
        key: the key as the file spells it (``K``, ``cam0.intrinsics``, ``M1``).
        line: 1-based line of the key, if known.
    """

    path: Path | None
    key: str
    line: int | None = None


def _fail(
    problem: str, where: Where, code: str, hint: str, expected: str | None = None
) -> KnowledgeError:
    return KnowledgeError(
        problem,
        path=where.path,
        line=where.line,
        key=where.key,
        code=code,
        hint=hint,
        expected=expected,
    )


def check_intrinsics(
    K: np.ndarray,
    *,
    path: Path | None = None,
    key: str = "camera_matrix",
    line: int | None = None,
) -> np.ndarray:
    """Check a (3, 3) intrinsic matrix; return it as float64.

    Raises:
        KnowledgeError: not 3x3 finite numbers (``not-finite``, ``bad-shape``),
            a zero or negative focal length (``singular-calibration``,
            ``negative-focal-length``), or a last row other than [0, 0, 1]
            (``bad-intrinsics``).
    """
    w = Where(path, key, line)
    K = finite_array(K, what=key, shape=(3, 3), path=path, key=key, line=line, error=KnowledgeError)
    fx, fy = K[0, 0], K[1, 1]
    if fx == 0 or fy == 0:
        raise _fail(
            f"{key} has a zero focal length (fx={fx:g}, fy={fy:g}): the camera is singular",
            w,
            "singular-calibration",
            "the calibration failed or the file is a placeholder; calibrate the camera again",
            "fx > 0 and fy > 0 [px]",
        )
    if fx < 0 or fy < 0:
        raise _fail(
            f"{key} has a negative focal length (fx={fx:g}, fy={fy:g})",
            w,
            "negative-focal-length",
            "focal lengths are positive in pixels; a mirrored image is not supported",
            "fx > 0 and fy > 0 [px]",
        )
    lo, hi = FOCAL_RANGE
    if not (lo <= fx <= hi and lo <= fy <= hi):
        raise _fail(
            f"{key} has a focal length out of range (fx={fx:g}, fy={fy:g})",
            w,
            "focal-out-of-range",
            "focal lengths are in pixels; check the unit and the calibration",
            f"{lo:g} <= fx, fy <= {hi:g} [px]",
        )
    if np.abs(K[:2, :3]).max(initial=0.0) > max(hi, MAX_PRINCIPAL):
        raise _fail(
            f"{key} has a principal point or skew out of range "
            f"(cx={K[0, 2]:g}, cy={K[1, 2]:g}, s={K[0, 1]:g})",
            w,
            "principal-point-out-of-range",
            "the principal point is in pixels, near the image centre",
            f"|cx|, |cy|, |s| <= {MAX_PRINCIPAL:g} [px]",
        )
    if not np.allclose(K[2], [0.0, 0.0, 1.0]) or K[1, 0] != 0:
        raise _fail(
            f"{key} is not an intrinsic matrix (its last row is {K[2].tolist()})",
            w,
            "bad-intrinsics",
            "K is [[fx, s, cx], [0, fy, cy], [0, 0, 1]]",
            "[[fx, s, cx], [0, fy, cy], [0, 0, 1]]",
        )
    return K


def check_rotation(
    R: np.ndarray,
    *,
    path: Path | None = None,
    key: str = "rectification_matrix",
    line: int | None = None,
) -> np.ndarray:
    """Check a (3, 3) rotation (orthonormal, determinant +1, to 1e-4); return it.

    Raises:
        KnowledgeError: not finite, wrong shape, or not a rotation
            (``singular-calibration`` for an all-zero matrix, else ``not-a-rotation``).
    """
    w = Where(path, key, line)
    R = finite_array(R, what=key, shape=(3, 3), path=path, key=key, line=line, error=KnowledgeError)
    if not np.any(R):
        raise _fail(
            f"{key} is all zeros",
            w,
            "singular-calibration",
            "an unrectified camera has the identity here",
            "a rotation matrix",
        )
    with np.errstate(all="ignore"):  # huge entries overflow: not a rotation either way
        ok = np.allclose(R @ R.T, np.eye(3), atol=1e-4) and np.linalg.det(R) > 0
    if not ok:
        raise _fail(
            f"{key} is not a rotation matrix",
            w,
            "not-a-rotation",
            "it must be orthonormal with determinant +1",
            "R @ R.T = I and det(R) = +1",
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
    where: Mapping[str, Where] | None = None,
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
        where: part name (one of :data:`PARTS`) -> where the file holds it, for
            formats that spell or place it differently; a part not given is
            reported as ``path`` and its ROS name.

    Raises:
        KnowledgeError: the first problem found, with its file, line, key, code,
            what was expected and a hint.
    """
    loc = {name: Where(path, name) for name in PARTS} | dict(where or {})
    for name, v in (("image_width", width), ("image_height", height)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 0 < v <= MAX_SIDE:
            raise _fail(
                f"{loc[name].key} must be an integer in 1..{MAX_SIDE}, not {v!r}",
                loc[name],
                "bad-image-size",
                "give the calibrated image's size in pixels",
                f"an integer in 1..{MAX_SIDE} [px]",
            )
    k = loc["camera_matrix"]
    K = check_intrinsics(K, path=k.path, key=k.key, line=k.line)
    d = loc["distortion_coefficients"]
    D = finite_array(
        D, what=d.key, path=d.path, key=d.key, line=d.line, error=KnowledgeError
    ).ravel()
    if D.size not in DISTORTION_LENGTHS:
        lengths = ", ".join(map(str, DISTORTION_LENGTHS[1:]))
        raise _fail(
            f"{d.key} has {D.size} values",
            d,
            "bad-distortion",
            f"OpenCV uses {lengths}",
            f"0, {lengths} coefficients",
        )
    r = loc["rectification_matrix"]
    R = check_rotation(R, path=r.path, key=r.key, line=r.line)
    p = loc["projection_matrix"]
    P = finite_array(
        P, what=p.key, shape=(3, 4), path=p.path, key=p.key, line=p.line, error=KnowledgeError
    )
    if not np.any(P):
        raise _fail(
            f"{p.key} is all zeros",
            p,
            "singular-calibration",
            "for a mono camera P is [K | 0]",
            "[[fx', 0, cx', Tx], [0, fy', cy', 0], [0, 0, 1, 0]]",
        )
    check_intrinsics(P[:, :3], path=p.path, key=p.key, line=p.line)
    check_principal_point(K, width, height, k)
    check_principal_point(P[:, :3], width, height, p)
    if np.abs(P[:, 3]).max() > P[0, 0] * BASELINE_RANGE[1]:
        raise _fail(
            f"{p.key} has a translation column of {P[:, 3].tolist()}: no usable baseline",
            p,
            "bad-baseline",
            "P[0, 3] is -fx * baseline, with the baseline in metres",
            f"|P[:, 3]| <= fx * {BASELINE_RANGE[1]:g}",
        )
    return K, D, R, P


def check_principal_point(K: np.ndarray, width: int, height: int, where: Where) -> None:
    """Refuse a principal point more than one image size outside the image.

    Args:
        K: (3, 3) intrinsics (or a projection's left 3x3) [px].
        width: image width [px].
        height: image height [px].
        where: where ``K`` was read.

    Raises:
        KnowledgeError: ``principal-point-out-of-range``.
    """
    cx, cy = float(K[0, 2]), float(K[1, 2])
    if not (-width <= cx <= 2 * width and -height <= cy <= 2 * height):
        raise _fail(
            f"{where.key} puts the principal point at ({cx:g}, {cy:g}) px, far outside the "
            f"{width}x{height} image",
            where,
            "principal-point-out-of-range",
            "cx and cy are in pixels, near the image centre; check the image size and the unit",
            f"-{width} <= cx <= {2 * width}, -{height} <= cy <= {2 * height} [px]",
        )


def check_baseline(baseline: float, where: Where) -> float:
    """Refuse a stereo baseline outside :data:`BASELINE_RANGE`; return it.

    The one baseline policy of every stereo format (ROS camera_info pairs,
    OpenCV ``stereo_calib``, Kalibr, CameraInfo topics).

    Raises:
        KnowledgeError: ``bad-baseline``.
    """
    lo, hi = BASELINE_RANGE
    if not lo <= baseline <= hi:
        raise _fail(
            f"{where.key} gives a baseline of {baseline:g} m: no usable stereo depth",
            where,
            "bad-baseline",
            "the baseline is the distance between the cameras in metres "
            "(calibrate with the board's square size in metres); the right camera's "
            "P[0, 3] is -fx * baseline",
            f"a baseline between {lo:g} and {hi:g} m",
        )
    return baseline


def check_depth_scale(scale: float, where: Where) -> float:
    """Refuse a BOP ``depth_scale`` outside :data:`DEPTH_SCALE_RANGE`; return it.

    Raises:
        KnowledgeError: ``bad-depth-scale``.
    """
    lo, hi = DEPTH_SCALE_RANGE
    if not lo <= scale <= hi:
        raise _fail(
            f"{where.key} is {scale:g}: depth would not be in a usable range",
            where,
            "bad-depth-scale",
            "depth_scale multiplies the depth image to give millimetres (often 1 or 0.1)",
            f"{lo:g} <= depth_scale <= {hi:g}",
        )
    return scale


__all__ = [
    "BASELINE_RANGE",
    "DEPTH_SCALE_RANGE",
    "FOCAL_RANGE",
    "MAX_PRINCIPAL",
    "MAX_TRANSLATION",
    "MIN_RECTIFIED_COVERAGE",
    "PARTS",
    "Where",
    "check_baseline",
    "check_calibration_arrays",
    "check_depth_scale",
    "check_intrinsics",
    "check_principal_point",
    "check_rotation",
]
