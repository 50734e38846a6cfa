"""kbtool.vision.distance_field: the blocked pair search against one particle at a time."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from kbtool.geometry.so3 import quat_exp
from kbtool.vision import distance_field
from kbtool.vision.distance_field import (
    DistanceField,
    grid_pair_blocks,
    grid_pairs,
    grid_pairs_reference,
)
from kbtool.vision.poses import pose_matrices


def _scene(n: int, seed: int) -> tuple[DistanceField, np.ndarray, np.ndarray]:
    """A mug-sized cylinder's field, points on and around it, and poses in 6-DoF nearby."""
    mesh = trimesh.creation.cylinder(radius=0.04, height=0.1, sections=32)
    field = DistanceField.build(mesh, 0.03, step=0.004)
    rng = np.random.default_rng(seed)
    pts = np.r_[trimesh.sample.sample_surface(mesh, 200, seed=seed)[0],
                rng.uniform(-0.3, 0.3, (300, 3))]
    pos = rng.normal(0, 0.08, (n, 3))
    q = quat_exp(rng.normal(0, 1.0, (n, 3)))
    return field, pts, pose_matrices(pos, q)


def _as_set(pairs: tuple) -> dict:
    i_part, i_pt, q = pairs
    return {(int(a), int(b)): row for a, b, row in zip(i_part, i_pt, q.T, strict=True)}


@pytest.mark.parametrize("block", [1, 7, 128])
def test_grid_pairs_match_the_reference(monkeypatch, block):
    field, pts, T = _scene(150, 0)
    monkeypatch.setattr(distance_field, "PARTICLE_BLOCK", block)
    fast, slow = _as_set(grid_pairs(T, pts, field)), _as_set(grid_pairs_reference(T, pts, field))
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
    blocks = list(grid_pair_blocks(T, pts, field))
    for i_part, _, _ in blocks:
        here = set(np.unique(i_part).tolist())
        assert not here & seen
        seen |= here
    assert len(blocks) > 3


def test_the_pair_blocks_stay_within_the_memory_bound(monkeypatch):
    """Many points: a block holds fewer particles, and the pairs are the same."""
    field, pts, T = _scene(40, 2)
    monkeypatch.setattr(distance_field, "PAIR_BLOCK", 2000)  # 4 particles x 500 points
    assert _as_set(grid_pairs(T, pts, field)).keys() == _as_set(
        grid_pairs_reference(T, pts, field)).keys()


def test_no_points_and_far_points_give_no_pairs():
    field, pts, T = _scene(10, 3)
    for p in (np.zeros((0, 3)), pts + 5.0):
        i_part, i_pt, q = grid_pairs(T, p, field)
        assert len(i_part) == len(i_pt) == 0 and q.shape == (3, 0)
