"""``recognize_scan``: find one model mesh in a range scan (a PLY point cloud), 6-DoF.

The job behind ``kbtool recognize-scan``: read the scan and the model (bounded
readers, units scaled to metres), run :func:`kbtool.vision.cloud_recognition.
recognize_cloud` (global start, particle filter, ICP polish) and report the pose
in the model file's own frame.  It writes nothing; the CLI prints the report.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kbtool.errors import UsageError
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.io.seed import check_seed
from kbtool.knowledge.mesh_files import load_mesh_file
from kbtool.sensors.point_cloud import read_point_cloud
from kbtool.vision.cloud_recognition import CloudModel, CloudOptions, recognize_cloud


@dataclass(frozen=True)
class ScanRequest:
    """What to look for, where.

    Attributes:
        scan: the ``.ply`` scan.
        model: the model mesh file (``.ply``, ``.stl``, ``.obj``, ...).
        scale: factor from the scan's units to metres (0.001 for millimetres).
        model_scale: the same for the model (None: ``scale``).
        near: (3,) roughly where the model is, scan frame [m] (None: anywhere).
        spread: how far ``near`` may be off [m].
        seed: seed of the search.
        options: recognition settings.
    """

    scan: Path
    model: Path
    scale: float = 1.0
    model_scale: float | None = None
    near: tuple[float, ...] | None = None
    spread: float = 0.05
    seed: int = 0
    options: CloudOptions = field(default_factory=CloudOptions)

    def __post_init__(self) -> None:
        check_seed(self.seed)


@dataclass
class ScanReport:
    """The answer.

    Attributes:
        T_scan_model: (4, 4) the model file's frame in the scan's frame [m].
        recognized: confident.
        reason: why not ('' when confident).
        fitness: share of the model's points the scan explains.
        hypotheses: the global start's hypotheses, (4, 4) in the model file's frame,
            with their fitness.
        seconds: wall time of the search [s] (reading excluded).
        cpu_seconds: CPU time of the search [s].
    """

    T_scan_model: np.ndarray
    recognized: bool
    reason: str
    fitness: float
    hypotheses: list[tuple[np.ndarray, float]]
    seconds: float
    cpu_seconds: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready view."""
        return {
            "T_scan_model": np.round(self.T_scan_model, 7).tolist(),
            "recognized": self.recognized,
            "reason": self.reason,
            "fitness": round(self.fitness, 4),
            "hypotheses": [
                {"T_scan_model": np.round(T, 7).tolist(), "fitness": round(f, 4)}
                for T, f in self.hypotheses
            ],
            "seconds": round(self.seconds, 3),
            "cpu_seconds": round(self.cpu_seconds, 3),
        }


#: The largest model recognize-scan looks for, scaled [m] (a room-sized object at most).
MAX_MODEL_SIZE = 100.0


def check_scaled(scan: np.ndarray, vertices: np.ndarray, model_scale: float) -> None:
    """Refuse a scan or model that its scale turned into infinities or an absurd size.

    Args:
        scan: (N, 3) scan points, scaled [m].
        vertices: (V, 3) model vertices, scaled [m].
        model_scale: the model's scale (for the message).

    Raises:
        UsageError: non-finite coordinates (``--scale`` or ``--model-scale``
            overflowed), or a model larger than :data:`MAX_MODEL_SIZE`.
    """
    if not np.isfinite(scan).all():
        raise UsageError(
            "--scale turns the scan's coordinates into infinities", key="--scale", code="bad-scale"
        )
    size = float(np.ptp(vertices, axis=0).max()) if len(vertices) else 0.0
    if not np.isfinite(size) or size > MAX_MODEL_SIZE:
        raise UsageError(
            f"the model scaled by {model_scale:g} is {size:.3g} m across (> {MAX_MODEL_SIZE:g} m)",
            key="--model-scale",
            code="bad-scale",
            hint="0.001 for a model in millimetres, 1 for metres",
        )


def recognize_scan(
    request: ScanRequest,
    limits: Limits = DEFAULT_LIMITS,
    progress: Callable[[int, int, str], None] | None = None,
) -> ScanReport:
    """Read the scan and the model and find the model's pose.

    ``progress`` is called with ``(step, 3, phase)`` as each phase starts:
    ``reading the scan and the model``, ``building the model``, ``searching``.

    Raises:
        InputFileError, FileTooLargeError: an unreadable scan or model.
        UsageError: a bad scale, spread or ``near``, or too few points.
        MissingExtraError: Open3D is not installed.
    """
    if not (np.isfinite(request.spread) and request.spread >= 0):
        raise UsageError(f"spread must be >= 0, not {request.spread}", key="--spread")
    if request.near is not None and (len(request.near) != 3 or not np.isfinite(request.near).all()):
        raise UsageError("--near must be three finite numbers", key="--near")

    def phase(step: int, name: str) -> None:
        if progress is not None:
            progress(step, 3, name)

    phase(0, "reading the scan and the model")
    scan = read_point_cloud(request.scan, request.scale, limits).points
    mesh = load_mesh_file(request.model, limits)
    model_scale = request.scale if request.model_scale is None else request.model_scale
    if not (np.isfinite(model_scale) and model_scale > 0):
        raise UsageError(f"model scale must be positive, not {model_scale}", key="--model-scale")
    mesh.apply_scale(model_scale)
    check_scaled(scan, np.asarray(mesh.vertices), model_scale)
    origin = np.asarray(mesh.vertices).mean(axis=0)
    mesh.apply_translation(-origin)  # search about the model's middle ...
    to_file = np.eye(4)
    to_file[:3, 3] = -origin  # ... and report in the file's frame
    phase(1, "building the model")
    model = CloudModel.build(mesh, request.options.gate)
    phase(2, "searching")
    near = None if request.near is None else np.asarray(request.near, dtype=np.float64)
    t, c = time.perf_counter(), time.process_time()
    r = recognize_cloud(
        model, scan, near, request.spread, request.options, np.random.default_rng(request.seed)
    )
    wall, cpu = time.perf_counter() - t, time.process_time() - c
    phase(3, "searching")
    return ScanReport(
        r.T_scene_model @ to_file,
        r.recognized,
        r.reason,
        r.fitness,
        [(h.T_scene_model @ to_file, h.fitness) for h in r.hypotheses],
        wall,
        cpu,
    )


__all__ = ["ScanReport", "ScanRequest", "recognize_scan"]
