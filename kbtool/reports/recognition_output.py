"""What ``recognize`` writes: the results JSON, the BOP CSV, overlays and likelihood plots."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from kbtool.knowledge.edges import auto_edges
from kbtool.sensors.bop import Estimate
from kbtool.sensors.image_sets import Frame
from kbtool.vision.cue_models import ObjectModels
from kbtool.vision.frame_context import cue_log_likelihoods
from kbtool.vision.histogram_learning import back_projection
from kbtool.vision.recognition import FrameResult


def _mat(T: np.ndarray) -> list[list[float]]:
    return [[float(x) for x in row] for row in np.asarray(T)]


def frame_json(r: FrameResult) -> dict[str, Any]:
    """One frame's results as JSON-ready data."""
    objs = []
    for o in r.objects:
        objs.append(
            {
                "instance": o.instance,
                "object": o.object,
                "obj_id": o.obj_id,
                "recognized": o.recognized,
                "reason": o.reason,
                "score": o.score,
                "top_weight": o.top_weight,
                "std": [float(x) for x in o.std],
                "likelihoods": o.likelihoods,
                "iterations": o.iterations,
                "seconds": o.seconds,
                "T_world_object": _mat(o.T_world_object),
                "R_m2c": [float(x) for x in o.T_cam_object[:3, :3].ravel()],
                "t_m2c": [float(x) for x in o.T_cam_object[:3, 3]],
            }
        )
    locs = []
    for loc in r.localization:
        locs.append(
            {
                "instance": loc.instance,
                "recognized": loc.recognized,
                "T_world_cam": _mat(loc.T_world_cam),
                "T_world_base": _mat(loc.T_world_base) if loc.T_world_base is not None else None,
                "error_position": loc.error_position,
                "error_rotation": loc.error_rotation,
            }
        )
    out: dict[str, Any] = {"im_id": r.im_id}
    if r.scene_id is not None:
        out["scene_id"] = r.scene_id
    if r.stamp is not None:
        out["stamp"] = r.stamp
    return out | {
        "time": r.seconds,
        "feature_time": r.feature_seconds,
        "objects": objs,
        "localization": locs,
    }


def estimates(results: list[FrameResult]) -> list[Estimate]:
    """The BOP estimates of recognised objects with an object id."""
    out = []
    for r in results:
        for o in r.objects:
            if o.obj_id is None:
                continue
            out.append(
                Estimate(
                    r.im_id,
                    o.obj_id,
                    o.score if o.recognized else 0.0,
                    o.T_cam_object[:3, :3],
                    o.T_cam_object[:3, 3],
                    r.seconds,
                    o.instance,
                    r.scene_id or 0,
                )
            )
    return out


def _model_edges(models: ObjectModels, mesh) -> np.ndarray:  # noqa: ANN001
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
        uv, z, vis = cam.project_from(T_cw, o.T_world_object[:3, 3][None])
        if vis[0]:
            label = f"{o.instance} {'ok' if o.recognized else 'low confidence'}"
            cv2.putText(
                img,
                label,
                tuple(np.rint(uv[0]).astype(int) + [5, -5]),
                cv2.FONT_HERSHEY_SIMPLEX,
                0.5,
                colour,
                1,
                cv2.LINE_AA,
            )
    edges = cv2.cvtColor(ctx.features.edges, cv2.COLOR_GRAY2BGR) // 2
    for s in np.rint(ctx.features.segments).astype(int):
        cv2.line(edges, (s[0], s[1]), (s[2], s[3]), (0, 0, 255), 1)
    sim = np.zeros(frame.bgr.shape[:2])

    for o in result.objects:
        m = models[o.instance]
        if m.color_model is not None:
            sim = np.maximum(
                sim, back_projection(frame.bgr, m.color_model.references.max(axis=0), m.color)
            )
    sim_img = cv2.cvtColor((sim * 255).astype(np.uint8), cv2.COLOR_GRAY2BGR)
    pts = frame.bgr // 3
    for (u, v), z in zip(ctx.features.corners, ctx.features.points[:, 2], strict=True):
        c = int(np.clip(255 * (1.5 - z) / 1.2, 0, 255))
        cv2.circle(pts, (int(round(u)), int(round(v))), 2, (0, c, 255 - c), -1)
    for panel, title in (
        (img, "estimate and particles"),
        (edges, "Canny and straight edges"),
        (sim_img, "colour similarity"),
        (pts, "3D feature points (near=green)"),
    ):
        cv2.putText(
            panel, title, (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (255, 255, 255), 1, cv2.LINE_AA
        )
    return np.vstack([np.hstack([img, edges]), np.hstack([sim_img, pts])])


def likelihood_plot(
    path: Path, result: FrameResult, models: dict[str, ObjectModels], prior_depths: dict[str, float]
) -> None:
    """Save a PNG with each particle's likelihood per cue, over its position (paper Fig. 5)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ctx = result.context
    assert ctx is not None
    objs = [o for o in result.objects if o.instance in result.particles]
    cues = sorted({c for o in objs for c in models[o.instance].enabled})
    if not objs or not cues:
        return
    fig, axes = plt.subplots(
        len(objs), len(cues), figsize=(4.2 * len(cues), 3.4 * len(objs)), squeeze=False
    )
    for i, o in enumerate(objs):
        p = result.particles[o.instance]
        lls = cue_log_likelihoods(
            p.matrices(), models[o.instance], ctx, prior_depths.get(o.instance, 1.0)
        )
        for j, cue in enumerate(cues):
            ax = axes[i][j]
            if cue not in lls:
                ax.axis("off")
                continue
            lik = np.exp(lls[cue] - lls[cue].max())
            sc = ax.scatter(
                p.positions[:, 0], p.positions[:, 1], c=lik, s=6, cmap="viridis", vmin=0, vmax=1
            )
            ax.plot(*o.T_world_object[:2, 3], "r+", ms=12)
            ax.set_title(f"{o.instance}: {cue} likelihood")
            ax.set_xlabel("world x [m]")
            ax.set_ylabel("world y [m]")
            ax.set_aspect("equal")
            fig.colorbar(sc, ax=ax, shrink=0.8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)
