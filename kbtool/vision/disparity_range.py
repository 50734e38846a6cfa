"""The stereo disparity range a recognition run searches: options, then knowledge, then 0-128.

Each bound comes from the options (``--min-disparity`` / ``--max-disparity``) when
given, else from the union of the searched objects' ``recognition.disparity``
(smallest ``min``, largest ``max``), else from :class:`StereoParams`' defaults.
"""

from __future__ import annotations

from dataclasses import replace

from kbtool.errors import UsageError
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.vision.recognition_types import RecognitionOptions


def with_disparity_range(kb: KnowledgeBase, options: RecognitionOptions) -> RecognitionOptions:
    """The options with ``features.stereo.d_min``/``d_max`` set.

    Raises:
        UsageError: the resulting range is empty (``min >= max``) or negative.
    """
    names = options.objects
    if names is None:
        names = [n for n, e in kb.instances.items() if e.mobility == "movable"]
    ranges = [
        r
        for n in [*names, *options.localize]
        if n in kb.instances and (r := kb.instance(n).knowledge.recognition.disparity) is not None
    ]
    stereo = options.features.stereo
    lo, hi = options.disparity
    d_min = lo if lo is not None else min((r.min for r in ranges), default=stereo.d_min)
    d_max = hi if hi is not None else max((r.max for r in ranges), default=stereo.d_max)
    if d_min < 0 or d_max <= d_min:
        raise UsageError(
            f"disparity range {d_min}-{d_max} px is empty",
            key="--min-disparity",
            hint="--min-disparity must be at least 0 and below --max-disparity",
        )
    if (d_min, d_max) == (stereo.d_min, stereo.d_max):
        return options
    features = replace(options.features, stereo=replace(stereo, d_min=d_min, d_max=d_max))
    return replace(options, features=features)
