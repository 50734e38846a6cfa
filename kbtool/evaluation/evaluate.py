"""``evaluate``: score pose estimates against ground truth, per object and overall."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kbtool.errors import LookupKbError
from kbtool.evaluation.metrics import add, adds, best_symmetry, diameter, model_points, pose_errors
from kbtool.geometry.transforms import make_transform
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.names import unknown_name_hint
from kbtool.knowledge.schema.visual import Symmetry
from kbtool.sensors.bop import Estimate, GtPose


@dataclass(frozen=True)
class Thresholds:
    """When an estimate counts as correct.

    Attributes:
        te: translation error [m].
        re_deg: rotation error [deg].
        add: ADD(-S) as a fraction of the object's diameter.
    """

    te: float = 0.02
    re_deg: float = 10.0
    add: float = 0.10


@dataclass
class Match:
    """One ground-truth pose and the estimate matched to it (if any)."""

    im_id: int
    obj_id: int
    object: str
    instance: str | None
    found: bool
    te: float | None = None
    re_deg: float | None = None
    add_fraction: float | None = None
    metric: str = "ADD"
    success: bool = False
    add_success: bool = False


@dataclass
class Stats:
    """Errors and success rates over a group of matches."""

    name: str
    n_gt: int
    n_found: int
    te_mean: float | None
    te_median: float | None
    re_mean_deg: float | None
    re_median_deg: float | None
    add_mean: float | None
    success_rate: float
    add_success_rate: float


@dataclass
class EvaluationReport:
    """The result of an evaluation."""

    thresholds: Thresholds
    per_object: list[Stats]
    overall: Stats
    matches: list[Match] = field(default_factory=list)
    mean_time: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready view."""
        return {
            "thresholds": asdict(self.thresholds),
            "overall": asdict(self.overall),
            "per_object": [asdict(s) for s in self.per_object],
            "mean_time_per_image": self.mean_time,
            "matches": [asdict(m) for m in self.matches],
        }


def _stats(name: str, matches: list[Match]) -> Stats:
    found = [m for m in matches if m.found]

    def agg(values: list[float], fn: Any) -> float | None:
        return float(fn(values)) if values else None

    te = [m.te for m in found if m.te is not None]
    re = [m.re_deg for m in found if m.re_deg is not None]
    ad = [m.add_fraction for m in found if m.add_fraction is not None]
    n = len(matches)
    return Stats(
        name,
        n,
        len(found),
        agg(te, np.mean),
        agg(te, np.median),
        agg(re, np.mean),
        agg(re, np.median),
        agg(ad, np.mean),
        sum(m.success for m in matches) / n if n else 0.0,
        sum(m.add_success for m in matches) / n if n else 0.0,
    )


class _ObjectInfo:
    def __init__(self, kb: KnowledgeBase, instance: str) -> None:
        entry = kb.instance(instance)
        self.name = entry.knowledge.name
        rec = entry.knowledge.recognition
        self.symmetry = rec.symmetry
        # an xy object's yaw is not estimated: its rotation about the support
        # normal (the object's z) is not scored, as for a symmetry axis
        self.yaw_free = rec.state == "xy" and rec.symmetry.type == "none"
        if self.yaw_free:
            self.symmetry = Symmetry(type="continuous", axis=[0.0, 0.0, 1.0])
        mesh = kb.geometry(instance).mesh
        self.points = model_points(mesh, 1000, seed=0)
        self.diameter = diameter(mesh)


def _gt_instance(
    g: GtPose, kb: KnowledgeBase, by_id: dict[int, str], path: Path | None, key: str
) -> str:
    """The knowledge instance a ground-truth pose is of."""
    if g.instance is not None:
        if g.instance not in kb.instances:
            raise LookupKbError(
                f"ground-truth instance '{g.instance}' is not in the knowledge",
                path=path,
                key=f"{key}.instance",
                code="unknown-instance",
                hint=unknown_name_hint(g.instance, set(kb.instances))
                + "; or give the knowledge the set was made from (--kb)",
            )
        entry = kb.instance(g.instance)
        if entry.knowledge.bop_id is not None and entry.knowledge.bop_id != g.obj_id:
            raise LookupKbError(
                f"ground-truth obj_id {g.obj_id} disagrees with instance '{g.instance}' "
                f"(bop_id {entry.knowledge.bop_id})",
                path=path,
                key=f"{key}.obj_id",
                code="unknown-obj-id",
                hint="give the knowledge the set was made from (--kb)",
            )
        return g.instance
    inst = by_id.get(g.obj_id)
    if inst is None:
        known = ", ".join(str(i) for i in sorted(by_id)) or "none"
        raise LookupKbError(
            f"ground-truth obj_id {g.obj_id} is not a bop_id in the knowledge (bop_ids: {known})",
            path=path,
            key=f"{key}.obj_id",
            code="unknown-obj-id",
            hint="give the knowledge the set was made from (--kb)",
        )
    return inst


def evaluate(
    estimates: list[Estimate],
    gt: dict[int, list[GtPose]],
    kb: KnowledgeBase,
    thresholds: Thresholds | None = None,
    objects: list[str] | None = None,
    gt_path: Path | None = None,
) -> EvaluationReport:
    """Score estimates against ground truth.

    Each ground-truth pose is matched with the highest-scoring estimate of the
    same object (and instance, when both name it) in the same image; a pose
    with no estimate counts as a failure.

    Args:
        estimates: the estimates.
        gt: image id -> ground-truth poses (an image set's ``scene_gt.json``).
        kb: the knowledge base that defines the objects (``bop_id``).
        thresholds: success thresholds.
        objects: object names to score (default: every object in the ground truth).
        gt_path: the ``scene_gt.json`` the ground truth was read from (for errors).

    Raises:
        LookupKbError: a ground-truth instance name or object id is not in the
            knowledge (``unknown-instance``, ``unknown-obj-id``); the error
            names ``gt_path`` and the entry's key.
    """
    th = thresholds or Thresholds()
    by_id: dict[int, str] = {}
    for name, entry in kb.instances.items():
        if entry.knowledge.bop_id is not None:
            by_id.setdefault(entry.knowledge.bop_id, name)
    infos: dict[str, _ObjectInfo] = {}
    matches: list[Match] = []
    used: set[int] = set()
    for im_id in sorted(gt):
        for n, g in enumerate(gt[im_id]):
            inst = _gt_instance(g, kb, by_id, gt_path, f"{im_id}[{n}]")
            if objects is not None and kb.instance(inst).knowledge.name not in objects:
                continue
            info = infos.setdefault(inst, _ObjectInfo(kb, inst))
            cands = [
                (k, e)
                for k, e in enumerate(estimates)
                if k not in used
                and e.im_id == im_id
                and e.obj_id == g.obj_id
                and (e.instance is None or g.instance is None or e.instance == g.instance)
            ]
            m = Match(im_id, g.obj_id, info.name, g.instance, found=bool(cands))
            if cands:
                k, e = max(cands, key=lambda c: c[1].score)
                used.add(k)
                T_est, T_gt = make_transform(e.R_m2c, e.t_m2c), g.T_m2c
                te, re = pose_errors(T_est, T_gt, info.symmetry)
                symmetric = info.symmetry.type != "none" and not info.yaw_free
                if info.yaw_free:  # ADD against the truth turned to the estimate's yaw
                    T_yaw = T_gt @ best_symmetry(T_est, T_gt, info.symmetry)
                    dist = add(info.points, T_est, T_yaw)
                else:
                    dist = (adds if symmetric else add)(info.points, T_est, T_gt)
                m.te, m.re_deg = te, float(np.degrees(re))
                m.metric = "ADD-S" if symmetric else ("ADD (yaw free)" if info.yaw_free else "ADD")
                m.add_fraction = dist / info.diameter if info.diameter > 0 else None
                m.success = te < th.te and m.re_deg < th.re_deg
                m.add_success = m.add_fraction is not None and m.add_fraction < th.add
            matches.append(m)
    groups: dict[str, list[Match]] = {}
    for m in matches:
        groups.setdefault(m.object, []).append(m)
    times = {e.im_id: e.time for e in estimates if e.time >= 0}
    return EvaluationReport(
        th,
        [_stats(n, ms) for n, ms in sorted(groups.items())],
        _stats("overall", matches),
        matches,
        float(np.mean(list(times.values()))) if times else None,
    )
