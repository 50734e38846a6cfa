"""The world state: current poses of movable instances and of the robot.

Recognition writes it and planning reads it.  It lives in its own file, named
by the environment, so the hand-written knowledge is never rewritten.  Every
write is atomic and keeps the previous state as ``<file>.bak``.
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Mapping
from pathlib import Path

import yaml
from pydantic import ValidationError

from kbtool.io.atomic_write import write_text_atomic
from kbtool.io.yaml_source import located_error, read_yaml
from kbtool.knowledge.schema.state import InstanceState, RobotState, WorldState

BACKUP_SUFFIX = ".bak"


def now_iso() -> str:
    """The current UTC time in ISO 8601, to the second."""
    return _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z")


def read_world_state(path: Path) -> WorldState | None:
    """Read a world state file; ``None`` if it does not exist.

    Raises:
        InputFileError: unreadable or not YAML.
        KnowledgeError: not a valid world state (the error names line and key).
    """
    if not path.is_file():
        return None
    doc = read_yaml(path)
    try:
        return WorldState.model_validate(doc.data)
    except ValidationError as e:
        raise located_error(doc, e, "delete the file to start again from the nominal poses") from e


def world_state_text(state: WorldState) -> str:
    """The YAML text kbtool writes for a world state."""
    body = yaml.safe_dump(
        state.model_dump(mode="json", exclude_none=True),
        sort_keys=False,
        default_flow_style=None,
        width=100,
    )
    return (
        "# Written by kbtool; do not edit by hand while kbtool runs.\n"
        "# Current poses of movable instances (world frame, m and rad).\n" + body
    )


def update_world_state(
    path: Path,
    environment: str,
    instances: Mapping[str, InstanceState] | None = None,
    robot: RobotState | None = None,
) -> WorldState:
    """Merge new poses into the world state file and write it atomically.

    Instances not named keep their previous entries; the previous file is kept
    as ``<file>.bak``.

    Args:
        path: the world state file (created if missing).
        environment: the environment's name.
        instances: instance name -> new state.
        robot: the robot's new base pose, if it was localised.

    Returns:
        The state written.

    Raises:
        KnowledgeError: the existing file is invalid (it is left untouched).
        WriteError: the file cannot be written (it is left untouched).
    """
    state = read_world_state(path) or WorldState(kind="world_state", environment=environment)
    merged = dict(state.instances)
    merged.update(instances or {})
    new = WorldState(
        kind="world_state",
        environment=environment,
        instances=merged,
        robot=robot if robot is not None else state.robot,
    )
    write_text_atomic(path, world_state_text(new), backup_suffix=BACKUP_SUFFIX)
    return new
