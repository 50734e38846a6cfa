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


def _entry_with(cache, mesh, **changes):
    """Rewrite the mesh's distance-field entry with ``changes`` (checksum recomputed or not)."""
    (entry,) = cache.glob("distance_field-*.npz")
    with np.load(entry) as z:
        arrays = {n: z[n] for n in z.files}
    fix_checksum = changes.pop("fix_checksum", True)
    arrays.update(changes)
    if fix_checksum:
        body = {n: a for n, a in arrays.items() if n != model_cache.CHECKSUM}
        arrays[model_cache.CHECKSUM] = model_cache.checksum(entry.stem, body)
    np.savez(entry, **arrays)
    return entry


@pytest.mark.parametrize(
    "damage",
    [
        "wrong_shape",
        "step_zero",
        "step_negative",
        "all_nan",
        "wrong_dtype",
        "bad_checksum",
        "no_checksum",
    ],
)
def test_model_cache_validates_every_entry_and_rebuilds_a_bad_one(cache, damage, caplog):
    mesh = trimesh.creation.box([0.05, 0.06, 0.07])
    good = _distance_field(mesh, 0.02)
    d = good.dist
    changes = {
        "wrong_shape": {"dist": d.reshape(-1)[: d.size // 2].reshape(-1, 1, 1)},
        "step_zero": {"step": np.asarray(0.0)},
        "step_negative": {"step": np.asarray(-0.002)},
        "all_nan": {"dist": np.full_like(d, np.nan)},
        "wrong_dtype": {"dist": d.astype(np.float64)},
        "bad_checksum": {"dist": d + np.float32(0.001), "fix_checksum": False},
        "no_checksum": {},
    }[damage]
    entry = _entry_with(cache, mesh, **changes)
    if damage == "no_checksum":
        with np.load(entry) as z:
            np.savez(entry, **{n: z[n] for n in z.files if n != model_cache.CHECKSUM})
    again = _distance_field(mesh, 0.02)
    np.testing.assert_array_equal(again.dist, good.dist)
    assert again.step == good.step
    assert "ignoring the cache entry" in caplog.text
    with np.load(entry) as z:  # rebuilt and rewritten whole
        np.testing.assert_array_equal(z["dist"], good.dist)


def test_model_cache_edge_entry_with_the_wrong_shape_is_rebuilt(cache, caplog):
    mesh = trimesh.creation.box([0.05, 0.06, 0.07])
    segs, normals = _edges(mesh, 0.5)
    (entry,) = cache.glob("edges-*.npz")
    bad = {"segments": segs[:, :3].copy(), "normals": normals}
    np.savez(entry, **bad, **{model_cache.CHECKSUM: model_cache.checksum(entry.stem, bad)})
    segs2, _ = _edges(mesh, 0.5)
    np.testing.assert_array_equal(segs2, segs)
    assert "not (S, 6)" in caplog.text


def test_model_cache_fifo_at_the_entry_path_never_blocks(cache, caplog):
    import os
    import threading

    mesh = trimesh.creation.box([0.05, 0.06, 0.07])
    key = model_cache.cache_key("distance_field", mesh, {"margin": 0.02})
    cache.mkdir(parents=True)
    os.mkfifo(cache / f"{key}.npz")
    done = []
    t = threading.Thread(target=lambda: done.append(_distance_field(mesh, 0.02)), daemon=True)
    t.start()
    t.join(20)
    assert done, "reading a FIFO cache entry blocked"
    assert "FIFO" in caplog.text
    assert (cache / f"{key}.npz").is_file()  # replaced by a real entry


def test_model_cache_folder_at_the_entry_path_is_ignored(cache, caplog):
    mesh = trimesh.creation.box([0.05, 0.06, 0.07])
    key = model_cache.cache_key("distance_field", mesh, {"margin": 0.02})
    (cache / f"{key}.npz").mkdir(parents=True)
    f = _distance_field(mesh, 0.02)
    assert f.dist.size > 0 and "a folder" in caplog.text


_FUZZ_MESH = trimesh.creation.box([0.05, 0.06, 0.07])


def _fuzz_arrays():
    from hypothesis import strategies as st
    from hypothesis.extra import numpy as hnp

    dtypes = st.sampled_from([np.float32, np.float64, np.int32, np.uint8, np.bool_])
    array = hnp.arrays(dtypes, hnp.array_shapes(min_dims=0, max_dims=4, max_side=4))
    names = st.sampled_from(["origin", "step", "dist", "normal", model_cache.CHECKSUM, "other"])
    return st.dictionaries(names, array, max_size=6)


def test_model_cache_reader_fuzzed_entries_are_rebuilt_or_used_never_a_crash(cache):
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    good = _distance_field(_FUZZ_MESH, 0.02)
    (entry,) = cache.glob("distance_field-*.npz")

    @settings(max_examples=25, deadline=None, suppress_health_check=list(HealthCheck))
    @given(st.one_of(st.binary(max_size=2000), _fuzz_arrays()))
    def check(content):
        if isinstance(content, bytes):
            entry.write_bytes(content)
        else:
            np.savez(entry, **content)
        again = _distance_field(_FUZZ_MESH, 0.02)
        np.testing.assert_array_equal(again.dist, good.dist)
        assert again.step == good.step

    check()
