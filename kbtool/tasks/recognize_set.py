"""Recognition over a whole image set: frames, per-file errors, outputs and the world state."""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

from kbtool.errors import UsageError
from kbtool.io.absolute_paths import absolute_paths
from kbtool.io.atomic_write import write_text_atomic
from kbtool.io.json_file import dumps_json
from kbtool.io.staged_output import StagedOutput, write_error
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.world_state import record
from kbtool.sensors.bop import write_bop_csv
from kbtool.sensors.image_sets import FrameError, ImageSet
from kbtool.tasks.dask_options import check_scale_out
from kbtool.tasks.recognize_batch import RecognitionJob, _recognizer, plan_chunks, run_serial
from kbtool.tasks.recognize_dask import run_dask
from kbtool.vision.recognition import FrameResult, RecognitionOptions, Recognizer
from kbtool.vision.recognition_types import ObjectResult
from kbtool.vision.results import estimates, frame_json

log = logging.getLogger(__name__)


@dataclass
class SetReport:
    """The outcome of recognising a set.

    Attributes:
        frames: per-frame results, in order.
        errors: frames that could not be read.
        outputs: files written.
        updated: instances (and 'robot') written to the world state.
    """

    frames: list[FrameResult] = field(default_factory=list)
    errors: list[FrameError] = field(default_factory=list)
    outputs: list[Path] = field(default_factory=list)
    updated: list[str] = field(default_factory=list)

    def to_dict(self, kb: KnowledgeBase, image_set: ImageSet) -> dict:
        """The results JSON (kbtool's format, read by ``kbtool evaluate``)."""
        return {
            "tool": "kbtool recognize",
            "knowledge": str(kb.root),
            "set": str(image_set.root),
            "frames": [frame_json(r) for r in self.frames],
            "errors": [
                {"im_id": e.im_id, "path": str(e.path), "problem": e.error.format()}
                for e in self.errors
            ],
        }


def default_landmarks(kb: KnowledgeBase) -> list[str]:
    """The fixed instances to localise the camera against by default: those with the edge cue.

    Raises:
        UsageError: no fixed instance has the edge cue.
    """
    names = [
        n
        for n, e in kb.instances.items()
        if e.mobility == "fixed" and e.knowledge.visual.edges.enabled
    ]
    if not names:
        raise UsageError(
            "no fixed object with the edge cue to localise against",
            hint="name one with --localize-with",
        )
    return names


def frame_policy(
    options: RecognitionOptions, image_set: ImageSet, frames: str | None = None
) -> str:
    """How the frames of a set relate: ``independent`` shots or a ``sequence``.

    The one rule every recognition over frames follows (``recognize``, ``plan
    --with-vision``, scenarios): ``frames`` if given, else ``options.frames``,
    else the set's layout's default (bags are sequences; folder sets and BOP
    datasets independent shots).
    """
    return frames or options.frames or image_set.default_frames


def recognize_set(
    kb: KnowledgeBase,
    image_set: ImageSet,
    options: RecognitionOptions,
    *,
    out: Path | str | None = None,
    overlays: bool = True,
    update: bool = False,
    progress: Callable[[int, int], None] | None = None,
    dump_particles: bool = False,
    frames: str | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    timings: bool = True,
) -> SetReport:
    """Recognise objects in every frame of a set.

    Args:
        kb: the knowledge base.
        image_set: the frames.
        options: recognition options.
        out: folder for results.json, results_bop.csv, overlays and plots (None: no files).
        overlays: write the overlay and likelihood PNGs.
        update: write confidently recognised poses (and the robot pose) to the world state.
        progress: called with (frames done, frames total).
        dump_particles: also write ``particles/<im_id>.npz`` (final particles and
            3D feature points, see :func:`~kbtool.vision.results.particle_arrays`)
            for ``kbtool view``.
        frames: ``independent`` or ``sequence`` (default: ``options.frames``, else
            the set's layout's).
        workers: run on a local Dask cluster of this many processes.
        scheduler: run on the Dask cluster at this address (``tcp://HOST:PORT``).
        timings: keep measured seconds (False: 0, so runs compare byte for byte).

    Returns:
        The report; unreadable frames are in ``errors`` and the others still processed.

    Raises:
        UsageError: a bad ``workers`` count or ``scheduler`` address (before
            anything is read or written).
        WriteError: ``out`` cannot be written (read-only, full disk); nothing
            was written into it.
    """
    check_scale_out(workers, scheduler)
    out = Path(out) if out is not None else None
    report = SetReport()
    sets = list(image_set.scenes()) if hasattr(image_set, "scenes") else [(None, image_set)]
    mode = frame_policy(options, image_set, frames)
    options = replace(options, frames=mode)
    chunks = plan_chunks(sets, mode)
    log.info(
        "recognising %s in %d frames (%s)",
        ", ".join(options.objects or ["every movable object"]),
        sum(len(c.entries) for c in chunks),
        mode,
    )
    # every output goes to a hidden folder first: a full or read-only disk, an
    # error or SIGTERM leaves --out as it was
    stage = StagedOutput(out) if out is not None else None
    dest = stage.open() if stage is not None else None
    if progress is not None:  # shown while the cue models are built
        progress(0, sum(len(c.entries) for c in chunks))
    try:
        # workers run in other folders: every path they get is absolute; the serial
        # run gets the same paths, so both write the same files and report the same errors
        # (the knowledge base travels as a loaded value: its own paths are left as they are)
        options, dest, chunks = absolute_paths((options, dest, chunks))
        job = RecognitionJob(kb, options, dest, overlays, timings, dump_particles)
        if workers is None and scheduler is None:
            _recognizer(job)  # raises here on unknown instances, before any frame
            items = run_serial(job, chunks, progress)
        else:
            Recognizer(kb, options)  # the same checks before anything is sent out
            items = run_dask(job, chunks, workers=workers, scheduler=scheduler, progress=progress)
        for item in items:
            if isinstance(item, FrameError):
                report.errors.append(item)
                continue
            report.frames.append(item)
            found = [o.instance for o in item.objects if o.recognized]
            log.debug("frame %d: recognised %s", item.im_id, ", ".join(found) or "nothing")
        if dest is not None and overlays:
            report.outputs.extend(
                sorted(p for d in ("overlays", "plots") for p in dest.rglob(f"{d}/*.png"))
            )
        if dest is not None and dump_particles:
            report.outputs.extend(sorted(dest.rglob("particles/*.npz")))
        if stage is not None and dest is not None and out is not None:
            path = dest / "results.json"
            write_text_atomic(path, dumps_json(report.to_dict(kb, image_set), indent=1))
            report.outputs.append(path)
            csv = dest / "results_bop.csv"
            write_bop_csv(csv, estimates(report.frames))
            report.outputs.append(csv)
            stage.commit()
            report.outputs = [out / p.relative_to(dest) for p in report.outputs]
    except OSError as e:
        assert out is not None
        raise write_error(e, out) from e
    finally:
        if stage is not None:
            stage.close()
    if update:
        report.updated = _update_world_state(kb, report.frames)
        log.info("world state updated: %s", ", ".join(report.updated) or "nothing confident")
    return report


def _update_world_state(kb: KnowledgeBase, frames: list[FrameResult]) -> list[str]:
    """Write the last confident pose of each object (and of the robot) to the world state."""
    latest: dict[str, ObjectResult] = {}
    base = None
    for r in frames:
        for o in r.objects:
            if o.recognized and kb.instance(o.instance).mobility == "movable":
                latest[o.instance] = o
        for loc in r.localization:
            if loc.recognized and loc.T_world_base is not None:
                base = loc.T_world_base
    if not latest and base is None:
        return []
    assert kb.world_state_path is not None
    record(kb.world_state_path, kb.environment.name, latest, base, root=kb.write_root)
    return sorted(latest) + (["robot"] if base is not None else [])
