"""kbtool.vision.surface_samples: the batched projection against the one-at-a-time loop."""

from __future__ import annotations

import numpy as np
import trimesh

from kbtool.geometry.transforms import make_transform, rpy_to_matrix
from kbtool.vision.surface_samples import project_samples, project_samples_reference


def test_projection_matches_the_reference():
    rng = np.random.default_rng(0)
    mesh = trimesh.creation.box(extents=[0.1, 0.06, 0.04])
    pts, face = trimesh.sample.sample_surface(mesh, 150, seed=1)
    nrm = mesh.face_normals[face]
    K = np.array([[200.0, 0, 60], [0, 200, 50], [0, 0, 1]])
    T = np.stack([make_transform(rpy_to_matrix(rng.normal(0, 1, 3)),
                                 [rng.normal(0, 0.05), rng.normal(0, 0.05), rng.uniform(0.3, 0.6)])
                  for _ in range(8)])
    fast = project_samples(T, pts, nrm, K, (100, 120))
    slow = project_samples_reference(T, pts, nrm, K, (100, 120))
    np.testing.assert_array_equal(fast[3], slow[3])
    ok = fast[3]
    for a, b in zip(fast[:2], slow[:2], strict=True):
        np.testing.assert_array_equal(a[ok], b[ok])
    np.testing.assert_allclose(fast[2], slow[2])
    # a box seen from any side shows at most three of its faces: under 60 % of the samples
    assert 0.1 < ok.mean() < 0.6
