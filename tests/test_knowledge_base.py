"""kbtool.knowledge.knowledge_base: loading a validated knowledge base."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.errors import KnowledgeError, LookupKbError, UsageError
from kbtool.knowledge.knowledge_base import load_knowledge
from kbtool.knowledge.schema import Pose
from kbtool.knowledge.schema.state import InstanceState
from kbtool.knowledge.world_state import update_world_state

from .conftest import KITCHEN


def test_load_bundled_kitchen():
    kb = load_knowledge(KITCHEN)
    assert kb.environment.name == "kitchen"
    assert set(kb.instances) == {
        "bar_counter",
        "kitchen_counter",
        "cup",
        "tea_bottle",
        "kettle",
        "water_outlet",
        "water_flow",
    }
    assert kb.instance("cup").mobility == "movable"
    assert kb.instance("kitchen_counter").mobility == "fixed"
    np.testing.assert_allclose(kb.instance("cup").T_world_object[:3, 3], [0.90, 0.72, 0.90])


def test_parent_chain_with_links():
    kb = load_knowledge(KITCHEN)
    counter = kb.instance("kitchen_counter").T_world_object
    outlet = kb.instance("water_outlet").T_world_object
    np.testing.assert_allclose(outlet[:3, 3], counter[:3, 3] + [0.24, 0.30, 0.85])
    flow = kb.instance("water_flow").T_world_object
    np.testing.assert_allclose(flow[:3, 3], outlet[:3, 3] + [-0.24, 0.0, 0.2175])


def test_spots_and_supports():
    kb = load_knowledge(KITCHEN)
    assert kb.spot("home") == (0.0, 0.0, 0.0)
    x, y, yaw = kb.spot("bar_counter/front")
    assert (round(x, 6), round(y, 6), yaw) == (0.5, 0.8, 0.0)
    T, size = kb.support("bar_counter/top")
    np.testing.assert_allclose(T[:3, 3], [1.05, 0.8, 0.9])
    np.testing.assert_allclose(size, [0.5, 1.0])
    with pytest.raises(LookupKbError, match="no spot"):
        kb.spot("sink")
    with pytest.raises(LookupKbError) as e:
        kb.instance("cupp")
    assert "did you mean 'cup'" in e.value.hint


def test_world_state_overrides_movable_poses(kitchen_copy):
    path = kitchen_copy / "state" / "world_state.yaml"
    update_world_state(
        path,
        "kitchen",
        {
            "cup": InstanceState(pose=Pose(xyz=[0.95, 0.65, 0.9]), source="recognize"),
        },
    )
    kb = load_knowledge(kitchen_copy)
    entry = kb.instance("cup")
    assert entry.from_world_state
    np.testing.assert_allclose(entry.T_world_object[:3, 3], [0.95, 0.65, 0.9])
    assert not kb.instance("tea_bottle").from_world_state


def test_invalid_knowledge_is_refused(kitchen_copy):
    (kitchen_copy / "meshes" / "kettle.ply").unlink()
    with pytest.raises(KnowledgeError) as e:
        load_knowledge(kitchen_copy)
    assert e.value.diagnostics and "kettle" in e.value.problem


def test_needs_exactly_one_environment(tmp_path):
    (tmp_path / "cup.yaml").write_text(
        "kind: object\nname: cup\nmobility: movable\nshape: {type: sphere, radius: 0.05}\n"
    )
    with pytest.raises(UsageError, match="found 0 environments"):
        load_knowledge(tmp_path)


def test_geometry_at_configuration():
    kb = load_knowledge(KITCHEN)
    closed = kb.geometry("water_outlet")
    opened = kb.geometry("water_outlet", {"lever_joint": 0.6})
    assert opened.bounds()[1, 2] > closed.bounds()[1, 2]


def test_loaded_knowledge_base_is_immutable():
    """Issue 13: load_knowledge returns a frozen value; poses change only through with_pose."""
    import dataclasses

    kb = load_knowledge(KITCHEN)
    cup = kb.instance("cup")
    with pytest.raises(dataclasses.FrozenInstanceError):
        cup.T_world_object = np.eye(4)  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        kb.world_state = None  # type: ignore[misc]
    with pytest.raises(TypeError):
        kb.instances["cup"] = cup  # type: ignore[index]
    with pytest.raises(ValueError, match="read-only"):
        cup.T_world_object[0, 3] = 5.0
    with pytest.raises(ValueError, match="read-only"):
        kb.geometry("water_outlet").link_poses["lever"][0, 3] = 1.0
    with pytest.raises(TypeError):
        kb.geometries["cup"] = kb.geometry("kettle")  # type: ignore[index]
    assert not hasattr(kb, "_ctx")


def test_with_pose_returns_a_new_knowledge_base():
    kb = load_knowledge(KITCHEN)
    T = np.eye(4)
    T[:3, 3] = [1.0, 2.0, 0.9]
    moved = kb.with_pose("cup", T)
    np.testing.assert_allclose(moved.instance("cup").T_world_object, T)
    np.testing.assert_allclose(kb.instance("cup").T_world_object[:3, 3], [0.90, 0.72, 0.90])
    assert moved.geometry("cup") is kb.geometry("cup")
    poses = moved.poses
    assert set(poses) == set(kb.instances)
    np.testing.assert_allclose(poses["cup"], T)
    with pytest.raises(AttributeError):
        poses._poses = {}  # type: ignore[misc]
    again = poses.with_pose("kettle", T)
    assert not np.allclose(poses["kettle"], T) and np.allclose(again["kettle"], T)
    np.testing.assert_allclose(kb.with_poses(again).instance("kettle").T_world_object, T)
    with pytest.raises(LookupKbError):
        kb.with_pose("cupp", T)
    with pytest.raises(UsageError):
        kb.with_pose("cup", np.full((4, 4), np.nan))


def test_builders_never_import_checks_and_checks_never_import_loaders():
    """Issue 13: loading is not validating; no circle between the loaders and validate."""
    import ast
    from pathlib import Path

    pkg = Path(__file__).resolve().parents[1] / "kbtool" / "knowledge"
    builders = [
        "object_geometry",
        "urdf",
        "urdf_xml",
        "srdf",
        "shapes",
        "mesh_files",
        "robot_files",
        "names",
        "world_poses",
        "paths",
        "scene",
        "world_state",
    ]
    validation = (
        "kbtool.knowledge.checks",
        "kbtool.knowledge.context",
        "kbtool.knowledge.validate",
    )
    loaders = ("kbtool.knowledge.knowledge_base", "kbtool.knowledge.robot_loading")

    def imports(path: Path) -> set[str]:
        out = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                out.add(node.module)
            elif isinstance(node, ast.Import):
                out.update(a.name for a in node.names)
        return out

    for name in builders:
        bad = {m for m in imports(pkg / f"{name}.py") if m.startswith(validation + loaders)}
        assert not bad, f"{name} imports {bad}"
    for path in [*(pkg / "checks").glob("*.py"), pkg / "context.py", pkg / "validate.py"]:
        bad = {m for m in imports(path) if m.startswith(loaders)}
        assert not bad, f"{path.name} imports {bad}"
