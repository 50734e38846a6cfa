"""Checks of object knowledge: shape files, links, joints, handles and spots.

The visual-cue checks (histograms, edges) are in :mod:`.visual_cues`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from kbtool.errors import FileTooLargeError, KbError, UnsafeInputError
from kbtool.io.yaml_source import SourceDoc
from kbtool.knowledge.checks.common import (
    check_known,
    check_unique_names,
)
from kbtool.knowledge.checks.footprint import footprint_contains, footprint_of
from kbtool.knowledge.checks.units import check_size, check_units, size_problem
from kbtool.knowledge.checks.visual_cues import check_color, check_edges
from kbtool.knowledge.context import Context
from kbtool.knowledge.object_geometry import build_object_geometry, urdf_mesh_files
from kbtool.knowledge.paths import resolve_reference
from kbtool.knowledge.schema.object import ObjectKnowledge
from kbtool.knowledge.schema.shape import MeshShape, UrdfShape
from kbtool.knowledge.shapes import ObjectGeometry
from kbtool.knowledge.urdf import UrdfInfo, parse_urdf


def load_urdf(ctx: Context, path: Path) -> UrdfInfo | None:
    """Parse a URDF once per run, reporting its problems at its own lines."""
    key = ("urdf", path)
    if key in ctx.cache:
        return ctx.cache[key]
    info = None
    try:
        info = parse_urdf(path, ctx.limits)
    except UnsafeInputError as e:
        ctx.add_error("unsafe-input", e)
    except FileTooLargeError as e:
        ctx.add_error("too-large", e)
    except KbError as e:
        ctx.add_error("urdf-syntax", e)
    if info is not None:
        for p in info.problems:
            ctx.add(
                "urdf", info.path, (), f"{p.key}: {p.problem}", p.hint, line=p.line, column=p.column
            )
    ctx.cache[key] = info
    return info


def check_urdf_meshes(ctx: Context, info: UrdfInfo) -> bool:
    """Report URDF mesh references that escape the root or are missing; True if all are fine."""
    bad = urdf_mesh_files(info, ctx.root, allow_outside=ctx.allow_outside)
    for e in bad:
        ctx.add_error(e.code, e)
    return not bad


def object_geometry(
    ctx: Context,
    doc: SourceDoc,
    obj: ObjectKnowledge,
    configuration: dict[str, float] | None = None,
) -> ObjectGeometry | None:
    """Build an object's geometry with the pure builder, reporting its errors as diagnostics."""
    key = ("geometry", doc.path) if not configuration else None
    if key is not None and key in ctx.cache:
        return ctx.cache[key]
    geom = _build_geometry(ctx, doc, obj, configuration)
    if key is not None:
        ctx.cache[key] = geom
    return geom


def _report(ctx: Context, doc: SourceDoc, e: KbError, name: str = "") -> None:
    """A builder error at the object's ``shape`` field (or at its own file and line)."""
    if e.line is not None and e.path is not None and e.path != doc.path:
        ctx.add_error(e.code, e)
        return
    loc: tuple[Any, ...] = tuple(e.key.split(".")) if e.key else ("shape",)
    code = e.code if e.code not in ("error", "input-file", "knowledge") else "mesh-load"
    ctx.add(code, doc, ("shape",) if code == "mesh-empty" else loc, e.problem + name, e.hint)


def _build_geometry(
    ctx: Context, doc: SourceDoc, obj: ObjectKnowledge, configuration: dict[str, float] | None
) -> ObjectGeometry | None:
    shape = obj.shape
    loc: tuple[Any, ...] = ("shape", "file")
    info = None
    if isinstance(shape, MeshShape) and ctx.reference(doc, loc, shape.file, "mesh") is None:
        return None
    if isinstance(shape, UrdfShape):
        path = ctx.reference(doc, loc, shape.file, "URDF")
        if path is None:
            return None
        info = load_urdf(ctx, path)
        if info is None:
            ctx.add(
                "urdf-load",
                doc,
                loc,
                f"URDF '{shape.file}' cannot be used",
                "see the diagnostics reported in the URDF itself",
            )
            return None
        for joint in shape.configuration:
            check_known(
                ctx,
                doc,
                ("shape", "configuration", joint),
                joint,
                info.joints,
                "joint",
                "unknown-joint",
            )
        if info.problems or not check_urdf_meshes(ctx, info):
            return None
    try:
        geom = build_object_geometry(
            obj,
            doc.path,
            ctx.root,
            allow_outside=ctx.allow_outside,
            limits=ctx.limits,
            configuration=configuration,
            urdf=info,
        )
    except KbError as e:
        shown = e.path.name if e.path is not None else ""
        _report(ctx, doc, e, f" ({shown})" if shown and e.code != "mesh-empty" else "")
        return None
    except Exception as e:  # yourdfpy raises bare exceptions on odd URDFs
        ctx.add(
            "urdf-load",
            doc,
            loc,
            f"URDF cannot be built: {type(e).__name__}: {e}",
            "check joints and origins in the URDF",
        )
        return None
    if obj.visual.shape.enabled and not geom.mesh.is_watertight:
        # the shape cue scores points against surface samples, which an open mesh
        # (a scanned or hand-made model with holes) has too; only inside/outside
        # tests (collision containment) need a closed volume
        ctx.warn(
            "not-watertight",
            doc,
            ("shape",),
            "the mesh is not watertight: the shape cue uses its surface as it is, and "
            "collision checks cannot tell its inside",
            "close the holes (e.g. trimesh.repair.fill_holes) if the planner must treat it "
            "as a solid",
        )
    return geom


def _urdf_info(ctx: Context, doc: SourceDoc, obj: ObjectKnowledge) -> UrdfInfo | None:
    """The parsed URDF of an object with a URDF shape (None otherwise, or when broken)."""
    if not isinstance(obj.shape, UrdfShape):
        return None
    try:
        path = resolve_reference(
            obj.shape.file, doc.path, ctx.root, allow_outside=ctx.allow_outside
        )
    except KbError:
        return None
    info: UrdfInfo | None = ctx.cache.get(("urdf", path))
    return info


def link_names(ctx: Context, doc: SourceDoc, obj: ObjectKnowledge) -> set[str] | None:
    """The links of an object, or None when they cannot be known (its URDF is broken)."""
    if isinstance(obj.shape, UrdfShape):
        info = _urdf_info(ctx, doc, obj)
        return set(info.links) if info is not None else None
    return {"base"}


def check_object(ctx: Context, doc: SourceDoc, obj: ObjectKnowledge) -> ObjectGeometry | None:
    """Run every object check once per file; returns the geometry when it could be built."""
    key = ("object-checked", doc.path)
    if key in ctx.cache:
        return ctx.cache[("geometry", doc.path)]
    ctx.cache[key] = True
    for field, items, what in (
        (("handles",), obj.handles, "handle"),
        (("frames",), obj.frames, "frame"),
        (("spots",), obj.spots, "spot"),
        (("supports",), obj.supports, "support surface"),
        (("visual", "color", "conditions"), obj.visual.color.conditions, "lighting condition"),
    ):
        check_unique_names(ctx, doc, field, items, what)
    if obj.manipulate is not None:
        check_unique_names(ctx, doc, ("manipulate", "motions"), obj.manipulate.motions, "motion")
    geom = object_geometry(ctx, doc, obj)
    links = link_names(ctx, doc, obj)
    _check_links(ctx, doc, obj, links)
    _check_motion_joints(ctx, doc, obj)
    _check_handles(ctx, doc, obj, geom, links)
    check_color(ctx, doc, obj)
    if obj.appearance.texture is not None:
        ctx.reference(doc, ("appearance", "texture"), obj.appearance.texture, "texture image")
    check_units(ctx, doc, obj)
    if geom is not None:
        check_size(ctx, doc, obj, geom)
        check_edges(ctx, doc, obj, geom)
        _check_own_spots(ctx, doc, obj, geom)
    if not obj.visual.occluder_only and not (
        obj.visual.shape.enabled or obj.visual.color.enabled or obj.visual.edges.enabled
    ):
        ctx.warn(
            "no-cue",
            doc,
            ("visual",),
            "every visual cue is disabled",
            "the object cannot be recognised; enable shape, color or edges",
        )
    return geom


def _check_links(
    ctx: Context, doc: SourceDoc, obj: ObjectKnowledge, links: set[str] | None
) -> None:
    if links is None:
        return
    for i, s in enumerate(obj.supports):
        check_known(ctx, doc, ("supports", i, "link"), s.link, links, "link", "unknown-link")
    for i, f in enumerate(obj.frames):
        check_known(ctx, doc, ("frames", i, "link"), f.link, links, "link", "unknown-link")
    if obj.manipulate is not None:
        check_known(
            ctx, doc, ("manipulate", "link"), obj.manipulate.link, links, "link", "unknown-link"
        )
        names = {h.name for h in obj.handles}
        for i, m in enumerate(obj.manipulate.motions):
            for j, h in enumerate(m.handles):
                check_known(
                    ctx,
                    doc,
                    ("manipulate", "motions", i, "handles", j),
                    h,
                    names,
                    "handle",
                    "unknown-handle",
                )
            first = m.keyframes[0]
            if first.frame == "start" and not first.joints and not first.pose.is_identity(1e-6):
                ctx.warn(
                    "motion-start",
                    doc,
                    ("manipulate", "motions", i, "keyframes", 0),
                    "the first keyframe is not the identity",
                    "keyframes are relative to the motion's start; begin with xyz [0,0,0]",
                )


def _check_motion_joints(ctx: Context, doc: SourceDoc, obj: ObjectKnowledge) -> None:
    """Key frames that set joints name joints of the object's URDF, within their limits."""
    if obj.manipulate is None:
        return
    moving = [
        (i, j, kf) for i, m in enumerate(obj.manipulate.motions) for j, kf in enumerate(m.keyframes)
    ]
    if not any(kf.joints for _, _, kf in moving):
        return
    info = _urdf_info(ctx, doc, obj)
    if info is None and not isinstance(obj.shape, UrdfShape):
        i, j, _ = next(x for x in moving if x[2].joints)
        ctx.add(
            "unknown-name",
            doc,
            ("manipulate", "motions", i, "keyframes", j, "joints"),
            "key frame joints need an articulated object (a URDF shape)",
            "move the object with 'pose', or give it a URDF shape",
        )
        return
    if info is None:
        return  # the broken URDF is reported by its own checks
    movable = {n: jt for n, jt in info.joints.items() if jt.type in ("revolute", "prismatic")}
    for i, j, kf in moving:
        for name, value in kf.joints.items():
            key = ("manipulate", "motions", i, "keyframes", j, "joints", name)
            if not check_known(ctx, doc, key, name, set(movable), "joint", "unknown-name"):
                continue
            jt = movable[name]
            lo = jt.lower if jt.lower is not None else -np.inf
            hi = jt.upper if jt.upper is not None else np.inf
            if not lo <= value <= hi:
                ctx.add(
                    "joint-limit",
                    doc,
                    key,
                    f"{name} = {value} is outside its URDF limits [{jt.lower}, {jt.upper}]",
                    f"keep the key frame within its range ({info.path.name} line {jt.line})",
                )


def _check_handles(
    ctx: Context,
    doc: SourceDoc,
    obj: ObjectKnowledge,
    geom: ObjectGeometry | None,
    links: set[str] | None,
) -> None:
    for i, h in enumerate(obj.handles):
        if links is not None and not check_known(
            ctx, doc, ("handles", i, "link"), h.link, links, "link", "unknown-link"
        ):
            continue
        if geom is None or h.link not in geom.link_poses:
            continue
        p = (geom.link_poses[h.link] @ h.pose.matrix())[:3, 3]
        lo, hi = geom.bounds()
        margin = ctx.tol.handle_margin + ctx.tol.handle_margin_rel * float(np.linalg.norm(hi - lo))
        outside = float(np.max(np.maximum(lo - p, 0.0) + np.maximum(p - hi, 0.0)))
        if outside > margin:
            ctx.warn(
                "handle-far",
                doc,
                ("handles", i, "pose"),
                f"handle '{h.name}' is {outside:.3f} m outside the object's bounds",
                "handle poses are in the link frame [m]; check units and the link",
            )
            continue
        gap = _off_surface(geom, h.link, p)
        if gap > HANDLE_SURFACE:
            ctx.warn(
                "handle-off-surface",
                doc,
                ("handles", i, "pose"),
                f"handle '{h.name}' is {gap * 1000:.0f} mm from its link's surface "
                f"(at most {HANDLE_SURFACE * 1000:.0f} mm): a hand there grasps air",
                "put the handle on the part the fingers close round (inside the "
                "object or on its surface), or add that part to the shape",
            )


#: A handle farther than this outside its link's surface grasps nothing [m].
HANDLE_SURFACE = 0.01


def _off_surface(geom: ObjectGeometry, link: str, p: np.ndarray) -> float:
    """How far the point ``p`` (3,, object frame) lies outside ``link``'s mesh [m] (0 inside).

    A point in a hollow the part's outside closes round (a cup's axis, inside
    its wall, or the middle of its rim) counts as in or on the part: the
    distance is to its convex hull, which fingers closing round the outside feel.
    """
    import trimesh

    mesh = geom.links.get(link)
    if mesh is None or len(mesh.faces) == 0:
        return 0.0
    local = np.linalg.inv(geom.link_poses[link]) @ np.append(p, 1.0)
    point = local[None, :3]
    if mesh.is_watertight and bool(mesh.contains(point)[0]):
        return 0.0
    gap = float(trimesh.proximity.closest_point(mesh, point)[1][0])
    if len(mesh.vertices) < 4:
        return gap
    hull = mesh.convex_hull
    if bool(hull.contains(point)[0]):
        return 0.0
    return min(gap, float(trimesh.proximity.closest_point(hull, point)[1][0]))


def _check_own_spots(
    ctx: Context, doc: SourceDoc, obj: ObjectKnowledge, geom: ObjectGeometry
) -> None:
    hull = footprint_of(geom.mesh.vertices)
    scale = size_problem(obj, geom)
    for i, spot in enumerate(obj.spots):
        depth = footprint_contains(hull, np.asarray(spot.xy))
        if depth > ctx.tol.spot_footprint_margin:
            ctx.add(
                "spot-in-footprint",
                doc,
                ("spots", i, "xy"),
                f"spot '{spot.name}' is {depth:.3f} m inside the object's own footprint",
                "the robot cannot stand there; move the spot out of the object"
                if scale is None
                else f"first fix the object's scale: {scale[0]} ({scale[1]})",
            )
