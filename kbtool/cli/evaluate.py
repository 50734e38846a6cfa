"""``kbtool evaluate``: score pose estimates against an image set's ground truth."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from kbtool.cli.options import (
    DEFAULT_KB,
    EveryOption,
    FirstOption,
    FramesSelectOption,
    frame_selection,
    given_or_default,
)
from kbtool.cli.output import Format, echo_json, handle_errors, shown_path
from kbtool.cli.progress import loading_knowledge, working
from kbtool.cli.ranges import bounds


def _fmt(v: float | None, scale: float = 1.0, digits: int = 2) -> str:
    return "-" if v is None else f"{v * scale:.{digits}f}"


@handle_errors
def evaluate_command(
    results: Annotated[Path, typer.Argument(help="kbtool results JSON or BOP results CSV.")],
    ground_truth: Annotated[
        Path, typer.Option("--ground-truth", "-g", help="Image set with scene_gt.json.")
    ],
    kb_path: Annotated[
        Path,
        typer.Option("--kb", help="Knowledge the set was made from (default relative to here)."),
    ] = DEFAULT_KB,
    te: Annotated[float, typer.Option(**bounds("--te"), help="Translation threshold [m].")] = 0.02,
    re: Annotated[float, typer.Option(**bounds("--re"), help="Rotation threshold [deg].")] = 10.0,
    add_threshold: Annotated[
        float,
        typer.Option(
            "--add", **bounds("--add"), help="ADD(-S) threshold, fraction of the diameter."
        ),
    ] = 0.10,
    objects: Annotated[str | None, typer.Option(help="Comma-separated objects to score.")] = None,
    bop_csv: Annotated[
        Path | None, typer.Option(help="Also write the estimates as a BOP results CSV.")
    ] = None,
    fmt: Annotated[Format, typer.Option("--format", "-f")] = Format.text,
    split: Annotated[str, typer.Option(help="BOP dataset: the split.")] = "test",
    scenes: Annotated[
        str | None, typer.Option(help="BOP dataset: scene ids, e.g. 48,49 (default: all).")
    ] = None,
    frames_select: FramesSelectOption = None,
    every: EveryOption = 1,
    first: FirstOption = None,
) -> None:
    """Translation and rotation errors (symmetry-aware), ADD(-S) and success rates.

    Against a BOP dataset root: per scene and in total, with the BOP Challenge's
    MSSD and MSPD recalls (AR_MSSD, AR_MSPD) beside.
    """
    selection = frame_selection(frames_select, every, first)
    kb = loading_knowledge(given_or_default(kb_path, DEFAULT_KB, "--kb"))  # shows a spinner
    from kbtool.evaluation.evaluate import Thresholds  # light once kb is loaded
    from kbtool.sensors.bop_dataset import is_bop_dataset
    from kbtool.tasks.evaluate import evaluate

    if is_bop_dataset(ground_truth):
        from kbtool.tasks.evaluate_dataset import evaluate_bop_dataset

        with working("scoring the estimates"):
            dreport = evaluate_bop_dataset(
                kb,
                results,
                ground_truth,
                split,
                scenes,
                Thresholds(te, re, add_threshold),
                objects.split(",") if objects else None,
                frames=selection,
            )
        _dataset_table(dreport, fmt)
        return
    with working("scoring the estimates"):
        report = evaluate(
            kb,
            results,
            ground_truth,
            Thresholds(te, re, add_threshold),
            objects.split(",") if objects else None,
            bop_csv,
            frames=selection,
        )
    if fmt is Format.json:
        echo_json(report.to_dict())
        return
    head = (
        f"{'object':<16}{'gt':>5}{'found':>7}{'te med [cm]':>13}{'re med [deg]':>14}"
        f"{'ADD(-S) [%D]':>14}{'ok te/re':>10}{'ok ADD':>9}"
    )
    typer.echo(head)
    for s in [*report.per_object, report.overall]:
        typer.echo(
            f"{s.name:<16}{s.n_gt:>5}{s.n_found:>7}{_fmt(s.te_median, 100):>13}"
            f"{_fmt(s.re_median_deg):>14}{_fmt(s.add_mean, 100, 1):>14}"
            f"{s.success_rate:>10.1%}{s.add_success_rate:>9.1%}"
        )
    typer.echo("(%D: percent of the object's diameter)")
    th = report.thresholds
    typer.echo(
        f"thresholds: te < {th.te * 100:g} cm and re < {th.re_deg:g} deg; "
        f"ADD(-S) < {th.add:.0%} of the diameter"
    )
    if report.mean_time is not None:
        typer.echo(f"mean time per image: {report.mean_time:.3f} s")
    if bop_csv is not None:
        typer.echo(f"wrote {shown_path(bop_csv)}")


def _dataset_table(report, fmt: Format) -> None:
    if fmt is Format.json:
        echo_json(report.to_dict())
        return
    typer.echo(
        f"{'scene':<8}{'gt':>5}{'found':>7}{'te med [cm]':>13}{'ADD(-S) [%D]':>14}"
        f"{'ok te/re':>10}{'ok ADD':>9}{'AR_MSSD':>9}{'AR_MSPD':>9}"
    )
    rows = [(str(s), r.overall, b) for s, (r, b) in sorted(report.per_scene.items())]
    rows.append(("total", report.total.overall, report.total_recall))
    for name, st, bop in rows:
        typer.echo(
            f"{name:<8}{st.n_gt:>5}{st.n_found:>7}{_fmt(st.te_median, 100):>13}"
            f"{_fmt(st.add_mean, 100, 1):>14}{st.success_rate:>10.1%}{st.add_success_rate:>9.1%}"
            f"{bop['AR_MSSD']:>9.3f}{bop['AR_MSPD']:>9.3f}"
        )
    typer.echo(
        "AR_MSSD / AR_MSPD: BOP recall averaged over thresholds 5-50 % of the diameter / "
        "5-50 px x width/640 (every ground-truth instance counted, no visibility filter)"
    )
