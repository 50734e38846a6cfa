"""Plots for people: per-particle cue likelihoods (paper Fig. 5) and learned histograms."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from kbtool.knowledge.schema.visual import HistogramLayout
from kbtool.vision.cue_models import ObjectModels
from kbtool.vision.frame_context import cue_log_likelihoods
from kbtool.vision.histogram_learning import LearnedHistogram, Sample, back_projection
from kbtool.vision.recognition import FrameResult


def likelihood_plot(
    path: Path, result: FrameResult, models: dict[str, ObjectModels], prior_depths: dict[str, float]
) -> None:
    """Save a PNG with each particle's likelihood per cue, over its position (paper Fig. 5)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ctx = result.context
    assert ctx is not None
    objs = [o for o in result.objects if o.instance in result.particles]
    cues = sorted({c for o in objs for c in models[o.instance].enabled})
    if not objs or not cues:
        return
    fig, axes = plt.subplots(
        len(objs), len(cues), figsize=(4.2 * len(cues), 3.4 * len(objs)), squeeze=False
    )
    for i, o in enumerate(objs):
        p = result.particles[o.instance]
        lls = cue_log_likelihoods(
            p.matrices(), models[o.instance], ctx, prior_depths.get(o.instance, 1.0)
        )
        for j, cue in enumerate(cues):
            ax = axes[i][j]
            if cue not in lls:
                ax.axis("off")
                continue
            lik = np.exp(lls[cue] - lls[cue].max())
            sc = ax.scatter(
                p.positions[:, 0], p.positions[:, 1], c=lik, s=6, cmap="viridis", vmin=0, vmax=1
            )
            ax.plot(*o.T_world_object[:2, 3], "r+", ms=12, label="estimate")
            ax.legend(loc="upper right", fontsize=7, framealpha=0.7)
            ax.set_title(f"{o.instance}: {cue} likelihood")
            ax.set_xlabel("world x [m]")
            ax.set_ylabel("world y [m]")
            ax.set_aspect("equal")
            fig.colorbar(sc, ax=ax, shrink=0.8, label="particle likelihood (1: best)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)


def histogram_plot(
    path: Path,
    learned: LearnedHistogram,
    title: str,
    samples: list[Sample],
    layout: HistogramLayout,
) -> None:
    """Save a PNG: the histogram as bars, and each sample's back-projection (ratio histogram).

    ``title`` names the histogram, e.g. ``cup / normal``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = min(len(samples), 6)
    fig, axes = plt.subplots(1, n + 1, figsize=(4 * (n + 1), 3.6))
    axes = np.atleast_1d(axes)
    v = learned.values
    axes[0].bar(np.arange(len(v)), v, width=1.0, color="tab:red")
    axes[0].bar(np.arange(len(v)), -learned.background, width=1.0, color="tab:gray")
    axes[0].set_title(f"{title} (red) vs background (grey)")
    axes[0].set_xlabel("bin (H-major, then S, V; white, black last)")
    for k in range(n):
        bp = back_projection(samples[k].bgr, learned.object_probability(), layout)
        axes[k + 1].imshow(bp, cmap="gray", vmin=0, vmax=1)
        axes[k + 1].contour(samples[k].mask, levels=[0.5], colors="r", linewidths=0.8)
        axes[k + 1].set_title(Path(samples[k].name).name or f"sample {k}")
        axes[k + 1].axis("off")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)
