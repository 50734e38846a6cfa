"""The BOP dataset format: ``scene_camera.json``, ``scene_gt.json`` and pose results.

Ground truth and cameras: BOP writes translations in millimetres and rotations
as row-major 3x3 lists; kbtool converts to metres on reading and back on
writing.  ``scene_gt.json`` entries may carry kbtool's extra key ``instance``
(the environment's instance name); BOP tools ignore it.

Pose estimates (kbtool's result JSON and the BOP results CSV) are read and
written by :mod:`kbtool.sensors.bop_results` and re-exported here, so this
module is the one place to import BOP I/O from.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from kbtool.errors import KnowledgeError
from kbtool.geometry.transforms import make_transform, non_rotations
from kbtool.io.atomic_write import write_text_atomic
from kbtool.io.finite import parse_int
from kbtool.io.json_file import dumps_json, read_json
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.sensors.bop_results import (
    MM,
    Estimate,
    bop_csv_text,
    read_bop_csv,
    read_kbtool_results,
    read_results,
    write_bop_csv,
)
from kbtool.sensors.calibration_checks import (
    FOCAL_RANGE,
    MAX_PRINCIPAL,
    MAX_TRANSLATION,
    Where,
    check_depth_scale,
    check_intrinsics,
)


@dataclass(frozen=True)
class GtPose:
    """A ground-truth (or estimated) object pose in one image.

    Attributes:
        obj_id: BOP object id (the object knowledge's ``bop_id``).
        R_m2c: (3, 3) rotation, model -> camera.
        t_m2c: (3,) translation, model -> camera [m].
        instance: the environment's instance name, if known.
    """

    obj_id: int
    R_m2c: np.ndarray
    t_m2c: np.ndarray
    instance: str | None = None

    @property
    def T_m2c(self) -> np.ndarray:
        """(4, 4) model -> camera transform [m]."""
        return make_transform(self.R_m2c, self.t_m2c)


@dataclass(frozen=True)
class CameraInfo:
    """One image's camera in ``scene_camera.json``.

    Attributes:
        K: (3, 3) intrinsics [px].
        depth_scale: multiply the depth image by this to get millimetres.
        T_cam_world: (4, 4) world -> camera [m], when the set records it.
    """

    K: np.ndarray
    depth_scale: float | None = None
    T_cam_world: np.ndarray | None = None


class _BopModel(BaseModel):
    model_config = ConfigDict(extra="allow", allow_inf_nan=False, strict=False)


class _CamEntry(_BopModel):
    cam_K: list[float] = Field(min_length=9, max_length=9)
    depth_scale: float | None = Field(default=None, gt=0)  # bounded in read_scene_camera
    cam_R_w2c: list[float] | None = Field(default=None, min_length=9, max_length=9)
    cam_t_w2c: list[float] | None = Field(default=None, min_length=3, max_length=3)


class _GtEntry(_BopModel):
    obj_id: int = Field(ge=0)
    cam_R_m2c: list[float] = Field(min_length=9, max_length=9)
    cam_t_m2c: list[float] = Field(min_length=3, max_length=3)
    instance: str | None = None


def _validate(model: type[BaseModel], value: Any, path: Path, prefix: str) -> Any:
    try:
        return model.model_validate(value)
    except ValidationError as e:
        first = e.errors()[0]
        where = ".".join(str(x) for x in first["loc"])
        raise KnowledgeError(
            f"{first['msg']}",
            path=path,
            key=f"{prefix}.{where}" if where else prefix,
            code="bad-entry",
            hint="see the BOP format documentation in the README",
        ) from e


def _entries(path: Path, model: type[BaseModel], data: Any, many: bool) -> dict[int, Any]:
    if not isinstance(data, dict):
        raise KnowledgeError(
            "expected an object keyed by image id",
            path=path,
            code="bad-type",
            hint="BOP files map im_id strings to entries",
        )
    out: dict[int, Any] = {}
    for key, value in data.items():
        im_id = parse_int(key, what="image id", path=path, key=key[:40], error=KnowledgeError)
        if not many:
            out[im_id] = _validate(model, value, path, str(key))
            continue
        if not isinstance(value, list):
            raise KnowledgeError(
                "expected a list of poses", path=path, key=str(key), code="bad-type"
            )
        out[im_id] = [_validate(model, v, path, f"{key}[{k}]") for k, v in enumerate(value)]
    return out


def read_scene_camera(
    path: Path, limits: Limits = DEFAULT_LIMITS, defaults: dict[str, Any] | None = None
) -> dict[int, CameraInfo]:
    """``scene_camera.json``: image id -> camera.

    Args:
        path: the file.
        limits: size caps.
        defaults: ``cam_K`` / ``depth_scale`` for entries that lack them (a BOP
            dataset's ``camera.json``).

    Raises:
        InputFileError: missing, not a regular file, too large, not UTF-8, not
            JSON, nested too deeply or with NaN/infinite/endless numbers.
        KnowledgeError: entries of the wrong form, a singular or negative
            ``cam_K``, a camera pose that is not a rotation.
    """
    data = read_json(path, limits, what="scene_camera.json")
    if defaults and isinstance(data, dict):
        data = {k: defaults | v if isinstance(v, dict) else v for k, v in data.items()}
    entries = _entries(path, _CamEntry, data, many=False)
    ids = list(entries)
    for im_id, e in entries.items():
        if (e.cam_R_w2c is None) != (e.cam_t_w2c is None):
            raise KnowledgeError(
                "cam_R_w2c and cam_t_w2c come together",
                path=path,
                key=f"{im_id}.{'cam_t_w2c' if e.cam_t_w2c is None else 'cam_R_w2c'}",
                code="missing-key",
                hint="give both or neither",
            )
    for im_id, e in entries.items():
        if e.depth_scale is not None:
            check_depth_scale(e.depth_scale, Where(path, f"{im_id}.depth_scale"))
    Ks = np.asarray([entries[i].cam_K for i in ids], dtype=np.float64).reshape(-1, 3, 3)
    # screen every K at once; the first bad one is re-checked alone for its exact error
    for k in _bad_intrinsics(Ks)[:1]:
        check_intrinsics(Ks[k], path=path, key=f"{ids[k]}.cam_K")
    posed = [i for i in ids if entries[i].cam_R_w2c is not None]
    Rs = np.asarray([entries[i].cam_R_w2c for i in posed], dtype=np.float64).reshape(-1, 3, 3)
    _check_rotations(Rs, path, [f"{i}.cam_R_w2c" for i in posed])
    ts = np.asarray([entries[i].cam_t_w2c for i in posed], dtype=np.float64).reshape(-1, 3) / MM
    _check_translations(ts, path, [f"{i}.cam_t_w2c" for i in posed])
    R_of = dict(zip(posed, Rs, strict=True))
    out = {}
    for k, im_id in enumerate(ids):
        e = entries[im_id]
        T = None
        if im_id in R_of:
            T = make_transform(R_of[im_id], np.asarray(e.cam_t_w2c) / MM)
        out[im_id] = CameraInfo(Ks[k], e.depth_scale, T)
    return out


def _bad_intrinsics(K: np.ndarray) -> np.ndarray:
    """Indices of (N, 3, 3) intrinsic matrices :func:`check_intrinsics` would refuse."""
    lo, hi = FOCAL_RANGE
    f = K[:, [0, 1], [0, 1]]
    ok = ((f >= lo) & (f <= hi)).all(axis=1) & (K[:, 1, 0] == 0)
    ok &= np.abs(K[:, :2, :]).max(axis=(1, 2)) <= max(hi, MAX_PRINCIPAL)
    ok &= np.isclose(K[:, 2], [0.0, 0.0, 1.0]).all(axis=1)
    return np.flatnonzero(~ok)


def _check_translations(t: np.ndarray, path: Path, keys: list[str]) -> None:
    """Refuse (N, 3) translations [m] longer than ``MAX_TRANSLATION`` (first one located)."""
    with np.errstate(over="ignore"):
        bad = np.flatnonzero(np.abs(t).max(axis=1, initial=0.0) > MAX_TRANSLATION)
    if len(bad):
        raise KnowledgeError(
            f"a translation of {t[int(bad[0])].tolist()} m is out of range",
            path=path,
            key=keys[int(bad[0])],
            code="translation-out-of-range",
            expected=f"|t| <= {MAX_TRANSLATION:g} m ({MAX_TRANSLATION * MM:g} mm per axis)",
            hint="BOP translations are in millimetres",
        )


def _check_rotations(R: np.ndarray, path: Path, keys: list[str]) -> None:
    bad = non_rotations(R)
    if len(bad):
        raise KnowledgeError(
            "not a rotation matrix",
            path=path,
            key=keys[int(bad[0])],
            code="not-a-rotation",
            hint="BOP rotations are row-major orthonormal 3x3 lists",
        )


def read_scene_gt(path: Path, limits: Limits = DEFAULT_LIMITS) -> dict[int, list[GtPose]]:
    """``scene_gt.json``: image id -> poses (metres).

    Raises:
        InputFileError: as :func:`read_scene_camera`.
        KnowledgeError: entries of the wrong form, rotations that are not rotations.
    """
    data = read_json(path, limits, what="scene_gt.json")
    entries = _entries(path, _GtEntry, data, many=True)
    flat = [(im_id, k, e) for im_id, es in entries.items() for k, e in enumerate(es)]
    Rs = np.asarray([e.cam_R_m2c for _, _, e in flat], dtype=np.float64).reshape(-1, 3, 3)
    _check_rotations(Rs, path, [f"{im_id}[{k}].cam_R_m2c" for im_id, k, _ in flat])
    ts = np.asarray([e.cam_t_m2c for _, _, e in flat], dtype=np.float64).reshape(-1, 3) / MM
    _check_translations(ts, path, [f"{im_id}[{k}].cam_t_m2c" for im_id, k, _ in flat])
    out: dict[int, list[GtPose]] = {im_id: [] for im_id in entries}
    for (im_id, _, e), R, t in zip(flat, Rs, ts, strict=True):
        out[im_id].append(GtPose(e.obj_id, R, t, e.instance))
    return out


def _flat(a: np.ndarray) -> list[float]:
    return [float(x) for x in np.asarray(a).ravel()]


def scene_camera_json(cams: dict[int, CameraInfo]) -> str:
    """The ``scene_camera.json`` text."""
    data = {}
    for im_id in sorted(cams):
        c = cams[im_id]
        entry: dict[str, Any] = {"cam_K": _flat(c.K)}
        if c.depth_scale is not None:
            entry["depth_scale"] = float(c.depth_scale)
        if c.T_cam_world is not None:
            entry["cam_R_w2c"] = _flat(c.T_cam_world[:3, :3])
            entry["cam_t_w2c"] = _flat(c.T_cam_world[:3, 3] * MM)
        data[str(im_id)] = entry
    return dumps_json(data, indent=1)


def scene_gt_json(gt: dict[int, list[GtPose]]) -> str:
    """The ``scene_gt.json`` text."""
    data = {}
    for im_id in sorted(gt):
        rows = []
        for g in gt[im_id]:
            row: dict[str, Any] = {
                "cam_R_m2c": _flat(g.R_m2c),
                "cam_t_m2c": _flat(g.t_m2c * MM),
                "obj_id": int(g.obj_id),
            }
            if g.instance is not None:
                row["instance"] = g.instance
            rows.append(row)
        data[str(im_id)] = rows
    return dumps_json(data, indent=1)


def write_scene_camera(path: Path, cams: dict[int, CameraInfo]) -> None:
    """Write ``scene_camera.json`` atomically."""
    write_text_atomic(path, scene_camera_json(cams))


def write_scene_gt(path: Path, gt: dict[int, list[GtPose]]) -> None:
    """Write ``scene_gt.json`` atomically."""
    write_text_atomic(path, scene_gt_json(gt))


__all__ = [
    "MM",
    "CameraInfo",
    "Estimate",
    "GtPose",
    "bop_csv_text",
    "read_bop_csv",
    "read_kbtool_results",
    "read_results",
    "read_scene_camera",
    "read_scene_gt",
    "scene_camera_json",
    "scene_gt_json",
    "write_bop_csv",
    "write_scene_camera",
    "write_scene_gt",
]
