"""kbtool.evaluation.evaluate and the BOP results I/O: scoring and the BOP CSV."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.errors import InputFileError, LookupKbError
from kbtool.evaluation.evaluate import Thresholds, evaluate
from kbtool.geometry.transforms import rpy_to_matrix
from kbtool.sensors.bop import (
    Estimate,
    GtPose,
    read_bop_csv,
    read_results,
    write_bop_csv,
)


def gt_and_estimates():
    R = rpy_to_matrix([0.4, 0.1, -0.2])
    gt = {
        0: [
            GtPose(1, R, np.array([0.1, 0, 0.6]), "cup"),
            GtPose(2, R, np.array([-0.1, 0, 0.6]), "tea_bottle"),
        ],
        1: [GtPose(1, R, np.array([0.1, 0, 0.6]), "cup")],
    }
    spin = R @ rpy_to_matrix([0, 0, 1.2])  # cup turned about its own axis: still right
    ests = [
        Estimate(0, 1, 0.9, spin, np.array([0.1, 0.005, 0.6]), 0.4),
        Estimate(0, 1, 0.1, R, np.array([0.3, 0, 0.6]), 0.4),  # lower score: ignored
        Estimate(0, 2, 0.8, R, np.array([-0.1, 0.05, 0.6]), 0.4),
    ]  # 5 cm off
    return gt, ests


def test_scores_by_object(kitchen_kb):
    gt, ests = gt_and_estimates()
    r = evaluate(ests, gt, kitchen_kb)
    cup, bottle = r.per_object
    assert (cup.name, cup.n_gt, cup.n_found) == ("cup", 2, 1)
    assert cup.te_median == pytest.approx(0.005)
    assert cup.re_median_deg == pytest.approx(0.0, abs=1e-6)
    assert cup.success_rate == 0.5  # the second frame has no estimate
    assert bottle.te_median == pytest.approx(0.05) and bottle.success_rate == 0.0
    assert r.overall.n_gt == 3 and r.overall.success_rate == pytest.approx(1 / 3)
    assert r.mean_time == pytest.approx(0.4)
    assert [m.metric for m in r.matches if m.found] == ["ADD-S", "ADD-S"]


def test_thresholds_and_object_filter(kitchen_kb):
    gt, ests = gt_and_estimates()
    r = evaluate(ests, gt, kitchen_kb, Thresholds(te=0.06), objects=["tea_bottle"])
    assert [s.name for s in r.per_object] == ["tea_bottle"] and r.overall.success_rate == 1.0


def test_issue12_item14_unknown_obj_ids_and_instances_are_located(kitchen_kb, tmp_path):
    where = tmp_path / "scene_gt.json"
    gt = {0: [GtPose(99, np.eye(3), np.zeros(3))]}
    with pytest.raises(LookupKbError, match="obj_id 99") as e:
        evaluate([], gt, kitchen_kb, gt_path=where)
    assert (e.value.path, e.value.key, e.value.code) == (where, "0[0].obj_id", "unknown-obj-id")
    cup_id = kitchen_kb.instance("cup").knowledge.bop_id
    gt = {
        3: [
            GtPose(cup_id, np.eye(3), np.zeros(3), "cup"),
            GtPose(cup_id, np.eye(3), np.zeros(3), "cupp"),
        ]
    }
    with pytest.raises(LookupKbError) as e:
        evaluate([], gt, kitchen_kb, gt_path=where)
    assert (e.value.path, e.value.key, e.value.code) == (where, "3[1].instance", "unknown-instance")
    assert "did you mean 'cup'" in e.value.hint


def test_bop_csv_round_trip(tmp_path):
    _, ests = gt_and_estimates()
    p = tmp_path / "r.csv"
    write_bop_csv(p, ests)
    back = read_results(p)
    assert len(back) == 3
    for a, b in zip(ests, back, strict=True):
        np.testing.assert_allclose(a.R_m2c, b.R_m2c)
        np.testing.assert_allclose(a.t_m2c, b.t_m2c)
        assert (a.im_id, a.obj_id, a.score, a.time) == (b.im_id, b.obj_id, b.score, b.time)


def test_bad_results(tmp_path):
    p = tmp_path / "r.csv"
    p.write_text("a,b\n")
    with pytest.raises(InputFileError, match="not a BOP results CSV"):
        read_bop_csv(p)
    p.write_text("scene_id,im_id,obj_id,score,R,t,time\n0,0,1,0.5,1 0 0,0 0 0,-1\n")
    with pytest.raises(InputFileError) as e:
        read_bop_csv(p)
    assert e.value.line == 2
    j = tmp_path / "r.json"
    j.write_text("{}")
    with pytest.raises(InputFileError, match="no 'frames'"):
        read_results(j)
    with pytest.raises(InputFileError, match="does not exist"):
        read_results(tmp_path / "none.json")


def test_yaw_of_an_xy_object_is_not_scored():
    """The independent benchmark's handled mug (state xy, no symmetry): yaw is not estimated."""
    from pathlib import Path

    from kbtool.knowledge.knowledge_base import load_knowledge

    kb = load_knowledge(
        Path(__file__).resolve().parents[1] / "benchmarks" / "independent" / "knowledge"
    )
    R = rpy_to_matrix([0.6, 0.0, 0.3])
    t = np.array([0.0, 0.05, 0.7])
    gt = {0: [GtPose(11, R, t, "mug")]}
    turned = R @ rpy_to_matrix([0, 0, 1.0])  # the handle elsewhere, same place
    report = evaluate([Estimate(0, 11, 1.0, turned, t, 0.1)], gt, kb)
    m = report.matches[0]
    assert m.success and m.re_deg < 1e-6 and m.metric == "ADD (yaw free)"
    assert m.add_fraction < 1e-9
    tipped = R @ rpy_to_matrix([0.3, 0, 0])  # tipped over: that is scored
    assert not evaluate([Estimate(0, 11, 1.0, tipped, t, 0.1)], gt, kb).matches[0].success
