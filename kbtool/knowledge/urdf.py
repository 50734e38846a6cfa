"""Safe URDF reading with source lines, and kinematics through yourdfpy.

lxml parses the file with entity resolution, DTD loading and network access
off; a DOCTYPE that declares entities or names an external DTD is refused.
Every link, joint and mesh reference keeps its ``sourceline`` so problems can
be reported at the URDF's own line, which yourdfpy alone cannot do.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from lxml import etree

from kbtool.errors import InputFileError, UnsafeInputError
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.knowledge.paths import check_size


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
    """A joint as written: its type, parent and child links, and line."""

    name: str
    type: str
    parent: str
    child: str
    line: int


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
    _model: Any = None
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

    def model(self, filename_handler: Any = None) -> Any:
        """The yourdfpy model (no meshes loaded), built once from the safe parse."""
        if self._model is None:
            import yourdfpy

            robot = yourdfpy.URDF._parse_robot(self._element)
            self._model = yourdfpy.URDF(
                robot=robot,
                build_scene_graph=True,
                load_meshes=False,
                filename_handler=filename_handler,
            )
        return self._model

    def link_transforms(
        self, configuration: dict[str, float] | None = None
    ) -> dict[str, np.ndarray]:
        """Each link's pose in the root link frame, at a joint configuration.

        Args:
            configuration: joint name -> position [rad or m]; unlisted joints at zero.

        Returns:
            link name -> (4, 4) float64 transform ``T_root_link``.
        """
        model = self.model()
        cfg = np.zeros(len(model.actuated_joint_names))
        for i, name in enumerate(model.actuated_joint_names):
            cfg[i] = (configuration or {}).get(name, 0.0)
        if len(cfg):
            model.update_cfg(cfg)
        return {link: np.asarray(model.get_transform(link, self.root_link)) for link in self.links}


def _secure_parser() -> etree.XMLParser:
    return etree.XMLParser(
        resolve_entities=False,
        no_network=True,
        load_dtd=False,
        dtd_validation=False,
        huge_tree=False,
        remove_comments=True,
    )


def _doctype_line(text: str) -> int:
    m = re.search(r"<!DOCTYPE", text)
    return text.count("\n", 0, m.start()) + 1 if m else 1


def parse_urdf(path: Path, limits: Limits = DEFAULT_LIMITS) -> UrdfInfo:
    """Parse a URDF safely and index its links, joints and meshes.

    Args:
        path: the URDF file.
        limits: size caps.

    Returns:
        The parsed URDF; structural problems are in ``problems``, not raised.

    Raises:
        InputFileError: the file is missing, too large or not well-formed XML.
        UnsafeInputError: the file declares entities or an external DTD.
    """
    check_size(path, limits.max_urdf_bytes, "URDF")
    data = path.read_bytes()
    text = data.decode("utf-8", errors="replace")
    if re.search(r"<!ENTITY|<!DOCTYPE[^>\[]*\b(SYSTEM|PUBLIC)\b", text):
        raise UnsafeInputError(
            "URDF declares XML entities or an external DTD, which kbtool refuses to resolve",
            path=path,
            line=_doctype_line(text),
            column=1,
            hint="remove the <!DOCTYPE ...> declaration; URDF needs none",
        )
    try:
        tree = etree.ElementTree(etree.fromstring(data, parser=_secure_parser()))
    except etree.XMLSyntaxError as e:
        line, col = e.position if e.position else (e.lineno, 0)
        raise InputFileError(
            f"URDF is not well-formed XML: {e.msg}",
            path=path,
            line=line,
            column=col or None,
            hint="fix the XML near this place",
        ) from e
    docinfo = tree.docinfo
    dtd = docinfo.internalDTD
    if (dtd is not None and list(dtd.iterentities())) or docinfo.system_url:
        raise UnsafeInputError(
            "URDF declares XML entities or an external DTD, which kbtool refuses to resolve",
            path=path,
            line=_doctype_line(text),
            column=1,
            hint="remove the <!DOCTYPE ...> declaration; URDF needs none",
        )
    root = tree.getroot()
    if root.tag != "robot":
        raise InputFileError(
            f"root element is <{root.tag}>, not <robot>",
            path=path,
            line=root.sourceline,
            hint="a URDF's root element is <robot name=...>",
        )
    info = UrdfInfo(path=path, name=root.get("name", ""), _element=root, _lines=text.splitlines())
    if not info.name:
        info.problem(root, "robot", "<robot> has no name attribute", "add name=...")
    _index(info, root)
    return info


def _index(info: UrdfInfo, root: Any) -> None:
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
        info.joints[name] = UrdfJoint(name, el.get("type", ""), pname, cname, el.sourceline)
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
    roots = [link for link in info.links if link not in children]
    if len(roots) == 1:
        info.root_link = roots[0]
    elif info.links:
        info.problem(
            root,
            "robot",
            f"the links form {len(roots)} trees, not one (roots: {', '.join(roots)})",
            "connect every link to the root with a joint",
        )
