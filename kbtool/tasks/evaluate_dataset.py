"""``evaluate`` over a BOP dataset: read results and scenes, score per scene and in total."""

from __future__ import annotations

from pathlib import Path

from kbtool.evaluation.dataset_evaluation import DatasetReport, evaluate_dataset
from kbtool.evaluation.evaluate import Thresholds
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.sensors.bop import read_results
from kbtool.sensors.bop_dataset import open_bop_dataset, parse_scenes
from kbtool.sensors.frame_selection import FrameSelection


def evaluate_bop_dataset(
    kb: KnowledgeBase,
    results: Path,
    root: Path,
    split: str = "test",
    scenes: str | None = None,
    thresholds: Thresholds | None = None,
    objects: list[str] | None = None,
    frames: FrameSelection | None = None,
) -> DatasetReport:
    """Score a results file (kbtool JSON or BOP CSV, with scene ids) against a BOP dataset.

    Args:
        kb: the knowledge of the dataset's objects (``bop_id``).
        results: the estimates.
        root: the dataset root.
        split: the split folder.
        scenes: scene ids as ``48,49`` or ``48-50`` (None: all).
        thresholds: success thresholds of the error report.
        objects: object names to score (default: all).
        frames: the images to score (None: all); estimates of others are left out.

    Raises:
        UsageError: a missing split or scene, a scene without ground truth.
        InputFileError, KnowledgeError: unreadable results or dataset files.
    """
    dataset = open_bop_dataset(root, split, parse_scenes(scenes))
    estimates = read_results(results)
    if frames is not None and not frames.everything:
        dataset = frames.apply(dataset)
        kept = {(sid, e.im_id) for sid, s in dataset.scenes() for e in s.entries}
        estimates = [e for e in estimates if (e.scene_id, e.im_id) in kept]
    return evaluate_dataset(estimates, dataset, kb, thresholds, objects)
