"""Kalibr's ``camchain.yaml``: the cameras of a multi-camera calibration.

Each ``camN`` entry has ``camera_model`` (kbtool reads ``pinhole``),
``intrinsics`` ``[fu, fv, pu, pv]`` [px], ``distortion_model`` (``radtan`` is
OpenCV's ``plumb_bob`` with k1 k2 p1 p2; ``equidistant`` is OpenCV's fisheye
k1..k4), ``distortion_coeffs``, ``resolution`` ``[width, height]`` and, from
``cam1`` on, ``T_cn_cnm1``: the 4x4 transform taking points of the previous
camera to this one [m].  kbtool uses ``cam0`` and ``cam1`` as the left and right
cameras of a stereo rig, rectified with ``cv2.stereoRectify`` (or its fisheye
form).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from kbtool.errors import KnowledgeError
from kbtool.io.finite import finite_array
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.io.yaml_source import read_yaml
from kbtool.sensors.calibration import CameraCalibration
from kbtool.sensors.calibration_checks import Where, check_baseline, check_calibration_arrays
from kbtool.sensors.opencv_stereo import rig_extrinsics
from kbtool.sensors.stereo_rig import StereoRig

_MODELS = {"radtan": "plumb_bob", "equidistant": "equidistant"}
_HINT = (
    "Kalibr's camchain.yaml has cam0 and cam1, each with camera_model: pinhole, intrinsics "
    "[fu, fv, pu, pv], distortion_model (radtan or equidistant), distortion_coeffs and "
    "resolution; cam1 has T_cn_cnm1"
)


def _numbers(
    path: Path, doc: Any, cam: str, key: str, n: int | None, shape: tuple[int, ...] | None = None
) -> np.ndarray:
    entry = doc.data[cam]
    where = f"{cam}.{key}"
    if key not in entry:
        raise KnowledgeError(
            f"missing '{key}'", path=path, key=where, expected=f"{n or shape} numbers", hint=_HINT
        )
    return finite_array(
        entry[key],
        what=f"'{key}'",
        shape=shape,
        size=n,
        hint=_HINT,
        error=KnowledgeError,
        path=path,
        line=doc.mark((cam, key)).line,
        key=where,
    )


def _camera(path: Path, doc: Any, cam: str) -> tuple[np.ndarray, np.ndarray, str, tuple[int, int]]:
    if not isinstance(doc.data.get(cam), dict):
        raise KnowledgeError(f"missing '{cam}'", path=path, key=cam, hint=_HINT)
    entry = doc.data[cam]
    model = entry.get("camera_model", "pinhole")
    if model != "pinhole":
        raise KnowledgeError(
            f"camera model '{model}' is not supported",
            path=path,
            line=doc.mark((cam, "camera_model")).line,
            key=f"{cam}.camera_model",
            hint="kbtool reads pinhole cameras (with radtan or equidistant distortion)",
        )
    dist = entry.get("distortion_model", "radtan")
    if dist not in _MODELS:
        raise KnowledgeError(
            f"distortion model '{dist}' is not supported",
            path=path,
            line=doc.mark((cam, "distortion_model")).line,
            key=f"{cam}.distortion_model",
            hint="use radtan or equidistant",
        )
    fu, fv, pu, pv = _numbers(path, doc, cam, "intrinsics", 4)
    D = _numbers(path, doc, cam, "distortion_coeffs", 4)
    res = _numbers(path, doc, cam, "resolution", 2)
    if np.any(res != np.round(res)) or np.any(np.abs(res) > 1e9):
        raise KnowledgeError(
            f"'resolution' must be two whole numbers, not {res.tolist()}",
            path=path,
            line=doc.mark((cam, "resolution")).line,
            key=f"{cam}.resolution",
            expected="[width, height] in pixels",
            hint=_HINT,
        )
    w, h = (int(v) for v in res)
    K = np.array([[fu, 0.0, pu], [0.0, fv, pv], [0.0, 0.0, 1.0]])

    def at(key: str) -> Where:
        return Where(path, f"{cam}.{key}", doc.mark((cam, key)).line)

    where = {
        "image_width": at("resolution"),
        "image_height": at("resolution"),
        "camera_matrix": at("intrinsics"),
        "distortion_coefficients": at("distortion_coeffs"),
    }
    # before cv2.stereoRectify, which would divide by a zero focal length
    check_calibration_arrays(
        w, h, K, D, np.eye(3), np.hstack([K, np.zeros((3, 1))]), path=path, where=where
    )
    return K, D, _MODELS[dist], (w, h)


def read_camchain(path: Path, limits: Limits = DEFAULT_LIMITS) -> StereoRig:
    """The stereo rig of ``cam0`` and ``cam1`` in a Kalibr camchain.

    Raises:
        InputFileError: missing or not YAML.
        KnowledgeError: a camera or key is missing or malformed (the key names
            it, e.g. ``cam1.T_cn_cnm1``), or the cameras differ in resolution.
    """
    import cv2

    doc = read_yaml(path, limits)
    if not isinstance(doc.data, dict):
        raise KnowledgeError("expected a mapping of cameras", path=path, key="cam0", hint=_HINT)
    K1, D1, m1, size = _camera(path, doc, "cam0")
    K2, D2, m2, size2 = _camera(path, doc, "cam1")
    if size != size2 or m1 != m2:
        raise KnowledgeError(
            "cam0 and cam1 differ in resolution or distortion model",
            path=path,
            key="cam1.resolution",
            hint="kbtool's stereo rig needs two like cameras",
        )
    T = _numbers(path, doc, "cam1", "T_cn_cnm1", None, shape=(4, 4))
    R, t = T[:3, :3], np.ascontiguousarray(T[:3, 3])
    line = doc.mark(("cam1", "T_cn_cnm1")).line
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-4) or np.linalg.det(R) < 0:
        raise KnowledgeError(
            "'T_cn_cnm1' is not a rigid transform",
            path=path,
            line=line,
            key="cam1.T_cn_cnm1",
            expected="a 4x4 transform with an orthonormal rotation (det +1)",
            hint=_HINT,
        )
    with np.errstate(over="ignore"):
        baseline = float(np.linalg.norm(t))
    check_baseline(baseline, Where(path, "cam1.T_cn_cnm1", line))
    u, _, vt = np.linalg.svd(R)  # Kalibr prints ~1e-5: snap to the nearest rotation
    R = u @ vt
    if m1 == "equidistant":
        R1, R2, P1, P2, _ = cv2.fisheye.stereoRectify(
            K1, D1, K2, D2, size, R, t.reshape(3, 1), cv2.fisheye.CALIB_ZERO_DISPARITY, balance=0.0
        )
    else:
        R1, R2, P1, P2, *_ = cv2.stereoRectify(
            K1, D1, K2, D2, size, R, t.reshape(3, 1), flags=cv2.CALIB_ZERO_DISPARITY, alpha=0
        )
    w, h = size
    extr = Where(path, "cam1.T_cn_cnm1", line)
    rect = {"rectification_matrix": extr, "projection_matrix": extr}
    cams = []
    for name, K, D, Rr, Pr, m in (("cam0", K1, D1, R1, P1, m1), ("cam1", K2, D2, R2, P2, m2)):
        K, D, Rr, Pr = check_calibration_arrays(w, h, K, D, Rr, Pr, path=path, where=rect)
        cams.append(CameraCalibration(name, w, h, K, D, Rr, Pr, m))
    try:
        return StereoRig(cams[0], cams[1])
    except KnowledgeError as e:
        raise KnowledgeError(
            e.problem,
            path=path,
            line=line,
            key="cam1.T_cn_cnm1",
            code=e.code,
            expected=e.expected,
            hint=e.hint
            if e.code == "bad-rectification"
            else "cam1 must be to the right of cam0 (t_x < 0 in T_cn_cnm1)",
        ) from e


def camchain_yaml(rig: StereoRig) -> str:
    """A camchain.yaml of a rig (``T_cn_cnm1`` recovered from the rectification)."""
    R, t = rig_extrinsics(rig)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, t
    names = {v: k for k, v in _MODELS.items()}

    def cam(c: CameraCalibration, extra: str) -> str:
        K = c.K
        fu_fv_pu_pv = ", ".join(repr(float(v)) for v in (K[0, 0], K[1, 1], K[0, 2], K[1, 2]))
        return (
            "  camera_model: pinhole\n"
            f"  intrinsics: [{fu_fv_pu_pv}]\n"
            f"  distortion_model: {names[c.distortion_model]}\n"
            f"  distortion_coeffs: [{', '.join(repr(float(v)) for v in c.D[:4])}]\n"
            f"  resolution: [{c.width}, {c.height}]\n" + extra
        )

    rows = "\n".join("  - [" + ", ".join(repr(float(v)) for v in r) + "]" for r in T)
    return (
        "cam0:\n"
        + cam(rig.left, "  rostopic: /cam0/image_raw\n")
        + "cam1:\n"
        + cam(rig.right, f"  T_cn_cnm1:\n{rows}\n  rostopic: /cam1/image_raw\n")
    )
