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

    Args:
        T_cam_obj: (N, 4, 4) particle poses in the camera frame.
        samples: (S, 3) surface points, object frame [m].
        normals: (S, 3) their outward face normals, object frame.
        K: (3, 3) camera intrinsics [px].
        shape: the image's (H, W).

    Returns:
        (N, S) int64 columns ``u``, rows ``v`` (0 where unusable), depths ``z`` [m],
        and a bool mask: the sample faces the camera and projects into the image.
    """
    R, t = T_cam_obj[:, :3, :3], T_cam_obj[:, :3, 3]
    Rt = np.transpose(R, (0, 2, 1))
    p = np.matmul(samples[None], Rt) + t[:, None, :]  # (N, S, 3)
    n = np.matmul(normals[None], Rt)
    z = p[..., 2]
    ok = (np.einsum("nsi,nsi->ns", n, p) < 0) & (z > 1e-3)
    zs = np.where(ok, z, 1.0)
    u = np.rint(K[0, 0] * p[..., 0] / zs + K[0, 1] * p[..., 1] / zs + K[0, 2]).astype(np.int64)
    v = np.rint(K[1, 1] * p[..., 1] / zs + K[1, 2]).astype(np.int64)
    H, W = shape
    ok &= (u >= 0) & (u < W) & (v >= 0) & (v < H)
    return np.where(ok, u, 0), np.where(ok, v, 0), z, ok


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
