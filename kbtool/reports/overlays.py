"""Recognition overlays: the paper's 2x2 panel of estimates, edges, colour and features."""

from __future__ import annotations

from typing import Any

import numpy as np

from kbtool.knowledge.edges import auto_edges
from kbtool.reports.legend import draw_legend, place_labels
from kbtool.sensors.image_sets import Frame
from kbtool.vision.cue_models import ObjectModels
from kbtool.vision.histogram_learning import back_projection
from kbtool.vision.recognition import FrameResult


def _model_edges(models: ObjectModels, mesh: Any) -> np.ndarray:
    if models.segments is not None:
        return models.segments

    return auto_edges(mesh, 0.3)


def overlay(
    frame: Frame, result: FrameResult, models: dict[str, ObjectModels], meshes: dict[str, Any]
) -> np.ndarray:
    """A 2x2 panel like the paper's figures.

    Top left, the estimates and the particles (bars by weight); top right, the
    Canny edges and straight segments; bottom left, the colour similarity;
    bottom right, the 3D feature points.  Returns (2H, 2W, 3) BGR uint8.
    """
    import cv2

    ctx = result.context
    assert ctx is not None
    cam = frame.camera
    T_cw = ctx.T_cam_world
    img = frame.bgr.copy()
    palette = [(0, 220, 0), (255, 160, 0), (0, 200, 255), (255, 0, 255)]
    boxes: list[tuple[int, int, int, int]] = []
    labels: list[tuple[str, tuple[int, int, int]]] = []
    legend: list[tuple[tuple[int, int, int], str]] = []
    for k, o in enumerate(result.objects):
        colour = palette[k % len(palette)] if o.recognized else (0, 0, 255)
        p = result.particles.get(o.instance)
        if p is not None:  # particles as vertical bars, height by weight (paper Fig. 8)
            w = p.weights()
            h = 0.12 * w / max(w.max(), 1e-12)
            base = p.positions
            top = base + np.array([0, 0, 1.0]) * h[:, None]
            uv0, z0, v0 = cam.project_from(T_cw, base)
            uv1, z1, v1 = cam.project_from(T_cw, top)
            for a, b, ok in zip(uv0, uv1, v0 & v1, strict=True):
                if ok:
                    cv2.line(
                        img,
                        tuple(np.rint(a).astype(int)),
                        tuple(np.rint(b).astype(int)),
                        (255, 80, 0),
                        1,
                    )
        segs = _model_edges(models[o.instance], meshes[o.instance])
        T = T_cw @ o.T_world_object
        a = segs[:, :3] @ T[:3, :3].T + T[:3, 3]
        b = segs[:, 3:] @ T[:3, :3].T + T[:3, 3]
        ua, za, _ = cam.project(a)
        ub, zb, _ = cam.project(b)
        front = np.concatenate([ua[za > 0], ub[zb > 0]])
        if len(front):
            lo, hi = np.rint(front.min(axis=0)).astype(int), np.rint(front.max(axis=0)).astype(int)
            boxes.append((int(lo[0]), int(lo[1]), int(hi[0]), int(hi[1])))
            labels.append((o.instance, colour))
        legend.append((colour, f"{o.instance}: {'found' if o.recognized else 'low confidence'}"))
        for pa, pb, ok in zip(ua, ub, (za > 0) & (zb > 0), strict=True):
            if ok:
                cv2.line(
                    img,
                    tuple(np.rint(pa).astype(int)),
                    tuple(np.rint(pb).astype(int)),
                    colour,
                    2,
                    cv2.LINE_AA,
                )
    _labels(img, boxes, labels)
    if result.particles:
        legend.append(((255, 80, 0), "particles: bar height = weight"))
    draw_legend(img, legend)
    edges = cv2.cvtColor(ctx.features.edges, cv2.COLOR_GRAY2BGR) // 2
    for s in np.rint(ctx.features.segments).astype(int):
        cv2.line(edges, (s[0], s[1]), (s[2], s[3]), (0, 0, 255), 1)
    sim = np.zeros(frame.bgr.shape[:2])

    for o in result.objects:
        m = models[o.instance]
        if m.color_model is not None and m.color is not None:
            sim = np.maximum(
                sim, back_projection(frame.bgr, m.color_model.references.max(axis=0), m.color)
            )
    sim_img = cv2.cvtColor((sim * 255).astype(np.uint8), cv2.COLOR_GRAY2BGR)
    pts = frame.bgr // 3
    for (u, v), z in zip(ctx.features.corners, ctx.features.points[:, 2], strict=True):
        c = int(np.clip(255 * (1.5 - z) / 1.2, 0, 255))
        cv2.circle(pts, (int(round(u)), int(round(v))), 2, (0, c, 255 - c), -1)
    draw_legend(edges, [((128, 128, 128), "Canny edges"), ((0, 0, 255), "straight segments")])
    draw_legend(sim_img, [((255, 255, 255), "bright: the objects' colours")])
    draw_legend(pts, [((0, 255, 0), "feature point 0.3 m away"), ((0, 0, 255), "1.5 m or more")])
    for panel, title in (
        (img, "estimate and particles"),
        (edges, "Canny and straight edges"),
        (sim_img, "colour similarity"),
        (pts, "3D feature points"),
    ):
        cv2.putText(
            panel, title, (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (255, 255, 255), 1, cv2.LINE_AA
        )
    return np.vstack([np.hstack([img, edges]), np.hstack([sim_img, pts])])


def _labels(
    img: np.ndarray,
    boxes: list[tuple[int, int, int, int]],
    labels: list[tuple[str, tuple[int, int, int]]],
) -> None:
    """Each object's name beside its outline, clear of the objects and of each other."""
    import cv2

    sizes = []
    for text, _ in labels:
        (w, h), base = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, 0.5, 1)
        sizes.append((w + 4, h + base + 4))
    for (text, colour), (x0, _y0, _, y1) in zip(
        labels, place_labels(boxes, sizes, img.shape[1], img.shape[0]), strict=True
    ):
        cv2.putText(
            img, text, (x0 + 2, y1 - 4), cv2.FONT_HERSHEY_SIMPLEX, 0.5, colour, 1, cv2.LINE_AA
        )
