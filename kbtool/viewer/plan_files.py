"""Reading a ``kbtool plan --out`` folder (plan.json + trajectory.csv) for the viewer.

Every problem is a located :class:`~kbtool.errors.InputFileError` (file, line,
column of the offending cell); non-finite numbers are refused.  Files are read
with a size cap.  The plan's ``robot`` must be a plain profile name (it names
``robots/<robot>.yaml``): a plan folder from someone else cannot make the viewer
load a YAML file from anywhere else.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydantic import TypeAdapter, ValidationError

from kbtool.errors import InputFileError
from kbtool.io.bounded_read import read_text_bounded
from kbtool.knowledge.schema.base import Name
from kbtool.planning.plan_world import SOURCES, PlanWorld, world_from_json

#: Largest plan.json / trajectory.csv kbtool reads [bytes].
MAX_PLAN_BYTES = 64_000_000

#: The CSV's first columns: time and the free-flyer base.
BASE_COLUMNS = ["time", "base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw"]


@dataclass(frozen=True)
class KeyInfo:
    """One key posture of a plan.

    Attributes:
        label: e.g. ``reach:grasp``.
        t: its time [s].
        T_world_object: (4, 4) the manipulated object there, or None if the plan does not say.
    """

    label: str
    t: float
    T_world_object: np.ndarray | None = None


@dataclass(frozen=True)
class PlanFiles:
    """A plan as written by ``kbtool plan``.

    Attributes:
        folder: the ``--out`` folder.
        robot: robot name.
        instance: the manipulated instance.
        motion: the motion.
        hand: the hand used (``left`` / ``right``).
        joint_names: the CSV's joint columns, in ``q[7:]`` order.
        keys: key postures, in time order.
        times: (T,) [s], increasing.
        q: (T, 7 + J) full configurations: base xyz [m], quaternion xyzw, joints [rad].
        world: the poses and joints the plan was made with (None: an older plan
            that did not record them; the knowledge's are drawn then).
    """

    folder: Path
    robot: str
    instance: str
    motion: str
    hand: str
    joint_names: list[str]
    keys: list[KeyInfo] = field(default_factory=list)
    times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    q: np.ndarray = field(default_factory=lambda: np.zeros((0, 7)))
    world: PlanWorld | None = None


def _read_text(path: Path) -> str:
    return read_text_bounded(path, MAX_PLAN_BYTES, what="plan file")


def _matrix(value: object, path: Path, key: str) -> np.ndarray:
    try:
        T = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as e:
        raise InputFileError("not a 4x4 matrix", path=path, key=key) from e
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise InputFileError("not a finite 4x4 matrix", path=path, key=key, expected="4x4")
    return T


_NAME = TypeAdapter(Name)


def _check_robot_name(data: dict, text: str, path: Path) -> None:
    """``robot`` must be a profile name: letters, digits, '_' and '-' (no '/', no '..')."""
    robot = data["robot"]
    try:
        _NAME.validate_python(robot)
    except ValidationError as e:
        at = text.find('"robot"')
        line = text.count("\n", 0, at) + 1 if at >= 0 else None
        column = at - (text.rfind("\n", 0, at) + 1) + 1 if at >= 0 else None
        raise InputFileError(
            f"robot '{robot[:60]}' is not a plain profile name",
            path=path,
            line=line,
            column=column,
            key="robot",
            expected="1-64 letters, digits, '_' or '-', starting with a letter or '_'",
            hint="kbtool plan writes its robot profile's name here (robots/<robot>.yaml); "
            "this plan was edited or not written by kbtool plan",
        ) from e


def read_plan_json(path: Path) -> dict:
    """The plan.json data, checked for the fields the viewer uses.

    Raises:
        InputFileError: not JSON, not a plan, a field missing or of the wrong
            type, or a ``robot`` that is not a plain profile name (located).
    """
    text = _read_text(path)
    try:
        data = json.loads(text, parse_constant=_no_constant)
    except json.JSONDecodeError as e:
        raise InputFileError(f"not JSON: {e.msg}", path=path, line=e.lineno, column=e.colno) from e
    except ValueError as e:
        raise InputFileError(str(e), path=path, hint="numbers must be finite") from e
    if not isinstance(data, dict) or data.get("tool") != "kbtool plan":
        raise InputFileError(
            "not a kbtool plan file", path=path, key="tool", expected="kbtool plan"
        )
    for k in ("robot", "instance", "motion", "hand"):
        if not isinstance(data.get(k), str):
            raise InputFileError("missing or not a string", path=path, key=k)
    _check_robot_name(data, text, path)
    if not isinstance(data.get("keyframes"), list):
        raise InputFileError("missing or not a list", path=path, key="keyframes")
    return data


def _no_constant(name: str) -> float:
    raise ValueError(f"{name} is not a finite number")


def read_trajectory(path: Path) -> tuple[list[str], np.ndarray, np.ndarray]:
    """``(joint_names, times (T,) [s], q (T, 7 + J))`` from trajectory.csv.

    Raises:
        InputFileError: wrong header, a short row, a cell that is not a finite
            number (line and column given) or times that go back.
    """
    lines = _read_text(path).splitlines()
    if not lines:
        raise InputFileError("empty trajectory", path=path, line=1)
    header = [h.strip() for h in lines[0].split(",")]
    if header[: len(BASE_COLUMNS)] != BASE_COLUMNS:
        raise InputFileError(
            "unexpected header", path=path, line=1, expected=",".join(BASE_COLUMNS) + ",<joints>"
        )
    rows: list[list[float]] = []
    for n, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        cells = line.split(",")
        if len(cells) != len(header):
            raise InputFileError(
                f"{len(cells)} cells, the header has {len(header)}", path=path, line=n
            )
        row = []
        col = 1
        for name, c in zip(header, cells, strict=True):
            try:
                v = float(c)
            except ValueError:
                v = math.nan
            if not math.isfinite(v):
                raise InputFileError(
                    f"'{c.strip()}' is not a finite number", path=path, line=n, column=col, key=name
                )
            row.append(v)
            col += len(c) + 1
        rows.append(row)
    if not rows:
        raise InputFileError("no samples", path=path, line=2)
    a = np.asarray(rows)
    if np.any(np.diff(a[:, 0]) < 0):
        bad = int(np.argmax(np.diff(a[:, 0]) < 0)) + 3
        raise InputFileError("time goes back", path=path, line=bad, column=1, key="time")
    return header[len(BASE_COLUMNS) :], a[:, 0], a[:, 1:]


def read_plan(folder: Path) -> PlanFiles:
    """Read a plan folder.

    Raises:
        InputFileError: a file is missing, unreadable or malformed (located).
    """
    folder = Path(folder)
    js = folder / "plan.json"
    data = read_plan_json(js)
    names, times, q = read_trajectory(folder / "trajectory.csv")
    if isinstance(data.get("joint_names"), list) and data["joint_names"] != names:
        raise InputFileError(
            "trajectory.csv's joints differ from plan.json's joint_names",
            path=folder / "trajectory.csv",
            line=1,
            hint="both must come from the same kbtool plan run",
        )
    keys = []
    for i, k in enumerate(data["keyframes"]):
        key = f"keyframes[{i}]"
        if not isinstance(k, dict) or not isinstance(k.get("label"), str):
            raise InputFileError("a key posture needs a label", path=js, key=key)
        t = k.get("t")
        if not isinstance(t, int | float) or not math.isfinite(t):
            raise InputFileError("t is not a finite number", path=js, key=f"{key}.t")
        T = k.get("T_world_object")
        keys.append(
            KeyInfo(
                k["label"], float(t), None if T is None else _matrix(T, js, f"{key}.T_world_object")
            )
        )
    world = _world(data["world"], js) if "world" in data else None
    return PlanFiles(
        folder,
        data["robot"],
        data["instance"],
        data["motion"],
        data["hand"],
        names,
        keys,
        times,
        q,
        world,
    )


def _world(value: object, path: Path) -> PlanWorld:
    """The plan's ``world``, every field checked (located by key)."""
    items = value.get("instances") if isinstance(value, dict) else None
    if not isinstance(items, dict):
        raise InputFileError("missing or not a mapping", path=path, key="world.instances")
    checked: dict[str, dict] = {}
    for name, item in items.items():
        key = f"world.instances.{name}"
        if not isinstance(item, dict):
            raise InputFileError("not a mapping", path=path, key=key)
        T = _matrix(item.get("T_world_object"), path, f"{key}.T_world_object")
        source = item.get("source")
        if source not in SOURCES:
            raise InputFileError(
                f"unknown source {source!r}",
                path=path,
                key=f"{key}.source",
                expected="|".join(SOURCES),
            )
        cfg = item.get("configuration", {})
        if not isinstance(cfg, dict) or not all(
            isinstance(v, int | float) and math.isfinite(v) for v in cfg.values()
        ):
            raise InputFileError(
                "not a mapping of joints to finite numbers", path=path, key=f"{key}.configuration"
            )
        checked[name] = {"T_world_object": T, "source": source, "configuration": cfg}
    return world_from_json({"instances": checked})
