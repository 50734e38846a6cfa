"""kbtool.vision.model_cache: distance fields and edge tables cached on disk."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from kbtool.vision import model_cache
from kbtool.vision.cue_models import _distance_field, _edges
from kbtool.vision.shape_cue import DistanceField


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    model_cache.enable_cache()
    yield tmp_path / "xdg" / "kbtool" / "models"
    model_cache.enable_cache()


def test_cached_field_is_bit_identical(cache):
    mesh = trimesh.creation.cylinder(radius=0.04, height=0.1, sections=24)
    built = DistanceField.build(mesh, 0.02)
    first = _distance_field(mesh, 0.02)
    assert len(list(cache.glob("distance_field-*.npz"))) == 1
    again = _distance_field(mesh, 0.02)
    for f in (first, again):
        np.testing.assert_array_equal(f.dist, built.dist)
        np.testing.assert_array_equal(f.normal, built.normal)
        np.testing.assert_array_equal(f.origin, built.origin)
        assert f.step == built.step
    segs, normals = _edges(mesh, 0.5)
    segs2, normals2 = _edges(mesh, 0.5)
    np.testing.assert_array_equal(segs, segs2)
    np.testing.assert_array_equal(normals, normals2)


def test_key_follows_mesh_and_settings():
    a = trimesh.creation.box([0.1, 0.1, 0.1])
    b = trimesh.creation.box([0.1, 0.1, 0.1 + 1e-12])
    k = model_cache.cache_key("distance_field", a, {"margin": 0.02})
    assert k != model_cache.cache_key("distance_field", b, {"margin": 0.02})
    assert k != model_cache.cache_key("distance_field", a, {"margin": 0.03})
    assert k != model_cache.cache_key("edges", a, {"margin": 0.02})
    assert k == model_cache.cache_key("distance_field", a.copy(), {"margin": 0.02})


@pytest.mark.parametrize("damage", [b"", b"not a zip file at all", None])
def test_corrupt_entry_is_ignored_and_rebuilt(cache, damage):
    mesh = trimesh.creation.box([0.05, 0.06, 0.07])
    good = _distance_field(mesh, 0.02)
    (entry,) = cache.glob("*.npz")
    data = entry.read_bytes()
    entry.write_bytes(data[: len(data) // 2] if damage is None else damage)
    again = _distance_field(mesh, 0.02)
    np.testing.assert_array_equal(again.dist, good.dist)
    # rebuilt and rewritten whole
    np.testing.assert_array_equal(np.load(entry)["dist"], good.dist)


def test_disabled_cache_writes_nothing(cache):
    model_cache.disable_cache()
    _distance_field(trimesh.creation.box([0.05, 0.05, 0.05]), 0.02)
    assert not cache.exists()


def test_unwritable_cache_still_builds(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocker))  # a file, not a folder
    model_cache.enable_cache()
    f = _distance_field(trimesh.creation.box([0.05, 0.05, 0.05]), 0.02)
    assert f.dist.size > 0
