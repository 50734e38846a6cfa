"""kbtool.vision.object_verdict: one object's result judged from its filter estimate."""

from __future__ import annotations

import time

import numpy as np
import pytest

from kbtool.geometry.transforms import make_transform, rpy_to_matrix
from kbtool.knowledge.viewpoints import look_at
from kbtool.vision.object_verdict import Check, object_result
from kbtool.vision.particle_filter import Estimate
from tests.test_camera_localization import _ctx
from tests.test_self_localization import _kb


def _check() -> Check:
    return Check(0.0, None, None, np.zeros((0, 3)), lambda T: np.zeros(len(T)))


@pytest.fixture
def block(tmp_path):
    """The block's knowledge: max_std_position 0.02 m, max_std_rotation 0.05 rad."""
    return _kb(tmp_path, (0.5, 0.4, 0.4)).instance("block").knowledge


def test_a_tight_estimate_is_recognised_with_its_camera_frame_pose(block):
    T_world_cam = look_at(np.array([-1.0, 0.2, 1.0]), np.zeros(3))
    T = make_transform(rpy_to_matrix([0.0, 0.1, 0.3]), [0.1, -0.1, 0.2])
    est = Estimate(T, np.full(6, 0.005), 0.3, 0, 7)
    cues = {"shape": 0.5, "edges": 0.4}
    t0 = time.perf_counter()
    r = object_result("block", block, _ctx(T_world_cam), est, cues, _check(), t0, T)
    assert r.recognized and r.reason == ""
    assert (r.instance, r.object, r.obj_id) == ("block", block.name, block.bop_id)
    assert r.score == pytest.approx(0.2) and r.likelihoods == cues
    assert r.iterations == 7 and r.top_weight == 0.3
    assert 0.0 <= r.seconds <= time.perf_counter() - t0
    np.testing.assert_allclose(r.T_cam_object, np.linalg.inv(T_world_cam) @ T, atol=1e-12)


def test_planar_states_have_two_positions_six_dof_three(block):
    """The same third std is a yaw (under 0.05 rad) for xy_yaw, a height (over 2 cm) for 6dof."""
    ctx, cues = _ctx(np.eye(4)), {"shape": 0.9}
    planar = Estimate(np.eye(4), np.array([0.01, 0.01, 0.04]), 0.3, 0, 5)
    assert object_result("block", block, ctx, planar, cues, _check(), 0.0, np.eye(4)).recognized
    six = Estimate(np.eye(4), np.array([0.01, 0.01, 0.04, 0.0, 0.0, 0.2]), 0.3, 0, 5)
    r = object_result("block", block, ctx, six, cues, _check(), 0.0, np.eye(4))
    assert not r.recognized
    assert r.reason == "position std 0.040 m > 0.02 m; rotation std 0.200 rad > 0.05 rad"


def test_no_cue_scores_zero_and_a_scattered_posterior_is_not_recognised(block):
    est = Estimate(np.eye(4), np.zeros(6), 1.0, 0, 1, mode_mass=0.3)
    r = object_result("block", block, _ctx(np.eye(4)), est, {}, _check(), 0.0, np.eye(4))
    assert r.score == 0.0 and not r.recognized
    assert r.reason == "only 0.30 of the weight near the best particle (< 0.5)"


def test_an_object_is_no_surer_than_the_camera_it_was_seen_from(block):
    from kbtool.vision.object_verdict import with_camera

    T_world_cam = look_at(np.array([-1.0, 0.0, 1.0]), np.zeros(3))
    T = make_transform(np.eye(3), [0.0, 0.0, 0.0])  # 1.41 m from the camera
    ctx, cues = _ctx(T_world_cam), {"shape": 0.9}

    def result():
        est = Estimate(T, np.array([0.004, 0.003]), 0.3, 0, 5)
        return object_result("block", block, ctx, est, cues, _check(), 0.0, T)

    # a known camera, or one off by 5 mm and 5 mrad (0.9 cm at 1.41 m): still confident
    assert with_camera(result(), 0.02, (0.0, 0.0), T_world_cam).recognized
    assert with_camera(result(), 0.02, (0.005, 0.005), T_world_cam).recognized
    r = with_camera(result(), 0.02, (0.03, 0.0), T_world_cam)
    assert not r.recognized and r.reason.startswith("the camera itself is uncertain by 3.0 cm")
    six = Estimate(T, np.array([0.004, 0.003, 0.019, 0.0, 0.0, 0.0]), 0.3, 0, 5)
    r6 = object_result("block", block, ctx, six, cues, _check(), 0.0, T)
    assert r6.recognized  # its own 1.9 cm height std passes; with 1 cm of camera it does not
    assert not with_camera(r6, 0.02, (0.01, 0.0), T_world_cam).recognized


def test_the_knowledge_cue_rule_out_ratio_decides_whether_a_rival_is_separated(block):
    """A rival the edges find 30 times less likely: ruled out at 0.05, not at 0.01."""
    from kbtool.vision.confidence import SecondMode

    T = np.eye(4)
    est = Estimate(T, np.full(6, 0.005), 0.3, 0, 7)
    cues, rival = {"shape": 0.1, "edges": 0.6}, {"shape": 0.9, "edges": 0.02}
    best = float(np.sum(np.log(list(cues.values()))))
    other = SecondMode(
        make_transform(np.eye(3), [0.3, 0.0, 0.0]),
        float(np.sum(np.log(list(rival.values())))),
        None,  # the search itself is not needed by the verdict
        None,  # the search itself is not needed by the verdict
    )
    check = Check(best, other, rival, np.zeros((0, 3)), lambda T: np.zeros(len(T)))
    ctx = _ctx(look_at(np.array([-1.0, 0.2, 1.0]), np.zeros(3)))
    assert object_result("block", block, ctx, est, cues, check, 0.0, T).recognized
    edges = block.visual.edges.model_copy(update={"rule_out_ratio": 0.01})
    visual = block.visual.model_copy(update={"edges": edges})
    strict = block.model_copy(update={"visual": visual})
    r = object_result("block", strict, ctx, est, cues, check, 0.0, T)
    assert not r.recognized and "scores 0.30 of the estimate" in r.reason
