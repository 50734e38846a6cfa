"""An object's visual-cue knowledge turned into ready-to-score models, built once per object."""

from __future__ import annotations

import logging
from dataclasses import dataclass
from dataclasses import field as dc_field

import numpy as np

from kbtool.errors import KnowledgeError
from kbtool.knowledge.edges import auto_edges_with_normals
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.schema.visual import ColorCue, EdgeCue, ShapeCue
from kbtool.vision.color_cue import SILHOUETTE_SAMPLES, ColorModel
from kbtool.vision.even_samples import even_surface_samples
from kbtool.vision.model_cache import cached
from kbtool.vision.sample_visibility import SampleVisibility, samples_for_state
from kbtool.vision.shape_cue import DistanceField

log = logging.getLogger(__name__)

CUES = ("shape", "color", "edges")


@dataclass
class CueOverrides:
    """Command-line overrides of the knowledge's cue settings.

    Attributes:
        enabled: cue name -> on/off; ``False`` turns a cue off, ``True`` keeps the
            knowledge's choice (an override never turns on a cue the knowledge disables).
        sigma: cue name -> sigma.
    """

    enabled: dict[str, bool] = dc_field(default_factory=dict)
    sigma: dict[str, float] = dc_field(default_factory=dict)


@dataclass
class ObjectModels:
    """Everything needed to score particles of one object.

    Attributes:
        instance: instance name.
        shape: shape cue settings, or None when off.
        field: its distance field.
        color: colour cue settings, or None when off.
        color_model: its references.
        edges: edge cue settings, or None when off.
        segments: (S, 6) visible edges, object frame [m].
        segment_normals: (S, 2, 3) face normals beside each edge, or None (explicit edges).
        box: (K, 3) points whose projection bounds the object: its convex hull's
            vertices (at most 64), object frame [m].
        radius: bounding-sphere radius [m].
        surface_samples: (S, 3) points spread evenly over the surface, for the
            silhouette colour window and the dense-depth coverage, object frame [m].
        surface_normals: (S, 3) their face normals.
        footprint_radius: farthest reach from the object's z axis [m] (what two
            objects standing on a surface must clear; 0: not computed).
        visibility: which samples the mesh itself hides, by viewing direction
            (None: a convex mesh, every camera-facing sample is visible).
    """

    instance: str
    shape: ShapeCue | None
    field: DistanceField | None
    color: ColorCue | None
    color_model: ColorModel | None
    edges: EdgeCue | None
    segments: np.ndarray | None
    segment_normals: np.ndarray | None
    box: np.ndarray
    radius: float
    surface_samples: np.ndarray = dc_field(default_factory=lambda: np.zeros((0, 3)))
    surface_normals: np.ndarray = dc_field(default_factory=lambda: np.zeros((0, 3)))
    footprint_radius: float = 0.0
    visibility: SampleVisibility | None = None

    @property
    def enabled(self) -> list[str]:
        """Names of the cues in use."""
        return [
            c
            for c, m in (("shape", self.shape), ("color", self.color), ("edges", self.edges))
            if m is not None
        ]


def _apply(cue, name: str, ov: CueOverrides):
    # overrides only narrow: a cue the knowledge disables stays off
    on = cue.enabled and ov.enabled.get(name, True)
    if not on:
        return None
    if name in ov.sigma:
        cue = cue.model_copy(update={"sigma": ov.sigma[name]})
    return cue


def _distance_field(mesh, margin: float) -> DistanceField:
    """The object's distance field, from the on-disk cache when it was built before."""

    def build() -> dict[str, np.ndarray]:
        f = DistanceField.build(mesh, margin)
        return {"origin": f.origin, "step": np.asarray(f.step), "dist": f.dist, "normal": f.normal}

    t = cached(
        "distance_field",
        mesh,
        {"margin": margin},
        ("origin", "step", "dist", "normal"),
        build,
        check=distance_field_problem,
    )
    return DistanceField(t["origin"], float(t["step"]), t["dist"], t["normal"])


def distance_field_problem(t: dict[str, np.ndarray]) -> str | None:
    """What makes cached distance-field arrays unusable, or None (see DistanceField's shapes)."""
    origin, step, dist, normal = t["origin"], t["step"], t["dist"], t["normal"]
    if origin.shape != (3,) or step.shape != ():
        return f"origin has shape {origin.shape} and step {step.shape}, not (3,) and ()"
    if not float(step) > 0:
        return f"step is {float(step)}, not > 0"
    if dist.dtype != np.float32 or normal.dtype != np.float32:
        return f"dist and normal are {dist.dtype} and {normal.dtype}, not float32"
    if dist.ndim != 3 or min(dist.shape) < 2 or normal.shape != dist.shape + (3,):
        return f"dist {dist.shape} and normal {normal.shape} are not (X, Y, Z) and (X, Y, Z, 3)"
    return None


def _edges(mesh, feature_angle: float) -> tuple[np.ndarray, np.ndarray]:
    """The mesh's straight feature edges and their face normals, cached on disk."""

    def build() -> dict[str, np.ndarray]:
        segs, normals = auto_edges_with_normals(mesh, feature_angle)
        return {"segments": segs, "normals": normals}

    t = cached(
        "edges",
        mesh,
        {"feature_angle": feature_angle},
        ("segments", "normals"),
        build,
        check=edges_problem,
    )
    return t["segments"], t["normals"]


def edges_problem(t: dict[str, np.ndarray]) -> str | None:
    """What makes cached edge arrays unusable, or None: (S, 6) segments, (S, 2, 3) normals."""
    segs, normals = t["segments"], t["normals"]
    if segs.ndim != 2 or segs.shape[1:] != (6,) or normals.shape != (len(segs), 2, 3):
        return f"segments {segs.shape} and normals {normals.shape} are not (S, 6) and (S, 2, 3)"
    return None


def build_models(
    kb: KnowledgeBase, instance: str, overrides: CueOverrides | None = None
) -> ObjectModels:
    """Build the cue models of one instance.

    Raises:
        KnowledgeError: the object has no usable cue (all off, or the colour cue
            without a histogram), naming the object file.
    """
    ov = overrides or CueOverrides()
    entry = kb.instance(instance)
    log.info("building the cue models of %s", instance)
    vis = entry.knowledge.visual
    mesh = kb.geometry(instance).mesh
    shape = _apply(vis.shape, "shape", ov)
    color = _apply(vis.color, "color", ov)
    edges = _apply(vis.edges, "edges", ov)
    awaiting = color is not None and not color.conditions
    if awaiting:  # validate warned: the cue awaits its first histogram
        log.warning("'%s': the colour cue has no histogram yet; left out", entry.knowledge.name)
        color = None
    if shape is None and color is None and edges is None:
        raise KnowledgeError(
            f"'{entry.knowledge.name}' has no usable visual cue"
            + (" (its colour cue has no histogram yet)" if awaiting else ""),
            path=entry.path,
            key="visual",
            hint=f"run kbtool learn-histogram {entry.knowledge.name} ..."
            if awaiting
            else "enable shape, color or edges in its knowledge, or with --cues",
        )
    field_ = _distance_field(mesh, shape.gate + 0.01) if shape is not None else None
    cmodel = None
    if color is not None:
        refs = np.stack([entry.histogram(c.name) for c in color.conditions])
        cmodel = ColorModel(color, refs, [c.name for c in color.conditions], color.sigma)
    segs, normals = None, None
    if edges is not None:
        if edges.segments == "auto":
            segs, normals = _edges(mesh, edges.feature_angle)
        else:
            segs = np.asarray(edges.segments, dtype=np.float64)
        if len(segs) == 0:
            raise KnowledgeError(
                f"'{entry.knowledge.name}' has the edge cue on but no edges",
                path=entry.path,
                key="visual.edges",
                hint="lower feature_angle, list segments, or disable the cue",
            )
    lo, hi = mesh.bounds
    box = np.array(
        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )
    radius = float(np.max(np.linalg.norm(np.asarray(mesh.vertices), axis=1)))
    samples, sample_normals = np.zeros((0, 3)), np.zeros((0, 3))
    if shape is not None or (color is not None and color.window == "silhouette"):
        # evenly spread (blue-noise) samples: a seeded draw, the same every run
        samples, face = even_surface_samples(mesh, SILHOUETTE_SAMPLES, seed=0)
        sample_normals = np.asarray(mesh.face_normals)[face]
        # a state without yaw scores only the parts that look the same at every heading
        samples, sample_normals = samples_for_state(
            mesh,
            np.asarray(samples, dtype=np.float64),
            np.asarray(sample_normals, dtype=np.float64),
            entry.knowledge.recognition.state,
            entry.knowledge.name,
        )
    visibility = SampleVisibility.build(mesh, np.asarray(samples, dtype=np.float64))
    return ObjectModels(
        instance,
        shape,
        field_,
        color,
        cmodel,
        edges,
        segs,
        normals,
        box,
        radius,
        np.asarray(samples, dtype=np.float64),
        np.asarray(sample_normals, dtype=np.float64),
        float(np.max(np.linalg.norm(np.asarray(mesh.vertices)[:, :2], axis=1))),
        visibility,
    )
