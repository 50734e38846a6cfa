"""``kbtool plan``: whole-body manipulation postures from knowledge."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from kbtool.cli.output import Format, echo_json, handle_errors, shown_path
from kbtool.errors import UsageError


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
    robot_path: Annotated[Path, typer.Option("--robot", help="Robot profile.")] = Path(
        "robots/kbhumanoid.yaml"
    ),
    kb_path: Annotated[Path, typer.Option("--kb", help="Knowledge folder.")] = Path(
        "knowledge/kitchen"
    ),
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
    place_spot: Annotated[
        str | None,
        typer.Option(help="Where to stand to put it down (default: the nearest spot)."),
    ] = None,
    with_vision: Annotated[
        Path | None, typer.Option(help="Recognise the object in this image set first.")
    ] = None,
    update: Annotated[
        bool, typer.Option(help="With --with-vision: write the recognised pose to the world state.")
    ] = False,
    rate: Annotated[float, typer.Option(min=1.0, max=1000.0, help="Trajectory rate [Hz].")] = 20.0,
    com_margin: Annotated[
        float,
        typer.Option(min=0.0, max=0.5, help="Required CoM margin inside the support polygon [m]."),
    ] = 0.015,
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
) -> None:
    """Plan stand, reach, grasp, carry, manipulate, put down and retreat: whole-body key postures.

    Exit codes: 0 planned, 1 a key posture cannot be reached or is refused
    (the message names it and the reason: out of reach, joint limit, balance or
    collision, including self-collision), 2 usage.
    """
    import numpy as np

    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.knowledge.robot_files import load_robot
    from kbtool.planning.ik import IkSettings
    from kbtool.planning.plan_output import plan_json, write_plan
    from kbtool.planning.planner import plan
    from kbtool.planning.robot_model import load_robot_model

    kb = load_knowledge(kb_path)
    rm = load_robot_model(load_robot(robot_path))
    if scenario is not None:
        _run_scenario(kb, rm, scenario, images, out, rate, pictures, fmt)
        return
    if object_name is None or (motion is None and place is None):
        raise UsageError(
            "give OBJECT and MOTION (or --place), or --scenario FILE",
            hint="e.g. kbtool plan tea_bottle pour",
        )
    from kbtool.planning.transport import destination

    carry = {
        "bring": destination(kb, _placement("--bring", bring, None)) if bring else None,
        "place": destination(kb, _placement("--place", place, place_spot)) if place else None,
    }
    if with_vision is not None:
        from kbtool.tasks.plan import plan_with_vision

        vp = plan_with_vision(
            kb,
            rm,
            object_name,
            motion,
            with_vision,
            spot=spot,
            hand=hand,
            update=update,
            hold=hold,
            settings=IkSettings(com_margin=com_margin),
            **carry,
        )
        result = vp.plan
        moved = float(np.linalg.norm(vp.recognised[:3, 3] - vp.prior[:3, 3]))
        typer.echo(
            f"recognised {object_name} in frame {vp.frame}, {moved * 100:.1f} cm from "
            "its prior pose",
            err=fmt is Format.json,
        )
    else:
        result = plan(
            kb,
            rm,
            object_name,
            motion,
            spot=spot,
            hand=hand,
            hold=hold,
            settings=IkSettings(com_margin=com_margin),
            **carry,
        )
    if out is not None:
        files = write_plan(rm, result, out, rate)
        if pictures:
            from kbtool.cli.progress import progress_bar
            from kbtool.reports.snapshots import write_pictures

            with progress_bar("snapshots", len(result.keys)):
                files += write_pictures(kb, rm, result, out)
    if fmt is Format.json:
        data = plan_json(rm, result, rate)
        data.pop("trajectory")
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
    from kbtool.planning.plan_output import interpolate, velocity_ratio

    ratio = velocity_ratio(rm, *interpolate(rm, result, rate))
    typer.echo(f"fastest joint along the trajectory: {ratio:.0%} of its velocity limit")
    if out is not None:
        typer.echo(
            f"wrote {len(files)} files to {shown_path(out)} (plan.json, trajectory.csv"
            + (", snapshots/, scenes/)" if pictures else ")")
        )


def _placement(option: str, text: str, spot: str | None):  # noqa: ANN202
    """``--bring INSTANCE:X,Y,Z`` or ``--place SURFACE[:X,Y[,YAW]]`` as a Placement."""
    from pydantic import ValidationError

    from kbtool.knowledge.schema.scenario import Placement

    ref, _, numbers = text.partition(":")
    try:
        values = [float(v) for v in numbers.split(",")] if numbers else []
    except ValueError:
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
            return Placement(relative_to=ref, pose={"xyz": values}, spot=spot)
        xy, yaw = (values[:2] or [0.0, 0.0]), (values[2] if len(values) == 3 else 0.0)
        return Placement(surface=ref, xy=xy, yaw=yaw, spot=spot)
    except ValidationError as e:
        first = e.errors()[0]
        raise UsageError(f"{option} '{text}': {first['msg']}", hint="see kbtool plan --help") from e


def _run_scenario(
    kb,
    rm,
    path: Path,
    images: Path | None,
    out: Path | None,
    rate: float,  # noqa: ANN001
    pictures: bool,
    fmt: Format,
) -> None:
    from kbtool.cli.progress import progress_bar
    from kbtool.planning.plan_output import write_plan
    from kbtool.tasks.scenario import read_scenario, run_scenario

    sc = read_scenario(path)
    with progress_bar("planning steps", len(sc.steps)) as bar:
        report = run_scenario(kb, rm, sc, images, progress=bar)
    rows = []
    for i, step in enumerate(report.steps):
        if step.plan is not None and out is not None:
            folder = out / f"{i + 1:02d}_{step.name}"
            write_plan(rm, step.plan, folder, rate)
            if pictures:
                from kbtool.reports.snapshots import write_pictures

                write_pictures(kb, rm, step.plan, folder)
        rows.append(
            {
                "step": step.name,
                "ok": step.plan is not None,
                "key_postures": len(step.plan.keys) if step.plan else 0,
                "error": step.error.format() if step.error else None,
            }
        )
    if fmt is Format.json:
        echo_json({"scenario": report.scenario, "ok": report.ok, "steps": rows})
    else:
        typer.echo(
            f"scenario {report.scenario}: {sum(r['ok'] for r in rows)} of "
            f"{len(sc.steps)} steps planned"
        )
        for r in rows:
            status = f"{r['key_postures']} key postures" if r["ok"] else f"failed: {r['error']}"
            typer.echo(f"  {r['step']:<20} {status}")
    if not report.ok:
        raise typer.Exit(1)
