"""Points spread over a model's surface, projected from many particle poses at once.

The silhouette colour window (:mod:`kbtool.vision.color_cue`) and the dense
depth coverage term (:mod:`kbtool.vision.shape_cue`) both look at the pixels
under an object's visible surface; this module projects the samples once per
call.  Distortion is ignored (pinhole ``K`` only): near the image centre of a
calibrated camera it moves a sample by well under a pixel.

With dense depth both cues score the same particles with the same samples in
one likelihood evaluation, so :func:`project_samples` remembers its last call
(by the identity of its arrays) and the second cue reuses the projection: about
a third of an RGB-D evaluation's time.  :func:`project_samples_uncached` is the
projection itself.
"""

from __future__ import annotations

import threading

import numpy as np

#: Per thread, ``last``: the last call's ((arrays), shape, result) (see the module doc).
_memo = threading.local()


def project_samples(
    T_cam_obj: np.ndarray, samples: np.ndarray, normals: np.ndarray, K: np.ndarray, shape: tuple
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`project_samples_uncached`, reusing the last result for the very same arrays.

    The same arrays means the same objects (``is``), not equal values, so a
    new pose array is always projected afresh; an array changed in place
    between two calls is not noticed, which no caller does.  Each thread has
    its own memory (a Dask worker with several threads stays correct).  ``u``, ``v`` and
    ``z`` come back read-only, the mask as a fresh copy the caller may change.
    """
    args = (T_cam_obj, samples, normals, K)
    last = getattr(_memo, "last", None)
    if (
        last is not None
        and all(a is b for a, b in zip(last[0], args, strict=True))
        and last[1] == tuple(shape)
    ):
        u, v, z, ok = last[2]
        return u, v, z, ok.copy()
    u, v, z, ok = project_samples_uncached(T_cam_obj, samples, normals, K, shape)
    for a in (u, v, z):
        a.flags.writeable = False
    _memo.last = (args, tuple(shape), (u, v, z, ok))
    return u, v, z, ok.copy()


def project_samples_uncached(
    T_cam_obj: np.ndarray, samples: np.ndarray, normals: np.ndarray, K: np.ndarray, shape: tuple
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Pixels and depths of the samples that face the camera, for every particle.

    A particle whose samples' bounding sphere (about the object origin) lies
    wholly outside the view frustum, widened by a pixel, has none in the
    image and is not projected.  For the others each image coordinate is one
    product with ``K R`` (``u = (K p)_0 / z``), and a sample faces the camera
    when ``n . p = n . s + n . (R^T t) < 0``, ``n`` and ``s`` in the object
    frame.

    Args:
        T_cam_obj: (N, 4, 4) particle poses in the camera frame.
        samples: (S, 3) surface points, object frame [m].
        normals: (S, 3) their outward face normals, object frame.
        K: (3, 3) camera intrinsics [px].
        shape: the image's (H, W).

    Returns:
        (N, S) int64 columns ``u``, rows ``v`` (0 where unusable), depths ``z``
        [m] (0 for the particles out of view), and a bool mask: the sample
        faces the camera and projects into the image.
    """
    n, s = len(T_cam_obj), len(samples)
    R, t = T_cam_obj[:, :3, :3], T_cam_obj[:, :3, 3]
    sT, nT = np.ascontiguousarray(samples.T), np.ascontiguousarray(normals.T)
    rows = np.flatnonzero(in_view(t, _sphere_radius(samples), K, shape))
    if len(rows) < n:  # only the particles in view are projected
        u, v = np.zeros((n, s), np.int64), np.zeros((n, s), np.int64)
        z, ok = np.zeros((n, s)), np.zeros((n, s), bool)
        if len(rows):
            z[rows] = _rows_times(R[rows, 2, :], sT) + t[rows, 2:3]
            u[rows], v[rows], ok[rows] = _project(R[rows], t[rows], z[rows], sT, nT, K, shape)
        return u, v, z, ok
    z = _rows_times(R[:, 2, :], sT) + t[:, 2:3]
    u, v, ok = _project(R, t, z, sT, nT, K, shape)
    return u, v, z, ok


def _rows_times(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N, 3) rows times (3, S): (N, S); one product when every row is the same.

    Particles of a state without rotation (``xy``) share one: the products are
    then those of one particle, broadcast.  einsum, not BLAS matmul: a threaded
    BLAS costs many times more CPU on these shapes, and with (3, S) operands
    einsum runs several times faster.
    """
    if len(a) > 1 and np.all(a == a[0]):
        return np.broadcast_to(np.einsum("j,js->s", a[0], b), (len(a), b.shape[1]))
    return np.einsum("nj,js->ns", a, b)


def _project(
    R: np.ndarray,
    t: np.ndarray,
    z: np.ndarray,
    sT: np.ndarray,
    nT: np.ndarray,
    K: np.ndarray,
    shape: tuple,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``u``, ``v`` and the mask of :func:`project_samples_uncached`, every particle in view.

    Takes (N, 3, 3) rotations, (N, 3) translations, (N, S) depths and (3, S)
    samples and normals.
    """
    H, W = shape
    facing = np.einsum("js,js->s", nT, sT)[None] + np.einsum(
        "nj,js->ns", np.einsum("nij,ni->nj", R, t), nT
    )
    ok = (facing < 0) & (z > 1e-3)
    inv_z = 1.0 / np.where(ok, z, 1.0)
    KR, Kt = np.matmul(K[None], R), t @ K.T
    uv = []
    for i, size in ((0, W), (1, H)):
        x = _rows_times(KR[:, i, :], sT) + Kt[:, i : i + 1]
        x *= inv_z
        c = np.rint(x, out=x).astype(np.int64)
        ok &= (c >= 0) & (c < size)
        uv.append(c)
    return uv[0] * ok, uv[1] * ok, ok


def _sphere_radius(samples: np.ndarray) -> float:
    """Radius [m] of a sphere about the object origin holding every sample (a little over)."""
    if len(samples) == 0:
        return 0.0
    return float(np.sqrt(np.max(np.einsum("sj,sj->s", samples, samples)))) * (1 + 1e-9) + 1e-9


def in_view(centres: np.ndarray, radius: float, K: np.ndarray, shape: tuple) -> np.ndarray:
    """Which spheres may show in the image: (N,) bool, False only when certainly not.

    A sphere is out of view when it lies wholly behind ``z = 1e-3`` or wholly
    outside one side plane of the frustum, the planes through the camera
    centre and the image lines a pixel beyond the border (``u = -1``,
    ``u = W``, ``v = -1``, ``v = H``).

    Args:
        centres: (N, 3) sphere centres, camera frame [m].
        radius: their radius [m].
        K: (3, 3) intrinsics [px].
        shape: the image's (H, W).
    """
    H, W = shape
    fx, skew, cx, fy, cy = K[0, 0], K[0, 1], K[0, 2], K[1, 1], K[1, 2]
    # inside half-spaces n . p >= 0 of the widened image's side planes
    planes = np.array(
        [[fx, skew, cx + 1.0], [-fx, -skew, W - cx], [0.0, fy, cy + 1.0], [0.0, -fy, H - cy]]
    )
    planes /= np.linalg.norm(planes, axis=1, keepdims=True)
    inside = np.all(centres @ planes.T >= -radius, axis=1)
    return inside & (centres[:, 2] + radius > 1e-3)


def project_samples_reference(
    T_cam_obj: np.ndarray, samples: np.ndarray, normals: np.ndarray, K: np.ndarray, shape: tuple
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The same, one particle and one sample at a time."""
    n, s = len(T_cam_obj), len(samples)
    u, v = np.zeros((n, s), np.int64), np.zeros((n, s), np.int64)
    z, ok = np.zeros((n, s)), np.zeros((n, s), bool)
    H, W = shape
    for i, T in enumerate(T_cam_obj):
        for j, (q, nrm) in enumerate(zip(samples, normals, strict=True)):
            p = T[:3, :3] @ q + T[:3, 3]
            z[i, j] = p[2]
            if p[2] <= 1e-3 or (T[:3, :3] @ nrm) @ p >= 0:
                continue
            uvw = K @ (p / p[2])
            uu, vv = int(np.rint(uvw[0])), int(np.rint(uvw[1]))
            if 0 <= uu < W and 0 <= vv < H:
                u[i, j], v[i, j], ok[i, j] = uu, vv, True
    return u, v, z, ok
