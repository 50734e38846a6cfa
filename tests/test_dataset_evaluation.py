"""kbtool.evaluation.dataset_evaluation: per-scene and total scores over a BOP dataset."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.evaluation.dataset_evaluation import evaluate_dataset
from kbtool.sensors.bop import Estimate
from kbtool.sensors.bop_dataset import open_bop_dataset

from .bop_fixtures import make_bop_dataset
from .conftest import SAMPLE


@pytest.mark.parametrize("models_info", [True, False])
def test_ground_truth_as_estimates_scores_full_marks(tmp_path, kitchen_kb, models_info):
    ds = open_bop_dataset(make_bop_dataset(tmp_path / "ds", SAMPLE, models_info=models_info))
    ests = []
    for scene, s in ds.scenes():
        for im_id, gts in (s.gt or {}).items():
            for g in gts:
                if g.obj_id == 1:  # the cup, turned about its symmetry axis
                    c, sn = np.cos(0.7), np.sin(0.7)
                    Rz = np.array([[c, -sn, 0], [sn, c, 0], [0, 0, 1]])
                    ests.append(Estimate(im_id, 1, 1.0, g.R_m2c @ Rz, g.t_m2c, 0.1, scene_id=scene))
    rep = evaluate_dataset(ests, ds, kitchen_kb, objects=["cup"])
    assert set(rep.per_scene) == {48, 49}
    assert rep.total.overall.n_gt == 5
    assert rep.total_recall["AR_MSSD"] == pytest.approx(1.0)
    assert rep.total_recall["AR_MSPD"] == pytest.approx(1.0)
    # one scene's estimates moved 3 cm: that scene's recall drops, the other's stays
    moved = [
        Estimate(e.im_id, e.obj_id, e.score, e.R_m2c, e.t_m2c + [0.03, 0, 0], e.time, scene_id=49)
        if e.scene_id == 49
        else e
        for e in ests
    ]
    rep = evaluate_dataset(moved, ds, kitchen_kb, objects=["cup"])
    assert rep.per_scene[48][1]["AR_MSSD"] == pytest.approx(1.0)
    assert rep.per_scene[49][1]["AR_MSSD"] < 1.0
    assert rep.to_dict()["per_scene"]["49"]["overall"]["success_rate"] == 0.0
