"""kbtool.planning.plan_world: a plan records the world it used; the viewer draws that world."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kbtool.errors import InputFileError
from kbtool.planning.plan_world import PlanWorld, world_from_json
from kbtool.viewer.plan_files import _world

from .conftest import KITCHEN


def _moved(kb, name, dx):
    T = kb.instance(name).T_world_object.copy()
    T[0, 3] += dx
    return T


def test_sources_round_trip_and_apply(kitchen_kb):
    kb = kitchen_kb.with_pose("cup", _moved(kitchen_kb, "cup", 0.078))
    world = PlanWorld.of(
        kb, articulation={"water_outlet": {"lever_joint": 0.5}}, vision={"cup"}, moved={"kettle"}
    )
    assert world.sources["cup"] == "vision" and world.sources["kettle"] == "earlier_step"
    assert world.sources["tea_bottle"] == "knowledge"
    assert set(world.poses) == set(kitchen_kb.instances)
    assert world.configurations["water_outlet"] == {"lever_joint": 0.5}
    data = json.loads(json.dumps(world.to_json()))
    back = world_from_json(data)
    np.testing.assert_array_equal(back.poses["cup"], kb.instance("cup").T_world_object)
    assert back.sources == world.sources and back.configurations == world.configurations
    # applied to the knowledge as loaded, it gives the plan's poses and joints
    applied = back.apply(kitchen_kb)
    np.testing.assert_allclose(
        applied.instance("cup").T_world_object, kb.instance("cup").T_world_object
    )
    assert applied.instance("water_outlet").instance.configuration["lever_joint"] == 0.5
    opened = applied.geometry("water_outlet").mesh.vertices
    closed = kitchen_kb.geometry("water_outlet").mesh.vertices
    assert not np.allclose(opened, closed)  # the lever is drawn lifted


@pytest.mark.parametrize(
    ("world", "key"),
    [
        ({}, "world.instances"),
        ({"instances": {"cup": []}}, "world.instances.cup"),
        ({"instances": {"cup": {"T_world_object": [[1]]}}}, "world.instances.cup.T_world_object"),
        (
            {"instances": {"cup": {"T_world_object": np.eye(4).tolist(), "source": "guess"}}},
            "world.instances.cup.source",
        ),
        (
            {
                "instances": {
                    "cup": {
                        "T_world_object": np.eye(4).tolist(),
                        "source": "vision",
                        "configuration": {"j": "open"},
                    }
                }
            },
            "world.instances.cup.configuration",
        ),
    ],
)
def test_a_bad_world_is_a_located_error(tmp_path, world, key):
    with pytest.raises(InputFileError) as e:
        _world(world, tmp_path / "plan.json")
    assert e.value.key == key


@pytest.mark.slow
def test_viewer_and_plan_json_draw_the_poses_the_plan_used(kitchen_kb, humanoid, tmp_path):
    from kbtool.planning.robot_model import load_robot_model
    from kbtool.tasks.plan import plan
    from kbtool.tasks.plan_request import PlanRequest
    from kbtool.tasks.view import ViewRequest, build_view_scene

    T = _moved(kitchen_kb, "tea_bottle", 0.078)  # as recognition would move it
    kb = kitchen_kb.with_pose("tea_bottle", T)
    done = plan(
        kb,
        load_robot_model(humanoid),
        PlanRequest(instance="cup", motion="wash"),
        out=tmp_path,
        pictures=False,
    )
    data = json.loads((tmp_path / "plan.json").read_text())
    np.testing.assert_allclose(data["world"]["instances"]["tea_bottle"]["T_world_object"], T)
    assert done.world is not None and done.world.sources["tea_bottle"] == "knowledge"
    scene = build_view_scene(ViewRequest(kb=KITCHEN, plan=tmp_path))
    mesh = next(p for p in scene.primitives if p.name == "/environment/tea_bottle/mesh")
    local = kitchen_kb.geometry("tea_bottle").mesh.vertices
    want = local @ T[:3, :3].T + T[:3, 3]
    np.testing.assert_allclose(mesh.vertices, want, atol=1e-5)  # drawn where the plan had it
