"""Which of a model's surface samples can be evidence: the ones the model itself does not hide.

The silhouette colour window and the dense-depth coverage term
(:mod:`kbtool.vision.surface_samples`) keep the samples whose face normal
points at the camera.  For a convex model that is exactly the visible
surface; for a model with concavities it is not: the inside of a mug's far
wall faces the camera but is hidden behind its near wall, and its samples
then land on pixels that show the near wall (colour of the right object, depth
a few centimetres nearer than the sample: a coverage miss at the true pose).
Measured on the independent benchmark's stereo frames (pybullet_data's mug):
30-50 of the ~150 camera-facing samples at the true pose were hidden this way.

:class:`SampleVisibility` tabulates, for viewing directions on an
azimuth x elevation grid of the object frame, which samples a ray towards the
camera leaves without hitting the mesh (Embree through trimesh, cast once per
mesh and cached on disk).  A particle looks its direction up (the camera seen
from the samples' centroid), so the table is orthographic: across an object
seen at 0.5 m from 10 cm away the true direction varies by up to ~6 degrees
besides the grid's 2.5-degree half step, which misjudges only samples at the
edge of being hidden.  A convex mesh gets no table (every facing sample is
visible).

Also here, :func:`yaw_invariant`: the samples that a state without yaw
(``xy``) can score.  Such a state keeps the knowledge's heading, so a part off
the object's axis (a mug's handle) sits where the real one is only by chance;
its samples land on the table or on the body and count against the true pose
as much as against any other.  The samples that stay on the surface when
turned about the object's z axis (the body of a mug, all of a cylinder) are
the same at every heading and are kept.

:func:`visibility_table_reference` and :func:`yaw_invariant_reference` are the
plain versions the fast paths are tested against.
"""

from __future__ import annotations

import hashlib
import logging
from dataclasses import dataclass

import numpy as np
import trimesh

from kbtool.scene.renderables import ray_intersector
from kbtool.vision.model_cache import cached

log = logging.getLogger(__name__)

#: Grid of viewing directions: azimuth bins over 360 degrees, elevation bins over 180.
AZIMUTH_BINS = 72
ELEVATION_BINS = 36

#: Rays start this far along their direction from the sample [m] (off its own face).
RAY_OFFSET = 1e-4

#: Headings tried by :func:`yaw_invariant`, and how near the surface a turned sample must stay [m].
YAW_STEPS = 24
YAW_TOLERANCE = 0.003

#: Fewest of the samples that must be yaw-invariant for :func:`yaw_invariant` to drop the others.
MIN_INVARIANT_SHARE = 0.5


def grid_directions(azimuth_bins: int = AZIMUTH_BINS, elevation_bins: int = ELEVATION_BINS):
    """(E, A, 3) unit directions at the centres of the azimuth x elevation grid."""
    az = -np.pi + (np.arange(azimuth_bins) + 0.5) * (2 * np.pi / azimuth_bins)
    el = -np.pi / 2 + (np.arange(elevation_bins) + 0.5) * (np.pi / elevation_bins)
    ce, se = np.cos(el)[:, None], np.sin(el)[:, None]
    return np.stack(
        [ce * np.cos(az)[None], ce * np.sin(az)[None], np.broadcast_to(se, (len(el), len(az)))],
        axis=-1,
    )


def direction_bins(
    directions: np.ndarray, azimuth_bins: int = AZIMUTH_BINS, elevation_bins: int = ELEVATION_BINS
) -> tuple[np.ndarray, np.ndarray]:
    """Elevation and azimuth bin of directions (N, 3) (any length > 0): two (N,) int arrays."""
    d = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    el = np.arcsin(np.clip(d[:, 2], -1.0, 1.0))
    az = np.arctan2(d[:, 1], d[:, 0])
    ie = np.clip(
        ((el + np.pi / 2) / np.pi * elevation_bins).astype(np.int64), 0, elevation_bins - 1
    )
    ia = ((az + np.pi) / (2 * np.pi) * azimuth_bins).astype(np.int64) % azimuth_bins
    return ie, ia


def visibility_table(
    mesh: trimesh.Trimesh, samples: np.ndarray, directions: np.ndarray
) -> np.ndarray:
    """Which samples are not hidden by the mesh, seen from far along each direction.

    Args:
        mesh: the model, object frame [m].
        samples: (S, 3) surface samples, object frame [m].
        directions: (D, 3) unit directions towards the camera, object frame.

    Returns:
        (D, S) bool: the ray from the sample along the direction hits nothing.
    """
    d = np.repeat(directions, len(samples), axis=0)
    o = np.tile(samples, (len(directions), 1)) + RAY_OFFSET * d
    hit = np.asarray(ray_intersector(mesh).intersects_any(o, d), dtype=bool)
    return ~hit.reshape(len(directions), len(samples))


def visibility_table_reference(
    mesh: trimesh.Trimesh, samples: np.ndarray, direction: np.ndarray
) -> np.ndarray:
    """The same for one direction, by exact ray-triangle tests against every face: (S,) bool."""
    tri = np.asarray(mesh.triangles)
    out = np.ones(len(samples), dtype=bool)
    for i, s in enumerate(samples):
        o = s + RAY_OFFSET * direction
        # Moller-Trumbore against all faces at once
        e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
        pvec = np.cross(direction, e2)
        det = np.einsum("ij,ij->i", e1, pvec)
        good = np.abs(det) > 1e-12
        inv = np.where(good, 1.0 / np.where(good, det, 1.0), 0.0)
        tvec = o - tri[:, 0]
        u = np.einsum("ij,ij->i", tvec, pvec) * inv
        qvec = np.cross(tvec, e1)
        v = (qvec @ direction) * inv
        t = np.einsum("ij,ij->i", e2, qvec) * inv
        hit = good & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
        out[i] = not bool(np.any(hit))
    return out


@dataclass(frozen=True)
class SampleVisibility:
    """Per viewing-direction bin, which surface samples the model itself leaves visible.

    Attributes:
        table: (E, A, S) bool, elevation x azimuth bins of the direction towards the camera.
        centroid: (3,) the samples' centroid, object frame [m] (where directions are taken from).
    """

    table: np.ndarray
    centroid: np.ndarray

    @classmethod
    def build(cls, mesh: trimesh.Trimesh, samples: np.ndarray) -> SampleVisibility | None:
        """The table of a mesh's samples (cached on disk), or None for a convex mesh."""
        if len(samples) == 0 or mesh.is_convex:
            return None
        dirs = grid_directions()

        def build() -> dict[str, np.ndarray]:
            vis = visibility_table(mesh, samples, dirs.reshape(-1, 3))
            return {"table": vis.reshape(*dirs.shape[:2], len(samples))}

        settings = {
            "bins": [AZIMUTH_BINS, ELEVATION_BINS],
            "offset": RAY_OFFSET,
            "samples": hashlib.sha256(
                np.ascontiguousarray(samples, np.float64).tobytes()
            ).hexdigest(),
        }
        want = (*dirs.shape[:2], len(samples))

        def check(t: dict[str, np.ndarray]) -> str | None:
            if t["table"].dtype != bool or t["table"].shape != want:
                return f"table is {t['table'].dtype} {t['table'].shape}, not bool {want}"
            return None

        t = cached("sample_visibility", mesh, settings, ("table",), build, check=check)
        return cls(np.asarray(t["table"], dtype=bool), samples.mean(axis=0))

    def lookup(self, T_cam_obj: np.ndarray) -> np.ndarray:
        """(N, S) bool: the samples each particle's own mesh leaves visible.

        Args:
            T_cam_obj: (N, 4, 4) particle poses in the camera frame.
        """
        R, t = T_cam_obj[:, :3, :3], T_cam_obj[:, :3, 3]
        # the camera (the origin) seen from the centroid, in the object frame
        to_cam = -(self.centroid[None] + np.einsum("nji,nj->ni", R, t))
        ie, ia = direction_bins(to_cam, self.table.shape[1], self.table.shape[0])
        return self.table[ie, ia]


def _turned(samples: np.ndarray, steps: int) -> np.ndarray:
    """(K, S, 3) the samples turned about the z axis by ``2 pi k / steps``, k = 1..steps-1."""
    a = 2 * np.pi * np.arange(1, steps) / steps
    c, s = np.cos(a)[:, None], np.sin(a)[:, None]
    x, y = samples[None, :, 0], samples[None, :, 1]
    z = np.broadcast_to(samples[None, :, 2], (len(a), len(samples)))
    return np.stack([c * x - s * y, s * x + c * y, z], axis=-1)


def yaw_invariant(
    mesh: trimesh.Trimesh,
    samples: np.ndarray,
    steps: int = YAW_STEPS,
    tolerance: float = YAW_TOLERANCE,
    seed: int = 0,
) -> np.ndarray:
    """Which samples stay on the surface at every heading about the object's z axis.

    Distances come from a k-d tree over dense surface samples (spaced well
    under ``tolerance``), so a distance is overestimated by at most about half
    that spacing.

    Args:
        mesh: the model, object frame [m].
        samples: (S, 3) surface samples, object frame [m].
        steps: headings tried (``2 pi k / steps``).
        tolerance: how near the surface a turned sample must stay [m].
        seed: seed of the dense sampling.

    Returns:
        (S,) bool.
    """
    from scipy.spatial import cKDTree

    spacing = tolerance / 4
    n = int(np.clip(mesh.area / spacing**2, 10_000, 400_000))
    dense, _ = trimesh.sample.sample_surface(mesh, n, seed=seed)
    d, _ = cKDTree(dense).query(_turned(samples, steps).reshape(-1, 3))
    return np.all(d.reshape(steps - 1, len(samples)) < tolerance, axis=0)


def yaw_invariant_reference(
    mesh: trimesh.Trimesh,
    samples: np.ndarray,
    steps: int = YAW_STEPS,
    tolerance: float = YAW_TOLERANCE,
) -> np.ndarray:
    """The same with exact point-to-mesh distances (trimesh closest point), heading by heading."""
    out = np.ones(len(samples), dtype=bool)
    for turned in _turned(samples, steps):
        _, d, _ = trimesh.proximity.closest_point(mesh, turned)
        out &= d < tolerance
    return out


def samples_for_state(
    mesh: trimesh.Trimesh, samples: np.ndarray, normals: np.ndarray, state: str, name: str
) -> tuple[np.ndarray, np.ndarray]:
    """The samples a recognition state can score: for ``xy``, the yaw-invariant ones.

    When fewer than ``MIN_INVARIANT_SHARE`` of them are (a box, say, whose state
    should estimate yaw), all are kept and a warning is logged.

    Returns:
        (S', 3) samples and (S', 3) their normals.
    """
    if state != "xy" or len(samples) == 0:
        return samples, normals
    keep = yaw_invariant(mesh, samples)
    if keep.mean() < MIN_INVARIANT_SHARE:
        log.warning(
            "%s: only %.0f%% of its surface looks the same at every heading; its state 'xy' "
            "keeps the knowledge's heading for all of it (state xy_yaw would estimate it)",
            name,
            100 * keep.mean(),
        )
        return samples, normals
    return samples[keep], normals[keep]
