"""The 2D straight-edge cue: projected model edges against straight lines in the image.

Following Okada et al. (2007): the model's visible 3D edges are projected and
cut into pieces of fixed length; each piece is compared with its nearest
image segment by ``value = d (2 - a)``, where ``d`` is the summed distance of
the piece's end points to that segment (zero under ``d_thr``) and ``a`` the
alignment of the two directions, ``|cos|`` (zero under ``a_thr``).  Read this
way, ``2 - a`` doubles the penalty of a misaligned match, which is what the
formula is for.  ``D_edge`` is the mean of the non-zero values, and the
likelihood is ``exp(-D_edge^2 / (2 sigma^2))`` (the paper's sign slip fixed).

The mean of the non-zero values says how badly the unmatched pieces miss, not
how many pieces match: a pose that pushes most of the model out of view (or
that slides along long straight edges until fewer, luckier pieces remain)
scores as well as the truth.  kbtool therefore adds a support term, as for
the 3D points, ``support * log(1 + M)`` in log space for the ``M`` visible
pieces that match (value zero); ``support=0`` gives the paper's cue exactly.

The nearest image segment of every pixel is tabulated once per frame with a
labelled distance transform, so a piece costs one look-up;
:func:`edge_log_likelihood_reference` searches every segment for every piece.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kbtool.sensors.camera import PinholeCamera

#: Fewest visible pieces for a particle to be scored on them.
MIN_PIECES = 6

#: Weight of the support term: how many visible pieces match a segment.
SUPPORT = 3.0


@dataclass
class EdgeModel:
    """An object's visible edges, cut into pieces.

    Attributes:
        pieces: (Q, 2, 3) end points of each piece, object frame [m].
        normals: (Q, 2, 3) normals of the two faces beside each piece (equal for
            boundary or explicit edges); a piece is visible if either faces the camera.
        always_visible: (Q,) bool, pieces of explicit edges (no face information).
    """

    pieces: np.ndarray
    normals: np.ndarray
    always_visible: np.ndarray

    @classmethod
    def from_segments(
        cls, segments: np.ndarray, normals: np.ndarray | None, length: float
    ) -> EdgeModel:
        """Cut segments (S, 6) into pieces about ``length`` [m] long."""
        pieces, piece_normals, always = [], [], []
        carried = 0.0  # length of short segments skipped since the last piece
        for k, seg in enumerate(np.asarray(segments, dtype=np.float64)):
            a, b = seg[:3], seg[3:]
            seg_len = float(np.linalg.norm(b - a))
            if seg_len < length:
                # a chain of short segments (a tessellated rim) gives one piece per
                # `length` of chain, not one per segment
                carried += seg_len
                if carried < length:
                    continue
                carried = 0.0
                n = 1
            else:
                n = int(np.ceil(seg_len / max(length, 1e-6)))
            t = np.linspace(0.0, 1.0, n + 1)
            ends = a + t[:, None] * (b - a)
            pieces.append(np.stack([ends[:-1], ends[1:]], axis=1))
            nk = normals[k] if normals is not None else np.zeros((2, 3))
            piece_normals.append(np.broadcast_to(nk, (n, 2, 3)))
            always.append(np.full(n, normals is None))
        if not pieces:
            return cls(np.zeros((0, 2, 3)), np.zeros((0, 2, 3)), np.zeros(0, dtype=bool))
        return cls(np.concatenate(pieces), np.concatenate(piece_normals), np.concatenate(always))


@dataclass
class SegmentMap:
    """The image's straight segments and, for every pixel, the nearest one.

    Attributes:
        segments: (L, 4) ``[x1, y1, x2, y2]`` [px].
        nearest: (H, W) int32 index of the nearest segment (-1 if there is none).
    """

    segments: np.ndarray
    nearest: np.ndarray

    @property
    def segments32(self) -> np.ndarray:
        """The segments as float32 (the fast path computes in single precision)."""
        if getattr(self, "_s32", None) is None:
            self._s32 = self.segments.astype(np.float32)
        return self._s32

    @classmethod
    def build(cls, segments: np.ndarray, width: int, height: int) -> SegmentMap:
        """Rasterise the segments and label every pixel with the nearest one."""
        import cv2

        if len(segments) == 0:
            return cls(np.zeros((0, 4)), np.full((height, width), -1, dtype=np.int32))
        ids = np.zeros((height, width), dtype=np.int32)
        for k, s in enumerate(np.rint(segments).astype(int)):
            cv2.line(ids, (int(s[0]), int(s[1])), (int(s[2]), int(s[3])), k + 1, 1)
        src = np.where(ids > 0, 0, 255).astype(np.uint8)
        _, found = cv2.distanceTransformWithLabels(
            src, cv2.DIST_L2, 5, labelType=cv2.DIST_LABEL_PIXEL
        )
        labels = np.asarray(found, dtype=np.intp)  # (H, W) label of each pixel's nearest seed
        zero = ids > 0
        lut = np.zeros(int(labels.max()) + 1, dtype=np.int32)
        lut[labels[zero]] = ids[zero] - 1
        return cls(np.asarray(segments, dtype=np.float64), lut[labels])


def _point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    t = np.clip(
        ((p - a) * ab).sum(axis=-1) / np.maximum((ab * ab).sum(axis=-1), 1e-12),
        0.0,
        1.0,
    )
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def _values(
    p0: np.ndarray, p1: np.ndarray, s: np.ndarray, d_thr: float, a_thr: float, max_dist: float
) -> np.ndarray:
    """``d (2 - a)`` of pieces (p0, p1) against segments ``s`` [..., 4]."""
    a, b = s[..., :2], s[..., 2:]
    d = _point_segment_distance(p0, a, b) + _point_segment_distance(p1, a, b)
    d = np.minimum(d, max_dist)
    d = np.where(d < d_thr, 0.0, d)
    u1 = p1 - p0
    u2 = b - a
    cos = np.abs((u1 * u2).sum(axis=-1)) / np.maximum(
        np.linalg.norm(u1, axis=-1) * np.linalg.norm(u2, axis=-1), 1e-12
    )
    align = np.where(cos >= a_thr, cos, 0.0)
    return d * (2.0 - align)


def project_pieces(
    model: EdgeModel,
    T_cam_obj: np.ndarray,
    camera: PinholeCamera,
    occluder_depth: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Project every particle's pieces.

    Args:
        model: the edge model.
        T_cam_obj: (N, 4, 4) object -> camera per particle.
        camera: the camera.
        occluder_depth: (H, W) depth of known occluders [m] (0 = none), or None.

    Returns:
        p0, p1: (N, Q, 2) projected end points [px]; use: (N, Q) bool visible pieces
        (Q = 0 when the model has no pieces: its edges are shorter than a
        piece, e.g. seen from kilometres away).
    """
    n = T_cam_obj.shape[0]
    if model.pieces.shape[0] == 0:
        return (
            np.zeros((n, 0, 2), np.float32),
            np.zeros((n, 0, 2), np.float32),
            np.zeros((n, 0), bool),
        )
    # single precision: sub-pixel accuracy is ample and it halves the memory traffic
    R = T_cam_obj[:, :3, :3].astype(np.float32)
    t = T_cam_obj[:, :3, 3].astype(np.float32)
    Rt = np.transpose(R, (0, 2, 1))
    q = model.pieces.shape[0]
    pieces = model.pieces.astype(np.float32).reshape(1, -1, 3)
    ends = (np.matmul(pieces, Rt) + t[:, None, :]).reshape(-1, q, 2, 3)
    uv, z, vis = camera.project(ends)
    normals = np.matmul(model.normals.astype(np.float32).reshape(1, -1, 3), Rt).reshape(-1, q, 2, 3)
    mid = 0.5 * (ends[:, :, 0, :] + ends[:, :, 1, :])
    facing = (normals * mid[:, :, None, :]).sum(axis=-1) < 0
    use = vis.all(axis=2) & (facing.any(axis=2) | model.always_visible[None, :])
    if occluder_depth is not None:
        muv = uv.mean(axis=2)
        xi = np.clip(np.rint(muv[..., 0]).astype(int), 0, camera.width - 1)
        yi = np.clip(np.rint(muv[..., 1]).astype(int), 0, camera.height - 1)
        occ = occluder_depth[yi, xi]
        use &= ~((occ > 0) & (occ < mid[..., 2] - 0.01))
    return uv[:, :, 0, :], uv[:, :, 1, :], use


def d_edge(values: np.ndarray, use: np.ndarray) -> np.ndarray:
    """The paper's D_edge: the mean of the non-zero values of used pieces, per particle."""
    nz = use & (values > 0)
    return np.where(use, values, 0.0).sum(axis=-1) / np.maximum(nz.sum(axis=-1), 1)


def edge_log_likelihood(
    p0: np.ndarray,
    p1: np.ndarray,
    use: np.ndarray,
    seg_map: SegmentMap,
    sigma: float,
    d_thr: float,
    a_thr: float,
    max_dist: float,
    support: float = SUPPORT,
) -> np.ndarray:
    """Log-likelihoods of particles from their projected pieces.

    Args:
        p0: (N, Q, 2) first end points [px].
        p1: (N, Q, 2) second end points [px].
        use: (N, Q) visible pieces.
        seg_map: the frame's segments and nearest-segment map.
        sigma: scale of D_edge [px].
        d_thr: distances under this count as zero [px].
        a_thr: alignments (|cos|) under this count as zero.
        max_dist: distance cap of one piece [px].
        support: weight of the support term (``support * log(1 + matched pieces)``).

    Returns:
        (N,) log-likelihoods.
    """
    worst = -((2.0 * max_dist) ** 2) / (2 * sigma * sigma)
    if len(seg_map.segments) == 0 or p0.shape[1] == 0:
        return np.full(p0.shape[0], worst)
    H, W = seg_map.nearest.shape
    p0 = p0.astype(np.float32)
    p1 = p1.astype(np.float32)
    mid = 0.5 * (p0 + p1)
    xi = np.clip(mid[..., 0] + 0.5, 0, W - 1).astype(np.int32)
    yi = np.clip(mid[..., 1] + 0.5, 0, H - 1).astype(np.int32)
    seg = seg_map.segments32[seg_map.nearest[yi, xi]]
    values = _values(p0, p1, seg, d_thr, a_thr, max_dist)
    D = d_edge(values, use)
    matched = (use & (values == 0)).sum(axis=1)
    ll = -D * D / (2 * sigma * sigma) + support * np.log1p(matched)
    return np.where(use.sum(axis=1) >= MIN_PIECES, ll, worst)


def edge_log_likelihood_reference(
    p0: np.ndarray,
    p1: np.ndarray,
    use: np.ndarray,
    segments: np.ndarray,
    sigma: float,
    d_thr: float,
    a_thr: float,
    max_dist: float,
    support: float = SUPPORT,
) -> np.ndarray:
    """The plain way: for each particle and piece, search every segment for the nearest."""
    worst = -((2.0 * max_dist) ** 2) / (2 * sigma * sigma)
    out = np.empty(p0.shape[0])
    for n in range(p0.shape[0]):
        if len(segments) == 0 or use[n].sum() < MIN_PIECES:
            out[n] = worst
            continue
        vals = []
        for q in np.flatnonzero(use[n]):
            mid = 0.5 * (p0[n, q] + p1[n, q])
            d_mid = _point_segment_distance(mid[None], segments[:, :2], segments[:, 2:])
            s = segments[int(np.argmin(d_mid))]
            vals.append(float(_values(p0[n, q], p1[n, q], s, d_thr, a_thr, max_dist)))
        v = np.asarray(vals)
        D = v.sum() / max(int((v > 0).sum()), 1)
        out[n] = -D * D / (2 * sigma * sigma) + support * np.log1p(int((v == 0).sum()))
    return out
