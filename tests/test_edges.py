"""kbtool.knowledge.edges: automatic visible edges from sharp mesh features."""

from __future__ import annotations

import numpy as np
import trimesh

from kbtool.knowledge.edges import auto_edges, feature_edges, merge_collinear

from .conftest import KITCHEN


def test_box_has_its_12_edges():
    segs = auto_edges(trimesh.creation.box(extents=[1, 2, 3]), 0.5)
    assert segs.shape == (12, 6)
    lengths = np.sort(np.linalg.norm(segs[:, 3:] - segs[:, :3], axis=1))
    np.testing.assert_allclose(lengths, [1] * 4 + [2] * 4 + [3] * 4)


def test_smooth_sides_are_not_edges():
    cyl = trimesh.creation.cylinder(radius=0.04, height=0.1, sections=48)
    segs = auto_edges(cyl, 0.5)
    assert len(segs) == 96  # two rims of 48 pieces, no vertical seams
    assert np.allclose(np.abs(segs[:, [2, 5]]), 0.05)


def test_counter_with_basin_edges():
    m = trimesh.load(KITCHEN / "meshes" / "kitchen_counter.stl")
    segs = auto_edges(m, 0.52)
    # 12 box edges + 4 rim + 4 basin floor + 4 basin corners
    assert len(segs) == 24


def test_collinear_pieces_merge():
    v = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [2, 1, 0]], dtype=float)
    e = np.array([[0, 1], [1, 2], [2, 3]])
    segs = merge_collinear(v, e)
    assert len(segs) == 2
    lengths = sorted(np.linalg.norm(segs[:, 3:] - segs[:, :3], axis=1))
    np.testing.assert_allclose(lengths, [1, 2])


def test_open_mesh_boundary_counts():
    m = trimesh.Trimesh(vertices=[[0, 0, 0], [1, 0, 0], [0, 1, 0]], faces=[[0, 1, 2]])
    assert len(feature_edges(m, 0.5)) == 3
