"""Learning colour knowledge from sample images: histograms, separability and back-projection.

The object's pixels come from masks, rectangles or the object model projected
at a known pose; several images accumulate into one normalised histogram laid
out as the knowledge's colour cue says (chromatic bins, then white and black).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kbtool.errors import InputFileError, UsageError
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.render_scene import build_scene
from kbtool.knowledge.schema.visual import HistogramLayout
from kbtool.scene.raycast import depth_map
from kbtool.sensors.image_sets import Frame, ImageSet
from kbtool.sensors.images import read_color, read_mask
from kbtool.vision.color_cue import bhattacharyya, bin_image


@dataclass
class Sample:
    """One sample image and the object's pixels in it.

    Attributes:
        bgr: (H, W, 3) uint8 image.
        mask: (H, W) bool object pixels.
        name: where it came from (file name), for messages and provenance.
        misfit: share of the mask's pixels with a measured depth that does not
            fit the object's model there (unknown clutter in front of it, or a
            wrong pose); 0 without a depth image.
    """

    bgr: np.ndarray
    mask: np.ndarray
    name: str = ""
    misfit: float = 0.0


@dataclass
class LearnedHistogram:
    """The result of learning.

    Attributes:
        values: (B,) normalised histogram of the object's pixels.
        background: (B,) normalised histogram of the other pixels.
        separability: Bhattacharyya distance between the two.
        pixels: object pixels per sample.
        object_counts: (B,) object pixel counts per bin.
        background_counts: (B,) other pixel counts per bin.
    """

    values: np.ndarray
    background: np.ndarray
    separability: float
    pixels: list[int]
    object_counts: np.ndarray | None = None
    background_counts: np.ndarray | None = None

    def object_probability(self) -> np.ndarray:
        """Per bin, the share of its pixels that were the object's: (B,) in [0, 1].

        This is Swain and Ballard's ratio histogram, the back-projection that
        shows where the object's colours stand out from their surroundings.
        """
        assert self.object_counts is not None and self.background_counts is not None
        total = self.object_counts + self.background_counts
        return np.where(total > 0, self.object_counts / np.maximum(total, 1), 0.0)


def _hsv(bgr: np.ndarray) -> np.ndarray:
    import cv2

    return cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV)


def learn(samples: list[Sample], layout: HistogramLayout) -> LearnedHistogram:
    """Accumulate the object's pixels of every sample into one histogram.

    Raises:
        InputFileError: a mask differs in size from its image, or is empty.
    """
    n = layout.size()
    obj = np.zeros(n)
    bg = np.zeros(n)
    pixels = []
    for s in samples:
        if s.mask.shape != s.bgr.shape[:2]:
            raise InputFileError(
                f"mask is {s.mask.shape[1]}x{s.mask.shape[0]} but the image is "
                f"{s.bgr.shape[1]}x{s.bgr.shape[0]}",
                path=s.name or None,
                hint="give one mask per image, of the same size",
            )
        count = int(s.mask.sum())
        if count == 0:
            raise InputFileError(
                "the object's region is empty",
                path=s.name or None,
                hint="check the mask, rectangle or pose",
            )
        bins = bin_image(_hsv(s.bgr), layout)
        obj += np.bincount(bins[s.mask], minlength=n)
        bg += np.bincount(bins[~s.mask], minlength=n)
        pixels.append(count)
    values = obj / obj.sum()
    background = bg / bg.sum() if bg.sum() > 0 else bg
    sep = float(bhattacharyya(values[None], background[None])[0]) if bg.sum() > 0 else 1.0
    return LearnedHistogram(values, background, sep, pixels, obj, bg)


def back_projection(bgr: np.ndarray, values: np.ndarray, layout: HistogramLayout) -> np.ndarray:
    """Per-pixel similarity to a histogram: (H, W) float64 in [0, 1].

    Args:
        bgr: the image.
        values: (B,) per-bin similarity: a histogram (scaled to its peak), or
            :meth:`LearnedHistogram.object_probability` for the ratio back-projection.
        layout: its layout.
    """
    bins = bin_image(_hsv(bgr), layout)
    sim = values / max(float(values.max()), 1e-12)
    return sim[bins]


def polygon_mask(shape: tuple[int, int], vertices: np.ndarray) -> np.ndarray:
    """A filled polygon as a (H, W) bool mask."""
    import cv2

    m = np.zeros(shape, dtype=np.uint8)
    cv2.fillPoly(m, [np.asarray(vertices, dtype=np.int32).reshape(-1, 1, 2)], 1)
    return m.astype(bool)


def rectangle_mask(shape: tuple[int, int], roi: tuple[int, int, int, int]) -> np.ndarray:
    """A rectangle ``(x, y, w, h)`` as a (H, W) bool mask.

    Raises:
        InputFileError: the rectangle is empty or lies outside the image.
    """
    x, y, w, h = roi
    H, W = shape
    if w <= 0 or h <= 0 or x < 0 or y < 0 or x + w > W or y + h > H:
        raise InputFileError(
            f"region {x},{y},{w},{h} is not inside the {W}x{H} image",
            hint="give --roi x,y,w,h within the image",
        )
    m = np.zeros(shape, dtype=bool)
    m[y : y + h, x : x + w] = True
    return m


def samples_from_masks(images: list[Path], masks: list[Path], max_pixels: int) -> list[Sample]:
    """Samples from image files and mask files, one mask per image.

    Raises:
        UsageError: the counts differ.
        ImageReadError: an image or mask cannot be read.
    """
    if len(masks) != len(images):
        raise UsageError(
            f"{len(images)} images but {len(masks)} masks",
            hint="give one --mask per image, in the same order",
        )
    return [
        Sample(read_color(i, max_pixels), read_mask(m, max_pixels), str(i))
        for i, m in zip(images, masks, strict=True)
    ]


def samples_from_roi(
    images: list[Path], roi: tuple[int, int, int, int], max_pixels: int
) -> list[Sample]:
    """Samples from image files and one rectangle ``(x, y, w, h)`` for all of them."""
    out = []
    for i in images:
        bgr = read_color(i, max_pixels)
        try:
            mask = rectangle_mask(bgr.shape[:2], roi)
        except InputFileError as e:
            raise InputFileError(e.problem, path=i, hint=e.hint) from None
        out.append(Sample(bgr, mask, str(i)))
    return out


#: Depth disagreement under which a pixel fits the model: max(this [m], share of the depth).
MISFIT_TOLERANCE = (0.02, 0.03)


def depth_misfit(mask: np.ndarray, d_model: np.ndarray, depth: np.ndarray | None) -> float:
    """Share of the mask's pixels whose measured depth does not fit the model's.

    A pixel fits when its measured depth is within ``max(2 cm, 3 %)`` of the
    model's rendered depth; pixels without a measurement (0, NaN) are left out.

    Args:
        mask: (H, W) bool the object's pixels.
        d_model: (H, W) the model's depth [m] (0: not on the model).
        depth: (H, W) measured depth [m] (0: none), or None.

    Returns:
        The share in [0, 1] (0 without depth or without measured pixels).
    """
    if depth is None or depth.shape != mask.shape:
        return 0.0
    measured = mask & np.isfinite(depth) & (depth > 0)
    n = int(measured.sum())
    if n == 0:
        return 0.0
    tol = np.maximum(MISFIT_TOLERANCE[0], MISFIT_TOLERANCE[1] * d_model[measured])
    return float(np.mean(np.abs(depth[measured] - d_model[measured]) > tol))


def samples_from_set(image_set: ImageSet, kb: KnowledgeBase, instance: str) -> list[Sample]:
    """Samples from an image set, the object's pixels found by projecting its model.

    The pose is the set's ground truth for the instance (or its object id).
    Only a set with no ``scene_gt.json`` at all falls back to the instance's
    current world pose seen from the frame's camera pose; a set whose ground
    truth lacks the object is refused, never learned from the nominal pose.
    Occlusion by the other objects of the knowledge is taken into account.

    Raises:
        UsageError: the set's ground truth has no pose of the object
            (``not-in-ground-truth``), or no frame gives both an image and a
            pose of the object.
    """
    entry = kb.instance(instance)
    bop_id = entry.knowledge.bop_id
    if image_set.gt is not None and not any(
        g.instance == instance or (g.instance is None and g.obj_id == bop_id)
        for poses in image_set.gt.values()
        for g in poses
    ):
        raise UsageError(
            f"the ground truth of '{image_set.root}' has no pose of '{instance}' "
            f"(instance name or obj_id {bop_id})",
            path=image_set.root / "scene_gt.json",
            code="not-in-ground-truth",
            hint="learn from a set that shows the object, or from --mask / --roi",
        )
    out = []
    for frame in image_set:
        if not isinstance(frame, Frame):
            continue
        T_wc = frame.T_world_cam
        pose = None
        for g in frame.gt:
            if g.instance == instance or (g.instance is None and g.obj_id == bop_id):
                pose = g.T_m2c
        if pose is not None and T_wc is None:
            T_wc = np.eye(4)
        if pose is None and T_wc is not None and image_set.gt is None:
            pose = np.linalg.inv(T_wc) @ entry.T_world_object
        if pose is None or T_wc is None:
            continue
        T_world_obj = T_wc @ pose
        d_obj = depth_map(build_scene(kb, {instance: T_world_obj}, floor=False), frame.camera, T_wc)
        mask = d_obj > 0
        others = {n: e.T_world_object for n, e in kb.instances.items() if n != instance}
        if others:
            d_all = depth_map(build_scene(kb, others), frame.camera, T_wc)
            mask &= ~((d_all > 0) & (d_all < d_obj - 1e-3))
        if mask.any():
            misfit = depth_misfit(mask, d_obj, frame.depth)
            out.append(Sample(frame.bgr, mask, str(frame.path), misfit))
    if not out:
        raise UsageError(
            f"no frame of '{image_set.root}' shows '{instance}' at a known pose",
            path=image_set.root,
            code="no-known-pose",
            hint="the set needs scene_gt.json or per-frame camera poses",
        )
    return out
