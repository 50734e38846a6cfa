"""The loaded knowledge base is a deep, frozen value: models, geometry, histograms, textures."""

from __future__ import annotations

import pickle

import numpy as np
import pydantic
import pytest

from kbtool.knowledge.knowledge_base import knowledge_from_models, load_knowledge

from .conftest import KITCHEN


def test_models_cannot_be_changed_in_place(kitchen_kb):
    with pytest.raises(pydantic.ValidationError, match="frozen"):
        kitchen_kb.environment.name = "other"  # type: ignore[misc]
    with pytest.raises(TypeError, match="immutable value"):
        kitchen_kb.environment.instances.append(kitchen_kb.environment.instances[0])
    cup = kitchen_kb.instance("cup")
    with pytest.raises(TypeError):
        cup.knowledge.visual.color.conditions.clear()
    with pytest.raises(TypeError):
        cup.instance.pose.xyz[0] = 5.0
    # a changed model is a new model, frozen too
    renamed = kitchen_kb.environment.model_copy(update={"name": "other"})
    assert renamed.name == "other" and kitchen_kb.environment.name != "other"
    with pytest.raises(TypeError):
        renamed.instances.append(renamed.instances[0])


def test_geometry_cannot_be_moved_in_place(kitchen_kb):
    g = kitchen_kb.geometry("cup")
    before = np.array(g.mesh.vertices)
    with pytest.raises(TypeError, match="read-only"):
        g.mesh.apply_translation([1.0, 0.0, 0.0])
    with pytest.raises(ValueError):
        g.mesh.vertices[0] = 0.0
    with pytest.raises(ValueError):
        g.link_poses["base"][0, 3] = 1.0
    with pytest.raises(TypeError):
        g.links["other"] = g.mesh  # type: ignore[index]
    moved = g.mesh.copy()
    moved.apply_translation([1.0, 0.0, 0.0])  # a copy is an ordinary mesh
    np.testing.assert_array_equal(np.asarray(kitchen_kb.geometry("cup").mesh.vertices), before)


def test_histograms_and_textures_are_read_at_load_time(kitchen_copy):
    kb = load_knowledge(kitchen_copy)
    cup = kb.instance("cup")
    names = [c.name for c in cup.knowledge.visual.color.conditions]
    assert names and list(cup.histograms) == names
    h = cup.histogram(names[0])
    assert not h.flags.writeable and abs(h.sum() - 1.0) < 1e-9
    textured = [e for e in kb.instances.values() if e.knowledge.appearance.texture]
    for e in textured:
        assert e.texture is not None and not e.texture.flags.writeable
    # deleting the sidecars afterwards changes nothing: nothing is read later
    for p in (kitchen_copy / "histograms").glob("*.yaml"):
        p.unlink()
    from kbtool.vision.cue_models import build_models

    models = build_models(kb, "cup")
    assert models.color_model is not None


def test_knowledge_base_pickles_whole(kitchen_kb):
    kb2 = pickle.loads(pickle.dumps(kitchen_kb))
    assert list(kb2.instances) == list(kitchen_kb.instances)
    np.testing.assert_array_equal(
        kb2.instance("cup").T_world_object, kitchen_kb.instance("cup").T_world_object
    )
    with pytest.raises(TypeError):
        kb2.geometry("cup").mesh.apply_scale(2.0)


def test_constructor_from_in_memory_models(kitchen_kb):
    env = kitchen_kb.environment
    objects = {i.object: kitchen_kb.instance(i.name).knowledge for i in env.instances}
    moved_env = env.model_copy(update={"name": "kitchen_in_memory"})
    kb = knowledge_from_models(moved_env, objects, root=str(KITCHEN), path=kitchen_kb.path)
    assert kb.environment.name == "kitchen_in_memory"
    np.testing.assert_allclose(
        kb.instance("cup").T_world_object, kitchen_kb.instance("cup").T_world_object
    )
    with pytest.raises(Exception, match="not among the objects"):
        knowledge_from_models(env, {}, root=KITCHEN)


def test_in_memory_models_read_their_files_inside_the_root(kitchen_kb):
    from kbtool.errors import PathEscapeError

    env = kitchen_kb.environment
    objects = {i.object: kitchen_kb.instance(i.name).knowledge for i in env.instances}
    cup = objects["objects/cup.yaml"]
    cond = cup.visual.color.conditions[0].model_copy(update={"file": "../../../../etc/passwd"})
    color = cup.visual.color.model_copy(update={"conditions": [cond]})
    objects["objects/cup.yaml"] = cup.model_copy(
        update={"visual": cup.visual.model_copy(update={"color": color})}
    )
    with pytest.raises(PathEscapeError):
        knowledge_from_models(env, objects, root=KITCHEN, path=kitchen_kb.path)
