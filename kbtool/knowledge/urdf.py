"""Safe URDF reading with source lines, structural checks and linear forward kinematics.

The XML is read by :mod:`kbtool.knowledge.urdf_xml` (bounded, no entities or
DTDs).  Every link, joint and mesh reference keeps its ``sourceline`` so that
problems are reported at the URDF's own line, which yourdfpy alone cannot do.
Link, joint and geometry counts are capped before anything is built, every
number in an origin, axis, limit or geometry must be finite, and every graph
walk (roots, cycles, forward kinematics) is linear in the number of links.
yourdfpy is used only to parse links' collision and visual geometry.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kbtool.errors import InputFileError
from kbtool.geometry.transforms import rpy_to_matrix
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.knowledge.urdf_xml import read_xml

#: Numeric attributes checked on each element: tag -> attribute -> count (0: any).
NUMERIC_ATTRIBUTES: dict[str, dict[str, int]] = {
    "origin": {"xyz": 3, "rpy": 3},
    "axis": {"xyz": 3},
    "limit": {"lower": 1, "upper": 1, "effort": 1, "velocity": 1},
    "box": {"size": 3},
    "cylinder": {"radius": 1, "length": 1},
    "sphere": {"radius": 1},
    "mesh": {"scale": 0},
    "mass": {"value": 1},
    "inertia": {a: 1 for a in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")},
    "mimic": {"multiplier": 1, "offset": 1},
    "dynamics": {"damping": 1, "friction": 1},
}

_MOVING = ("revolute", "continuous", "prismatic")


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
        T[:3, :3] = j.origin[:3, :3] @ axis_angle(j.axis, q)
    return T


def axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """(3, 3) rotation by ``angle`` [rad] about ``axis`` (normalised here)."""
    x, y, z = axis / np.linalg.norm(axis)
    c, s = math.cos(angle), math.sin(angle)
    C = 1.0 - c
    return np.array(
        [
            [c + x * x * C, x * y * C - z * s, x * z * C + y * s],
            [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
            [z * x * C - y * s, z * y * C + x * s, c + z * z * C],
        ]
    )


def _limits(joint: Any) -> tuple[float | None, float | None]:
    """A revolute or prismatic joint's ``<limit lower upper>`` [rad] or [m] (None if not given)."""
    if joint.get("type", "") not in ("revolute", "prismatic"):
        return None, None
    limit = joint.find("limit")
    out: list[float | None] = []
    for attr in ("lower", "upper"):
        try:
            v = float(limit.get(attr)) if limit is not None and limit.get(attr) else None
        except ValueError:
            v = None
        out.append(v if v is not None and np.isfinite(v) else None)
    return out[0], out[1]


def parse_urdf(path: Path, limits: Limits = DEFAULT_LIMITS) -> UrdfInfo:
    """Parse a URDF safely and index its links, joints and meshes.

    Args:
        path: the URDF file.
        limits: size and count caps.

    Returns:
        The parsed URDF; structural problems (unknown links, cycles, several
        trees, non-finite numbers) are in ``problems``, not raised.

    Raises:
        InputFileError: the file is missing, too large, not well-formed XML, or
            has more links, joints or geometry elements than the caps allow.
        UnsafeInputError: the file declares entities or an external DTD.
    """
    root, data = read_xml(path, limits, "URDF")
    if root.tag != "robot":
        raise InputFileError(
            f"root element is <{root.tag}>, not <robot>",
            path=path,
            line=root.sourceline,
            hint="a URDF's root element is <robot name=...>",
        )
    _check_counts(path, root, limits)
    text = data.decode("utf-8", errors="replace")
    info = UrdfInfo(path=path, name=root.get("name", ""), _element=root, _lines=text.splitlines())
    if not info.name:
        info.problem(root, "robot", "<robot> has no name attribute", "add name=...")
    _check_numbers(info, root)
    _index_links(info, root)
    _index_joints(info, root)
    _check_tree(info, root)
    return info


def _check_counts(path: Path, root: Any, limits: Limits) -> None:
    for what, found, cap in (
        ("links", root.findall("link"), limits.max_urdf_links),
        ("joints", root.findall("joint"), limits.max_urdf_joints),
        ("collision and visual elements", root.findall("link/*"), limits.max_urdf_geometries),
    ):
        if len(found) > cap:
            raise InputFileError(
                f"URDF has {len(found)} {what}, over the cap of {cap}",
                path=path,
                line=found[cap].sourceline,
                code="too-large",
                hint="simplify the model, or raise the cap in Limits",
            )


def _floats(text: str) -> list[float] | None:
    try:
        return [float(v) for v in text.split()]
    except ValueError:
        return None


def _check_numbers(info: UrdfInfo, root: Any) -> None:
    for el in root.iter(*NUMERIC_ATTRIBUTES):
        for attr, count in NUMERIC_ATTRIBUTES[str(el.tag)].items():
            text = el.get(attr)
            if text is None:
                continue
            values = _floats(text)
            key = f"<{el.tag}> {attr}"
            if values is None or (count and len(values) != count) or not values:
                n = f"{count} numbers" if count > 1 else "a number"
                info.problem(el, key, f"'{text[:40]}' is not {n}", "write plain numbers (SI units)")
            elif not all(math.isfinite(v) for v in values):
                info.problem(
                    el, key, f"'{text[:40]}' is not finite", "NaN and infinity are not allowed"
                )


def _index_links(info: UrdfInfo, root: Any) -> None:
    for el in root.findall("link"):
        name = el.get("name")
        if not name:
            info.problem(el, "link", "<link> has no name attribute", "add name=...")
            continue
        if name in info.links:
            info.problem(
                el,
                f"link {name}",
                f"duplicate link name '{name}'",
                f"first defined at line {info.links[name]}",
            )
            continue
        info.links[name] = el.sourceline
        for mesh in el.iter("mesh"):
            fname = mesh.get("filename")
            if fname:
                info.meshes.append(MeshRef(fname, mesh.sourceline, name, info.column(mesh)))
            else:
                info.problem(
                    mesh,
                    f"link {name}",
                    "<mesh> has no filename attribute",
                    'add filename="meshes/part.stl" (relative to the URDF) or use a primitive',
                )


def _vector(el: Any, attr: str, default: list[float]) -> np.ndarray:
    values = _floats(el.get(attr, "")) if el is not None and el.get(attr) else None
    if values is None or len(values) != 3 or not all(math.isfinite(v) for v in values):
        return np.array(default, dtype=np.float64)
    return np.array(values, dtype=np.float64)


def _joint_kinematics(el: Any) -> tuple[np.ndarray, np.ndarray, tuple[str, float, float] | None]:
    origin = el.find("origin")
    T = np.eye(4)
    T[:3, :3] = rpy_to_matrix(_vector(origin, "rpy", [0.0, 0.0, 0.0]))
    T[:3, 3] = _vector(origin, "xyz", [0.0, 0.0, 0.0])
    axis = _vector(el.find("axis"), "xyz", [1.0, 0.0, 0.0])
    mimic = None
    m = el.find("mimic")
    if m is not None:
        mult = _floats(m.get("multiplier", "1")) or [1.0]
        off = _floats(m.get("offset", "0")) or [0.0]
        mimic = (m.get("joint", ""), mult[0], off[0])
    return T, axis, mimic


def _index_joints(info: UrdfInfo, root: Any) -> None:
    children: set[str] = set()
    for el in root.findall("joint"):
        name = el.get("name", "")
        parent = el.find("parent")
        child = el.find("child")
        pname = parent.get("link", "") if parent is not None else ""
        cname = child.get("link", "") if child is not None else ""
        if not name:
            info.problem(el, "joint", "<joint> has no name attribute", "add name=...")
            continue
        if name in info.joints:
            info.problem(el, f"joint {name}", f"duplicate joint name '{name}'")
            continue
        origin, axis, mimic = _joint_kinematics(el)
        jtype = el.get("type", "")
        if jtype in _MOVING and not np.linalg.norm(axis) > 1e-12:
            info.problem(el.find("axis"), f"joint {name}.axis", "the joint axis has zero length")
            axis = np.array([1.0, 0.0, 0.0])
        lower, upper = _limits(el)
        info.joints[name] = UrdfJoint(
            name, jtype, pname, cname, el.sourceline, origin, axis, mimic, lower, upper
        )
        for role, link, sub in (("parent", pname, parent), ("child", cname, child)):
            if link not in info.links:
                info.problem(
                    sub if sub is not None else el,
                    f"joint {name}.{role}",
                    f"unknown link '{link}'",
                    "define the link or fix the name",
                )
        if cname in children:
            info.problem(el, f"joint {name}.child", f"link '{cname}' has two parents")
        children.add(cname)


def _check_tree(info: UrdfInfo, root: Any) -> None:
    """Report joint cycles (at the first joint's line) and forests; linear in size."""
    up: dict[str, UrdfJoint] = {}
    for j in info.joints.values():
        if j.child in info.links and j.parent in info.links:
            up.setdefault(j.child, j)
    state: dict[str, int] = {}  # 1: on the current walk, 2: done
    in_cycle: set[str] = set()
    for start in info.links:
        walk: list[str] = []
        cur: str | None = start
        while cur is not None and cur not in state:
            state[cur] = 1
            walk.append(cur)
            cur = up[cur].parent if cur in up else None
        if cur is not None and state.get(cur) == 1:
            cycle = walk[walk.index(cur) :]
            in_cycle.update(cycle)
            joints = sorted((up[link] for link in cycle), key=lambda j: j.line)
            first = joints[0]
            el = next(e for e in root.findall("joint") if e.get("name") == first.name)
            info.problem(
                el,
                f"joint {first.name}",
                "the joints form a cycle: " + " -> ".join(j.name for j in joints),
                "a URDF is a tree; remove one joint of the cycle",
            )
        for link in walk:
            state[link] = 2
    roots = [link for link in info.links if link not in up and link not in in_cycle]
    if len(roots) == 1:
        info.root_link = roots[0]
    elif info.links and not (in_cycle and len(roots) <= 1):
        info.problem(
            root,
            "robot",
            f"the links form {len(roots)} trees, not one (roots: {', '.join(roots[:10])})",
            "connect every link to the root with a joint",
        )
