"""Kinect-like depth: the post-process that turns a rendered exact depth image into a sensor's.

The renderer gives exact depth along the optical axis.  A structured-light sensor
(Kinect v1) loses and perturbs it in well-known ways, applied here in this order:

1. **Projector shadow**: the IR projector sits ``projector_baseline`` (7.5 cm) to the
   camera's right; a pixel the projector cannot see (a nearer surface to its right
   hides it from the projector) has no depth.  Per row: projected into the
   projector, ``u_p = u - f b / z`` must keep increasing from right to left.
2. **Grazing surfaces**: no depth where the surface normal is more than
   ``max_incidence`` (78 deg) from the viewing ray (normals from the depth image).
3. **Depth edges**: pixels within one pixel of a jump above 3 cm drop out with
   probability ``edge_dropout`` (0.5).
4. **Materials**: each label (instance) has its own dropout probability, e.g. dark
   glass 0.6 (the IR pattern passes through or is reflected away).
5. **Speckle**: any pixel drops with probability ``speckle`` (0.3 %).
6. **Axial noise**: Gaussian, sigma(z) = 1.2 mm + 1.9 mm (z - 0.4 m)^2
   (Nguyen, Izadi, Lovell 2012, Kinect v1, z in m).
7. **Disparity quantisation**: disparity ``f_ir b / z`` rounded to 1/8 px with the IR
   camera's own focal length (580 px), whatever the rendered resolution.
8. **Range**: no depth nearer than 0.5 m or farther than 4.0 m.

0 means "no depth", as in BOP depth images.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class KinectNoise:
    """Parameters of the Kinect-like post-process (units in brackets)."""

    projector_baseline: float = 0.075  # [m]
    max_incidence_deg: float = 78.0  # [deg]
    edge_jump: float = 0.03  # [m]
    edge_dropout: float = 0.5
    speckle: float = 0.003
    sigma_0: float = 0.0012  # [m]
    sigma_2: float = 0.0019  # [1/m]
    f_ir: float = 580.0  # [px]
    subpixel: float = 8.0  # disparity steps per pixel
    z_min: float = 0.5  # [m]
    z_max: float = 4.0  # [m]
    label_dropout: dict[int, float] = field(default_factory=dict)


def projector_shadow(depth: np.ndarray, fx: float, baseline: float) -> np.ndarray:
    """(H, W) bool: pixels the projector (``baseline`` [m] to the right) cannot light.

    ``depth`` (H, W) [m], 0 = none.  A pixel is shadowed when some pixel to its right
    projects at or left of it in the projector image (it is nearer and hides it).
    """
    H, W = depth.shape
    u = np.arange(W, dtype=float)[None, :]
    with np.errstate(divide="ignore"):
        u_p = np.where(depth > 0, u - fx * baseline / np.where(depth > 0, depth, 1.0), np.inf)
    # smallest projector column among the pixels strictly to the right
    right_min = np.minimum.accumulate(u_p[:, ::-1], axis=1)[:, ::-1]
    right_min = np.concatenate([right_min[:, 1:], np.full((H, 1), np.inf)], axis=1)
    return (depth > 0) & (u_p >= right_min - 1e-9)


def incidence_cosine(depth: np.ndarray, K: np.ndarray) -> np.ndarray:
    """(H, W) |cos| of the angle between surface normal and viewing ray (0 where unknown).

    Normals from central differences of the back-projected points; ``K`` (3, 3) [px].
    """
    H, W = depth.shape
    v, u = np.mgrid[0:H, 0:W].astype(float)
    rays = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u)], -1)
    P = rays * depth[..., None]
    du = np.zeros_like(P)
    dv = np.zeros_like(P)
    du[:, 1:-1] = P[:, 2:] - P[:, :-2]
    dv[1:-1] = P[2:] - P[:-2]
    n = np.cross(du, dv)
    norm = np.linalg.norm(n, axis=-1) * np.linalg.norm(rays, axis=-1)
    cos = np.abs(np.sum(n * rays, axis=-1)) / np.where(norm > 0, norm, 1.0)
    ok = depth > 0
    ok[:, 1:-1] &= (depth[:, 2:] > 0) & (depth[:, :-2] > 0)
    ok[1:-1] &= (depth[2:] > 0) & (depth[:-2] > 0)
    ok[[0, -1]] = False
    ok[:, [0, -1]] = False
    return np.where(ok & (norm > 0), cos, 0.0)


def depth_edges(depth: np.ndarray, jump: float) -> np.ndarray:
    """(H, W) bool: pixels with a 4-neighbour whose depth differs by more than ``jump`` [m]."""
    e = np.zeros(depth.shape, bool)
    dx = np.abs(np.diff(depth, axis=1)) > jump
    dy = np.abs(np.diff(depth, axis=0)) > jump
    e[:, 1:] |= dx
    e[:, :-1] |= dx
    e[1:] |= dy
    e[:-1] |= dy
    return e


def kinect_depth(
    depth: np.ndarray,
    labels: np.ndarray,
    K: np.ndarray,
    rng: np.random.Generator,
    noise: KinectNoise | None = None,
) -> np.ndarray:
    """(H, W) float32 noisy depth [m] (0 = dropout) from exact ``depth`` (H, W) [m].

    ``labels`` (H, W) int: the instance per pixel (``noise.label_dropout`` keys).
    """
    p = noise or KinectNoise()
    z = np.where(np.isfinite(depth), depth, 0.0).astype(float)
    keep = z > 0
    keep &= ~projector_shadow(z, K[0, 0], p.projector_baseline)
    cos_min = np.cos(np.radians(p.max_incidence_deg))
    inner = np.zeros_like(keep)
    inner[1:-1, 1:-1] = True
    keep &= ~(inner & (incidence_cosine(z, K) < cos_min))
    keep &= ~(depth_edges(z, p.edge_jump) & (rng.random(z.shape) < p.edge_dropout))
    drop = np.zeros(z.shape)
    for label, prob in p.label_dropout.items():
        drop[labels == label] = prob
    keep &= rng.random(z.shape) >= drop
    keep &= rng.random(z.shape) >= p.speckle
    sigma = p.sigma_0 + p.sigma_2 * (z - 0.4) ** 2
    noisy = z + rng.normal(0.0, 1.0, z.shape) * sigma
    fb = p.f_ir * p.projector_baseline
    with np.errstate(divide="ignore"):
        disparity = np.round(fb / np.where(noisy > 0, noisy, np.inf) * p.subpixel) / p.subpixel
        noisy = np.where(disparity > 0, fb / np.where(disparity > 0, disparity, 1.0), 0.0)
    keep &= (noisy >= p.z_min) & (noisy <= p.z_max)
    return np.where(keep, noisy, 0.0).astype(np.float32)
