"""kbtool.vision.depth_edges: the near side of depth jumps, and their straight segments."""

from __future__ import annotations

import numpy as np

from kbtool.vision.depth_edges import (
    depth_boundaries,
    depth_boundaries_reference,
    depth_edge_segments,
)


def _square(H: int = 60, W: int = 80) -> np.ndarray:
    """A 1 m deep square (rows 15-44, columns 20-59) in front of a 2 m wall."""
    z = np.full((H, W), 2.0)
    z[15:45, 20:60] = 1.0
    return z


def test_the_near_side_of_a_jump_is_marked_and_nothing_else():
    z = _square()
    b = depth_boundaries(z)
    ring = np.zeros_like(b)
    ring[15:45, 20:60] = True
    ring[16:44, 21:59] = False
    np.testing.assert_array_equal(b, ring)  # the square's own border pixels, not the wall's


def test_a_steep_but_continuous_surface_and_holes_are_not_outlines():
    H, W, f = 40, 60, 500.0
    # a plane seen at 80 degrees incidence: depth grows z tan(80) / f per column
    z = np.empty((H, W))
    z[:, 0] = 1.0
    for c in range(1, W):
        z[:, c] = z[:, c - 1] * (1 + np.tan(np.radians(80.0)) / f)
    z[10:20, 10:20] = 0.0  # no measurement
    assert not depth_boundaries(z).any()


def test_noise_raises_the_threshold():
    z = np.full((10, 10), 3.0)
    z[:, 5:] = 3.3  # a 10 % jump: an outline for a clean sensor
    assert depth_boundaries(z).any()
    # k = 0.01 /m: sigma 9 cm at 3 m, a difference of two is 13 cm; 4 of them exceed 30 cm
    assert not depth_boundaries(z, depth_noise=0.01).any()


def test_fast_equals_reference_on_a_noisy_image_with_holes():
    rng = np.random.default_rng(4)
    z = _square(24, 30)
    z += rng.normal(0.0, 0.02, z.shape)
    z[rng.random(z.shape) < 0.05] = 0.0
    for k in (0.0, 0.005):
        np.testing.assert_array_equal(
            depth_boundaries(z, depth_noise=k), depth_boundaries_reference(z, depth_noise=k)
        )


def test_a_square_outline_gives_segments_along_its_four_sides():
    s = depth_edge_segments(_square(), split_px=1.5, min_line_px=12.0)
    ends = s.reshape(-1, 2)
    # every end point lies on the square's border (within the split threshold)
    on_side = np.minimum.reduce(
        [
            np.abs(ends[:, 1] - 15),
            np.abs(ends[:, 1] - 44),
            np.abs(ends[:, 0] - 20),
            np.abs(ends[:, 0] - 59),
        ]
    )
    assert np.all(on_side <= 1.5)
    # and each side is covered by a segment running along it
    d = s[:, 2:] - s[:, :2]
    along_x = np.abs(d[:, 0]) > 10 * np.abs(d[:, 1])
    along_y = np.abs(d[:, 1]) > 10 * np.abs(d[:, 0])
    for row in (15, 44):
        assert np.any(along_x & (np.abs(s[:, 1] - row) <= 1.5) & (np.abs(d[:, 0]) > 30))
    for col in (20, 59):
        assert np.any(along_y & (np.abs(s[:, 0] - col) <= 1.5) & (np.abs(d[:, 1]) > 20))


def test_depth_consistency_matches_the_plain_loop_and_rejects_a_far_edge():
    from kbtool.vision.depth_edges import depth_consistent, depth_consistent_reference

    rng = np.random.default_rng(8)
    depth = np.full((40, 50), 2.5)  # a wall 2.5 m away...
    depth[:, :20] = 1.0  # ...beside a table edge 1 m away
    depth[rng.random(depth.shape) < 0.2] = 0.0  # dropouts
    depth[30:, 40:] = 0.0  # a hole: no evidence either way
    uv = np.column_stack([rng.uniform(-3, 53, 60), rng.uniform(-3, 43, 60)])
    uv[:3] = [[10, 10], [35, 10], [45, 35]]  # on the table, on the wall, in the hole
    z = np.full(60, 1.0)  # every model edge expected at the table's depth
    tol = np.full(60, 0.05)
    fast = depth_consistent(depth, uv, z, tol, 3)
    np.testing.assert_array_equal(fast, depth_consistent_reference(depth, uv, z, tol, 3))
    assert fast[0] and not fast[1] and fast[2]
