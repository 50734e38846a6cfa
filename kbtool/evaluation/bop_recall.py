"""MSSD and MSPD pose errors and their recall, as the BOP Challenge (2019 on) defines them.

- Symmetry set: the identity and the discrete symmetries of ``models_info.json``,
  each combined with a continuous symmetry discretised into
  ``ceil(pi / max_sym_disc_step)`` rotations about its axis through its offset
  (``max_sym_disc_step = 0.01``: the point farthest from the axis moves at most 1 %
  of the diameter between steps).
- ``MSSD = min_S max_x ||R_e x + t_e - (R_g S x + t_g)||`` over model points x [m];
  ``MSPD`` is the same with the points projected by the image's K [px].
- An estimate is correct at a threshold when its error is below it: MSSD
  thresholds are 0.05, 0.10, ..., 0.50 of the diameter; MSPD thresholds are
  5, 10, ..., 50 px times ``width / 640``.  Per image and object only the ``n``
  best-scoring estimates count (``n``: that object's ground-truth instances),
  and each is matched greedily, best score first, to the ground truth with the
  smallest error below the threshold.  Recall is matched instances over
  ground-truth instances; AR is its mean over the thresholds.

kbtool's own code, written from the definitions in bop_toolkit (``pose_error.py``,
``misc.get_symmetry_transformations``, ``score.py``).  Not done here: BOP's
visibility filter (instances under 10 % visible are left out there; here every
ground-truth instance counts).  :func:`mssd_reference` is the plain loop the
vectorised :func:`mssd` is tested against.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from kbtool.errors import KnowledgeError
from kbtool.evaluation.metrics import symmetry_about
from kbtool.sensors.bop_models_info import MAX_SYM_DISC_STEP, MAX_SYMMETRY_TRANSFORMS

#: Symmetry transforms compared at once by :func:`mssd` and :func:`mspd` (bounds memory).
SYMMETRY_BLOCK = 256

MSSD_THRESHOLDS = tuple(np.arange(0.05, 0.51, 0.05))
MSPD_THRESHOLDS = tuple(np.arange(5.0, 51.0, 5.0))


def symmetry_transforms(
    discrete: np.ndarray,
    continuous: Sequence[tuple[np.ndarray, np.ndarray]],
    max_sym_disc_step: float = MAX_SYM_DISC_STEP,
) -> np.ndarray:
    """The BOP symmetry set of an object.

    Args:
        discrete: (N, 4, 4) discrete symmetries [m], the identity not included.
        continuous: (axis (3,), offset (3,) [m]) of each continuous symmetry.
        max_sym_disc_step: the discretisation step, a fraction of the diameter.

    Returns:
        (S, 4, 4) model-frame transforms, the identity first.

    Raises:
        KnowledgeError: the set would exceed ``MAX_SYMMETRY_TRANSFORMS``
            (:func:`~kbtool.sensors.bop_models_info.read_models_info` refuses
            such files first, with their location).
    """
    disc = [np.eye(4), *np.asarray(discrete, dtype=np.float64).reshape(-1, 4, 4)]
    n_cont = len(continuous) * int(np.ceil(np.pi / max_sym_disc_step))
    if len(disc) * max(1, n_cont) > MAX_SYMMETRY_TRANSFORMS:
        raise KnowledgeError(
            f"{len(disc) - 1} discrete x {len(continuous)} continuous symmetries make "
            f"{len(disc) * max(1, n_cont)} symmetry transforms",
            key="symmetries",
            code="too-many-symmetries",
            expected=f"at most {MAX_SYMMETRY_TRANSFORMS}",
        )
    cont: list[np.ndarray] = []
    for axis, offset in continuous:
        n = int(np.ceil(np.pi / max_sym_disc_step))
        cont.extend(symmetry_about(axis, offset, 2 * np.pi * i / n) for i in range(n))
    if not cont:
        return np.stack(disc)
    return np.stack([C @ D for D in disc for C in cont])


def _transform(T: np.ndarray, pts: np.ndarray) -> np.ndarray:
    return pts @ T[..., :3, :3].swapaxes(-1, -2) + T[..., None, :3, 3]


def mssd(T_est: np.ndarray, T_gt: np.ndarray, points: np.ndarray, syms: np.ndarray) -> float:
    """Maximum symmetry-aware surface distance [m].

    Args:
        T_est: (4, 4) estimated model -> camera [m].
        T_gt: (4, 4) true model -> camera [m].
        points: (N, 3) model points [m].
        syms: (S, 4, 4) symmetry transforms (:func:`symmetry_transforms`).
    """
    pe = _transform(T_est, points)
    return min(
        float(np.linalg.norm(_transform(T_gt @ block, points) - pe, axis=-1).max(axis=1).min())
        for block in _blocks(syms)
    )


def _blocks(syms: np.ndarray) -> list[np.ndarray]:
    """``syms`` in blocks of :data:`SYMMETRY_BLOCK`, so (S, N, 3) is never held at once."""
    return [syms[i : i + SYMMETRY_BLOCK] for i in range(0, len(syms), SYMMETRY_BLOCK)]


def _project(K: np.ndarray, p: np.ndarray) -> np.ndarray:
    z = np.where(np.abs(p[..., 2]) > 1e-9, p[..., 2], 1e-9)
    return np.stack([K[0, 0] * p[..., 0] / z + K[0, 2], K[1, 1] * p[..., 1] / z + K[1, 2]], axis=-1)


def mspd(
    T_est: np.ndarray, T_gt: np.ndarray, points: np.ndarray, syms: np.ndarray, K: np.ndarray
) -> float:
    """Maximum symmetry-aware projection distance [px] with intrinsics K (3, 3)."""
    pe = _project(K, _transform(T_est, points))
    return min(
        float(
            np.linalg.norm(_project(K, _transform(T_gt @ block, points)) - pe, axis=-1)
            .max(axis=1)
            .min()
        )
        for block in _blocks(syms)
    )


def mssd_reference(
    T_est: np.ndarray, T_gt: np.ndarray, points: np.ndarray, syms: np.ndarray
) -> float:
    """MSSD one symmetry and one point at a time."""
    best = np.inf
    for S in syms:
        T = T_gt @ S
        worst = 0.0
        for x in points:
            e = T_est[:3, :3] @ x + T_est[:3, 3]
            g = T[:3, :3] @ x + T[:3, 3]
            worst = max(worst, float(np.linalg.norm(e - g)))
        best = min(best, worst)
    return best


@dataclass(frozen=True)
class Candidate:
    """An estimate's errors against every ground truth of its object in its image.

    Attributes:
        key: (scene_id, im_id, obj_id).
        score: the estimate's score.
        mssd: (G,) MSSD to each ground-truth instance [m].
        mspd: (G,) MSPD to each [px].
    """

    key: tuple[int, int, int]
    score: float
    mssd: np.ndarray
    mspd: np.ndarray


def _matched(cands: list[Candidate], n_gt: int, err: str, th: float) -> int:
    """Greedy BOP matching of one (scene, image, object): instances matched below ``th``."""
    taken = np.zeros(n_gt, dtype=bool)
    for c in sorted(cands, key=lambda c: -c.score)[:n_gt]:
        e = np.where(taken, np.inf, getattr(c, err))
        k = int(np.argmin(e))
        if e[k] < th:
            taken[k] = True
    return int(taken.sum())


def recall(
    cands: list[Candidate],
    n_gt: dict[tuple[int, int, int], int],
    diameters: dict[int, float],
    width: int,
) -> dict[str, float]:
    """AR_MSSD, AR_MSPD and their mean (``AR``) over the given ground truth.

    Args:
        cands: the estimates' errors.
        n_gt: (scene_id, im_id, obj_id) -> number of ground-truth instances.
        diameters: obj_id -> diameter [m].
        width: image width [px] (MSPD thresholds scale with ``width / 640``).
    """
    total = sum(n_gt.values())
    if total == 0:
        return {"AR_MSSD": 0.0, "AR_MSPD": 0.0, "AR": 0.0}
    groups: dict[tuple[int, int, int], list[Candidate]] = {}
    for c in cands:
        if c.key in n_gt:
            groups.setdefault(c.key, []).append(c)
    out = {}
    for name, err, ths in (
        ("AR_MSSD", "mssd", MSSD_THRESHOLDS),
        ("AR_MSPD", "mspd", MSPD_THRESHOLDS),
    ):
        rates = []
        for th in ths:
            hit = sum(
                _matched(
                    g, n_gt[k], err, th * diameters[k[2]] if err == "mssd" else th * width / 640
                )
                for k, g in groups.items()
            )
            rates.append(hit / total)
        out[name] = float(np.mean(rates))
    out["AR"] = (out["AR_MSSD"] + out["AR_MSPD"]) / 2
    return out
