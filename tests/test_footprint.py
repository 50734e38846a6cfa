"""kbtool.knowledge.checks.footprint: floor footprints and point depth."""

from __future__ import annotations

import numpy as np
import trimesh

from kbtool.knowledge.checks.footprint import footprint_contains, footprint_of


def test_box_footprint():
    planes = footprint_of(trimesh.creation.box(extents=[2, 1, 1]).vertices)
    assert footprint_contains(planes, np.array([0.0, 0.0])) == 0.5
    assert footprint_contains(planes, np.array([0.9, 0.0])) > 0
    assert footprint_contains(planes, np.array([1.5, 0.0])) < 0


def test_degenerate_footprint():
    assert footprint_of(np.zeros((2, 3))) is None
    assert footprint_contains(None, np.zeros(2)) == -np.inf
    assert footprint_of(np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0.0]])) is None
