"""kbtool.tasks.learn_histogram: learning from poses agrees with learning from exact masks."""

from __future__ import annotations

import pytest

from kbtool.errors import LookupKbError
from kbtool.sensors.image_sets import Frame, open_image_set
from kbtool.sensors.images import read_mask
from kbtool.tasks.learn_histogram import resolve_object
from kbtool.vision.color_cue import bhattacharyya
from kbtool.vision.histogram_learning import Sample, learn, samples_from_set

from .conftest import SAMPLE


@pytest.mark.parametrize("instance", ["cup", "tea_bottle"])
def test_pose_from_matches_exact_masks(kitchen_kb, instance):
    # the sample set has no distractors: everything that occludes is in the knowledge
    root = SAMPLE
    s = open_image_set(root)
    layout = kitchen_kb.instance(instance).knowledge.visual.color
    from_pose = learn(samples_from_set(s, kitchen_kb, instance), layout)
    exact = []
    for f in s:
        assert isinstance(f, Frame)
        for k, g in enumerate(f.gt):
            if g.instance == instance:
                exact.append(
                    Sample(
                        f.bgr, read_mask(root / "mask_visib" / f"{f.im_id:06d}_{k:06d}.png", 10**7)
                    )
                )
    from_masks = learn(exact, layout)
    d = float(bhattacharyya(from_pose.values[None], from_masks.values[None])[0])
    assert d < 0.1, d


def test_resolve_object(kitchen_kb):
    assert resolve_object(kitchen_kb, "cup") == "cup"
    with pytest.raises(LookupKbError, match="unknown object"):
        resolve_object(kitchen_kb, "plate")


def test_depth_misfit_counts_measured_pixels_off_the_model():
    import numpy as np

    from kbtool.vision.histogram_learning import depth_misfit

    mask = np.zeros((4, 4), bool)
    mask[:2] = True  # 8 pixels
    model = np.where(mask, 1.0, 0.0)
    depth = model.copy()
    assert depth_misfit(mask, model, depth) == 0.0
    assert depth_misfit(mask, model, None) == 0.0
    depth[0, :2] = 0.8  # clutter 20 cm in front
    depth[0, 2] = 1.02  # within 3 %: fits
    depth[1, :2] = 0.0  # no measurement: left out
    assert depth_misfit(mask, model, depth) == pytest.approx(2 / 6)
    depth[1, 2] = np.nan
    assert depth_misfit(mask, model, depth) == pytest.approx(2 / 5)
