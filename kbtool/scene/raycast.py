"""Ray casting one camera view of a render scene: colour, depth and per-pixel owner.

Rays through every pixel (distortion included) are cast with trimesh's
intersector (Embree through embreex); the first hit gives the depth, the
triangle's owner and its normal; a second cast towards the light gives shadows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from kbtool.scene.renderables import RenderScene, ray_intersector
from kbtool.scene.shading import Lighting, Sensor, Texture, albedo, lambert, to_srgb8
from kbtool.sensors.camera import PinholeCamera

#: Sky/background colour (linear RGB) where a ray hits nothing.
BACKGROUND = (0.18, 0.2, 0.24)


@dataclass
class View:
    """One rendered image.

    Attributes:
        bgr: (H, W, 3) uint8 colour image.
        depth: (H, W) float32 z in the camera frame [m]; 0 where nothing was hit.
        owner: (H, W) int32 index of the renderable seen at each pixel, -1 for none.
    """

    bgr: np.ndarray
    depth: np.ndarray
    owner: np.ndarray


def _hits(
    intersector, mesh: trimesh.Trimesh, origins: np.ndarray, dirs: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """First-hit triangle (-1 for none) and distance along each ray."""
    tri = np.asarray(intersector.intersects_first(origins, dirs), dtype=np.int64)
    t = np.full(len(dirs), np.inf)
    hit = np.flatnonzero(tri >= 0)
    if len(hit):
        # take(), not fancy indexing of (F, 3, 3) triangles: several times faster
        face = tri.take(hit)
        n = np.asarray(mesh.face_normals).take(face, axis=0)
        v0 = np.asarray(mesh.vertices).take(np.asarray(mesh.faces)[:, 0].take(face), axis=0)
        denom = np.einsum("ij,ij->i", dirs.take(hit, axis=0), n)
        denom = np.where(np.abs(denom) < 1e-12, 1e-12, denom)
        t[hit] = np.einsum("ij,ij->i", v0 - origins.take(hit, axis=0), n) / denom
    return tri, t


def render_view(
    scene: RenderScene,
    camera: PinholeCamera,
    T_world_cam: np.ndarray,
    lighting: Lighting,
    sensor: Sensor,
    texture: Texture,
    rng: np.random.Generator,
) -> View:
    """Render one view.

    Args:
        scene: what to render.
        camera: the camera (its distortion is honoured).
        T_world_cam: (4, 4) optical frame in the world.
        lighting: the lights.
        sensor: noise, blur and gain.
        texture: the procedural texture.
        rng: randomness for sensor noise.
    """
    H, W = camera.height, camera.width
    d_cam = camera.pixel_rays().reshape(-1, 3)
    R, o = T_world_cam[:3, :3], T_world_cam[:3, 3]
    dirs = d_cam @ R.T
    origins = np.broadcast_to(o, dirs.shape).copy()
    tri, t = _hits(scene.intersector, scene.mesh, origins, dirs)
    hit = tri >= 0
    owner = np.full(len(dirs), -1, dtype=np.int32)
    owner[hit] = scene.face_owner[tri[hit]]
    depth = np.zeros(len(dirs), dtype=np.float32)
    depth[hit] = (t[hit] * d_cam[hit, 2]).astype(np.float32)
    linear = np.broadcast_to(np.asarray(BACKGROUND), (len(dirs), 3)).copy()
    if np.any(hit):
        pts = origins[hit] + dirs[hit] * t[hit, None]
        normals = scene.mesh.face_normals[tri[hit]]
        lit = np.ones(len(pts), dtype=bool)
        light = np.asarray(lighting.direction, dtype=np.float64)
        light /= np.linalg.norm(light)
        if lighting.shadows:
            start = pts + normals * 1e-4 * np.sign(normals @ light)[:, None] + light * 1e-4
            lit = ~np.asarray(
                scene.intersector.intersects_any(start, np.broadcast_to(light, start.shape).copy()),
                dtype=bool,
            )
        gain = lambert(normals, dirs[hit], lighting, lit)
        linear[hit] = albedo(scene, owner[hit], pts, texture, normals) * gain
    bgr = to_srgb8(linear.reshape(H, W, 3), sensor, rng)
    image = depth.reshape(H, W)
    if sensor.depth_noise > 0:
        noisy = image + rng.normal(0.0, sensor.depth_noise, size=image.shape).astype(np.float32)
        image = np.where(image > 0, np.maximum(noisy, 1e-3), 0).astype(np.float32)
    return View(bgr, image, owner.reshape(H, W))


#: Sub-pixel sample offsets of the silhouette (a pixel counts if any sample hits).
_SUBPIXEL = np.array([[-0.3, -0.3], [0.3, -0.3], [-0.3, 0.3], [0.3, 0.3], [0.0, 0.0]])


def silhouette(
    scene: RenderScene, index: int, camera: PinholeCamera, T_world_cam: np.ndarray
) -> np.ndarray:
    """The unoccluded silhouette of one renderable: (H, W) bool.

    A pixel belongs to it when any of five samples spread over the pixel hits
    the object, so every point of the object projects into a mask pixel.
    """
    item = scene.items[index]
    T_cam_world = np.linalg.inv(T_world_cam)
    uv, z, _ = camera.project_from(T_cam_world, np.asarray(item.mesh.vertices))
    mask = np.zeros((camera.height, camera.width), dtype=bool)
    front = z > 1e-3
    if not np.any(front):
        return mask
    top = [camera.width - 1, camera.height - 1]
    lo = np.clip(np.floor(uv[front].min(axis=0)) - 2, 0, top).astype(int)
    hi = np.clip(np.ceil(uv[front].max(axis=0)) + 2, 0, top).astype(int)
    u, v = np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1))
    centres = np.stack([u, v], axis=-1).reshape(-1, 2).astype(np.float64)
    samples = (centres[:, None, :] + _SUBPIXEL[None]).reshape(-1, 2)
    rays = camera.rays_at(samples) @ T_world_cam[:3, :3].T
    origins = np.broadcast_to(T_world_cam[:3, 3], rays.shape).copy()
    hits = np.asarray(ray_intersector(item.mesh).intersects_any(origins, rays), dtype=bool)
    mask[lo[1] : hi[1] + 1, lo[0] : hi[0] + 1] = (
        hits.reshape(len(centres), -1).any(axis=1).reshape(u.shape)
    )
    return mask


def depth_map(scene: RenderScene, camera: PinholeCamera, T_world_cam: np.ndarray) -> np.ndarray:
    """Depth of the scene from a camera, without shading: (H, W) float32 [m], 0 = nothing."""
    d_cam = camera.pixel_rays().reshape(-1, 3)
    # einsum, not a BLAS product: threaded BLAS spent ~100 ms of CPU on these
    # 307 200 x 3 rays on a shared machine, einsum ~6 ms (one thread: 2 ms)
    dirs = np.einsum("ij,kj->ik", d_cam, T_world_cam[:3, :3])
    origins = np.broadcast_to(T_world_cam[:3, 3], dirs.shape).copy()
    tri, t = _hits(scene.intersector, scene.mesh, origins, dirs)
    depth = np.where(tri >= 0, t * d_cam[:, 2], 0.0).astype(np.float32)
    return depth.reshape(camera.height, camera.width)
