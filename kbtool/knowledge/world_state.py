"""The world state: current poses of movable instances and of the robot.

Recognition writes it and planning reads it.  It lives in its own file, named
by the environment, so the hand-written knowledge is never rewritten.  Every
write is atomic and keeps the previous state as ``<file>.bak``.
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Protocol

import numpy as np
import yaml
from pydantic import ValidationError

from kbtool.io.atomic_write import write_text_atomic
from kbtool.io.file_lock import file_lock
from kbtool.io.yaml_source import located_error, read_yaml
from kbtool.knowledge.schema.base import Pose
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
    *,
    root: Path | None = None,
) -> WorldState:
    """Merge new poses into the world state file and write it atomically.

    Instances not named keep their previous entries; the previous file is kept
    as ``<file>.bak``.  The read, merge and write happen under an exclusive
    lock on the file (:func:`kbtool.io.file_lock.file_lock`), so two processes
    updating different instances at once both keep their poses.

    Args:
        path: the world state file (created if missing).
        environment: the environment's name.
        instances: instance name -> new state.
        robot: the robot's new base pose, if it was localised.
        root: the folder the lock file must stay in (the knowledge root; None:
            the file's own folder).

    Returns:
        The state written.

    Raises:
        KnowledgeError: the existing file is invalid (it is left untouched).
        WriteError: the file cannot be written, or another process kept it
            locked (it is left untouched).
    """
    with file_lock(path, root=root):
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


class Sighting(Protocol):
    """What recognition found of one object (a recognition result has these attributes)."""

    @property
    def T_world_object(self) -> np.ndarray:
        """(4, 4) the recognised pose, world frame [m]."""

    @property
    def std(self) -> np.ndarray | Sequence[float]:
        """Posterior standard deviation per state axis."""

    @property
    def top_weight(self) -> float:
        """Largest normalised particle weight."""


def record(
    path: Path,
    environment: str,
    objects: Mapping[str, Sighting] | None = None,
    T_world_base: np.ndarray | None = None,
    *,
    source: str = "recognize",
    root: Path | None = None,
) -> WorldState:
    """Record recognised poses (and the localised robot base) in the world state, stamped now.

    The one place that turns recognition results into world-state entries;
    :func:`update_world_state` merges and writes them.

    Args:
        path: the world state file (created if missing).
        environment: the environment's name.
        objects: instance name -> what recognition found.
        T_world_base: (4, 4) the robot base pose [m], if it was localised.
        source: who found the poses.
        root: the folder the lock file must stay in (the knowledge root).

    Raises:
        KnowledgeError: the existing file is invalid (it is left untouched).
        WriteError: the file cannot be written (it is left untouched).
    """
    stamp = now_iso()
    instances = {
        name: InstanceState(
            pose=Pose.from_matrix(s.T_world_object),
            source=source,
            stamp=stamp,
            std=[float(x) for x in s.std],
            top_weight=float(s.top_weight),
        )
        for name, s in (objects or {}).items()
    }
    robot = (
        None
        if T_world_base is None
        else RobotState(base=Pose.from_matrix(T_world_base), source=source, stamp=stamp)
    )
    return update_world_state(path, environment, instances, robot, root=root)
