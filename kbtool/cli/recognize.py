"""``kbtool recognize``: multi-cue particle-filter recognition on an image set."""

from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, cast

import typer

from kbtool.cli.numbers import parse_floats, parse_sigmas
from kbtool.cli.options import (
    DEFAULT_KB,
    EveryOption,
    FirstOption,
    FramesSelectOption,
    KbOption,
    SchedulerOption,
    WorkersOption,
    frame_selection,
    given_or_default,
)
from kbtool.cli.output import Format, echo_json, handle_errors, shown_path
from kbtool.cli.progress import loading_knowledge, progress_bar
from kbtool.cli.ranges import bounds
from kbtool.errors import UsageError

if TYPE_CHECKING:
    from kbtool.sensors.frame_selection import FrameSelection
    from kbtool.tasks.recognize_set import SetReport
    from kbtool.vision.recognition_types import InitMode, ObjectResult


def parse_cues(text: str | None) -> dict[str, bool]:
    """``"shape,color"`` -> the named cues on, the others off."""
    if text is None:
        return {}
    names = [c.strip() for c in text.split(",") if c.strip()]
    bad = [c for c in names if c not in ("shape", "color", "edges")]
    if bad:
        raise UsageError(f"unknown cue '{bad[0]}'", key="--cues", hint="cues: shape, color, edges")
    return {c: c in names for c in ("shape", "color", "edges")}


@handle_errors
def recognize_command(
    images: Annotated[
        Path,
        typer.Argument(
            help="Image set (stereo, RGB-D or plain folder), BOP dataset root, or ROS bag "
            "(.bag, ROS 2 folder, .db3, .mcap)."
        ),
    ],
    kb_path: KbOption = DEFAULT_KB,
    objects: Annotated[
        str | None, typer.Option(help="Comma-separated instances (default: every movable one).")
    ] = None,
    self_localize: Annotated[
        bool, typer.Option(help="Localise the camera and robot against fixed objects.")
    ] = False,
    localize_with: Annotated[
        str | None,
        typer.Option(
            help="Fixed instances to localise against (default: those with the edge cue)."
        ),
    ] = None,
    cues: Annotated[
        str | None,
        typer.Option(
            help="Cues to use, e.g. shape,color: only narrows what each object's knowledge "
            "enables (a cue the knowledge turns off stays off), and leaves the "
            "self-localisation objects' cues alone (default: the knowledge's)."
        ),
    ] = None,
    sigma: Annotated[
        list[str] | None, typer.Option(help="CUE=VALUE: override a cue's sigma.")
    ] = None,
    particles: Annotated[int | None, typer.Option(**bounds("--particles"))] = None,
    iterations: Annotated[int | None, typer.Option(**bounds("--iterations"))] = None,
    init: Annotated[
        str,
        typer.Option(
            help=(
                "auto, uniform, prior, or global (6dof objects in RGB-D frames: "
                "Open3D FPFH + RANSAC hypotheses, needs pip install 'kbtool[global]')."
            )
        ),
    ] = "auto",
    robot_path: Annotated[
        Path | None,
        typer.Option("--robot", help="Robot profile (base pose, frames without camera poses)."),
    ] = None,
    spot: Annotated[
        str | None, typer.Option(help="Where the robot stands, for frames without camera poses.")
    ] = None,
    frames: Annotated[
        str,
        typer.Option(
            help="independent (every frame starts afresh: separate shots), sequence "
            "(particles carry over: video) or auto (independent: image folders and BOP "
            "sets carry no timestamps)."
        ),
    ] = "auto",
    stereo_depth: Annotated[
        str,
        typer.Option(
            help="sparse (corners matched by correlation, the paper's), dense (OpenCV "
            "StereoSGBM depth, scored with the dense-depth coverage term) or auto (sparse, "
            "and dense for an object whose estimate has too few sparse points under it) "
            "for stereo sets."
        ),
    ] = "sparse",
    camera_prior_offset: Annotated[
        str | None,
        typer.Option(
            help="dx,dy,dz,droll,dpitch,dyaw [m, deg]: start self-localisation from the "
            "set's camera poses made this wrong (the report gives the correction and the error)."
        ),
    ] = None,
    seed: Annotated[int, typer.Option(**bounds("--seed"))] = 0,
    update: Annotated[bool, typer.Option(help="Write confident poses to the world state.")] = False,
    out: Annotated[
        Path | None, typer.Option("--out", "-o", help="Folder for results, overlays and plots.")
    ] = None,
    no_pictures: Annotated[
        bool, typer.Option("--no-pictures", help="Skip overlays and plots.")
    ] = False,
    dump_particles: Annotated[
        bool,
        typer.Option(
            "--dump-particles", help="Also write particles/<im_id>.npz (for kbtool view)."
        ),
    ] = False,
    fmt: Annotated[Format, typer.Option("--format", "-f")] = Format.text,
    left: Annotated[str | None, typer.Option(help="Bag: colour (left) image topic.")] = None,
    right: Annotated[str | None, typer.Option(help="Bag: right image topic.")] = None,
    depth: Annotated[str | None, typer.Option(help="Bag: registered depth topic.")] = None,
    camera_info: Annotated[
        str | None, typer.Option(help="Bag: CameraInfo topic, or a calibration file.")
    ] = None,
    right_camera_info: Annotated[
        str | None, typer.Option(help="Bag: the right camera's CameraInfo topic.")
    ] = None,
    sync_tolerance: Annotated[
        float,
        typer.Option(
            **bounds("--sync-tolerance"), help="Bag: largest stamp difference joined (s)."
        ),
    ] = 0.01,
    frames_select: FramesSelectOption = None,
    first: FirstOption = None,
    every: EveryOption = 1,
    start: Annotated[
        float | None,
        typer.Option(**bounds("--start"), help="Bag: from this time (s after the first message)."),
    ] = None,
    end: Annotated[
        float | None,
        typer.Option(**bounds("--end"), help="Bag: up to this time (s after the first message)."),
    ] = None,
    world_frame: Annotated[str, typer.Option(help="Bag: the TF frame of the world.")] = "world",
    split: Annotated[str | None, typer.Option(help="BOP dataset: the split (test).")] = None,
    scenes: Annotated[
        str | None, typer.Option(help="BOP dataset: scene ids, e.g. 48,49 or 48-50.")
    ] = None,
    workers: WorkersOption = None,
    scheduler: SchedulerOption = None,
    min_disparity: Annotated[
        int | None,
        typer.Option(**bounds("--min-disparity"), help="Smallest stereo disparity searched (px)."),
    ] = None,
    max_disparity: Annotated[
        int | None,
        typer.Option(**bounds("--max-disparity"), help="Largest stereo disparity searched (px)."),
    ] = None,
    no_cache: Annotated[
        bool, typer.Option("--no-cache", help="Rebuild distance fields and edge tables.")
    ] = False,
    no_timings: Annotated[
        bool, typer.Option("--no-timings", help="Write 0 for timings (comparable outputs).")
    ] = False,
) -> None:
    """Recognise knowledge objects in an image set with a multi-cue particle filter.

    Exit codes: 0 all frames read, 1 some frames unreadable (the others are
    still processed), 2 usage.
    """
    from kbtool.tasks.dask_options import check_scale_out

    check_scale_out(workers, scheduler)  # before anything is read
    if frames not in ("auto", "independent", "sequence"):
        raise UsageError(
            f"--frames must be auto, independent or sequence, not '{frames}'", key="--frames"
        )
    if stereo_depth not in ("auto", "sparse", "dense"):
        raise UsageError(
            f"--stereo-depth must be auto, sparse or dense, not '{stereo_depth}'",
            key="--stereo-depth",
        )
    selection = frame_selection(frames_select, every, first)  # before anything is read
    kb = loading_knowledge(given_or_default(kb_path, DEFAULT_KB, "--kb"))  # shows a spinner
    from kbtool.knowledge.robot_loading import load_robot  # these are light once kb is loaded
    from kbtool.tasks.open_input import open_input
    from kbtool.tasks.recognize_set import default_landmarks, recognize_set
    from kbtool.vision.cue_models import CueOverrides
    from kbtool.vision.features import FeatureParams
    from kbtool.vision.recognition import RecognitionOptions

    image_set = open_input(
        images,
        _input_options(
            left,
            right,
            depth,
            camera_info,
            right_camera_info,
            sync_tolerance,
            start,
            end,
            world_frame,
            split,
            scenes,
            selection,
        ),
    )
    localize: list[str] = []
    if localize_with:
        localize = localize_with.split(",")
    elif self_localize:
        localize = default_landmarks(kb)
    prior_error: tuple[float, ...] = (0.0, 0.0, 0.0)
    if camera_prior_offset is not None:
        # metres then degrees: a prior over 10 m or 360 deg off is no prior
        try:
            vals = list(parse_floats(camera_prior_offset, 6, "--camera-prior-offset", 360.0))
        except UsageError:
            vals = []
        if len(vals) != 6 or any(abs(v) > 10.0 for v in vals[:3]):
            raise UsageError(
                "--camera-prior-offset takes six numbers (at most 10 m, then at most 360 deg), "
                f"got '{camera_prior_offset[:80]}'",
                key="--camera-prior-offset",
                code="bad-option",
                hint="dx,dy,dz in metres then droll,dpitch,dyaw in degrees",
            )
        prior_error = (*vals[:3], *(math.radians(v) for v in vals[3:]))
        if not localize:
            raise UsageError(
                "--camera-prior-offset needs self-localisation", hint="add --self-localize"
            )
    robot = load_robot(robot_path) if robot_path is not None else None
    options = RecognitionOptions(
        objects=objects.split(",") if objects else None,
        localize=localize,
        overrides=CueOverrides(parse_cues(cues), parse_sigmas(sigma)),
        particles=particles,
        iterations=iterations,
        init=cast("InitMode", init),  # RecognitionOptions checks it
        seed=seed,
        robot=robot,
        spot=spot,
        camera_prior_error=prior_error,
        features=FeatureParams(
            stereo_dense=stereo_depth == "dense", stereo_dense_fallback=stereo_depth == "auto"
        ),
        disparity=(min_disparity, max_disparity),
    )
    if no_cache:
        from kbtool.vision.model_cache import disable_cache

        disable_cache()
    with progress_bar("recognising", len(image_set)) as bar:
        report = recognize_set(
            kb,
            image_set,
            options,
            out=out,
            overlays=not no_pictures,
            update=update,
            progress=bar,
            dump_particles=dump_particles,
            frames=None if frames == "auto" else frames,
            workers=workers,
            scheduler=scheduler,
            timings=not no_timings,
        )
    if fmt is Format.json:
        echo_json(report.to_dict(kb, image_set) | {"updated": report.updated})
    else:
        _summary(report)
        if out is not None:
            typer.echo(f"wrote {len(report.outputs)} files to {shown_path(out)}")
        if report.updated:
            typer.echo(f"updated the world state: {', '.join(report.updated)}")
    for e in report.errors:
        typer.echo(f"kbtool: error: frame {e.im_id}: {e.error.format()}", err=True)
    if report.errors:
        typer.echo(
            f"kbtool: {len(report.errors)} of {len(image_set)} frames could not be read", err=True
        )
        raise typer.Exit(1)


def _input_options(
    left: str | None,
    right: str | None,
    depth: str | None,
    camera_info: str | None,
    right_camera_info: str | None,
    sync_tolerance: float,
    start: float | None,
    end: float | None,
    world_frame: str,
    split: str | None,
    scenes: str | None,
    selection: FrameSelection,
):
    """The bag and BOP options, noting which were set (they fit only their input)."""
    from kbtool.sensors.bop_dataset import parse_scenes
    from kbtool.sensors.rosbag import BagOptions
    from kbtool.sensors.rosbag_topics import BagTopics
    from kbtool.tasks.open_input import InputOptions

    info_file = None
    if camera_info is not None and not camera_info.startswith("/"):
        info_file, camera_info = Path(camera_info), None
    bag = BagOptions(
        BagTopics(left, right, depth, camera_info, right_camera_info),
        tolerance=sync_tolerance,
        start=start,
        end=end,
        world_frame=world_frame,
        camera_info_file=info_file,
    )
    bag_set = [
        f"--{n.replace('_', '-')}"
        for n, v in (
            ("left", left),
            ("right", right),
            ("depth", depth),
            ("camera_info", camera_info),
            ("right_camera_info", right_camera_info),
            ("start", start),
            ("end", end),
        )
        if v is not None
    ]
    bop_set = [n for n, v in (("--split", split), ("--scenes", scenes)) if v is not None]
    return InputOptions(
        bag,
        split or "test",
        parse_scenes(scenes),
        tuple(bag_set),
        tuple(bop_set),
        selection,
    )


def _summary(report: SetReport) -> None:
    rows: dict[str, list[ObjectResult]] = defaultdict(list)
    for r in report.frames:
        for o in r.objects:
            rows[o.instance].append(o)
    typer.echo(
        f"{'object':<16}{'frames':>7}{'recognised':>12}{'mean std [mm]':>15}"
        f"{'top weight':>12}{'time [s]':>10}"
    )
    for name, objs in rows.items():
        ok = sum(o.recognized for o in objs)
        std = sum(float(max(o.std[:2])) for o in objs) / len(objs) * 1000
        tw = sum(o.top_weight for o in objs) / len(objs)
        t = sum(o.seconds for o in objs) / len(objs)
        typer.echo(f"{name:<16}{len(objs):>7}{ok:>12}{std:>15.1f}{tw:>12.4f}{t:>10.2f}")
    for r in report.frames:
        for loc in r.localization:
            line = (
                f"frame {r.im_id}: camera localised against {loc.instance}: corrected by "
                f"{loc.correction_position * 100:.1f} cm, "
                f"{loc.correction_rotation * 57.2958:.2f} deg"
            )
            if loc.error_position is not None and loc.error_rotation is not None:
                line += (
                    f"; {loc.error_position * 100:.1f} cm, "
                    f"{loc.error_rotation * 57.2958:.2f} deg from the set's pose"
                )
            verdict = "confident" if loc.recognized else f"not confident: {loc.reason}"
            typer.echo(f"{line}; {verdict}")
