"""The BOP dataset format: ``scene_camera.json``, ``scene_gt.json`` and pose results.

Ground truth and cameras: BOP writes translations in millimetres and rotations
as row-major 3x3 lists; kbtool converts to metres on reading and back on
writing.  ``scene_gt.json`` entries may carry kbtool's extra key ``instance``
(the environment's instance name); BOP tools ignore it.

Pose estimates: kbtool's result JSON and the BOP results CSV.  BOP CSV rows
are ``scene_id,im_id,obj_id,score,R,t,time`` with ``R`` nine space-separated
numbers (row-major), ``t`` three in millimetres and ``time`` in seconds (-1
when unknown).
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from kbtool.errors import InputFileError, KnowledgeError
from kbtool.geometry.transforms import make_transform
from kbtool.io.atomic_write import write_text_atomic

MM = 1000.0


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
    model_config = ConfigDict(extra="allow")


class _CamEntry(_BopModel):
    cam_K: list[float] = Field(min_length=9, max_length=9)
    depth_scale: float | None = Field(default=None, gt=0)
    cam_R_w2c: list[float] | None = Field(default=None, min_length=9, max_length=9)
    cam_t_w2c: list[float] | None = Field(default=None, min_length=3, max_length=3)


class _GtEntry(_BopModel):
    obj_id: int = Field(ge=0)
    cam_R_m2c: list[float] = Field(min_length=9, max_length=9)
    cam_t_m2c: list[float] = Field(min_length=3, max_length=3)
    instance: str | None = None


def read_json(path: Path) -> Any:
    """Parse a JSON file; syntax errors carry the file's line and column.

    Raises:
        InputFileError: missing or not JSON.
    """
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise InputFileError(f"cannot read '{path.name}': {e.strerror}", path=path) from e
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise InputFileError(
            f"invalid JSON: {e.msg}",
            path=path,
            line=e.lineno,
            column=e.colno,
            hint="the file may be truncated",
        ) from e


def _rotation(values: list[float], path: Path, key: str) -> np.ndarray:
    R = np.asarray(values, dtype=np.float64).reshape(3, 3)
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-4) or np.linalg.det(R) < 0:
        raise KnowledgeError(
            "not a rotation matrix",
            path=path,
            key=key,
            hint="BOP rotations are row-major orthonormal 3x3 lists",
        )
    return R


def _entries(path: Path, model: type[BaseModel], data: Any, many: bool) -> dict[int, Any]:
    if not isinstance(data, dict):
        raise KnowledgeError(
            "expected an object keyed by image id",
            path=path,
            hint="BOP files map im_id strings to entries",
        )
    out: dict[int, Any] = {}
    for key, value in data.items():
        try:
            im_id = int(key)
        except ValueError:
            raise KnowledgeError(
                f"image id '{key}' is not an integer", path=path, key=str(key)
            ) from None
        try:
            if many:
                if not isinstance(value, list):
                    raise KnowledgeError("expected a list of poses", path=path, key=str(key))
                out[im_id] = [model.model_validate(v) for v in value]
            else:
                out[im_id] = model.model_validate(value)
        except ValidationError as e:
            first = e.errors()[0]
            where = ".".join(str(x) for x in first["loc"])
            raise KnowledgeError(
                f"{first['msg']}",
                path=path,
                key=f"{key}.{where}",
                hint="see the BOP format documentation in the README",
            ) from e
    return out


def read_scene_camera(path: Path, defaults: dict[str, Any] | None = None) -> dict[int, CameraInfo]:
    """``scene_camera.json``: image id -> camera.

    Args:
        path: the file.
        defaults: ``cam_K`` / ``depth_scale`` for entries that lack them (a BOP
            dataset's ``camera.json``).

    Raises:
        InputFileError: missing or not JSON.
        KnowledgeError: entries of the wrong form.
    """
    data = read_json(path)
    if defaults and isinstance(data, dict):
        data = {k: defaults | v if isinstance(v, dict) else v for k, v in data.items()}
    out = {}
    for im_id, e in _entries(path, _CamEntry, data, many=False).items():
        T = None
        if e.cam_R_w2c is not None and e.cam_t_w2c is not None:
            R = _rotation(e.cam_R_w2c, path, f"{im_id}.cam_R_w2c")
            T = make_transform(R, np.asarray(e.cam_t_w2c) / MM)
        out[im_id] = CameraInfo(
            np.asarray(e.cam_K, dtype=np.float64).reshape(3, 3), e.depth_scale, T
        )
    return out


def read_scene_gt(path: Path) -> dict[int, list[GtPose]]:
    """``scene_gt.json``: image id -> poses (metres).

    Raises:
        InputFileError: missing or not JSON.
        KnowledgeError: entries of the wrong form.
    """
    out = {}
    for im_id, entries in _entries(path, _GtEntry, read_json(path), many=True).items():
        out[im_id] = [
            GtPose(
                e.obj_id,
                _rotation(e.cam_R_m2c, path, f"{im_id}.cam_R_m2c"),
                np.asarray(e.cam_t_m2c, dtype=np.float64) / MM,
                e.instance,
            )
            for e in entries
        ]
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
    return json.dumps(data, indent=1) + "\n"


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
    return json.dumps(data, indent=1) + "\n"


def write_scene_camera(path: Path, cams: dict[int, CameraInfo]) -> None:
    """Write ``scene_camera.json`` atomically."""
    write_text_atomic(path, scene_camera_json(cams))


def write_scene_gt(path: Path, gt: dict[int, list[GtPose]]) -> None:
    """Write ``scene_gt.json`` atomically."""
    write_text_atomic(path, scene_gt_json(gt))


@dataclass(frozen=True)
class Estimate:
    """One pose estimate.

    Attributes:
        im_id: image id.
        obj_id: BOP object id.
        score: confidence (higher is better).
        R_m2c: (3, 3) rotation, model -> camera.
        t_m2c: (3,) translation [m].
        time: seconds spent on the image (-1 if unknown).
        instance: instance name, if the producer knew it.
        scene_id: BOP scene id.
    """

    im_id: int
    obj_id: int
    score: float
    R_m2c: np.ndarray
    t_m2c: np.ndarray
    time: float = -1.0
    instance: str | None = None
    scene_id: int = 0


def read_bop_csv(path: Path) -> list[Estimate]:
    """Read a BOP results CSV.

    Raises:
        InputFileError: missing, or a row of the wrong form (the error names the line).
    """
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise InputFileError(f"cannot read results: {e.strerror}", path=path) from e
    rows = list(csv.reader(io.StringIO(text)))
    if not rows or [c.strip() for c in rows[0]] != [
        "scene_id",
        "im_id",
        "obj_id",
        "score",
        "R",
        "t",
        "time",
    ]:
        raise InputFileError(
            "not a BOP results CSV",
            path=path,
            line=1,
            hint="the header must be scene_id,im_id,obj_id,score,R,t,time",
        )
    out = []
    for n, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        try:
            scene, im, obj, score, R, t, tm = row
            Rm = np.array([float(x) for x in R.split()]).reshape(3, 3)
            tv = np.array([float(x) for x in t.split()]) / MM
            out.append(
                Estimate(int(im), int(obj), float(score), Rm, tv, float(tm), scene_id=int(scene))
            )
        except (ValueError, TypeError) as e:
            raise InputFileError(
                f"bad results row: {e}", path=path, line=n, hint="R has 9 numbers, t has 3 (mm)"
            ) from e
    return out


def read_kbtool_results(path: Path) -> list[Estimate]:
    """Read kbtool's own result JSON (``kbtool recognize`` writes it).

    Raises:
        InputFileError: missing, not JSON, or not of the expected form.
    """
    data = read_json(path)
    if not isinstance(data, dict) or "frames" not in data:
        raise InputFileError(
            "not a kbtool results file (no 'frames')",
            path=path,
            hint="give kbtool recognize's results.json or a BOP CSV",
        )
    out = []
    for f in data["frames"]:
        for o in f.get("objects", []):
            if o.get("obj_id") is None or o.get("R_m2c") is None:
                continue
            out.append(
                Estimate(
                    int(f["im_id"]),
                    int(o["obj_id"]),
                    float(o.get("score", 1.0)),
                    np.asarray(o["R_m2c"], dtype=float).reshape(3, 3),
                    np.asarray(o["t_m2c"], dtype=float),
                    float(f.get("time", -1.0)),
                    o.get("instance"),
                    int(f.get("scene_id", 0)),
                )
            )
    return out


def read_results(path: Path) -> list[Estimate]:
    """Read estimates from a BOP CSV (``.csv``) or kbtool JSON (anything else)."""
    if not path.is_file():
        raise InputFileError(f"results file '{path}' does not exist", path=path)
    return read_bop_csv(path) if path.suffix.lower() == ".csv" else read_kbtool_results(path)


def bop_csv_text(estimates: list[Estimate]) -> str:
    """The BOP results CSV of some estimates."""
    lines = ["scene_id,im_id,obj_id,score,R,t,time"]
    for e in estimates:
        R = " ".join(repr(float(x)) for x in e.R_m2c.ravel())
        t = " ".join(repr(float(x)) for x in e.t_m2c * MM)
        lines.append(f"{e.scene_id},{e.im_id},{e.obj_id},{e.score!r},{R},{t},{e.time!r}")
    return "\n".join(lines) + "\n"


def write_bop_csv(path: Path, estimates: list[Estimate]) -> None:
    """Write a BOP results CSV atomically."""
    write_text_atomic(path, bop_csv_text(estimates))
