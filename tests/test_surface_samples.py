"""kbtool.vision.surface_samples: the batched projection against the one-at-a-time loop."""

from __future__ import annotations

import numpy as np
import trimesh

from kbtool.geometry.transforms import make_transform, rpy_to_matrix
from kbtool.vision.surface_samples import (
    in_view,
    project_samples,
    project_samples_reference,
    project_samples_uncached,
)

K = np.array([[200.0, 0, 60], [0, 200, 50], [0, 0, 1]])


def _box_samples(n: int, seed: int, poses: int) -> tuple:
    """Samples and normals of a small box, and random poses 0.3-0.6 m in front of the camera."""
    rng = np.random.default_rng(seed)
    mesh = trimesh.creation.box(extents=[0.1, 0.06, 0.04])
    pts, face = trimesh.sample.sample_surface(mesh, n, seed=seed + 1)
    T = np.stack(
        [
            make_transform(
                rpy_to_matrix(rng.normal(0, 1, 3)),
                [rng.normal(0, 0.05), rng.normal(0, 0.05), rng.uniform(0.3, 0.6)],
            )
            for _ in range(poses)
        ]
    )
    return pts, mesh.face_normals[face], T


def test_projection_matches_the_reference():
    pts, nrm, T = _box_samples(150, 0, 8)
    fast = project_samples(T, pts, nrm, K, (100, 120))
    slow = project_samples_reference(T, pts, nrm, K, (100, 120))
    np.testing.assert_array_equal(fast[3], slow[3])
    ok = fast[3]
    for a, b in zip(fast[:2], slow[:2], strict=True):
        np.testing.assert_array_equal(a[ok], b[ok])
    np.testing.assert_allclose(fast[2], slow[2])
    # a box seen from any side shows at most three of its faces: under 60 % of the samples
    assert 0.1 < ok.mean() < 0.6


def test_the_second_call_with_the_same_arrays_reuses_the_projection():
    pts, nrm, T = _box_samples(80, 1, 5)
    first = project_samples(T, pts, nrm, K, (100, 120))
    first[3][:] = False  # callers narrow the mask in place: the next one gets a fresh copy
    again = project_samples(T, pts, nrm, K, (100, 120))
    plain = project_samples_uncached(T, pts, nrm, K, (100, 120))
    assert again[0] is first[0] and again[3] is not first[3]
    for a, b in zip(again, plain, strict=True):
        np.testing.assert_array_equal(a, b)
    assert not again[0].flags.writeable and not again[2].flags.writeable
    # a new pose array (even with equal values) is projected afresh
    other = project_samples(T.copy(), pts, nrm, K, (100, 120))
    assert other[0] is not first[0]
    np.testing.assert_array_equal(other[0], plain[0])


def test_each_thread_has_its_own_memory():
    import threading

    pts, nrm, T = _box_samples(40, 2, 3)
    here = project_samples(T, pts, nrm, K, (100, 120))
    there: list = []
    worker = threading.Thread(
        target=lambda: there.append(project_samples(T, pts, nrm, K, (100, 120)))
    )
    worker.start()
    worker.join()
    assert there[0][0] is not here[0]  # projected afresh in the other thread
    np.testing.assert_array_equal(there[0][0], here[0])
    assert project_samples(T, pts, nrm, K, (100, 120))[0] is here[0]  # this thread's is kept


def _scattered_poses(seed: int, n: int) -> np.ndarray:
    """Poses in front of, beside, above and behind the camera (skewed K below)."""
    rng = np.random.default_rng(seed)
    return np.stack(
        [
            make_transform(
                rpy_to_matrix(rng.normal(0, 1, 3)),
                [rng.uniform(-0.3, 0.3), rng.uniform(-0.25, 0.25), rng.uniform(-0.3, 0.9)],
            )
            for _ in range(n)
        ]
    )


def test_poses_out_of_view_match_the_reference():
    """Culled particles (wholly out of the frustum) come out as the plain loop has them."""
    pts, nrm, _ = _box_samples(120, 3, 1)
    T = _scattered_poses(4, 300)
    Ks = K.copy()
    Ks[0, 1] = 5.0  # a skewed camera: the side planes are not axis-aligned
    for k in (K, Ks):
        fast = project_samples_uncached(T, pts, nrm, k, (100, 120))
        slow = project_samples_reference(T, pts, nrm, k, (100, 120))
        np.testing.assert_array_equal(fast[3], slow[3])
        for a, b in zip(fast[:2], slow[:2], strict=True):
            np.testing.assert_array_equal(a[fast[3]], b[fast[3]])
        seen = fast[3].any(axis=1)
        # depths of the particles in view; those out of view are not projected (0)
        rows = in_view(T[:, :3, 3], float(np.max(np.linalg.norm(pts, axis=1))), k, (100, 120))
        np.testing.assert_allclose(fast[2][rows], slow[2][rows])
        assert np.all(fast[2][~rows] == 0) and np.all(rows[seen])
        assert 0.1 < seen.mean() < 0.9  # both kinds of pose were there


def test_in_view_rejects_only_spheres_that_show_nothing():
    """A sphere is called out of view only when no point of it projects into the image."""
    rng = np.random.default_rng(5)
    centres = np.c_[rng.uniform(-0.4, 0.4, (2000, 2)), rng.uniform(-0.3, 1.2, 2000)]
    radius = 0.1
    keep = in_view(centres, radius, K, (100, 120))
    # dense points of every rejected sphere: none projects into the image
    d = rng.normal(size=(400, 3))
    ball = radius * d / np.linalg.norm(d, axis=1, keepdims=True) * rng.random((400, 1)) ** (1 / 3)
    for c in centres[~keep]:
        p = c + ball
        p = p[p[:, 2] > 1e-3]
        u = K[0, 0] * p[:, 0] / p[:, 2] + K[0, 2]
        v = K[1, 1] * p[:, 1] / p[:, 2] + K[1, 2]
        assert not np.any(
            (np.rint(u) >= 0) & (np.rint(u) < 120) & (np.rint(v) >= 0) & (np.rint(v) < 100)
        )
    # and it does reject: spheres well behind, or far beside, the camera
    assert not keep[centres[:, 2] < -radius].any() and 0.2 < keep.mean() < 0.8


def test_particles_sharing_one_rotation_match_the_reference():
    """State xy: every particle has the same rotation (the products are made once)."""
    pts, nrm, T = _box_samples(100, 6, 40)
    T[:, :3, :3] = T[0, :3, :3]
    fast = project_samples_uncached(T, pts, nrm, K, (100, 120))
    slow = project_samples_reference(T, pts, nrm, K, (100, 120))
    np.testing.assert_array_equal(fast[3], slow[3])
    for a, b in zip(fast[:2], slow[:2], strict=True):
        np.testing.assert_array_equal(a[fast[3]], b[fast[3]])
    np.testing.assert_allclose(fast[2], slow[2])
    assert fast[3].any() and fast[2].flags.writeable
