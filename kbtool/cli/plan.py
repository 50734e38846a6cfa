"""``kbtool plan``: whole-body manipulation postures from knowledge."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, cast

import typer

from kbtool.cli.numbers import parse_floats
from kbtool.cli.options import (
    DEFAULT_KB,
    DEFAULT_ROBOT,
    EveryOption,
    FirstOption,
    FramesSelectOption,
    KbOption,
    RobotOption,
    frame_selection,
    given_or_default,
    selection_needs,
)
from kbtool.cli.output import Format, echo_json, handle_errors, shown_path
from kbtool.cli.progress import loading_knowledge, progress_bar, working
from kbtool.cli.ranges import bounds
from kbtool.errors import UsageError
from kbtool.planning.plan_defaults import DEFAULT_COM_MARGIN, DEFAULT_RATE

if TYPE_CHECKING:
    from kbtool.knowledge.knowledge_base import KnowledgeBase
    from kbtool.knowledge.schema.scenario import Placement
    from kbtool.planning.plan_defaults import Hand
    from kbtool.planning.robot_model import RobotModel
    from kbtool.sensors.frame_selection import FrameSelection


@handle_errors
def plan_command(
    object_name: Annotated[
        str | None, typer.Argument(metavar="OBJECT", help="Instance to manipulate.")
    ] = None,
    motion: Annotated[
        str | None, typer.Argument(help="A motion of its manipulate frame, e.g. pour.")
    ] = None,
    scenario: Annotated[
        Path | None, typer.Option(help="Run a scenario file's steps instead.")
    ] = None,
    images: Annotated[
        Path | None, typer.Option(help="With --scenario: the image set for steps with_vision.")
    ] = None,
    robot_path: RobotOption = DEFAULT_ROBOT,
    kb_path: KbOption = DEFAULT_KB,
    spot: Annotated[
        str | None,
        typer.Option(help="Where to stand (default: the nearest spot facing the object)."),
    ] = None,
    hand: Annotated[
        str | None, typer.Option(help="left or right (default: the handle's, or the nearer).")
    ] = None,
    hold: Annotated[
        str | None,
        typer.Option(
            help="Instance the other hand holds where it stands, then lets go (the cup while "
            "pouring)."
        ),
    ] = None,
    bring: Annotated[
        str | None,
        typer.Option(
            metavar="INSTANCE:X,Y,Z",
            help="Carry the object to this position in an instance's frame [m] before the "
            "motion, e.g. water_flow:0,0,-0.2.",
        ),
    ] = None,
    place: Annotated[
        str | None,
        typer.Option(
            metavar="SURFACE[:X,Y[,YAW]]",
            help="Put the object down here after the motion (MOTION may then be left out), "
            "e.g. kitchen_counter/top:-0.1,0.3.",
        ),
    ] = None,
    target: Annotated[
        str | None,
        typer.Option(
            help="Instance the motion acts on, e.g. the cup a pour goes into (default: the "
            "nearest instance with the motion's target role)."
        ),
    ] = None,
    place_spot: Annotated[
        str | None,
        typer.Option(help="Where to stand to put it down (default: the nearest spot)."),
    ] = None,
    with_vision: Annotated[
        Path | None,
        typer.Option(
            help="Recognise the object (and the target and held object) in this image set first."
        ),
    ] = None,
    update: Annotated[
        bool, typer.Option(help="With --with-vision: write the recognised pose to the world state.")
    ] = False,
    rate: Annotated[
        float, typer.Option(**bounds("--rate"), help="Trajectory rate [Hz].")
    ] = DEFAULT_RATE,
    com_margin: Annotated[
        float,
        typer.Option(
            **bounds("--com-margin"), help="Required CoM margin inside the support polygon [m]."
        ),
    ] = DEFAULT_COM_MARGIN,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            "-o",
            help="Folder for plan.json, trajectory.csv, snapshots and GLB scenes.",
        ),
    ] = None,
    pictures: Annotated[
        bool, typer.Option(help="With --out: PNG snapshots and GLB scenes of the key postures.")
    ] = True,
    fmt: Annotated[Format, typer.Option("--format", "-f")] = Format.text,
    frames_select: FramesSelectOption = None,
    every: EveryOption = 1,
    first: FirstOption = None,
) -> None:
    """Plan stand, reach, grasp, carry, manipulate, put down and retreat: whole-body key postures.

    Exit codes: 0 planned, 1 a key posture cannot be reached or is refused
    (the message names it and the reason: out of reach, joint limit, balance or
    collision, including self-collision), 2 usage.
    """
    selection = frame_selection(frames_select, every, first)
    if scenario is not None:
        selection_needs(selection, images, "--images")
    else:
        selection_needs(selection, with_vision, "--with-vision")
    kb = loading_knowledge(given_or_default(kb_path, DEFAULT_KB, "--kb"))
    with working("loading the robot"):  # the planner's imports and the model take seconds
        from kbtool.knowledge.robot_loading import load_robot
        from kbtool.planning.plan_output import (
            plan_json,
            played_misses,
            trajectory_samples,
            velocity_ratio,
        )
        from kbtool.planning.robot_model import load_robot_model
        from kbtool.tasks.plan import plan
        from kbtool.tasks.plan_request import PlanRequest

        rm = load_robot_model(load_robot(given_or_default(robot_path, DEFAULT_ROBOT, "--robot")))
    if scenario is not None:
        _run_scenario(kb, rm, scenario, images, out, rate, pictures, fmt, selection)
        return
    if object_name is None or (motion is None and place is None):
        raise UsageError(
            "give OBJECT and MOTION (or --place), or --scenario FILE",
            hint="e.g. kbtool plan tea_bottle pour",
        )
    request = PlanRequest(
        instance=object_name,
        motion=motion,
        spot=spot,
        hand=cast("Hand | None", hand),  # PlanRequest checks it
        hold=hold,
        bring=_placement("--bring", bring, None) if bring else None,
        place=_placement("--place", place, place_spot) if place else None,
        images=with_vision,
        update=update,
        com_margin=com_margin,
        target=target,
    )
    with progress_bar("planning", 1) as bar:
        done = plan(
            kb, rm, request, out=out, rate=rate, pictures=pictures, progress=bar, frames=selection
        )
    result, files = done.plan, done.files
    for name, seen in done.seen.items():
        typer.echo(
            f"recognised {name} in frame {seen.frame}, "
            f"{seen.moved * 100:.1f} cm from its prior pose",
            err=fmt is Format.json,
        )
    if fmt is Format.json:
        data = plan_json(rm, result, rate)
        samples = ("times", "q", "planned_times")  # the figures stay, the samples are in the files
        data["trajectory"] = {k: v for k, v in data["trajectory"].items() if k not in samples}
        echo_json(data)
        return
    where = (
        result.spot
        if result.end_spot in (None, result.spot)
        else (f"{result.spot} -> {result.end_spot}")
    )
    what = f"'{motion}' of" if motion else "carrying"
    typer.echo(
        f"{result.robot} at {where}, {result.hand} hand on '{result.handle}', {what} "
        f"{result.instance}: {len(result.keys)} key postures"
    )
    typer.echo(
        f"{'key posture':<18}{'t [s]':>7}{'hand err [mm]':>15}{'[deg]':>8}{'CoM margin [cm]':>17}"
    )
    for k in result.keys:
        pe = max(k.position_error.values(), default=0.0) * 1000
        re = max(k.rotation_error.values(), default=0.0) * 57.29578
        typer.echo(f"{k.label:<18}{k.t:>7.1f}{pe:>15.2f}{re:>8.2f}{k.com_margin * 100:>17.1f}")
    ratio = velocity_ratio(rm, *trajectory_samples(rm, result, rate))
    typer.echo(f"fastest joint along the trajectory: {ratio:.0%} of its velocity limit")
    tr = result.trajectory
    if tr is not None and math.isfinite(tr.zmp_margin):
        typer.echo(
            f"largest joint acceleration: {tr.peak_acceleration:.2f} rad/s², "
            f"{tr.peak_acceleration_ratio:.0%} of its limit; "
            f"ZMP at least {tr.zmp_margin * 100:.1f} cm inside the feet "
            f"({tr.zmp_required * 100:.1f} cm required)"
        )
    if tr is not None and math.isfinite(tr.played_zmp_margin):
        typer.echo(
            f"as played (PCHIP at 100 Hz): ZMP at least {tr.played_zmp_margin * 100:.1f} cm "
            f"inside the feet, largest acceleration {tr.played_acceleration_ratio:.0%} of its "
            f"limit, deepest contact {tr.played_depth * 1000:.1f} mm"
        )
        for miss in played_misses(tr):
            typer.echo(f"NOT EXECUTABLE as played: {miss}")
    if out is not None:
        typer.echo(
            f"wrote {len(files)} files to {shown_path(out)} (plan.json, trajectory.csv"
            + (", snapshots/, scenes/)" if pictures else ")")
        )


def _placement(option: str, text: str, spot: str | None) -> Placement:
    """``--bring INSTANCE:X,Y,Z`` or ``--place SURFACE[:X,Y[,YAW]]`` as a Placement."""
    from pydantic import ValidationError

    from kbtool.knowledge.schema.base import Pose
    from kbtool.knowledge.schema.scenario import Placement

    ref, _, numbers = text.partition(":")
    values: list[float] | None
    try:
        values = list(parse_floats(numbers, len(numbers.split(",")), option)) if numbers else []
    except UsageError:
        values = None
    bring = option == "--bring"
    if values is None or (len(values) != 3 if bring else len(values) not in (0, 2, 3)):
        raise UsageError(
            f"{option} '{text}': expected "
            + ("INSTANCE:X,Y,Z [m]" if bring else "SURFACE[:X,Y[,YAW]] ([m], [rad])"),
            hint="e.g. " + ("water_flow:0,0,-0.2" if bring else "kitchen_counter/top:-0.1,0.3"),
        )
    try:
        if bring:
            return Placement(relative_to=ref, pose=Pose(xyz=values), spot=spot)
        xy, yaw = (values[:2] or [0.0, 0.0]), (values[2] if len(values) == 3 else 0.0)
        return Placement(surface=ref, xy=xy, yaw=yaw, spot=spot)
    except ValidationError as e:
        first = e.errors()[0]
        raise UsageError(f"{option} '{text}': {first['msg']}", hint="see kbtool plan --help") from e


def _run_scenario(
    kb: KnowledgeBase,
    rm: RobotModel,
    path: Path,
    images: Path | None,
    out: Path | None,
    rate: float,
    pictures: bool,
    fmt: Format,
    selection: FrameSelection,
) -> None:
    from kbtool.planning.plan_output import played_misses
    from kbtool.tasks.scenario import (
        read_scenario,
        run_scenario,
        scenario_figures,
        write_scenario_files,
    )

    sc = read_scenario(path)
    with progress_bar("planning steps", len(sc.steps)) as bar:
        report = run_scenario(kb, rm, sc, images, progress=bar, rate=rate, frames=selection)
    if out is not None:
        write_scenario_files(kb, rm, report, out, rate, pictures)
    rows = [
        {
            "step": step.name,
            "ok": step.plan is not None,
            "key_postures": len(step.plan.keys) if step.plan else 0,
            "error": step.error.format() if step.error else None,
            "not_executable_as_played": played_misses(step.plan.trajectory if step.plan else None),
        }
        for step in report.steps
    ]
    whole = scenario_figures(rm, report)
    if fmt is Format.json:
        echo_json({"scenario": report.scenario, "ok": report.ok, "steps": rows, "motion": whole})
    else:
        planned = sum(1 for r in rows if r["ok"])
        typer.echo(f"scenario {report.scenario}: {planned} of {len(sc.steps)} steps planned")
        for r, step in zip(rows, report.steps, strict=True):
            status = f"{r['key_postures']} key postures" if r["ok"] else f"failed: {r['error']}"
            typer.echo(f"  {r['step']:<20} {status}")
            for miss in played_misses(step.plan.trajectory if step.plan else None):
                typer.echo(f"  {'':<20} NOT EXECUTABLE as played: {miss}")
        if whole is not None:
            typer.echo(
                f"the steps joined by transitions: {whole['duration_s']:.1f} s, fastest joint "
                f"{whole['max_velocity_ratio']:.0%} of its velocity limit, largest acceleration "
                f"{whole['max_acceleration_ratio']:.0%} of its limit, ZMP at least "
                f"{whole['min_zmp_margin_m'] * 100:.1f} cm inside the feet"
            )
    if not report.ok:
        raise typer.Exit(1)
