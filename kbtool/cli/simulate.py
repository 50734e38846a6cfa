"""``kbtool simulate``: plans executed in MuJoCo physics and measured, step by step."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from kbtool.cli.options import DEFAULT_KB, DEFAULT_ROBOT, KbOption, RobotOption, given_or_default
from kbtool.cli.output import Format, echo_json, handle_errors, shown_path
from kbtool.cli.progress import progress_bar
from kbtool.cli.ranges import bounds


@handle_errors
def simulate_command(
    plans: Annotated[
        Path | None,
        typer.Argument(
            metavar="PLAN_DIR",
            help="A kbtool plan --out folder, or a folder of step folders (plan --scenario --out).",
        ),
    ] = None,
    scenario: Annotated[
        Path | None, typer.Option(help="Plan and simulate a scenario file's steps instead.")
    ] = None,
    robot_path: RobotOption = DEFAULT_ROBOT,
    kb_path: KbOption = DEFAULT_KB,
    with_vision: Annotated[
        bool,
        typer.Option(
            "--with-vision",
            help="With --scenario: before each with_vision step, recognise the objects in the "
            "robot's simulated camera images and plan on what was seen.",
        ),
    ] = False,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out", "-o", help="Folder for simulation.json, videos, camera images and plans."
        ),
    ] = None,
    video: Annotated[bool, typer.Option(help="With --out: a video of each step.")] = True,
    seed: Annotated[int, typer.Option(**bounds("--seed"), help="Recognition seed.")] = 0,
    fmt: Annotated[Format, typer.Option("--format", "-f")] = Format.text,
) -> None:
    """Run plans in MuJoCo physics with the robot on its own feet, and measure every step.

    A step succeeds only if the robot stayed upright (tilt, CoM over the feet,
    no foot slip), no contact went deeper than 5 mm, no servo needed more than
    the URDF's effort, held objects stayed in the hand, placed objects ended
    within 1 cm and 5 deg of the plan, levers reached their angle and a pour's
    mouth stayed over the opening, tilted.  Exit codes: 0 every step
    succeeded, 1 a step failed (the reasons are printed), 2 usage, 3 MuJoCo
    missing (pip install 'kbtool[sim]').
    """
    from kbtool.tasks.simulate import simulate
    from kbtool.tasks.simulation_report import SimulateRequest, simulation_json

    request = SimulateRequest(
        robot=given_or_default(robot_path, DEFAULT_ROBOT, "--robot"),
        kb=given_or_default(kb_path, DEFAULT_KB, "--kb"),
        plans=plans,
        scenario=scenario,
        with_vision=with_vision,
        out=out,
        video=video,
        seed=seed,
    )
    with progress_bar("simulating steps", 1) as bar:
        report = simulate(request, progress=bar)
    if fmt is Format.json:
        data = simulation_json(report)
        for step in data["steps"]:
            step.pop("samples")
        echo_json(data)
    else:
        ok = sum(s.ok for s in report.steps)
        speed = report.simulated_seconds / max(report.physics_seconds, 1e-9)
        typer.echo(
            f"{report.robot}: {ok} of {len(report.steps)} steps succeeded in simulation "
            f"({report.simulated_seconds:.1f} s simulated, {speed:.1f}x real time)"
        )
        for s in report.steps:
            typer.echo(f"  {s.name:<22} {'ok' if s.ok else 'FAILED'}")
            for r in s.reasons:
                typer.echo(f"      {r}")
            for name, err in s.recognised.items():
                typer.echo(f"      vision put {name} {err * 100:.1f} cm from where it is")
        if out is not None:
            typer.echo(f"wrote {len(report.files)} files to {shown_path(out)}")
    if not report.ok:
        raise typer.Exit(1)
