"""The environment as viewer primitives: instance meshes, handles, spots, supports and edges.

Pure: reads a loaded :class:`~kbtool.knowledge.knowledge_base.KnowledgeBase` and
returns primitives in the world frame [m]; nothing here knows about viser.
"""

from __future__ import annotations

import numpy as np

from kbtool.knowledge.edges import auto_edges
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.schema.object import Handle
from kbtool.viewer.primitives import Arrows, Label, Mesh, Primitive, Rgb, Segments

HANDLE_COLOR: Rgb = (255, 140, 0)
APPROACH_COLOR: Rgb = (255, 200, 0)
FREE_AXIS_COLOR: Rgb = (200, 0, 200)
SPOT_COLOR: Rgb = (0, 150, 60)
SUPPORT_COLOR: Rgb = (60, 160, 255)
EDGE_COLOR: Rgb = (230, 20, 120)

#: Foot rectangle of a spot footprint (length, width) [m] and the feet's half spacing [m].
FOOT_SIZE = (0.22, 0.12)
FOOT_HALF_SPACING = 0.1


def srgb(linear: np.ndarray | list[float]) -> Rgb:
    """A linear RGB colour in [0, 1] as 8-bit sRGB (gamma 2.2, like the GLB scenes)."""
    c = np.clip(np.power(np.clip(np.asarray(linear, dtype=float), 0, 1), 1 / 2.2), 0, 1)
    r, g, b = (int(round(float(v) * 255)) for v in c[:3])
    return (r, g, b)


def transform_points(T: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Apply a (4, 4) transform to (..., 3) points."""
    p = np.asarray(p, dtype=float)
    return p @ T[:3, :3].T + T[:3, 3]


def gripper_glyph(T_world_handle: np.ndarray, width: float = 0.05) -> np.ndarray:
    """(5, 2, 3) segments of an open two-finger gripper at a handle frame [m].

    The grasp frame's x axis points out of the palm (the approach), z runs along
    the axis the fingers close around, so the fingers lie on either side along y.
    """
    w, back, reach = width / 2, 0.06, 0.02
    local = np.array(
        [
            [[-back, -w, 0], [-back, w, 0]],  # palm
            [[-back, -w, 0], [reach, -w, 0]],  # fingers
            [[-back, w, 0], [reach, w, 0]],
            [[-back - 0.04, 0, 0], [-back, 0, 0]],  # wrist
            [[0, 0, -0.015], [0, 0, 0.015]],  # the grasp point, along z
        ]
    )
    return transform_points(T_world_handle, local)


def handle_frame(kb: KnowledgeBase, instance: str, handle: Handle) -> np.ndarray:
    """(4, 4) world pose of one of an instance's handles."""
    entry = kb.instance(instance)
    T_link = kb.geometry(instance).link_poses.get(handle.link, np.eye(4))
    return entry.T_world_object @ T_link @ handle.pose.matrix()


def handle_primitives(kb: KnowledgeBase, instance: str) -> list[Primitive]:
    """Gripper glyphs, approach arrows (pre-grasp to grasp) and free axes of an instance."""
    entry = kb.instance(instance)
    out: list[Primitive] = []
    for h in entry.knowledge.handles:
        T = handle_frame(kb, instance, h)
        base = f"/environment/{instance}/handles/{h.name}"
        out.append(Segments(f"{base}/gripper", gripper_glyph(T), HANDLE_COLOR, 3.0))
        d = T[:3, :3] @ np.asarray(h.approach.direction, dtype=float)
        tail = T[:3, 3] - max(h.approach.pregrasp, 0.03) * d
        out.append(Arrows(f"{base}/approach", np.array([[tail, T[:3, 3]]]), APPROACH_COLOR))
        axis = getattr(h.constraint, "axis", None)
        if axis is not None:
            a = T[:3, :3] @ np.asarray(axis, dtype=float)
            seg = np.array([[T[:3, 3] - 0.06 * a, T[:3, 3] + 0.06 * a]])
            out.append(Segments(f"{base}/free_axis", seg, FREE_AXIS_COLOR, 3.0))
        out.append(Label(f"{base}/label", f"{instance}/{h.name}", tuple(T[:3, 3] + [0, 0, 0.03])))
    return out


def footprint(x: float, y: float, yaw: float) -> np.ndarray:
    """(9, 2, 3) floor segments of two feet and a heading arrow at a spot [m]."""
    lx, ly = FOOT_SIZE[0] / 2, FOOT_SIZE[1] / 2
    rect = np.array([[lx, ly], [-lx, ly], [-lx, -ly], [lx, -ly]])
    segs = []
    for side in (FOOT_HALF_SPACING, -FOOT_HALF_SPACING):
        c = rect + [0.0, side]
        segs += [[c[i], c[(i + 1) % 4]] for i in range(4)]
    segs.append([[0.0, 0.0], [0.25, 0.0]])
    local = np.asarray(segs, dtype=float)
    R = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
    xy = local @ R.T + [x, y]
    return np.concatenate([xy, np.full((*xy.shape[:2], 1), 0.002)], axis=-1)


def spot_primitives(kb: KnowledgeBase) -> list[Primitive]:
    """Footprints and labels of the environment's and the instances' spots."""
    names = [s.name for s in kb.environment.spots]
    names += [f"{i}/{s.name}" for i, e in kb.instances.items() for s in e.knowledge.spots]
    out: list[Primitive] = []
    for n in names:
        x, y, yaw = kb.spot(n)
        out.append(Segments(f"/spots/{n}/footprint", footprint(x, y, yaw), SPOT_COLOR, 2.0))
        out.append(Label(f"/spots/{n}/label", n, (x, y, 0.02)))
    return out


def support_primitives(kb: KnowledgeBase) -> list[Primitive]:
    """Each support surface as a translucent rectangle, 2 mm above the surface."""
    out: list[Primitive] = []
    for inst, e in kb.instances.items():
        names = [s.name for s in e.knowledge.supports] + [s.name for s in e.instance.supports]
        for s in dict.fromkeys(names):
            T, size = kb.support(f"{inst}/{s}")
            hx, hy = size / 2
            corners = transform_points(
                T,
                np.array([[-hx, -hy, 0.002], [hx, -hy, 0.002], [hx, hy, 0.002], [-hx, hy, 0.002]]),
            )
            out.append(
                Mesh(
                    f"/environment/{inst}/supports/{s}",
                    corners.astype(np.float32),
                    np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32),
                    SUPPORT_COLOR,
                    0.35,
                )
            )
    return out


def edge_segments(kb: KnowledgeBase, instance: str) -> np.ndarray:
    """(S, 2, 3) the instance's model edges (written or auto-extracted) in the world [m]."""
    entry = kb.instance(instance)
    cue = entry.knowledge.visual.edges
    if cue.segments == "auto":
        segs = auto_edges(kb.geometry(instance).mesh, cue.feature_angle)
    else:
        segs = np.asarray(cue.segments, dtype=float).reshape(-1, 6)
    return transform_points(entry.T_world_object, segs.reshape(-1, 2, 3))


def instance_mesh(kb: KnowledgeBase, instance: str, name: str | None = None) -> Mesh:
    """An instance's merged mesh at its world pose, in its appearance colour."""
    entry = kb.instance(instance)
    mesh = kb.geometry(instance).mesh
    return Mesh(
        name or f"/environment/{instance}/mesh",
        transform_points(entry.T_world_object, mesh.vertices).astype(np.float32),
        np.asarray(mesh.faces, dtype=np.uint32),
        srgb(entry.knowledge.appearance.color),
    )


def environment_primitives(
    kb: KnowledgeBase, *, skip_meshes: frozenset[str] = frozenset()
) -> list[Primitive]:
    """Every instance's mesh, handles and edges, the spots and the support surfaces.

    Args:
        kb: the knowledge base.
        skip_meshes: instances whose mesh is drawn elsewhere (a plan's carried object).
    """
    out: list[Primitive] = []
    for name, entry in kb.instances.items():
        if name not in skip_meshes:
            out.append(instance_mesh(kb, name))
            T = entry.T_world_object
            top = transform_points(T, kb.geometry(name).bounds()[1] * [0, 0, 1])
            out.append(Label(f"/environment/{name}/label", name, tuple(top + [0, 0, 0.05])))
        out += handle_primitives(kb, name)
        if entry.knowledge.visual.edges.enabled:
            segs = edge_segments(kb, name)
            if len(segs):
                out.append(Segments(f"/environment/{name}/edges", segs, EDGE_COLOR, 2.0))
    out += support_primitives(kb)
    out += spot_primitives(kb)
    return out
