"""What a URDF declares, with source lines, and its linear forward kinematics.

:func:`kbtool.knowledge.urdf.parse_urdf` builds these from the file.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kbtool.errors import InputFileError
from kbtool.geometry.transforms import axis_rotation


@dataclass(frozen=True)
class UrdfProblem:
    """A problem inside a URDF, at its line."""

    line: int
    key: str
    problem: str
    hint: str = ""
    column: int = 1


@dataclass(frozen=True)
class UrdfJoint:
    """A joint as written: its type, links, line, and kinematics.

    Attributes:
        origin: (4, 4) ``T_parent_joint`` [m].
        axis: (3,) the joint axis in the joint frame (unit length for revolute joints).
        mimic: ``(joint, multiplier, offset)`` when the joint mimics another.
        lower: a revolute or prismatic joint's lower position limit [rad] or [m], or None.
        upper: its upper position limit, or None.
        velocity: its ``<limit velocity>`` [rad/s] or [m/s], or None when not given.
    """

    name: str
    type: str
    parent: str
    child: str
    line: int
    origin: np.ndarray = field(default_factory=lambda: np.eye(4), compare=False)
    axis: np.ndarray = field(default_factory=lambda: np.array([1.0, 0, 0]), compare=False)
    mimic: tuple[str, float, float] | None = None
    lower: float | None = None
    upper: float | None = None
    velocity: float | None = None


@dataclass(frozen=True)
class MeshRef:
    """A ``<mesh filename=...>`` in a link, at its line."""

    filename: str
    line: int
    link: str
    column: int = 1


@dataclass
class UrdfInfo:
    """What a URDF declares, with source lines.

    Attributes:
        path: the file.
        name: the robot name.
        links: link name -> line.
        joints: joint name -> joint.
        meshes: mesh references.
        problems: structural problems found while reading.
        root_link: the root of the link tree ('' if there is none).
    """

    path: Path
    name: str
    links: dict[str, int] = field(default_factory=dict)
    joints: dict[str, UrdfJoint] = field(default_factory=dict)
    meshes: list[MeshRef] = field(default_factory=list)
    problems: list[UrdfProblem] = field(default_factory=list)
    root_link: str = ""
    _element: Any = None
    _robot: Any = None
    _lines: list[str] = field(default_factory=list)

    def column(self, el: Any) -> int:
        """1-based column of an element's start tag on its source line."""
        line = el.sourceline or 0
        if not 0 < line <= len(self._lines):
            return 1
        return self._lines[line - 1].find("<" + str(el.tag)) + 1 or 1

    def problem(self, el: Any, key: str, problem: str, hint: str = "") -> None:
        """Record a structural problem at an element."""
        self.problems.append(UrdfProblem(el.sourceline or 0, key, problem, hint, self.column(el)))

    def frames(self) -> set[str]:
        """Names usable as frames: links and joints (as pinocchio sees them)."""
        return set(self.links) | set(self.joints)

    def robot(self) -> Any:
        """Yourdfpy's parse of the links and joints (geometry elements), built once.

        Raises:
            InputFileError: yourdfpy cannot parse an element.
        """
        if self._robot is None:
            import yourdfpy

            try:
                self._robot = yourdfpy.URDF._parse_robot(self._element)
            except Exception as e:  # yourdfpy raises bare exceptions on odd elements
                raise InputFileError(
                    f"URDF cannot be parsed: {type(e).__name__}: {e}",
                    path=self.path,
                    code="urdf-load",
                    hint="check the links' geometry and origins",
                ) from e
        return self._robot

    def link_transforms(
        self, configuration: dict[str, float] | None = None
    ) -> dict[str, np.ndarray]:
        """Each link's pose in the root link frame, at a joint configuration.

        One walk from the root (linear in the number of links).  Revolute and
        continuous joints rotate about their unit axis, prismatic joints slide
        along it; fixed, floating and planar joints stay at their origin, as in
        yourdfpy.  A mimic joint follows ``multiplier * q + offset``.

        Args:
            configuration: joint name -> position [rad or m]; unlisted joints at zero.

        Returns:
            link name -> (4, 4) float64 transform ``T_root_link``, for every link
            reachable from the root.
        """
        cfg = configuration or {}
        children: dict[str, list[UrdfJoint]] = {}
        for j in self.joints.values():
            children.setdefault(j.parent, []).append(j)
        out = {self.root_link: np.eye(4)} if self.root_link else {}
        queue = deque(out)
        while queue:
            link = queue.popleft()
            for j in children.get(link, []):
                if j.child in out:
                    continue
                out[j.child] = out[link] @ joint_motion(j, self._position(j, cfg))
                queue.append(j.child)
        return out

    def _position(self, j: UrdfJoint, cfg: dict[str, float]) -> float:
        if j.mimic is None:
            return float(cfg.get(j.name, 0.0))
        other = self.joints.get(j.mimic[0])
        actuated = other is not None and other.mimic is None and other.type != "fixed"
        q = float(cfg.get(j.mimic[0], 0.0)) if actuated else 0.0
        return j.mimic[1] * q + j.mimic[2]


def joint_motion(j: UrdfJoint, q: float) -> np.ndarray:
    """(4, 4) ``T_parent_child`` of a joint at position ``q`` [rad or m]."""
    T = j.origin.copy()
    if j.type == "prismatic":
        T[:3, 3] += j.origin[:3, :3] @ (q * j.axis)
    elif j.type in ("revolute", "continuous"):
        T[:3, :3] = j.origin[:3, :3] @ axis_rotation(j.axis, q)
    return T
