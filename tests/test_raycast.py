"""kbtool.scene.raycast: the Embree depth map against trimesh's plain numpy ray caster."""

from __future__ import annotations

import numpy as np
import trimesh

from kbtool.scene.raycast import _hits, depth_map
from kbtool.scene.renderables import Renderable, merge
from kbtool.sensors.camera import PinholeCamera


def _scene():
    box = trimesh.creation.box(extents=[0.3, 0.2, 0.1])
    box.apply_translation([0.05, 0.0, 1.0])
    ball = trimesh.creation.icosphere(subdivisions=2, radius=0.08)
    ball.apply_translation([-0.15, 0.05, 0.8])
    items = [Renderable(n, m, np.ones(3), np.eye(4)) for n, m in (("box", box), ("ball", ball))]
    return merge(items)


def test_depth_map_matches_the_plain_ray_caster():
    from trimesh.ray import ray_triangle

    scene = _scene()
    camera = PinholeCamera(np.array([[120.0, 0, 40], [0, 120, 30], [0, 0, 1]]), 80, 60)
    depth = depth_map(scene, camera, np.eye(4))
    rays = camera.pixel_rays().reshape(-1, 3)
    origins = np.zeros_like(rays)
    tri, t = _hits(ray_triangle.RayMeshIntersector(scene.mesh), scene.mesh, origins, rays)
    plain = np.where(tri >= 0, t * rays[:, 2], 0.0).reshape(60, 80)
    hit = (depth > 0) & (plain > 0)
    assert hit.mean() > 0.2 and np.mean((depth > 0) != (plain > 0)) < 0.01  # edges may differ
    np.testing.assert_allclose(depth[hit], plain[hit], atol=1e-5)
    # the ball is in front of the box: the nearest surfaces are seen
    assert 0.7 < depth[hit].min() < 0.75 and np.isclose(np.median(depth[depth > 0.9]), 0.95)


def test_rays_that_miss_have_no_depth():
    scene = _scene()
    camera = PinholeCamera(np.array([[120.0, 0, 40], [0, 120, 30], [0, 0, 1]]), 80, 60)
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])  # looking away from everything
    assert np.all(depth_map(scene, camera, T) == 0)
