"""One object's result from its filter estimate: the confidence verdict and the record.

:class:`kbtool.vision.recognition.Recognizer` runs the particle filter and the
second-mode search; :func:`object_result` turns what they found (a
:class:`Check` beside the estimate and its cue likelihoods) into an
:class:`~kbtool.vision.recognition_types.ObjectResult` judged by the
knowledge's confidence thresholds (:func:`kbtool.vision.confidence.confidence_reasons`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from kbtool.knowledge.schema import ObjectKnowledge
from kbtool.vision.confidence import SecondMode, confidence_reasons
from kbtool.vision.cue_contrast import CueContrast
from kbtool.vision.frame_context import FrameContext
from kbtool.vision.frame_doubts import camera_doubt
from kbtool.vision.particle_filter import Estimate
from kbtool.vision.recognition_types import ObjectResult


@dataclass
class Check:
    """What the confidence checks need beyond the estimate.

    Attributes:
        best_log_likelihood: summed log-likelihood of the estimate's best particle.
        second: the best hypothesis away from the estimate, if any.
        second_cues: cue -> likelihood there.
        points: (P, 3) the measured points the object was scored on, world frame [m].
        log_likelihood: (N, 4, 4) poses -> (N,) the summed cue log-likelihoods used.
        contrasts: cue -> the second hypothesis against the estimate, with the
            cue's noise (:mod:`kbtool.vision.cue_contrast`; None: not measured).
        log_prior_ratio: log of the position prior at the second hypothesis over
            that at the estimate (0: a uniform start, no prior).
    """

    best_log_likelihood: float
    second: SecondMode | None
    second_cues: dict[str, float] | None
    points: np.ndarray
    log_likelihood: Callable[[np.ndarray], np.ndarray]
    contrasts: dict[str, CueContrast] | None = None
    log_prior_ratio: float = 0.0


def object_result(
    name: str,
    knowledge: ObjectKnowledge,
    ctx: FrameContext,
    est: Estimate,
    cues: dict[str, float],
    check: Check,
    t0: float,
    T_world: np.ndarray,
) -> ObjectResult:
    """The result of one object in one frame, judged by its knowledge's thresholds.

    Args:
        name: the instance.
        knowledge: its object's knowledge (name, BOP id, confidence thresholds).
        ctx: the frame (its camera pose gives ``T_cam_object``).
        est: the filter's estimate; ``len(est.std)`` of 2 or 3 is a planar
            state (two positions), else 6-DoF (three).
        cues: cue -> likelihood at the best particle.
        check: the second mode and best log-likelihood beside the estimate.
        t0: ``time.perf_counter()`` when the object's search began [s].
        T_world: (4, 4) the pose reported, world frame [m] (the estimate, or a
            fixed landmark's known pose).
    """
    conf = knowledge.recognition.confidence
    n_pos = 2 if len(est.std) in (2, 3) else 3  # xy, xy_yaw: 2 positions; 6dof: 3
    visual = knowledge.visual
    rule_out = {
        "shape": visual.shape.rule_out_ratio,
        "color": visual.color.rule_out_ratio,
        "edges": visual.edges.rule_out_ratio,
    }
    reasons = confidence_reasons(
        est,
        n_pos,
        cues,
        conf,
        check.second,
        check.second_cues,
        check.best_log_likelihood,
        rule_out,
        check.contrasts,
        check.log_prior_ratio,
    )
    return result_record(name, knowledge, ctx, est, cues, reasons, t0, T_world)


def result_record(
    name: str,
    knowledge: ObjectKnowledge,
    ctx: FrameContext,
    est: Estimate,
    cues: dict[str, float],
    reasons: list[str],
    t0: float,
    T_world: np.ndarray,
) -> ObjectResult:
    """The :class:`ObjectResult` of an estimate already judged (``reasons`` empty: confident).

    Args:
        name: the instance.
        knowledge: its object's knowledge (name and BOP id).
        ctx: the frame (its camera pose gives ``T_cam_object``).
        est: the estimate (spread, top weight, iterations).
        cues: cue -> likelihood at the best particle; their product is the score.
        reasons: why the result is not confident.
        t0: ``time.perf_counter()`` when the object's search began [s].
        T_world: (4, 4) the pose reported, world frame [m].
    """
    score = float(np.prod(list(cues.values()))) if cues else 0.0
    return ObjectResult(
        name,
        knowledge.name,
        knowledge.bop_id,
        not reasons,
        "; ".join(reasons),
        T_world,
        ctx.T_cam_world @ T_world,
        est.std,
        est.top_weight,
        score,
        cues,
        est.iterations,
        time.perf_counter() - t0,
    )


def with_camera(
    obj: ObjectResult,
    max_std_position: float,
    camera_spread: tuple[float, float],
    T_world_cam: np.ndarray,
) -> ObjectResult:
    """``obj`` judged with the camera's own spread too (updated in place).

    Not confident when the object's position std and the camera's spread at
    its distance, together, exceed ``max_std_position``
    (:func:`kbtool.vision.frame_doubts.camera_doubt`).

    Args:
        obj: the object's result; ``std`` of 2 or 3 is a planar state (two
            positions), else 6-DoF (three).
        max_std_position: the knowledge's confident limit [m].
        camera_spread: the camera's (position [m], rotation [rad]) spread
            (zeros: the camera is known).
        T_world_cam: (4, 4) the camera the object was scored from [m].
    """
    if not any(camera_spread):
        return obj
    std = np.asarray(obj.std)
    n_pos = 2 if len(std) in (2, 3) else 3
    distance = float(np.linalg.norm(obj.T_world_object[:3, 3] - T_world_cam[:3, 3]))
    why = camera_doubt(float(np.max(std[:n_pos])), camera_spread, distance, max_std_position)
    if why is not None:
        obj.recognized = False
        obj.reason = "; ".join(r for r in (obj.reason, why) if r)
    return obj


__all__ = ["Check", "object_result", "result_record", "with_camera"]
