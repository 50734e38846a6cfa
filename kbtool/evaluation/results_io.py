"""Pose estimates on disk: kbtool's result JSON and the BOP results CSV.

BOP CSV rows are ``scene_id,im_id,obj_id,score,R,t,time`` with ``R`` nine
space-separated numbers (row-major), ``t`` three in millimetres and ``time``
in seconds (-1 when unknown).
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kbtool.atomic_write import write_text_atomic
from kbtool.errors import InputFileError
from kbtool.vision.bop_format import MM, read_json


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
