"""BOP ``models/models_info.json``: each object's diameter and symmetries, bounded.

Each entry is ``{"diameter" [mm], "symmetries_discrete": [[16 numbers, t in mm]],
"symmetries_continuous": [{"axis": [3], "offset": [3, mm]}]}``.  The BOP
symmetry set of an object is the product of its discrete symmetries (the
identity added) and its continuous ones, each discretised into
``ceil(pi / MAX_SYM_DISC_STEP)`` rotations; MSSD and MSPD compare every model
point under every member of that set, so the set's size is capped here, at
reading, with an error naming the file and the object (a 15 KB file can
otherwise ask for hundreds of thousands of transforms).  A continuous axis of
zero length, a discrete symmetry that is not a rigid transform and numbers
out of range are refused the same way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from kbtool.errors import KnowledgeError
from kbtool.geometry.transforms import non_rotations
from kbtool.io.json_file import read_json
from kbtool.sensors.bop_results import MM
from kbtool.sensors.calibration_checks import MAX_TRANSLATION

_HINT = "see the BOP format: https://github.com/thodan/bop_toolkit/blob/master/docs/bop_datasets_format.md"

#: Discretisation step of a continuous symmetry, a fraction of the diameter (BOP's value).
MAX_SYM_DISC_STEP = 0.01

#: Rotations each continuous symmetry is discretised into.
CONTINUOUS_STEPS = math.ceil(math.pi / MAX_SYM_DISC_STEP)

#: Largest symmetry set accepted per object: (1 + discrete) x (continuous x steps).
MAX_SYMMETRY_TRANSFORMS = 4096


@dataclass(frozen=True)
class ModelInfo:
    """One object of ``models_info.json``.

    Attributes:
        obj_id: BOP object id.
        diameter: largest distance between two model points [m].
        symmetries_discrete: (N, 4, 4) model-frame symmetries [m] (identity not included).
        symmetries_continuous: (unit axis (3,), offset (3,) [m]) pairs.
    """

    obj_id: int
    diameter: float
    symmetries_discrete: np.ndarray = field(default_factory=lambda: np.zeros((0, 4, 4)))
    symmetries_continuous: tuple[tuple[np.ndarray, np.ndarray], ...] = ()


def symmetry_set_size(n_discrete: int, n_continuous: int) -> int:
    """How many transforms the BOP symmetry set of an object has."""
    return (1 + n_discrete) * max(1, n_continuous * CONTINUOUS_STEPS)


def _fail(path: Path, key: str, problem: str, code: str, expected: str | None = None) -> NoReturn:
    raise KnowledgeError(problem, path=path, key=key, code=code, expected=expected, hint=_HINT)


def _continuous(path: Path, key: str, syms: Any) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    if not isinstance(syms, list):
        raise TypeError("symmetries_continuous is not a list")
    out = []
    for i, s in enumerate(syms):
        where = f"{key}.symmetries_continuous[{i}]"
        if not isinstance(s, dict):
            raise TypeError(f"{where} is not an object")
        axis = np.asarray(s["axis"], dtype=np.float64).reshape(3)
        offset = np.asarray(s["offset"], dtype=np.float64).reshape(3) / MM
        if not (np.all(np.isfinite(axis)) and np.all(np.isfinite(offset))):
            _fail(path, where, "axis or offset is not finite", "not-finite")
        scale = float(np.abs(axis).max())
        if scale < 1e-12:  # also a denormal axis, whose normalisation would overflow
            _fail(
                path,
                f"{where}.axis",
                f"axis {axis.tolist()} has no direction",
                "zero-axis",
                "a non-zero direction, such as [0, 0, 1]",
            )
        if np.abs(offset).max() > MAX_TRANSLATION:
            _fail(
                path,
                f"{where}.offset",
                "offset out of range",
                "translation-out-of-range",
                f"|offset| <= {MAX_TRANSLATION * MM:g} mm",
            )
        unit = axis / scale
        out.append((unit / np.linalg.norm(unit), offset))
    return tuple(out)


def _entry(path: Path, key: str, e: Any) -> ModelInfo:
    where = "obj_id"
    try:
        if not (key.isascii() and key.isdigit()):
            raise ValueError(f"object id '{key[:40]}' is not a number in ASCII digits")
        obj_id = int(key)
        if not isinstance(e, dict):
            raise TypeError("not an object")
        where = "diameter"
        diameter = float(e["diameter"]) / MM
        where = "symmetries_discrete"
        disc = np.asarray(e.get("symmetries_discrete", []), dtype=np.float64).reshape(-1, 4, 4)
        where = "symmetries_continuous"
        cont_raw = e.get("symmetries_continuous", [])
        n_cont = len(cont_raw) if isinstance(cont_raw, list) else 0
        size = symmetry_set_size(len(disc), n_cont)
        if size > MAX_SYMMETRY_TRANSFORMS:
            _fail(
                path,
                f"{key}.symmetries_continuous" if n_cont else f"{key}.symmetries_discrete",
                f"{len(disc)} discrete x {n_cont} continuous symmetries make {size} "
                "symmetry transforms",
                "too-many-symmetries",
                f"at most {MAX_SYMMETRY_TRANSFORMS} transforms: (1 + discrete) x "
                f"(continuous x {CONTINUOUS_STEPS})",
            )
        cont = _continuous(path, key, cont_raw)
    except (KeyError, TypeError, ValueError, OverflowError) as err:
        raise KnowledgeError(
            f"bad entry: {err}", path=path, key=f"{key}.{where}", hint=_HINT
        ) from err
    if not (np.isfinite(diameter) and 0 < diameter <= MAX_TRANSLATION):
        _fail(
            path,
            f"{key}.diameter",
            "diameter is not a positive finite number in range",
            "bad-diameter",
            f"0 < diameter <= {MAX_TRANSLATION * MM:g} mm",
        )
    if not np.all(np.isfinite(disc)):
        _fail(path, f"{key}.symmetries_discrete", "a number is not finite", "not-finite")
    disc[:, :3, 3] /= MM
    bad = non_rotations(disc[:, :3, :3])
    big = np.flatnonzero(np.abs(disc[:, :3, 3]).max(axis=1, initial=0.0) > MAX_TRANSLATION)
    rows_ok = np.allclose(disc[:, 3], [0.0, 0.0, 0.0, 1.0]) if len(disc) else True
    if len(bad) or len(big) or not rows_ok:
        k = int(bad[0]) if len(bad) else int(big[0]) if len(big) else 0
        _fail(
            path,
            f"{key}.symmetries_discrete[{k}]",
            "not a rigid transform in range",
            "not-a-rigid-transform",
            f"a row-major 4x4 [R t; 0 0 0 1], R a rotation, |t| <= {MAX_TRANSLATION * MM:g} mm",
        )
    return ModelInfo(obj_id, diameter, disc, cont)


def read_models_info(path: Path) -> dict[int, ModelInfo]:
    """``models_info.json``: object id -> diameter and symmetries (converted to metres).

    Raises:
        InputFileError: not JSON, or over the JSON caps.
        KnowledgeError: an entry of the wrong form, a zero continuous axis, or a
            symmetry set over :data:`MAX_SYMMETRY_TRANSFORMS`; the key names it
            (``5.symmetries_discrete``, ``5.symmetries_continuous[0].axis``).
    """
    data = read_json(path)
    if not isinstance(data, dict):
        raise KnowledgeError("expected an object keyed by obj_id", path=path, hint=_HINT)
    return {info.obj_id: info for info in (_entry(path, k, e) for k, e in data.items())}


__all__ = [
    "CONTINUOUS_STEPS",
    "MAX_SYMMETRY_TRANSFORMS",
    "MAX_SYM_DISC_STEP",
    "ModelInfo",
    "read_models_info",
    "symmetry_set_size",
]
