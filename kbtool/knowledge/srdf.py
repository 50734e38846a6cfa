"""Reading an SRDF's named postures (``<group_state>``), safely and with source lines.

A pure builder: it raises :class:`~kbtool.errors.KbError` for a bad file and
reports nothing itself; the robot checks turn its errors into diagnostics.
"""

from __future__ import annotations

import math
from pathlib import Path

from lxml import etree

from kbtool.errors import InputFileError
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.knowledge.urdf_xml import read_xml

GroupStates = dict[str, dict[str, list[float]]]


def srdf_group_states(path: Path, limits: Limits = DEFAULT_LIMITS) -> GroupStates:
    """The ``<group_state>`` entries of an SRDF: state name -> joint name -> values.

    Args:
        path: the SRDF file.
        limits: size caps (the URDF cap applies).

    Raises:
        InputFileError: unreadable, too large, not XML, or a value that is not
            a finite number (located at its line).
        UnsafeInputError: the file declares XML entities or an external DTD.
    """
    root, _ = read_xml(path, limits, "SRDF")
    out: GroupStates = {}
    for gs in root.iter("group_state"):
        joints: dict[str, list[float]] = {}
        for j in gs.iter("joint"):
            joints[j.get("name", "")] = _values(path, j)
        out[gs.get("name", "")] = joints
    return out


def _values(path: Path, el: etree._Element) -> list[float]:
    text = el.get("value", "")
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        values = [math.nan]
    if not all(math.isfinite(v) for v in values):
        raise InputFileError(
            f"joint '{el.get('name', '')}' value '{text[:40]}' is not a list of finite numbers",
            path=path,
            line=el.sourceline,
            key="group_state.joint.value",
            hint="write plain numbers [rad or m]",
        )
    return values
