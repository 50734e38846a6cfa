"""Invariants of the bundled kitchen knowledge: it models the paper's world and stays fresh."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest
import trimesh

from kbtool.knowledge.knowledge_base import load_knowledge

from .conftest import KITCHEN


def _meshes_module():
    path = KITCHEN / "meshes" / "generate_meshes.py"
    spec = importlib.util.spec_from_file_location("gen_meshes", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("name", ["kitchen_counter.stl", "tea_bottle.obj", "kettle.ply"])
def test_committed_meshes_match_their_generator(name):
    built = _meshes_module().MESHES[name]()
    committed = trimesh.load(KITCHEN / "meshes" / name, force="mesh")
    np.testing.assert_allclose(committed.bounds, built.bounds, atol=1e-6)
    assert abs(committed.volume - built.volume) < 1e-6
    assert len(committed.faces) == len(built.faces)


def test_paper_world_is_modelled():
    kb = load_knowledge(KITCHEN)
    k = {n: e.knowledge for n, e in kb.instances.items()}
    assert k["kitchen_counter"].mobility == "fixed" and k["kitchen_counter"].visual.edges.enabled
    assert k["bar_counter"].mobility == "fixed" and k["bar_counter"].supports
    cup = k["cup"]
    assert cup.mobility == "movable" and cup.handles and cup.visual.color.conditions
    assert cup.recognition.state == "xy"
    bottle = k["tea_bottle"]
    assert bottle.handles and "pour" in [m.name for m in bottle.manipulate.motions]
    assert k["kettle"].handles and k["kettle"].manipulate is not None
    flow = k["water_flow"]
    assert flow.shape.type == "cylinder" and flow.visual.shape.enabled
    assert not flow.visual.color.enabled and not flow.visual.edges.enabled
    assert k["water_outlet"].shape.type == "urdf"
    spots = {s.name for e in kb.instances.values() for s in e.knowledge.spots}
    assert {"front", "sink_front"} <= spots


def test_every_bundled_file_explains_itself():
    for p in sorted(KITCHEN.rglob("*.yaml")):
        comments = [line for line in p.read_text().splitlines() if line.lstrip().startswith("#")]
        assert len(comments) >= 2, f"{p} needs comments explaining its choices"


def test_movable_objects_rest_on_their_support():
    kb = load_knowledge(KITCHEN)
    for name, entry in kb.instances.items():
        if entry.instance.rests_on is None:
            continue
        T_surface, size = kb.support(entry.instance.rests_on)
        local = np.linalg.inv(T_surface) @ entry.T_world_object
        assert abs(local[2, 3]) < 1e-9, name
        assert np.all(np.abs(local[:2, 3]) <= size / 2), name
