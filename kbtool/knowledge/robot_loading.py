"""Loading a robot profile: validate it, then hand back its files.

Kept apart from :mod:`kbtool.knowledge.robot_files` (pure: locating files,
reading SRDF postures) so that the robot checks can use those without an
import circle through :mod:`kbtool.knowledge.validate`.
"""

from __future__ import annotations

from pathlib import Path

from kbtool.errors import KnowledgeError, MissingExtraError
from kbtool.knowledge.robot_files import LoadedRobot, robot_files
from kbtool.knowledge.schema.robot import RobotProfile
from kbtool.knowledge.validate import run_checks


def load_robot(path: Path | str, allow_outside: bool = False) -> LoadedRobot:
    """Validate and load a robot profile.

    Raises:
        KnowledgeError: the profile has errors (all of them in ``diagnostics``).
        MissingExtraError: it needs example-robot-data, which is not installed.
    """
    path = Path(path).resolve()
    ctx = run_checks(path, root=path.parent, allow_outside=allow_outside)
    missing = [d for d in ctx.report.warnings if d.code == "missing-extra"]
    if missing:
        raise MissingExtraError(missing[0].problem.split(";")[0], path=path, hint=missing[0].hint)
    if ctx.report.errors:
        first = ctx.report.sorted()[0]
        raise KnowledgeError(
            f"robot profile is invalid: {first.format()}",
            path=path,
            diagnostics=ctx.report.diagnostics,
            hint="run kbtool validate on it for the full list",
        )
    profile = ctx.models[path]
    if not isinstance(profile, RobotProfile):
        raise KnowledgeError(
            "this file is not a robot profile",
            path=path,
            key="kind",
            hint="robot profiles have kind: robot",
        )
    return LoadedRobot(profile, path, robot_files(profile, path, path.parent, allow_outside))
