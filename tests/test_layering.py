"""Package layering: every import inside kbtool points down the stack, never up or sideways.

errors, io -> geometry -> sensors -> scene -> knowledge -> {vision, planning,
render, evaluation, simulation} -> {reports, viewer} -> tasks -> cli.  Imports are read
with ``ast`` from every module, function-local and ``TYPE_CHECKING`` imports
included, so a cycle cannot hide inside a function.  Outside ``kbtool.cli``
(which keeps ``kbtool --help`` fast) a function may import lazily only a heavy
third-party package.
"""

from __future__ import annotations

import ast
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from .conftest import REPO

LIB = REPO / "kbtool"

#: Level of each top-level part of kbtool; a module may import only lower levels (or its own
#: package).  Packages on the same level are siblings and do not import each other.
LEVELS: dict[str, int] = {
    "_version": 0,
    "errors": 0,
    "io": 1,
    "geometry": 2,
    "sensors": 3,
    "scene": 4,
    "knowledge": 5,
    "vision": 6,
    "planning": 6,
    "render": 6,
    "evaluation": 6,
    "simulation": 6,
    "reports": 7,
    "viewer": 7,
    "tasks": 8,
    "cli": 9,
    "__main__": 10,
    "__init__": 10,  # the lazy façade (it imports through importlib, by name)
}

#: Third-party packages slow enough to import that a function may import them on first use.
HEAVY = frozenset(
    {
        "PIL",
        "coal",
        "cv2",
        "daqp",
        "embreex",
        "jsonschema",
        "lxml",
        "matplotlib",
        "mujoco",
        "open3d",
        "pink",
        "pinocchio",
        "qpsolvers",
        "dask",
        "distributed",
        "rosbags",
        "scipy",
        "trimesh",
        "viser",
        "websockets",
        "yourdfpy",
    }
)

#: Function-local kbtool imports still waiting for their fix (module, imported module).
#: (The loaders' use of the checks went with the split into pure builders and checks.)
KNOWN_LOCAL: frozenset[tuple[str, str]] = frozenset()


@dataclass(frozen=True)
class Edge:
    """One import statement: who imports what, where, and how."""

    module: str
    target: str
    line: int
    local: bool  # inside a function


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(REPO).with_suffix("").parts)
    if parts[-1] == "__init__" and len(parts) > 1:
        parts = parts[:-1]
    return ".".join(parts)


def _resolve(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    base = module.split(".")
    if not is_package:
        base = base[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join([*base, *([node.module] if node.module else [])])


def _edges(path: Path) -> list[Edge]:
    return _edges_of(path.read_text(), _module_name(path), path.name == "__init__.py")


def _edges_of(source: str, module: str, is_package: bool) -> list[Edge]:
    tree = ast.parse(source)
    out: list[Edge] = []

    def visit(node: ast.AST, local: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inner = local or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            if isinstance(child, ast.Import):
                out.extend(Edge(module, a.name, child.lineno, inner) for a in child.names)
            elif isinstance(child, ast.ImportFrom):
                target = _resolve(module, is_package, child)
                out.append(Edge(module, target, child.lineno, inner))
            visit(child, inner)

    visit(tree, False)
    return out


def _all_edges() -> list[Edge]:
    return [e for p in sorted(LIB.rglob("*.py")) for e in _edges(p)]


def _part(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def test_every_part_of_kbtool_has_a_level():
    parts = {_part(_module_name(p)) for p in LIB.rglob("*.py")}
    assert parts <= set(LEVELS), f"give these a level in LEVELS: {sorted(parts - set(LEVELS))}"


def test_imports_point_down_only():
    wrong = []
    for e in _all_edges():
        if not e.target.startswith("kbtool.") and e.target != "kbtool":
            continue
        src, dst = _part(e.module), _part(e.target)
        if src == dst:
            continue
        if LEVELS[dst] >= LEVELS[src]:
            how = "sideways" if LEVELS[dst] == LEVELS[src] else "up"
            wrong.append(f"{e.module}:{e.line} imports {e.target} ({how})")
    assert not wrong, "\n".join(wrong)


def test_no_function_local_imports_hide_kbtool_cycles():
    wrong = []
    for e in _all_edges():
        if not e.local or _part(e.module) == "cli" or not e.target.startswith("kbtool"):
            continue
        if (e.module, e.target) not in KNOWN_LOCAL:
            wrong.append(f"{e.module}:{e.line} imports {e.target} inside a function")
    assert not wrong, "\n".join(wrong)


def test_the_known_local_imports_are_still_there():
    """An entry of KNOWN_LOCAL that was fixed is taken off the list."""
    present = {(e.module, e.target) for e in _all_edges() if e.local}
    assert KNOWN_LOCAL <= present, f"fixed, remove from KNOWN_LOCAL: {KNOWN_LOCAL - present}"


def test_lazy_imports_are_only_heavy_third_party_packages():
    wrong = []
    for e in _all_edges():
        if not e.local or _part(e.module) == "cli" or e.target.startswith("kbtool"):
            continue
        if e.target.split(".")[0] not in HEAVY:
            wrong.append(f"{e.module}:{e.line} imports {e.target} inside a function")
    assert not wrong, "\n".join(wrong)


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        ("from kbtool.tasks.plan import x\n", ["kbtool.tasks.plan"]),
        ("def f():\n    from ..vision import recognition\n", ["kbtool.vision"]),
        ("from . import camera\n", ["kbtool.sensors"]),
        ("import kbtool.scene.raycast as rc\n", ["kbtool.scene.raycast"]),
    ],
)
def test_the_import_reader_resolves_absolute_and_relative_imports(source, expected):
    assert [e.target for e in _edges_of(source, "kbtool.sensors.camera", False)] == expected


def test_the_import_reader_sees_imports_inside_functions():
    (edge,) = _edges_of("def f():\n    import cv2\n", "kbtool.vision.x", False)
    assert edge.local and edge.target == "cv2"


def test_an_upward_import_is_caught(monkeypatch):
    fake = Edge("kbtool.sensors.camera", "kbtool.knowledge.knowledge_base", 1, False)
    monkeypatch.setattr(sys.modules[__name__], "_all_edges", lambda: [fake])
    with pytest.raises(AssertionError, match="up"):
        test_imports_point_down_only()


def test_a_sideways_import_is_caught(monkeypatch):
    fake = Edge("kbtool.planning.planner", "kbtool.render.placement", 1, True)
    monkeypatch.setattr(sys.modules[__name__], "_all_edges", lambda: [fake])
    with pytest.raises(AssertionError, match="sideways"):
        test_imports_point_down_only()
