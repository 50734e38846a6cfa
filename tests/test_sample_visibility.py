"""kbtool.vision.sample_visibility: self-hidden samples and yaw-invariant samples, fast vs plain."""

from __future__ import annotations

import logging

import numpy as np
import pytest
import trimesh

from kbtool.vision.model_cache import disable_cache, enable_cache
from kbtool.vision.sample_visibility import (
    SampleVisibility,
    direction_bins,
    grid_directions,
    samples_for_state,
    visibility_table,
    visibility_table_reference,
    yaw_invariant,
    yaw_invariant_reference,
)


def open_cup(radius: float = 0.04, height: float = 0.1) -> trimesh.Trimesh:
    """A cup without a lid: a cylinder's side and bottom, inner and outer faces (open mesh)."""
    c = trimesh.creation.cylinder(radius=radius, height=height, sections=32)
    c.apply_translation([0, 0, height / 2])
    keep = ~(np.isclose(c.triangles_center[:, 2], height) & (c.face_normals[:, 2] > 0.9))
    outer = trimesh.Trimesh(c.vertices, c.faces[keep], process=False)
    inner = outer.copy()
    inner.apply_scale([0.95, 0.95, 1.0])
    inner.apply_translation([0, 0, 0.003])
    inner.invert()
    return trimesh.util.concatenate([outer, inner])


def cup_with_handle() -> trimesh.Trimesh:
    handle = trimesh.creation.box([0.01, 0.04, 0.05])
    handle.apply_translation([0, 0.055, 0.05])
    cup = trimesh.creation.cylinder(radius=0.04, height=0.1, sections=64)
    cup.apply_translation([0, 0, 0.05])
    return trimesh.util.concatenate([cup, handle])


@pytest.fixture(autouse=True)
def no_cache():
    disable_cache()
    yield
    enable_cache()


def test_table_matches_exact_ray_tests():
    mesh = open_cup()
    samples, _ = trimesh.sample.sample_surface_even(mesh, 150, seed=1)
    dirs = grid_directions(12, 6).reshape(-1, 3)[::5]
    fast = visibility_table(mesh, samples, dirs)
    for k, d in enumerate(dirs):
        ref = visibility_table_reference(mesh, samples, d)
        assert np.mean(fast[k] != ref) <= 0.01, k  # Embree's float32 may split a grazing ray
    assert fast.any() and not fast.all()


def test_far_inner_wall_hidden_from_the_side_and_seen_from_above():
    mesh = open_cup()
    # a point on the inside of the wall at -x, low down, facing +x
    s = np.array([[-0.038 * 0.95 + 0.0005, 0.0, 0.02]])
    side = np.array([[1.0, 0.0, 0.0]])
    above = np.array([[0.2, 0.0, 1.0]]) / np.linalg.norm([0.2, 0.0, 1.0])
    assert not visibility_table(mesh, s, side)[0, 0]
    assert visibility_table(mesh, s, above)[0, 0]


def test_convex_meshes_get_no_table_and_lookup_uses_the_camera_direction():
    box = trimesh.creation.box([0.1, 0.1, 0.1])
    assert (
        SampleVisibility.build(box, trimesh.sample.sample_surface_even(box, 50, seed=0)[0]) is None
    )
    mesh = open_cup()
    samples, _ = trimesh.sample.sample_surface_even(mesh, 100, seed=0)
    vis = SampleVisibility.build(mesh, samples)
    assert vis is not None and vis.table.shape[2] == len(samples)
    # a camera 0.5 m from the samples' centroid along d (object frame), any orientation
    d = np.array([0.3, -0.2, 0.9]) / np.linalg.norm([0.3, -0.2, 0.9])
    R = trimesh.transformations.random_rotation_matrix(np.random.default_rng(0).random(3))[:3, :3]
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = -R @ (vis.centroid + 0.5 * d)  # the camera (the origin) sits there
    ie, ia = direction_bins(d[None])
    np.testing.assert_array_equal(vis.lookup(T[None])[0], vis.table[ie[0], ia[0]])
    assert ie[0] > vis.table.shape[0] // 2  # above the cup


def test_direction_bins_round_trip():
    dirs = grid_directions()
    ie, ia = direction_bins(dirs.reshape(-1, 3))
    E, A = dirs.shape[:2]
    np.testing.assert_array_equal(ie, np.repeat(np.arange(E), A))
    np.testing.assert_array_equal(ia, np.tile(np.arange(A), E))


def test_yaw_invariant_drops_the_handle_and_matches_exact_distances():
    mesh = cup_with_handle()
    samples, _ = trimesh.sample.sample_surface_even(mesh, 200, seed=0)
    fast = yaw_invariant(mesh, samples)
    ref = yaw_invariant_reference(mesh, samples)
    assert np.mean(fast != ref) <= 0.02
    on_handle = np.abs(samples[:, 1] - 0.055) < 0.0051 + (samples[:, 1] > 0.0405)
    assert not fast[samples[:, 1] > 0.045].any()
    assert fast[~on_handle].mean() > 0.9


def test_samples_for_state(caplog):
    mesh = cup_with_handle()
    s, n = trimesh.sample.sample_surface_even(mesh, 200, seed=0)
    n = mesh.face_normals[n]
    kept, _ = samples_for_state(mesh, s, n, "xy", "cup")
    assert len(kept) < len(s)
    assert len(samples_for_state(mesh, s, n, "xy_yaw", "cup")[0]) == len(s)
    box = trimesh.creation.box([0.2, 0.05, 0.1])
    bs, bf = trimesh.sample.sample_surface_even(box, 100, seed=0)
    with caplog.at_level(logging.WARNING):
        kept, _ = samples_for_state(box, bs, box.face_normals[bf], "xy", "plank")
    assert len(kept) == len(bs) and "plank" in caplog.text
