"""Checks of an object's visual-cue knowledge: colour histograms and straight edges."""

from __future__ import annotations

import numpy as np
import trimesh

from kbtool.io.yaml_source import SourceDoc
from kbtool.knowledge.checks.common import check_histogram
from kbtool.knowledge.context import Context
from kbtool.knowledge.edges import auto_edges_with_normals
from kbtool.knowledge.schema.object import ObjectKnowledge
from kbtool.knowledge.schema.state import HistogramFile
from kbtool.knowledge.shapes import ObjectGeometry


def check_color(ctx: Context, doc: SourceDoc, obj: ObjectKnowledge) -> None:
    """The colour cue has histograms, of the cue's layout, learned for this object."""
    cue = obj.visual.color
    base = ("visual", "color", "conditions")
    if cue.enabled and not cue.conditions:
        # a new object's colour cue awaits its first histogram: recognition leaves
        # it out until then, so the object can be rendered and photographed first
        ctx.warn(
            "no-histogram",
            doc,
            ("visual", "color"),
            "the colour cue awaits its first histogram: recognition leaves it out until then",
            f"run kbtool learn-histogram {obj.name} ..., or set enabled: false",
        )
    for i, cond in enumerate(cue.conditions):
        if cond.values is not None:
            check_histogram(ctx, doc, base + (i, "values"), cue, cond.values)
            continue
        assert cond.file is not None
        path = ctx.reference(doc, base + (i, "file"), cond.file, "histogram file")
        if path is None:
            continue
        hdoc, hist = ctx.model(path, expect="histogram")
        if hist is None or hdoc is None:
            continue
        assert isinstance(hist, HistogramFile)
        layout = ("bins", "ranges", "achromatic")
        if any(getattr(hist, f) != getattr(cue, f) for f in layout):
            ctx.add(
                "histogram-shape",
                doc,
                base + (i, "file"),
                f"'{cond.file}' was learned with other bins, ranges or achromatic settings "
                "than this object's colour cue",
                "relearn it with the object's bins, or copy its settings here",
            )
        check_histogram(ctx, hdoc, ("values",), hist, hist.values)
        if hist.object != obj.name:
            ctx.warn(
                "histogram-object",
                hdoc,
                ("object",),
                f"histogram was learned for '{hist.object}', used by '{obj.name}'",
            )


def check_edges(ctx: Context, doc: SourceDoc, obj: ObjectKnowledge, geom: ObjectGeometry) -> None:
    """The edge cue has edges, and listed edges lie on the mesh surface."""
    cue = obj.visual.edges
    segs = cue.segments
    if cue.enabled and (not segs or segs == "auto"):
        found = len(auto_edges_with_normals(geom.mesh, cue.feature_angle)[0]) if segs else 0
        if found == 0:
            ctx.add(
                "no-edges",
                doc,
                ("visual", "edges"),
                "the edge cue is enabled but the object has no edges "
                + ("sharper than feature_angle" if segs else "(segments is empty)"),
                "lower feature_angle, list segments, or set enabled: false",
            )
    if segs == "auto" or not segs:
        return
    mesh = geom.mesh
    for i, s in enumerate(segs):
        a, b = np.asarray(s[:3]), np.asarray(s[3:])
        pts = a + np.linspace(0.0, 1.0, 9)[:, None] * (b - a)
        _, dist, _ = trimesh.proximity.closest_point(mesh, pts)
        worst = float(np.max(dist))
        if worst > ctx.tol.edge_on_surface:
            ctx.add(
                "edge-off-surface",
                doc,
                ("visual", "edges", "segments", i),
                f"edge lies up to {worst:.4f} m off the mesh surface "
                f"(tolerance {ctx.tol.edge_on_surface} m)",
                "edges are [x1, y1, z1, x2, y2, z2] in the object frame [m]; or use segments: auto",
            )
