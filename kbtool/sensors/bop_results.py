"""Pose estimates on disk: kbtool's result JSON and the BOP results CSV (re-exported by bop).

BOP CSV rows are ``scene_id,im_id,obj_id,score,R,t,time`` with ``R`` nine
space-separated numbers (row-major), ``t`` three in millimetres and ``time``
in seconds (-1 when unknown).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from kbtool.errors import InputFileError, KbError
from kbtool.geometry.transforms import non_rotations
from kbtool.io.atomic_write import write_text_atomic
from kbtool.io.bounded_read import read_text_bounded
from kbtool.io.finite import parse_int, parse_number
from kbtool.io.json_file import read_json
from kbtool.io.limits import DEFAULT_LIMITS, Limits

#: Millimetres per metre: BOP writes translations in millimetres.
MM = 1000.0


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


BOP_HEADER = ["scene_id", "im_id", "obj_id", "score", "R", "t", "time"]


def _row_error(path: Path, line: int, problem: str, code: str, key: str | None = None) -> KbError:
    return InputFileError(
        f"bad results row: {problem}",
        path=path,
        line=line,
        key=key,
        code=code,
        hint="a row is scene_id,im_id,obj_id,score,R,t,time; R has 9 numbers, t has 3 (mm)",
    )


def _numbers(text: str, n: int, path: Path, line: int, key: str) -> np.ndarray:
    parts = text.split()
    if len(parts) != n:
        raise _row_error(path, line, f"{key} has {len(parts)} numbers, not {n}", "bad-shape", key)
    return np.array(
        [parse_number(x, what=key, path=path, line=line, key=key) for x in parts], dtype=np.float64
    )


def _check_rotations(R: np.ndarray, path: Path, lines: list[int] | None, keys: list[str]) -> None:
    """Refuse the first of (N, 3, 3) matrices that is not a rotation (to 1e-3)."""
    bad = non_rotations(R, atol=1e-3)
    if len(bad):
        k = int(bad[0])
        raise InputFileError(
            f"{keys[k]} is not a rotation matrix",
            path=path,
            line=lines[k] if lines is not None else None,
            key=keys[k],
            code="not-a-rotation",
            hint="R is a row-major orthonormal 3x3 matrix with determinant +1",
        )


def _row_values(row: list[str], path: Path, n: int, max_chars: int) -> list[float]:
    """The 17 numbers of a row (ids, score, R, t, time), or the located error of its fault."""
    scene, im, obj, score, R, t, tm = row
    try:
        if max(len(scene), len(im), len(obj)) > max_chars:
            raise ValueError
        ints = [float(int(x)) for x in (scene, im, obj)]
        Rv, tv = R.split(), t.split()
        if len(Rv) != 9 or len(tv) != 3:
            raise ValueError
        vals = [*ints, float(score), *map(float, Rv), *map(float, tv), float(tm)]
        if all(map(math.isfinite, vals)):
            return vals
    except (ValueError, OverflowError):
        pass
    # the slow, field-by-field path names the field and the problem
    where: dict[str, Any] = {"path": path, "line": n, "max_chars": max_chars}
    for name, text in (("scene_id", scene), ("im_id", im), ("obj_id", obj)):
        parse_int(text, what=name, key=name, **where)
    parse_number(score, what="score", key="score", **where)
    _numbers(R, 9, path, n, "R")
    _numbers(t, 3, path, n, "t")
    parse_number(tm, what="time", key="time", **where)
    raise _row_error(path, n, "unreadable numbers", "not-a-number")  # pragma: no cover


def read_bop_csv(path: Path, limits: Limits = DEFAULT_LIMITS) -> list[Estimate]:
    """Read a BOP results CSV.

    Raises:
        InputFileError: missing, not a regular file, not UTF-8, or a row of the
            wrong form: wrong field count, a field over ``limits.max_csv_field``
            characters, a non-finite or endless number, R or t of the wrong
            length, R not a rotation (each error names the line and a code).
        FileTooLargeError: over ``limits.max_csv_bytes`` (nothing is read).
    """
    text = read_text_bounded(path, limits.max_csv_bytes, what="results CSV")
    reader = csv.reader(io.StringIO(text))
    try:
        header = next(reader, [])
    except csv.Error as e:
        raise _row_error(path, reader.line_num, str(e), "csv-syntax") from e
    if [c.strip() for c in header] != BOP_HEADER:
        raise InputFileError(
            "not a BOP results CSV",
            path=path,
            line=1,
            code="bad-header",
            hint="the header must be scene_id,im_id,obj_id,score,R,t,time",
        )
    lines: list[int] = []
    values: list[list[float]] = []
    while True:
        try:
            row = next(reader)
        except StopIteration:
            break
        except csv.Error as e:
            raise _row_error(path, reader.line_num, str(e), "csv-syntax") from e
        n = reader.line_num
        if not row:
            continue
        if len(row) != len(BOP_HEADER):
            raise _row_error(path, n, f"{len(row)} fields, not {len(BOP_HEADER)}", "bad-shape")
        for name, field in zip(BOP_HEADER, row, strict=True):
            if len(field) > limits.max_csv_field:
                raise _row_error(
                    path, n, f"{name} is {len(field)} characters long", "too-long", name
                )
        values.append(_row_values(row, path, n, limits.max_number_chars))
        lines.append(n)
    v = np.asarray(values, dtype=np.float64).reshape(-1, 17)
    Rs = v[:, 4:13].reshape(-1, 3, 3)
    _check_rotations(Rs, path, lines, ["R"] * len(lines))
    ts = v[:, 13:16] / MM
    return [
        Estimate(int(r[1]), int(r[2]), float(r[3]), R, t, float(r[16]), scene_id=int(r[0]))
        for r, R, t in zip(values, Rs, ts, strict=True)
    ]


class _ObjectEntry(BaseModel):
    model_config = ConfigDict(extra="allow", allow_inf_nan=False)

    obj_id: int | None = None
    instance: str | None = None
    score: float = 1.0
    R_m2c: list[float] | None = Field(default=None, min_length=9, max_length=9)
    t_m2c: list[float] | None = Field(default=None, min_length=3, max_length=3)


class _FrameEntry(BaseModel):
    model_config = ConfigDict(extra="allow", allow_inf_nan=False)

    im_id: int
    scene_id: int = 0
    time: float = -1.0
    objects: list[_ObjectEntry] = Field(default_factory=list)


class _ResultsFile(BaseModel):
    model_config = ConfigDict(extra="allow", allow_inf_nan=False)

    frames: list[_FrameEntry]


def read_kbtool_results(path: Path, limits: Limits = DEFAULT_LIMITS) -> list[Estimate]:
    """Read kbtool's own result JSON (``kbtool recognize`` writes it).

    Raises:
        InputFileError: missing, not JSON (located), or not of the expected
            form: the error's key names the field (``frames[2].objects[0].t_m2c``).
    """
    data = read_json(path, limits, what="results JSON")
    if not isinstance(data, dict) or "frames" not in data:
        raise InputFileError(
            "not a kbtool results file (no 'frames')",
            path=path,
            code="missing-key",
            hint="give kbtool recognize's results.json or a BOP CSV",
        )
    try:
        results = _ResultsFile.model_validate(data)
    except ValidationError as e:
        first = e.errors()[0]
        key = "".join(f"[{x}]" if isinstance(x, int) else f".{x}" for x in first["loc"])
        raise InputFileError(
            f"not a kbtool results file: {first['msg']}",
            path=path,
            key=key.lstrip(".") or None,
            code="bad-entry",
            hint="give kbtool recognize's results.json or a BOP CSV",
        ) from e
    found = []
    for i, f in enumerate(results.frames):
        for j, o in enumerate(f.objects):
            if o.obj_id is None or o.R_m2c is None:
                continue
            if o.t_m2c is None:
                raise InputFileError(
                    "an estimate with R_m2c has no t_m2c",
                    path=path,
                    key=f"frames[{i}].objects[{j}].t_m2c",
                    code="missing-key",
                    hint="give t_m2c, three numbers in metres",
                )
            found.append((i, j, f, o, int(o.obj_id)))
    Rs = np.asarray([x[3].R_m2c for x in found], dtype=np.float64).reshape(-1, 3, 3)
    _check_rotations(Rs, path, None, [f"frames[{i}].objects[{j}].R_m2c" for i, j, *_ in found])
    return [
        Estimate(
            f.im_id,
            obj_id,
            o.score,
            R,
            np.asarray(o.t_m2c, dtype=float),
            f.time,
            o.instance,
            f.scene_id,
        )
        for (_, _, f, o, obj_id), R in zip(found, Rs, strict=True)
    ]


def read_results(path: Path | str, limits: Limits = DEFAULT_LIMITS) -> list[Estimate]:
    """Read estimates from a BOP CSV (``.csv``) or kbtool JSON (anything else).

    Raises:
        InputFileError: see :func:`read_bop_csv` and :func:`read_kbtool_results`.
    """
    path = Path(path)
    if path.suffix.lower() == ".csv":
        return read_bop_csv(path, limits)
    return read_kbtool_results(path, limits)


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
