"""Recognition over many frames as units of work, run in order or on a Dask cluster.

A batch is cut into *chunks*: in ``independent`` mode one frame each (the
recogniser forgets its particles and is reseeded from ``(seed, scene_id, im_id)``
before every frame), in ``sequence`` mode one whole sequence (a set, or a scene
of a BOP dataset; reseeded from ``(seed, scene_id)`` at its start, particles
carried over inside it).  A chunk's results depend only on the chunk, so running
the chunks one after another here or as Dask tasks on any number of workers
gives the same numbers, and results are put back in chunk order.

On a cluster the job carries the knowledge base itself (a frozen value: its
geometry, histograms and textures were read when it was loaded), so a changed
knowledge base (``kb.with_pose(...)``) recognises there exactly as here.  Every
worker process builds the recogniser once (cached by the job's token) and reads
frames from the set itself, so workers need kbtool installed and read access to
the images (and write access to the output folder for overlays), not to the
knowledge files; the Dask side is in
:mod:`kbtool.tasks.recognize_dask`.
"""

from __future__ import annotations

import io
import logging
import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from kbtool.errors import KbError, UsageError
from kbtool.io.atomic_write import write_bytes_atomic
from kbtool.io.seed import check_seed
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.reports.overlays import overlay
from kbtool.reports.plots import likelihood_plot
from kbtool.sensors.image_sets import FrameError
from kbtool.sensors.images import write_color
from kbtool.vision.recognition import Recognizer
from kbtool.vision.results import particle_arrays

log = logging.getLogger(__name__)

#: Per-process cache of recognisers, keyed by the job token.
_RECOGNIZERS: dict[str, Any] = {}


def frame_seed(seed: int, scene_id: int | None, im_id: int | None) -> list[int]:
    """The seed of one frame (or, with ``im_id=None``, one sequence): SeedSequence entropy.

    The seed is used whole (it is checked to be 0 .. 2**32 - 1 where it is
    given, see :mod:`kbtool.io.seed`); ``scene_id=None`` is the word 0xFFFFFFFF.

    Raises:
        UsageError: ``seed`` out of range.
    """
    ids = [-1 if scene_id is None else int(scene_id)]
    if im_id is not None:
        ids.append(int(im_id))
    return [check_seed(seed), *(p & 0xFFFFFFFF for p in ids)]


@dataclass(frozen=True)
class RecognitionJob:
    """What every chunk of a batch shares.

    Attributes:
        kb: the knowledge base (sent to each worker once, as a value).
        options: recognition options.
        out: folder for overlays and plots (None: none).
        overlays: write the overlay and likelihood PNGs.
        timings: keep the measured seconds (False writes 0, for byte-comparable output).
        dump_particles: write ``particles/<im_id>.npz`` per frame (for ``kbtool view``).
        token: identifies the job in the workers' recogniser cache.
    """

    kb: KnowledgeBase
    options: Any
    out: Path | None = None
    overlays: bool = True
    timings: bool = True
    dump_particles: bool = False
    token: str = field(default_factory=lambda: uuid.uuid4().hex)


@dataclass(frozen=True)
class Chunk:
    """One unit of work: frames of one set, in order."""

    image_set: Any
    entries: tuple[Any, ...]
    mode: str
    scene_id: int | None = None


def plan_chunks(sets: Sequence[tuple[int | None, Any]], mode: str) -> list[Chunk]:
    """Cut (scene id, image set) pairs into chunks.

    Raises:
        UsageError: ``mode`` is neither ``independent`` nor ``sequence``.
    """
    if mode not in ("independent", "sequence"):
        raise UsageError(f"--frames must be independent or sequence, not '{mode}'")
    out = []
    for scene_id, s in sets:
        if mode == "sequence":
            out.append(Chunk(s, tuple(s.entries), mode, scene_id))
        else:
            out.extend(Chunk(s, (e,), mode, scene_id) for e in s.entries)
    return [c for c in out if c.entries]


def _recognizer(job: RecognitionJob) -> Any:
    rec = _RECOGNIZERS.get(job.token)
    if rec is None:
        _RECOGNIZERS.clear()  # one job per process at a time
        rec = Recognizer(job.kb, job.options)
        _RECOGNIZERS[job.token] = rec
    return rec


def _light(result: Any, job: RecognitionJob, scene_id: int | None) -> Any:
    """The result without images and particles (what is kept and sent back)."""
    objects = [o if job.timings else replace(o, seconds=0.0) for o in result.objects]
    return replace(
        result,
        particles={},
        context=None,
        objects=objects,
        scene_id=scene_id,
        seconds=result.seconds if job.timings else 0.0,
        feature_seconds=result.feature_seconds if job.timings else 0.0,
    )


def run_chunk(
    job: RecognitionJob, chunk: Chunk, stop: Callable[[], bool] | None = None
) -> list[Any]:
    """Recognise one chunk; returns FrameResults (light) and FrameErrors in frame order.

    Args:
        job: what every chunk shares (the knowledge base among it).
        chunk: the frames.
        stop: asked before every frame; True ends the chunk there (a cancelled run:
            nothing more is written).
    """
    rec = _recognizer(job)
    seed = rec.options.seed
    if chunk.mode == "sequence":
        rec.reset(seed if chunk.scene_id is None else frame_seed(seed, chunk.scene_id, None))
    out: list[Any] = []
    frames = (
        chunk.image_set
        if chunk.mode == "sequence" and len(chunk.entries) == len(chunk.image_set)
        else None
    )
    items = (
        iter(frames) if frames is not None else (_load(chunk.image_set, e) for e in chunk.entries)
    )
    for item in items:
        if stop is not None and stop():
            break
        if isinstance(item, FrameError):
            out.append(item)
            continue
        if chunk.mode == "independent":
            rec.reset(frame_seed(seed, chunk.scene_id, item.im_id))
        result = rec.process(item)
        if job.out is not None and job.overlays:
            _pictures(job, chunk.scene_id, item, result, rec)
        if job.out is not None and job.dump_particles:
            _particle_dump(_scene_out(job.out, chunk.scene_id), result)
        out.append(_light(result, job, chunk.scene_id))
    return out


def _load(image_set: Any, entry: Any) -> Any:

    try:
        return image_set.load(entry)
    except KbError as e:
        return FrameError(entry.im_id, e.path or Path(str(image_set.root)), e)


def _pictures(job: RecognitionJob, scene_id: int | None, frame: Any, result: Any, rec: Any) -> None:

    assert job.out is not None
    out = _scene_out(job.out, scene_id)
    meshes = {n: rec.kb.geometry(n).mesh for n in rec.models}
    write_color(
        out / "overlays" / f"{frame.im_id:06d}.png", overlay(frame, result, rec.models, meshes)
    )
    ctx = result.context
    depths = (
        {
            o.instance: float(np.linalg.norm(o.T_world_object[:3, 3] - ctx.T_world_cam[:3, 3]))
            for o in result.objects
        }
        if ctx is not None
        else {}
    )
    likelihood_plot(
        out / "plots" / f"{frame.im_id:06d}_likelihoods.png", result, rec.models, depths
    )


def _scene_out(out: Path, scene_id: int | None) -> Path:
    return out if scene_id is None else out / f"scene_{scene_id:06d}"


def _particle_dump(out: Path, result: Any) -> None:
    """``particles/<im_id>.npz``: the frame's final particles and 3D feature points."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **particle_arrays(result))  # type: ignore[arg-type]
    write_bytes_atomic(out / "particles" / f"{result.im_id:06d}.npz", buf.getvalue())


def run_serial(
    job: RecognitionJob,
    chunks: list[Chunk],
    progress: Callable[[int, int], None] | None = None,
) -> list[Any]:
    """Run the chunks here, one after another."""
    total = sum(len(c.entries) for c in chunks)
    done, out = 0, []
    for c in chunks:
        out.extend(run_chunk(job, c))
        done += len(c.entries)
        if progress is not None:
            progress(done, total)
    return out
