"""``learn-histogram``: learn colour knowledge and store it under a lighting condition."""

from __future__ import annotations

import datetime as _dt
import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kbtool.errors import LookupKbError
from kbtool.knowledge.checks.common import unknown_name_hint
from kbtool.knowledge.histogram_io import condition_values
from kbtool.knowledge.histogram_store import store_condition
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.schema.state import Provenance, SourceImage
from kbtool.knowledge.schema.visual import HistogramBins, HistogramLayout
from kbtool.vision.color_cue import bhattacharyya
from kbtool.vision.histogram_learning import LearnedHistogram, Sample, back_projection, learn

#: Below this object-vs-background distance the object is hard to tell apart.
SEPARABILITY_WARNING = 0.3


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
    """

    instance: str
    object: str
    condition: str
    sidecar: Path
    object_edited: bool
    learned: LearnedHistogram
    distances: dict[str, float] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)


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
                ref = condition_values(entry.path, c)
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
        entry.path, condition, layout, learned.values, prov, round(learned.separability, 4), kb.root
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
    )


def histogram_plot(
    path: Path, report: LearnReport, samples: list[Sample], layout: HistogramLayout
) -> None:
    """Save a PNG: the histogram as bars, and each sample's back-projection (ratio histogram)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = min(len(samples), 6)
    fig, axes = plt.subplots(1, n + 1, figsize=(4 * (n + 1), 3.6))
    axes = np.atleast_1d(axes)
    v = report.learned.values
    axes[0].bar(np.arange(len(v)), v, width=1.0, color="tab:red")
    axes[0].bar(np.arange(len(v)), -report.learned.background, width=1.0, color="tab:gray")
    axes[0].set_title(f"{report.object} / {report.condition} (red) vs background (grey)")
    axes[0].set_xlabel("bin (H-major, then S, V; white, black last)")
    for k in range(n):
        bp = back_projection(samples[k].bgr, report.learned.object_probability(), layout)
        axes[k + 1].imshow(bp, cmap="gray", vmin=0, vmax=1)
        axes[k + 1].contour(samples[k].mask, levels=[0.5], colors="r", linewidths=0.8)
        axes[k + 1].set_title(Path(samples[k].name).name or f"sample {k}")
        axes[k + 1].axis("off")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)
