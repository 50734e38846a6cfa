"""Recognition results as viewer primitives, one group per frame.

Reads a ``kbtool recognize --out`` folder: ``results.json`` (estimates, and the
camera each frame was scored with) and, when recognition ran with
``--dump-particles``, ``particles/<im_id>.npz`` (final particles and 3D feature
points).  Images come from the image set, if given.  Pure apart from reading
those files; world frame [m].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from kbtool.errors import InputFileError
from kbtool.io.bounded_read import read_bytes_bounded
from kbtool.io.json_file import read_json
from kbtool.io.limits import DEFAULT_LIMITS
from kbtool.io.npz_file import read_npz_bounded
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.viewer.environment_scene import srgb, transform_points
from kbtool.viewer.primitives import Frustum, Label, Mesh, Points, ViewerScene

#: Largest results.json / particle dump kbtool reads [bytes].
MAX_RESULTS_BYTES = 256_000_000

#: Most the arrays of one particle dump may take once decompressed, read from
#: their ``.npy`` headers before decompressing [bytes] (2.7 million 3D points).
MAX_PARTICLE_DUMP_ARRAY_BYTES = 64_000_000

#: Widest camera image shown in a frustum [px] (larger ones are subsampled).
MAX_IMAGE_WIDTH = 320

FEATURE_COLOR = (0, 200, 120)


@dataclass(frozen=True)
class FrameCamera:
    """The camera of one frame.

    Attributes:
        T_world_cam: (4, 4) optical frame in the world [m].
        K: (3, 3) intrinsics [px].
        width: [px].
        height: [px].
    """

    T_world_cam: np.ndarray
    K: np.ndarray
    width: int
    height: int

    @property
    def fov(self) -> float:
        """Vertical field of view [rad]."""
        return 2.0 * math.atan(self.height / (2.0 * float(self.K[1, 1])))


@dataclass(frozen=True)
class FrameEstimates:
    """One frame's results.

    Attributes:
        im_id: image id.
        camera: the camera, when results.json or the image set gives it.
        estimates: ``(instance, recognised, score, (4, 4) T_world_object)``.
        particles: instance -> ``(positions (N, 3) [m], weights (N,))``.
        feature_points: (P, 3) world [m], or None.
    """

    im_id: int
    camera: FrameCamera | None
    estimates: list[tuple[str, bool, float, np.ndarray]] = field(default_factory=list)
    particles: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    feature_points: np.ndarray | None = None


def _finite(value: Any, shape: tuple[int, ...], path: Path, key: str) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as e:
        raise InputFileError("not numbers", path=path, key=key) from e
    if a.shape != shape or not np.all(np.isfinite(a)):
        raise InputFileError(
            f"expected finite numbers of shape {shape}", path=path, key=key, expected=shape
        )
    return a


def _real(a: np.ndarray | None, path: Path, key: str) -> np.ndarray | None:
    if a is not None and a.dtype.kind not in "biuf":
        raise InputFileError(
            f"'{key}' holds {a.dtype} values, not real numbers", path=path, key=key
        )
    return a


def read_particle_dump(path: Path) -> tuple[dict[str, tuple[np.ndarray, np.ndarray]], Any]:
    """``(instance -> (positions, weights), feature_points or None)`` from a dump.

    Raises:
        FileTooLargeError: the arrays would take over
            :data:`MAX_PARTICLE_DUMP_ARRAY_BYTES` (from the headers, before decompressing).
        InputFileError: unreadable, or arrays of the wrong shape or not finite.
    """
    data = read_bytes_bounded(path, MAX_RESULTS_BYTES, what="particle dump")
    arrays = read_npz_bounded(data, path, MAX_PARTICLE_DUMP_ARRAY_BYTES, what="particle dump")
    out = {}
    for key, pos in arrays.items():
        if not key.endswith("/positions"):
            continue
        name = key[: -len("/positions")]
        _real(pos, path, key)
        w = _real(arrays.get(f"{name}/weights"), path, f"{name}/weights")
        if w is None or pos.ndim != 2 or pos.shape[1] != 3 or w.shape != (len(pos),):
            raise InputFileError("positions and weights do not match", path=path, key=name)
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(w))):
            raise InputFileError("non-finite particles", path=path, key=name)
        out[name] = (pos.astype(float), w.astype(float))
    pts = _real(arrays.get("feature_points"), path, "feature_points")
    if pts is not None:
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise InputFileError("feature_points is not (P, 3)", path=path, key="feature_points")
        pts = pts[np.all(np.isfinite(pts), axis=1)].astype(float)
    return out, pts


def read_results_folder(folder: Path) -> list[FrameEstimates]:
    """Read the frames of a ``kbtool recognize --out`` folder.

    Raises:
        InputFileError: results.json missing or malformed (key named), or a dump bad.
    """
    path = Path(folder) / "results.json"
    if not path.is_file():
        raise InputFileError(
            "no results.json", path=path, hint="give the --out folder of kbtool recognize"
        )
    limits = replace(DEFAULT_LIMITS, max_json_bytes=MAX_RESULTS_BYTES)
    data = read_json(path, limits, what="results file")
    if not isinstance(data, dict) or not isinstance(data.get("frames"), list):
        raise InputFileError("not a kbtool results file (no 'frames')", path=path, key="frames")
    out = []
    for i, f in enumerate(data["frames"]):
        key = f"frames[{i}]"
        if not isinstance(f, dict) or not isinstance(f.get("im_id"), int):
            raise InputFileError("a frame needs an integer im_id", path=path, key=key)
        cam = None
        c = f.get("camera")
        if isinstance(c, dict):
            w, h = c.get("width"), c.get("height")
            if not (isinstance(w, int) and isinstance(h, int) and w > 0 and h > 0):
                raise InputFileError("bad camera size", path=path, key=f"{key}.camera")
            cam = FrameCamera(
                _finite(c.get("T_world_cam"), (4, 4), path, f"{key}.camera.T_world_cam"),
                _finite(c.get("K"), (3, 3), path, f"{key}.camera.K"),
                w,
                h,
            )
        ests = []
        for j, o in enumerate(f.get("objects", [])):
            k = f"{key}.objects[{j}]"
            if not isinstance(o, dict) or not isinstance(o.get("instance"), str):
                raise InputFileError("an estimate needs an instance", path=path, key=k)
            T = _finite(o.get("T_world_object"), (4, 4), path, f"{k}.T_world_object")
            score = o.get("score", 0.0)
            ok = bool(o.get("recognized", False))
            ests.append((o["instance"], ok, float(score) if score is not None else 0.0, T))
        dump = Path(folder) / "particles" / f"{f['im_id']:06d}.npz"
        particles: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        pts = None
        if dump.is_file():
            particles, pts = read_particle_dump(dump)
        out.append(FrameEstimates(f["im_id"], cam, ests, particles, pts))
    return out


def weight_colors(w: np.ndarray) -> np.ndarray:
    """(N, 3) uint8: dark blue (lowest weight) through green to yellow (highest)."""
    u = (w - w.min()) / max(float(w.max() - w.min()), 1e-12)
    stops = np.array([[40, 20, 120], [30, 150, 140], [120, 210, 60], [250, 230, 30]], float)
    x = u * (len(stops) - 1)
    i = np.clip(np.floor(x).astype(int), 0, len(stops) - 2)
    f = (x - i)[:, None]
    return np.rint(stops[i] * (1 - f) + stops[i + 1] * f).astype(np.uint8)


def camera_image(bgr: np.ndarray) -> np.ndarray:
    """(h, w, 3) RGB uint8, subsampled to at most :data:`MAX_IMAGE_WIDTH` wide."""
    step = max(1, int(math.ceil(bgr.shape[1] / MAX_IMAGE_WIDTH)))
    return np.ascontiguousarray(bgr[::step, ::step, ::-1])


def recognition_scene(
    kb: KnowledgeBase,
    frames: list[FrameEstimates],
    scene: ViewerScene,
    images: dict[int, tuple[np.ndarray, FrameCamera | None]] | None = None,
) -> None:
    """Add each frame's frustum, estimates, particles and feature points to ``scene``.

    Args:
        kb: the knowledge base (meshes of the estimated instances).
        frames: the results.
        scene: extended in place; ``scene.frames`` gets the image ids.
        images: im_id -> (BGR image, camera from the set) to show in the frustums.
    """
    images = images or {}
    for k, fr in enumerate(frames):
        scene.frames.append(fr.im_id)
        base = f"/recognition/{fr.im_id:06d}"
        img, set_cam = images.get(fr.im_id, (None, None))
        cam = fr.camera or set_cam
        if cam is not None:
            scene.add(
                Frustum(
                    f"{base}/camera",
                    T_world_cam=cam.T_world_cam,
                    fov=cam.fov,
                    aspect=cam.width / cam.height,
                    image=None if img is None else camera_image(img),
                    frame=k,
                )
            )
        for name, ok, score, T in fr.estimates:
            if name not in kb.instances:
                continue
            mesh = kb.geometry(name).mesh
            color = srgb(kb.instance(name).knowledge.appearance.color) if ok else (150, 150, 150)
            scene.add(
                Mesh(
                    f"{base}/estimates/{name}",
                    transform_points(T, mesh.vertices).astype(np.float32),
                    np.asarray(mesh.faces, dtype=np.uint32),
                    color,
                    0.6,
                    frame=k,
                ),
                Label(
                    f"{base}/estimates/{name}_label",
                    f"{name} {'ok' if ok else 'low confidence'} ({score:.3f})",
                    tuple(T[:3, 3] + [0, 0, 0.12]),
                    frame=k,
                ),
            )
        for name, (pos, w) in fr.particles.items():
            scene.add(Points(f"{base}/particles/{name}", pos, weight_colors(w), 0.006, frame=k))
        if fr.feature_points is not None and len(fr.feature_points):
            cols = np.tile(np.array(FEATURE_COLOR, np.uint8), (len(fr.feature_points), 1))
            scene.add(Points(f"{base}/feature_points", fr.feature_points, cols, 0.005, frame=k))
