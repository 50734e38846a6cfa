"""Unit and sanity checks: sizes, distances and angles that are valid numbers but implausible.

A mesh exported in millimetres, a pose written in millimetres or an angle
written in degrees passes every schema rule; these checks say so, naming the
file, the key and the likely fix (``scale: 0.001``, metres, radians).  They are
warnings (a 4 m counter or a 25 m corridor may be real), except a ``bop_id``
used by two objects, which is an error (BOP results could not tell them apart).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel

from kbtool.io.yaml_source import SourceDoc
from kbtool.knowledge.context import Context
from kbtool.knowledge.schema.base import Pose
from kbtool.knowledge.schema.object import ObjectKnowledge
from kbtool.knowledge.schema.shape import MeshShape, UrdfShape
from kbtool.knowledge.shapes import ObjectGeometry

#: An object larger than this across [m] is likely in millimetres.
MAX_OBJECT_SIZE = 3.0
#: An object smaller than this across [m] is likely scaled twice.
MIN_OBJECT_SIZE = 0.005
#: A pose farther than this from its frame's origin [m] is likely in millimetres.
MAX_DISTANCE = 20.0


def object_size(geom: ObjectGeometry) -> float:
    """The largest extent of an object's axis-aligned bounds [m]."""
    lo, hi = geom.bounds()
    return float(np.max(hi - lo))


def size_problem(obj: ObjectKnowledge, geom: ObjectGeometry) -> tuple[str, str] | None:
    """(problem, hint) when the object's size is implausible, else None."""
    size = object_size(geom)
    shape = obj.shape
    what = f"'{shape.file}'" if isinstance(shape, MeshShape | UrdfShape) else "the shape"
    scale = shape.scale if isinstance(shape, MeshShape) else None
    at = f" at scale {scale}" if scale is not None else ""
    if size > MAX_OBJECT_SIZE:
        return (
            f"the mesh {what} is {size:.4g} m across{at}: is it in millimetres?",
            "a mesh in millimetres needs `scale: 0.001` under shape (its size becomes "
            f"{size / 1000:.4g} m)",
        )
    if 0 < size < MIN_OBJECT_SIZE:
        return (
            f"the mesh {what} is only {size * 1000:.3g} mm across{at}",
            "check shape.scale: a mesh already in metres needs no scale (remove it)",
        )
    return None


def check_size(ctx: Context, doc: SourceDoc, obj: ObjectKnowledge, geom: ObjectGeometry) -> None:
    """Warn when an object is over ~3 m or under ~5 mm across."""
    found = size_problem(obj, geom)
    if found is not None:
        loc: tuple[Any, ...] = ("shape", "scale") if _has_scale(doc) else ("shape",)
        ctx.warn("implausible-size", doc, loc, found[0], found[1])


def _has_scale(doc: SourceDoc) -> bool:
    data = doc.data
    return (
        isinstance(data, dict) and isinstance(data.get("shape"), dict) and "scale" in data["shape"]
    )


def check_units(ctx: Context, doc: SourceDoc, model: BaseModel) -> None:
    """Warn on every pose over ~20 m from its frame's origin and every angle over 2π [rad]."""
    for loc, value in _walk(model, ()):
        if isinstance(value, Pose):
            d = float(np.linalg.norm(value.xyz))
            if d > MAX_DISTANCE:
                ctx.warn(
                    "implausible-distance",
                    doc,
                    (*loc, "xyz"),
                    f"the pose is {d:.4g} m from its frame's origin: is it in millimetres?",
                    f"write positions in metres ({d:.4g} mm = {d / 1000:.4g} m)",
                )
            for axis, a in zip(("roll", "pitch", "yaw"), value.rpy or (), strict=False):
                _angle(ctx, doc, (*loc, "rpy"), f"{axis} {a:g}", a)
        elif loc and loc[-1] == "yaw" and isinstance(value, float):
            _angle(ctx, doc, loc, f"yaw {value:g}", value)
        elif loc and loc[-1] == "xy" and isinstance(value, list) and len(value) == 2:
            d = math.hypot(*value)
            if d > MAX_DISTANCE:
                ctx.warn(
                    "implausible-distance",
                    doc,
                    loc,
                    f"the spot is {d:.4g} m from its frame's origin: is it in millimetres?",
                    f"write positions in metres ({d:.4g} mm = {d / 1000:.4g} m)",
                )


def _angle(ctx: Context, doc: SourceDoc, loc: tuple[Any, ...], what: str, a: float) -> None:
    if abs(a) > 2 * math.pi + 1e-9:
        ctx.warn(
            "angle-not-radians",
            doc,
            loc,
            f"{what} is over 2π: angles are in radians, is it in degrees?",
            f"write radians ({a:g}° = {math.radians(a):.4f} rad)",
        )


def _walk(value: Any, loc: tuple[Any, ...]) -> Any:
    """(location, value) of every field, list item and mapping value under ``value``."""
    yield loc, value
    if isinstance(value, BaseModel):
        for name in type(value).model_fields:
            yield from _walk(getattr(value, name), (*loc, name))
    elif isinstance(value, list | tuple):
        for i, v in enumerate(value):
            yield from _walk(v, (*loc, i))
    elif isinstance(value, dict):
        for k, v in value.items():
            yield from _walk(v, (*loc, k))


def check_bop_ids(ctx: Context, objects: dict[Path, tuple[SourceDoc, ObjectKnowledge]]) -> None:
    """Error on a ``bop_id`` used by two object files (each named, with the other)."""
    first: dict[int, Path] = {}
    for path, (doc, obj) in sorted(objects.items()):
        if obj.bop_id is None:
            continue
        other = first.setdefault(obj.bop_id, path)
        if other != path:
            ctx.add(
                "duplicate-bop-id",
                doc,
                ("bop_id",),
                f"bop_id {obj.bop_id} is also the bop_id of '{other.name}' ({other})",
                "give each object its own bop_id (BOP results name objects by it)",
            )
