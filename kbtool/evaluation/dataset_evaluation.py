"""Evaluating estimates over the scenes of a BOP dataset: per scene and in total.

Per scene the translation/rotation errors and ADD(-S) of
:func:`kbtool.evaluation.evaluate.evaluate`, beside the BOP recalls AR_MSSD and
AR_MSPD (:mod:`kbtool.evaluation.bop_recall`).  Model points, diameters and
symmetries come from the dataset (``models/obj_*.ply``, ``models_info.json``)
when it has them, else from the knowledge (the object's mesh and symmetry).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any, cast

import numpy as np

from kbtool.errors import UsageError
from kbtool.evaluation.bop_recall import Candidate, mspd, mssd, recall, symmetry_transforms
from kbtool.evaluation.evaluate import EvaluationReport, Thresholds, _stats, evaluate
from kbtool.evaluation.metrics import diameter, model_points, symmetry_about
from kbtool.geometry.transforms import make_transform
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.sensors.bop import Estimate

#: Model points used for MSSD/MSPD (BOP uses the model's vertices; a sample keeps it fast).
N_POINTS = 1000


@dataclass
class _Model:
    points: np.ndarray
    diameter: float
    syms: np.ndarray


@dataclass
class DatasetReport:
    """Per-scene and total scores.

    Attributes:
        per_scene: scene id -> (the error report, the BOP recalls).
        total: every scene's matches together.
        total_recall: AR_MSSD, AR_MSPD and AR over every scene.
    """

    per_scene: dict[int, tuple[EvaluationReport, dict[str, float]]]
    total: EvaluationReport
    total_recall: dict[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready view."""
        return {
            "total": self.total.to_dict() | {"bop": self.total_recall},
            "per_scene": {
                str(s): {"overall": asdict(r.overall), "bop": b}
                for s, (r, b) in sorted(self.per_scene.items())
            },
        }


def _models(dataset: Any, kb: KnowledgeBase, obj_ids: set[int]) -> dict[int, _Model]:
    import trimesh

    by_id = {
        e.knowledge.bop_id: n for n, e in kb.instances.items() if e.knowledge.bop_id is not None
    }
    out = {}
    for obj_id in sorted(obj_ids):
        info = dataset.models_info.get(obj_id)
        path = dataset.model_path(obj_id)
        inst = by_id.get(obj_id)
        if path is not None:
            mesh = cast("trimesh.Trimesh", trimesh.load(path, force="mesh"))
            mesh.apply_scale(0.001)  # BOP models are in millimetres
        elif inst is not None:
            mesh = kb.geometry(inst).mesh
        else:
            raise UsageError(
                f"object {obj_id} has no model in the dataset and no bop_id in the knowledge",
                hint="give the knowledge the dataset's objects, or the dataset's models/",
            )
        if info is not None:
            syms = symmetry_transforms(info.symmetries_discrete, info.symmetries_continuous)
            dia = info.diameter
        else:
            sym = kb.instance(inst).knowledge.recognition.symmetry if inst else None
            cont = (
                [(np.asarray(sym.axis), np.asarray(sym.offset))]
                if sym and sym.type == "continuous"
                else []
            )
            disc = np.zeros((0, 4, 4))
            if sym is not None and sym.type == "discrete":
                disc = np.stack(
                    [
                        symmetry_about(
                            np.asarray(sym.axis), np.asarray(sym.offset), 2 * np.pi * k / sym.order
                        )
                        for k in range(1, sym.order)
                    ]
                )
            syms = symmetry_transforms(disc, cont)
            dia = diameter(mesh)
        out[obj_id] = _Model(model_points(mesh, N_POINTS, seed=0), dia, syms)
    return out


def evaluate_dataset(
    estimates: list[Estimate],
    dataset: Any,
    kb: KnowledgeBase,
    thresholds: Thresholds | None = None,
    objects: list[str] | None = None,
) -> DatasetReport:
    """Score estimates (with scene ids) against every scene of a BOP dataset.

    Raises:
        UsageError: a scene has no ground truth, or an object has no model.
    """
    per_scene: dict[int, tuple[EvaluationReport, dict[str, float]]] = {}
    all_matches = []
    cands: list[Candidate] = []
    n_gt: dict[tuple[int, int, int], int] = {}
    names = None
    if objects is not None:
        names = {e.knowledge.bop_id for e in kb.instances.values() if e.knowledge.name in objects}
    obj_ids = {g.obj_id for _, s in dataset.scenes() for gts in (s.gt or {}).values() for g in gts}
    models = _models(dataset, kb, obj_ids if names is None else obj_ids & names)
    width = int((dataset.camera or {}).get("width", 640))
    for scene_id, s in dataset.scenes():
        if s.gt is None:
            raise UsageError(f"scene {scene_id} has no scene_gt.json", path=s.root)
        ests = [e for e in estimates if e.scene_id == scene_id]
        report = evaluate(ests, s.gt, kb, thresholds, objects)
        all_matches.extend(report.matches)
        scene_cands: list[Candidate] = []
        scene_n: dict[tuple[int, int, int], int] = {}
        for im_id, gts in s.gt.items():
            for g in gts:
                if g.obj_id in models:
                    key = (scene_id, im_id, g.obj_id)
                    scene_n[key] = scene_n.get(key, 0) + 1
        for e in ests:
            key = (scene_id, e.im_id, e.obj_id)
            if key not in scene_n:
                continue
            m = models[e.obj_id]
            T_est = make_transform(e.R_m2c, e.t_m2c)
            gts = [g for g in s.gt[e.im_id] if g.obj_id == e.obj_id]
            K = s.cameras[e.im_id].K if e.im_id in s.cameras else s.camera_of(e.im_id).K
            scene_cands.append(
                Candidate(
                    key,
                    e.score,
                    np.array([mssd(T_est, g.T_m2c, m.points, m.syms) for g in gts]),
                    np.array([mspd(T_est, g.T_m2c, m.points, m.syms, K) for g in gts]),
                )
            )
        dia = {k: m.diameter for k, m in models.items()}
        per_scene[scene_id] = (report, recall(scene_cands, scene_n, dia, width))
        cands.extend(scene_cands)
        n_gt.update(scene_n)
    th = thresholds or Thresholds()
    times = {(e.scene_id, e.im_id): e.time for e in estimates if e.time >= 0}
    total = EvaluationReport(
        th,
        [
            _stats(n, [m for m in all_matches if m.object == n])
            for n in sorted({m.object for m in all_matches})
        ],
        _stats("overall", all_matches),
        all_matches,
        float(np.mean(list(times.values()))) if times else None,
    )
    dia = {k: m.diameter for k, m in models.items()}
    return DatasetReport(per_scene, total, recall(cands, n_gt, dia, width))
