"""An object's distance field, and the particle-point pairs that fall in it.

:class:`DistanceField` tabulates, on a regular grid in the object frame, the
distance to the nearest surface point and that point's face normal (built once
per object, cached on disk by :mod:`kbtool.vision.model_cache`).
:func:`point_blocks` gathers, for many particle poses at once, the measured
points that may fall in each particle's grid, in grid coordinates: the only
pairs the shape cue (:mod:`kbtool.vision.shape_cue`) looks up.
:func:`grid_pairs` picks the pairs inside, and :func:`grid_pairs_reference`
is that search one particle at a time.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from dataclasses import field as dc_field
from functools import cached_property

import numpy as np
import trimesh


@dataclass
class DistanceField:
    """Nearest-surface distance and normal on a regular grid in the object frame.

    Attributes:
        origin: (3,) the first cell centre [m].
        step: cell size [m].
        dist: (X, Y, Z) float32 distances [m].
        normal: (X, Y, Z, 3) float32 unit normals of the nearest surface point.
    """

    origin: np.ndarray
    step: float
    dist: np.ndarray
    normal: np.ndarray
    _near: dict = dc_field(default_factory=dict, init=False, repr=False, compare=False)

    @classmethod
    def build(
        cls,
        mesh: trimesh.Trimesh,
        margin: float,
        step: float = 0.002,
        max_cells: int = 2_000_000,
        seed: int = 0,
    ) -> DistanceField:
        """Tabulate, for every cell, the nearest of dense surface samples.

        Args:
            mesh: the object's mesh, object frame [m].
            margin: how far beyond the mesh bounds the grid reaches [m] (the gate).
            step: wanted cell size [m]; coarsened so the grid has at most ``max_cells``.
            max_cells: cap on the number of cells.
            seed: seed of the surface sampling.
        """
        from scipy.ndimage import distance_transform_edt

        lo, hi = mesh.bounds[0] - margin, mesh.bounds[1] + margin
        extent = hi - lo
        step = max(step, float((np.prod(extent) / max_cells) ** (1 / 3)))
        shape = tuple(int(v) for v in np.maximum(np.ceil(extent / step).astype(int) + 1, 2))
        # samples about step/3 apart: every surface cell holds at least one
        n_samples = int(np.clip(mesh.area / (step / 3) ** 2, 5_000, 2_000_000))
        pts, face = trimesh.sample.sample_surface(mesh, n_samples, seed=seed)
        cell = np.clip(np.rint((pts - lo) / step).astype(np.int64), 0, np.asarray(shape) - 1)
        occupied = np.zeros(shape, dtype=bool)
        occupied[cell[:, 0], cell[:, 1], cell[:, 2]] = True
        sample_at = np.zeros(shape + (3,), dtype=np.float64)
        sample_at[cell[:, 0], cell[:, 1], cell[:, 2]] = pts
        normal_at = np.zeros(shape + (3,), dtype=np.float32)
        normal_at[cell[:, 0], cell[:, 1], cell[:, 2]] = mesh.face_normals[face]
        # nearest surface cell of every cell (exact Euclidean transform), then the exact
        # distance to the surface sample stored in that cell
        _, (ix, iy, iz) = distance_transform_edt(~occupied, return_indices=True)
        centres = lo + step * np.moveaxis(np.indices(shape), 0, -1)
        dist = np.linalg.norm(centres - sample_at[ix, iy, iz], axis=-1)
        return cls(lo.astype(np.float64), step, dist.astype(np.float32), normal_at[ix, iy, iz])

    def lookup(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distance [m] (inf outside the grid) and normal at points (..., 3)."""
        shape = self.dist.shape
        q = (p - self.origin) * (1.0 / self.step) + 0.5
        inside = np.all((q >= 0) & (q < shape), axis=-1)
        idx = q.astype(np.int64)  # floor for the in-grid (non-negative) cells
        lin = (idx[..., 0] * shape[1] + idx[..., 1]) * shape[2] + idx[..., 2]
        lin = np.where(inside, lin, 0)
        d = self.dist.reshape(-1)[lin].astype(np.float64)
        n = self.normal.reshape(-1, 3)[lin]
        return np.where(inside, d, np.inf), n

    def near_cells(self, gate: float) -> tuple[np.ndarray, np.ndarray]:
        """The cell range ``[lo, hi)`` (each (3,) int) holding every cell nearer than ``gate``.

        A point whose cell lies outside it is ``gate`` or more from the surface
        (by the table), so the shape cue need not look at it.  Remembered per gate.
        """
        if gate not in self._near:
            near = np.nonzero(self.dist < np.float64(gate))  # compared as the cue does
            if len(near[0]) == 0:
                self._near[gate] = (np.zeros(3, np.int64), np.zeros(3, np.int64))
            else:
                lo = np.array([a.min() for a in near])
                self._near[gate] = (lo, np.array([a.max() for a in near]) + 1)
        return self._near[gate]

    @cached_property
    def normals_by_axis(self) -> np.ndarray:
        """(3, X * Y * Z) float32 the normals, one row per axis (cells in C order)."""
        return np.ascontiguousarray(self.normal.reshape(-1, 3).T)


#: Particles tested together by :func:`point_blocks` (fewer when the points are
#: many: a block holds at most ``PAIR_BLOCK`` particle-point pairs, about 8 MB an array).
PARTICLE_BLOCK = 128
PAIR_BLOCK = 1 << 20


def point_blocks(
    T_world_obj: np.ndarray,
    points_world: np.ndarray,
    field: DistanceField,
    cells: tuple[np.ndarray, np.ndarray] | None = None,
) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Blocks of neighbouring particles, with the points that may fall in their grids.

    Particles are taken in blocks of neighbours (sorted along world x); a block
    keeps only the points inside the world box around its particles' cell
    ranges and turns each of them into each particle's grid coordinates by one
    product per axis.  Blocks are small enough for their arrays to stay in the
    processor's cache while the caller works on them.  :func:`grid_pairs`
    picks the pairs inside the range; :func:`grid_pairs_reference` is that
    search one particle at a time.

    Args:
        T_world_obj: (N, 4, 4) particle poses.
        points_world: (M, 3) points, world frame [m].
        field: the object's distance field.
        cells: the cell range ``[lo, hi)`` looked at (default the whole grid),
            e.g. :meth:`DistanceField.near_cells`.

    Yields:
        (B,) particle indices, (S,) point indices and (3, B, S) the points' grid
        coordinates ``(p_obj - origin) / step + 0.5`` in each particle.  Each
        particle is in one block, and every point within its cell range is
        among its block's points.
    """
    n, m = len(T_world_obj), len(points_world)
    c_lo, c_hi = cells if cells is not None else (np.zeros(3), np.asarray(field.dist.shape))
    if n == 0 or m == 0 or np.any(c_hi <= c_lo):
        return
    # the cell range as a box in the object frame: its centre and half extents [m]
    centre = field.origin + field.step * ((c_lo + c_hi) / 2 - 0.5)
    half = 0.5 * field.step * (c_hi - c_lo)
    R, t = T_world_obj[:, :3, :3], T_world_obj[:, :3, 3]
    centres = np.einsum("nij,j->ni", R, centre) + t
    # half extents of each particle's box, turned into the world: |R| h (a
    # little over, so that rounding never drops a point)
    reach = np.einsum("nij,j->ni", np.abs(R), half) * (1 + 1e-9) + 1e-9
    # q_i = p . R[:, i] / step + (0.5 - origin_i / step - t . R[:, i] / step)
    A = np.empty((n, 3, 4))
    A[:, :, :3] = np.transpose(R, (0, 2, 1)) / field.step
    A[:, :, 3] = 0.5 - field.origin / field.step - np.einsum("nj,nji->ni", t, R) / field.step
    aug = np.ones((4, m))
    aug[:3] = points_world.T
    order = np.argsort(centres[:, 0], kind="stable")
    block = max(1, min(PARTICLE_BLOCK, PAIR_BLOCK // m))
    for a in range(0, n, block):
        idx = order[a : a + block]
        c, r = centres[idx], reach[idx]
        box = np.all(
            (points_world >= (c - r).min(axis=0)) & (points_world <= (c + r).max(axis=0)), axis=1
        )
        sel = np.flatnonzero(box)
        if len(sel):
            # einsum, not BLAS: a threaded BLAS costs many times more CPU on these shapes
            yield idx, sel, np.einsum("nik,km->inm", A[idx], aug[:, sel])


def in_cells(q: np.ndarray, cells: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """Which grid coordinates (3, ...) lie in the cell range ``[lo, hi)``: (...) bool."""
    lo, hi = cells
    inside = (q[0] >= lo[0]) & (q[0] < hi[0])
    inside &= (q[1] >= lo[1]) & (q[1] < hi[1])
    inside &= (q[2] >= lo[2]) & (q[2] < hi[2])
    return inside


def grid_pairs(
    T_world_obj: np.ndarray,
    points_world: np.ndarray,
    field: DistanceField,
    cells: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Point-particle pairs whose point lies in the particle's cell range (default: grid).

    Returns:
        (K,) particle indices, (K,) point indices and (3, K) grid coordinates;
        a particle's pairs in increasing point order.
    """
    rng = cells if cells is not None else (np.zeros(3), np.asarray(field.dist.shape))
    parts, pts, qs = [], [], []
    for idx, sel, q in point_blocks(T_world_obj, points_world, field, rng):
        flat = np.flatnonzero(in_cells(q, rng))
        row = flat // len(sel)
        parts.append(idx.take(row))
        pts.append(sel.take(flat - row * len(sel)))
        qs.append(q.reshape(3, -1).take(flat, axis=1))
    if not parts:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((3, 0))
    return np.concatenate(parts), np.concatenate(pts), np.concatenate(qs, axis=1)


def grid_pairs_reference(
    T_world_obj: np.ndarray,
    points_world: np.ndarray,
    field: DistanceField,
    cells: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`grid_pairs` the plain way: every point into every particle's frame."""
    lo, hi = cells if cells is not None else (np.zeros(3), np.asarray(field.dist.shape))
    parts, pts, qs = [], [], []
    for i, T in enumerate(T_world_obj):
        p_obj = (points_world - T[:3, 3]) @ T[:3, :3]
        q = (p_obj - field.origin) / field.step + 0.5
        inside = np.flatnonzero(np.all((q >= lo) & (q < hi), axis=1))
        parts.append(np.full(len(inside), i, dtype=np.int64))
        pts.append(inside)
        qs.append(q[inside])
    if not parts:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((3, 0))
    return np.concatenate(parts), np.concatenate(pts), np.concatenate(qs).reshape(-1, 3).T
