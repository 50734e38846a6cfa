"""kbtool.vision.distance_field: the blocked pair search against one particle at a time."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from kbtool.geometry.so3 import quat_exp
from kbtool.vision import distance_field
from kbtool.vision.distance_field import (
    DistanceField,
    grid_pairs,
    grid_pairs_reference,
    point_blocks,
)
from kbtool.vision.poses import pose_matrices


def _scene(n: int, seed: int) -> tuple[DistanceField, np.ndarray, np.ndarray]:
    """A mug-sized cylinder's field, points on and around it, and poses in 6-DoF nearby."""
    mesh = trimesh.creation.cylinder(radius=0.04, height=0.1, sections=32)
    field = DistanceField.build(mesh, 0.03, step=0.004)
    rng = np.random.default_rng(seed)
    pts = np.r_[
        trimesh.sample.sample_surface(mesh, 200, seed=seed)[0], rng.uniform(-0.3, 0.3, (300, 3))
    ]
    pos = rng.normal(0, 0.08, (n, 3))
    q = quat_exp(rng.normal(0, 1.0, (n, 3)))
    return field, pts, pose_matrices(pos, q)


def _as_set(pairs: tuple) -> dict:
    i_part, i_pt, q = pairs
    return {(int(a), int(b)): row for a, b, row in zip(i_part, i_pt, q.T, strict=True)}


@pytest.mark.parametrize(("block", "gate"), [(1, None), (7, None), (128, None), (7, 0.01)])
def test_grid_pairs_match_the_reference(monkeypatch, block, gate):
    field, pts, T = _scene(150, 0)
    monkeypatch.setattr(distance_field, "PARTICLE_BLOCK", block)
    cells = None if gate is None else field.near_cells(gate)
    fast = _as_set(grid_pairs(T, pts, field, cells))
    slow = _as_set(grid_pairs_reference(T, pts, field, cells))
    assert len(slow) > 1000 and fast.keys() == slow.keys()
    for k, q in slow.items():
        np.testing.assert_allclose(fast[k], q, rtol=0, atol=1e-9)
        assert np.all(q >= 0) and np.all(q < field.dist.shape)


def test_grid_pairs_of_one_particle_come_in_point_order():
    field, pts, T = _scene(60, 1)
    i_part, i_pt, _ = grid_pairs(T, pts, field)
    for i in np.unique(i_part):
        assert np.all(np.diff(i_pt[i_part == i]) > 0)


def test_each_particle_lies_in_one_block(monkeypatch):
    """The shape cue sums a particle's pairs block by block: they must not be split."""
    field, pts, T = _scene(100, 4)
    monkeypatch.setattr(distance_field, "PARTICLE_BLOCK", 16)
    seen: set = set()
    blocks = list(point_blocks(T, pts, field))
    for idx, sel, q in blocks:
        here = set(idx.tolist())
        assert not here & seen and q.shape == (3, len(idx), len(sel))
        seen |= here
    assert len(blocks) > 3 and seen <= set(range(len(T)))


def test_the_pair_blocks_stay_within_the_memory_bound(monkeypatch):
    """Many points: a block holds fewer particles, and the pairs are the same."""
    field, pts, T = _scene(40, 2)
    monkeypatch.setattr(distance_field, "PAIR_BLOCK", 2000)  # 4 particles x 500 points
    assert (
        _as_set(grid_pairs(T, pts, field)).keys()
        == _as_set(grid_pairs_reference(T, pts, field)).keys()
    )


def test_no_points_and_far_points_give_no_pairs():
    field, pts, T = _scene(10, 3)
    for p in (np.zeros((0, 3)), pts + 5.0):
        i_part, i_pt, q = grid_pairs(T, p, field)
        assert len(i_part) == len(i_pt) == 0 and q.shape == (3, 0)


def test_near_cells_hold_every_cell_nearer_than_the_gate():
    field, pts, T = _scene(5, 5)
    lo, hi = field.near_cells(0.01)
    near = np.argwhere(field.dist < 0.01)
    assert np.all(near >= lo) and np.all(near < hi)
    assert np.all(near.min(axis=0) == lo) and np.all(near.max(axis=0) == hi - 1)
    assert np.all(hi - lo < field.dist.shape)  # tighter than the grid (margin 3 cm)
    assert field.near_cells(0.01) is field.near_cells(0.01)
    lo, hi = field.near_cells(0.0)  # nothing is nearer than 0: an empty range, no pairs
    assert np.all(hi <= lo)
    assert len(grid_pairs(T, pts, field, (lo, hi))[0]) == 0
