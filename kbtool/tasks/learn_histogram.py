"""``learn-histogram``: learn colour knowledge and store it under a lighting condition."""

from __future__ import annotations

import datetime as _dt
import hashlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from kbtool.errors import LookupKbError, UsageError
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.knowledge.histogram_store import store_condition
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.names import unknown_name_hint
from kbtool.knowledge.schema.state import Provenance, SourceImage
from kbtool.knowledge.schema.visual import HistogramBins, HistogramLayout
from kbtool.reports.plots import histogram_plot
from kbtool.sensors.frame_selection import FrameSelection
from kbtool.sensors.image_sets import open_image_set
from kbtool.tasks.counted_frames import counted
from kbtool.vision.color_cue import bhattacharyya
from kbtool.vision.histogram_learning import (
    LearnedHistogram,
    Sample,
    learn,
    samples_from_masks,
    samples_from_roi,
    samples_from_set,
)

#: Below this object-vs-background distance the object is hard to tell apart.
SEPARABILITY_WARNING = 0.3

DEFAULT_CONDITION = "normal"
"""The lighting condition learned when none is named."""


@dataclass(frozen=True)
class SampleSource:
    """Where the object's pixels come from: exactly one of ``masks``, ``roi`` or ``pose_from``.

    Attributes:
        images: the sample images (with ``masks`` or ``roi``).
        masks: one mask image per sample image (non-zero = object).
        roi: ``(x, y, w, h)`` rectangle of the object in every image [px].
        pose_from: an image set; the object's model is projected at its
            ground-truth (or world-state) pose.
        frames: which frames of ``pose_from`` to learn from (None: all).
    """

    images: tuple[Path, ...] = ()
    masks: tuple[Path, ...] = ()
    roi: tuple[int, int, int, int] | None = None
    pose_from: Path | None = None
    frames: FrameSelection | None = None

    def __post_init__(self) -> None:
        given = sum((bool(self.masks), self.roi is not None, self.pose_from is not None))
        if given != 1:
            raise UsageError(
                "give exactly one of --mask, --roi or --pose-from",
                hint="masks per image, one rectangle, or an image set with poses",
            )
        if self.pose_from is None and not self.images:
            raise UsageError("no sample images given", hint="list the images after OBJECT")


def collect_samples(
    kb: KnowledgeBase,
    instance: str,
    source: SampleSource,
    limits: Limits = DEFAULT_LIMITS,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[list[Sample], str]:
    """The samples of a source, and how their pixels were chosen (for the provenance).

    ``progress`` is called with (frames read, frames) as each frame of
    ``pose_from`` is read.
    """
    cap = limits.max_image_pixels
    if source.pose_from is not None:
        image_set = (source.frames or FrameSelection()).apply(open_image_set(source.pose_from))
        samples = samples_from_set(counted(image_set, progress), kb, instance)
        return samples, f"pose-from {source.pose_from}"
    if source.masks:
        return samples_from_masks(list(source.images), list(source.masks), cap), "mask"
    assert source.roi is not None
    roi_text = ",".join(str(v) for v in source.roi)
    return samples_from_roi(list(source.images), source.roi, cap), f"roi {roi_text}"


def learn_from(
    kb: KnowledgeBase,
    name: str,
    source: SampleSource,
    condition: str = DEFAULT_CONDITION,
    bins: tuple[int, int, int] | None = None,
    plot: Path | None = None,
    progress: Callable[..., None] | None = None,
) -> LearnReport:
    """Collect the samples of a source, learn and store the histogram, optionally plot it.

    ``progress`` is called with (steps done, steps total, phase): ``reading
    frames`` (per frame of ``pose_from``), ``learning``, ``plotting``.

    Raises:
        LookupKbError: unknown object.
        InputFileError: unreadable images or masks, or an empty region.
        UsageError: bins that disagree with the object's other conditions.
    """
    instance = resolve_object(kb, name)

    def frames(done: int, total: int) -> None:
        if progress is not None:
            progress(done, total, "reading frames")

    samples, region = collect_samples(kb, instance, source, progress=frames)
    if progress is not None:
        progress(0, 1, "learning")
    report = learn_histogram(kb, instance, samples, condition, region, bins)
    report.warnings.extend(misfit_warnings(samples))
    if plot is not None:
        if progress is not None:
            progress(0, 1, "plotting")
        cue = kb.instance(instance).knowledge.visual.color
        title = f"{report.object} / {report.condition}"
        histogram_plot(plot, report.learned, title, samples, cue)
    return report


#: A sample whose mask has more than this share of depth misfits is warned about.
MISFIT_WARNING = 0.05


def misfit_warnings(samples: list[Sample]) -> list[str]:
    """Warnings for samples whose mask includes pixels whose depth does not fit the object."""
    bad = [s for s in samples if s.misfit > MISFIT_WARNING]
    if not bad:
        return []
    worst = max(bad, key=lambda s: s.misfit)
    return [
        f"{len(bad)} of {len(samples)} training images have more than {MISFIT_WARNING:.0%} of "
        f"the object's pixels at a depth that does not fit it (worst {worst.misfit:.0%}, "
        f"{Path(worst.name).name}): unknown clutter in front of the object, or a wrong pose, "
        "is being learned as the object's colour; check those images, or learn from --mask"
    ]


@dataclass
class LearnReport:
    """What was learned and where it went.

    Attributes:
        instance: the instance whose knowledge was used.
        object: the object's name.
        condition: the lighting condition.
        sidecar: the histogram file written.
        object_edited: whether the object file gained a line.
        learned: the histogram and its separability.
        distances: other condition -> Bhattacharyya distance to the new one.
        warnings: human-readable warnings (poor separability).
        samples: how many sample images were learned from.
        cue_enabled: the object's colour cue was off and is now switched on.
    """

    instance: str
    object: str
    condition: str
    sidecar: Path
    object_edited: bool
    learned: LearnedHistogram
    distances: dict[str, float] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    samples: int = 0
    cue_enabled: bool = False


def resolve_object(kb: KnowledgeBase, name: str) -> str:
    """The instance for an instance or object name.

    Raises:
        LookupKbError: neither an instance nor an object of the knowledge.
    """
    if name in kb.instances:
        return name
    for inst, entry in kb.instances.items():
        if entry.knowledge.name == name:
            return inst
    names = set(kb.instances) | {e.knowledge.name for e in kb.instances.values()}
    raise LookupKbError(
        f"unknown object '{name}'", path=kb.path, hint=unknown_name_hint(name, names)
    )


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def learn_histogram(
    kb: KnowledgeBase,
    name: str,
    samples: list[Sample],
    condition: str,
    region: str,
    bins: tuple[int, int, int] | None = None,
) -> LearnReport:
    """Learn a histogram from samples and store it as a condition of the object.

    Args:
        kb: the knowledge base.
        name: instance or object name.
        samples: the images with the object's pixels.
        condition: lighting condition name.
        region: how the pixels were chosen (for the provenance).
        bins: (h, s, v) bin counts, default the object's.

    Raises:
        LookupKbError: unknown object.
        InputFileError: a mask of the wrong size, or an empty region.
        UsageError: bins that disagree with the object's other conditions.
        KnowledgeError: the object file cannot be edited safely.
    """
    instance = resolve_object(kb, name)
    entry = kb.instance(instance)
    cue = entry.knowledge.visual.color
    layout = HistogramLayout(bins=cue.bins, ranges=cue.ranges, achromatic=cue.achromatic)
    if bins is not None:
        layout = layout.model_copy(update={"bins": HistogramBins(h=bins[0], s=bins[1], v=bins[2])})
    learned = learn(samples, layout)
    distances = {}
    if layout.bins == cue.bins:
        for c in cue.conditions:
            if c.name != condition:
                ref = entry.histogram(c.name)
                distances[c.name] = float(bhattacharyya(ref[None], learned.values[None])[0])
    images = []
    for s, px in zip(samples, learned.pixels, strict=True):
        p = Path(s.name)
        images.append(
            SourceImage(path=s.name, sha256=_sha256(p) if p.is_file() else "0" * 64, pixels=px)
        )
    stamp = _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z")
    prov = Provenance(date=stamp, images=images, region=region)
    stored = store_condition(
        entry.path,
        condition,
        layout,
        learned.values,
        prov,
        round(learned.separability, 4),
        kb.root,
        lock_root=kb.write_root,
    )
    warnings = []
    if learned.separability < SEPARABILITY_WARNING:
        warnings.append(
            f"'{entry.knowledge.name}' is hard to tell from its surroundings by colour "
            f"(Bhattacharyya distance {learned.separability:.2f} < {SEPARABILITY_WARNING}); "
            "rely on other cues or learn under better light"
        )
    return LearnReport(
        instance,
        entry.knowledge.name,
        condition,
        stored.sidecar,
        stored.object_edited,
        learned,
        distances,
        warnings,
        len(samples),
        stored.cue_enabled,
    )
