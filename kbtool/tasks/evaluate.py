"""``evaluate``: score a results file against an image set's ground truth."""

from __future__ import annotations

from pathlib import Path

from kbtool.errors import UsageError
from kbtool.evaluation import evaluate as scoring
from kbtool.evaluation.evaluate import EvaluationReport, Thresholds
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.sensors.bop import read_results, write_bop_csv
from kbtool.sensors.frame_selection import FrameSelection
from kbtool.sensors.image_sets import open_image_set


def evaluate(
    kb: KnowledgeBase,
    results: Path | str,
    ground_truth: Path | str,
    thresholds: Thresholds | None = None,
    objects: list[str] | None = None,
    bop_csv: Path | str | None = None,
    frames: FrameSelection | None = None,
) -> EvaluationReport:
    """Score the estimates in ``results`` against the ground truth of an image set.

    Args:
        kb: the knowledge the set was made from (object diameters, symmetries).
        results: kbtool's results JSON or a BOP results CSV.
        ground_truth: an image set with ``scene_gt.json``.
        thresholds: when an estimate counts as correct (default: :class:`Thresholds`).
        objects: objects to score (default: all).
        bop_csv: also write the estimates here as a BOP results CSV.
        frames: the images to score (None: all); estimates of others are left out.

    Raises:
        UsageError: the set has no ground truth.
        InputFileError: unreadable results.
    """
    bop_csv = Path(bop_csv) if bop_csv is not None else None
    estimates = read_results(results)
    image_set = open_image_set(ground_truth)
    if frames is not None and not frames.everything:
        image_set = frames.apply(image_set)  # its ground truth too
        kept = set(image_set.im_ids)
        estimates = [e for e in estimates if e.im_id in kept]
    if image_set.gt is None:
        raise UsageError(
            f"image set '{ground_truth}' has no scene_gt.json",
            path=ground_truth,
            hint="evaluate against a set with ground truth, e.g. one from kbtool render",
        )
    report = scoring.evaluate(
        estimates,
        image_set.gt,
        kb,
        thresholds or Thresholds(),
        objects,
        gt_path=image_set.root / "scene_gt.json",
    )
    if bop_csv is not None:
        write_bop_csv(bop_csv, estimates)
    return report
