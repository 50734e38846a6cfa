"""Safe URDF reading with source lines and structural checks.

The XML is read by :mod:`kbtool.knowledge.urdf_xml` (bounded, no entities or
DTDs).  Every link, joint and mesh reference keeps its ``sourceline`` so that
problems are reported at the URDF's own line, which yourdfpy alone cannot do.
Link, joint and geometry counts are capped before anything is built, every
number in an origin, axis, limit or geometry must be finite, and every graph
walk (roots, cycles, forward kinematics) is linear in the number of links.
yourdfpy is used only to parse links' collision and visual geometry.  The
result types and the forward kinematics are in :mod:`kbtool.knowledge.urdf_model`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from kbtool.errors import InputFileError
from kbtool.geometry.transforms import rpy_to_matrix
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.knowledge.urdf_model import MeshRef, UrdfInfo, UrdfJoint, UrdfProblem, joint_motion
from kbtool.knowledge.urdf_xml import read_xml

__all__ = [
    "MeshRef",
    "UrdfInfo",
    "UrdfJoint",
    "UrdfProblem",
    "joint_motion",
    "parse_urdf",
]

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


def _limits(joint: Any) -> tuple[float | None, float | None, float | None]:
    """A joint's ``<limit lower upper velocity>`` [rad] [m] [rad/s] [m/s] (None if not given).

    The position limits only for revolute and prismatic joints.
    """
    limit = joint.find("limit")
    out: list[float | None] = []
    for attr in ("lower", "upper", "velocity"):
        try:
            v = float(limit.get(attr)) if limit is not None and limit.get(attr) else None
        except ValueError:
            v = None
        out.append(v if v is not None and np.isfinite(v) else None)
    if joint.get("type", "") not in ("revolute", "prismatic"):
        out[:2] = [None, None]
    return out[0], out[1], out[2]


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
    if root.tag == "mujoco":
        raise InputFileError(
            "this is an MJCF (MuJoCo) model, not a URDF: kbtool plans with URDF robots",
            path=path,
            line=root.sourceline,
            code="mjcf-robot",
            hint="convert it to a URDF (e.g. load it with pinocchio.buildModelFromMJCF to check "
            "it, then export a URDF with a converter such as mjcf2urdf) and name that in `urdf`",
        )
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
        info.joints[name] = UrdfJoint(
            name, jtype, pname, cname, el.sourceline, origin, axis, mimic, *_limits(el)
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
