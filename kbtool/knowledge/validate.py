"""``validate``: check a knowledge folder or file and report every problem in one run."""

from __future__ import annotations

from pathlib import Path

from kbtool.errors import UsageError
from kbtool.io.limits import DEFAULT_LIMITS, DEFAULT_TOLERANCES, Limits, Tolerances
from kbtool.knowledge.checks.common import check_histogram
from kbtool.knowledge.checks.environment import check_environment
from kbtool.knowledge.checks.objects import check_object
from kbtool.knowledge.checks.robot import check_calibration, check_robot
from kbtool.knowledge.checks.scenario import check_scenario
from kbtool.knowledge.checks.units import check_bop_ids
from kbtool.knowledge.context import Context
from kbtool.knowledge.diagnostics import Report
from kbtool.knowledge.paths import find_root
from kbtool.knowledge.schema import (
    Environment,
    HistogramFile,
    ObjectKnowledge,
    RobotProfile,
    Scenario,
)
from kbtool.sensors.calibration import is_opencv_storage

YAML_SUFFIXES = (".yaml", ".yml")


def discover(path: Path) -> list[Path]:
    """The YAML files to check under ``path`` (itself, if it is a file), sorted.

    Hidden folders and files are skipped.
    """
    path = path.resolve()
    if path.is_file():
        return [path]
    out = []
    for p in sorted(path.rglob("*")):
        rel = p.relative_to(path)
        if any(part.startswith(".") for part in rel.parts):
            continue
        if p.is_file() and p.suffix.lower() in YAML_SUFFIXES:
            out.append(p)
    return out


def make_context(
    path: Path,
    *,
    root: Path | None = None,
    allow_outside: bool = False,
    limits: Limits = DEFAULT_LIMITS,
    tol: Tolerances = DEFAULT_TOLERANCES,
) -> Context:
    """A fresh validation context for ``path``.

    Raises:
        UsageError: ``path`` does not exist.
    """
    if not path.exists():
        raise UsageError(
            f"'{path}' does not exist",
            path=path,
            hint="give a knowledge folder, an environment, object or robot file",
        )
    root = (root or find_root(path)).resolve()
    return Context(
        root=root, report=Report(root=root), allow_outside=allow_outside, limits=limits, tol=tol
    )


def check_file(ctx: Context, path: Path) -> None:
    """Check one YAML file by its kind (calibration files have none)."""
    real = ctx.confined(path)
    if real is None:
        return
    path = real
    if is_opencv_storage(path):
        check_calibration(ctx, path)
        return
    doc = ctx.read(path)
    if doc is None:
        return
    if isinstance(doc.data, dict) and "kind" not in doc.data and "camera_matrix" in doc.data:
        check_calibration(ctx, path)
        return
    doc, model = ctx.model(path)
    if model is None or doc is None:
        return
    if isinstance(model, Environment):
        check_environment(ctx, doc, model)
    elif isinstance(model, ObjectKnowledge):
        check_object(ctx, doc, model)
    elif isinstance(model, RobotProfile):
        check_robot(ctx, doc, model)
    elif isinstance(model, HistogramFile):
        check_histogram(ctx, doc, ("values",), model, model.values)
    elif isinstance(model, Scenario):
        check_scenario(ctx, doc, model)


def run_checks(
    path: Path | str,
    *,
    root: Path | None = None,
    allow_outside: bool = False,
    limits: Limits = DEFAULT_LIMITS,
    tol: Tolerances = DEFAULT_TOLERANCES,
) -> Context:
    """Check every YAML file under ``path``; the context holds the report and what was read.

    Raises:
        UsageError: ``path`` does not exist or holds no YAML file.
    """
    path = Path(path)
    ctx = make_context(path, root=root, allow_outside=allow_outside, limits=limits, tol=tol)
    files = discover(path)
    if not files:
        raise UsageError(
            f"no YAML files under '{path}'",
            path=path,
            hint="point at a knowledge folder such as knowledge/kitchen",
        )
    # scenarios last: their checks look the environment's objects up
    for f in sorted(files, key=lambda p: "scenarios" in p.parts):
        check_file(ctx, f)
    objects = {}
    for p, m in ctx.models.items():
        doc = ctx.read(p) if isinstance(m, ObjectKnowledge) else None
        if doc is not None and isinstance(m, ObjectKnowledge):
            objects[p] = (doc, m)
    check_bop_ids(ctx, objects)
    return ctx


def validate(
    path: Path | str,
    *,
    root: Path | None = None,
    allow_outside: bool = False,
    limits: Limits = DEFAULT_LIMITS,
    tol: Tolerances = DEFAULT_TOLERANCES,
) -> Report:
    """Check a knowledge folder, environment, object file or robot profile.

    Every problem is reported, each at its file, line and column; nothing is raised
    for bad knowledge.

    Args:
        path: a folder (every YAML file under it) or one file.
        root: the knowledge root references must stay in (default: see
            :func:`kbtool.knowledge.paths.find_root`).
        allow_outside: accept absolute paths and paths outside the root.
        limits: size caps.
        tol: tolerances of the geometric checks.

    Returns:
        The report; ``report.exit_code()`` is 0 when there is no error.

    Raises:
        UsageError: ``path`` does not exist or holds no YAML file.
    """
    return run_checks(path, root=root, allow_outside=allow_outside, limits=limits, tol=tol).report
