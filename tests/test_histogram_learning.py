"""kbtool.vision.histogram_learning on a real photo: scikit-image's coffee cup."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.errors import InputFileError
from kbtool.knowledge.schema.visual import HistogramLayout
from kbtool.vision.histogram_learning import (
    Sample,
    back_projection,
    learn,
    polygon_mask,
    rectangle_mask,
)

skimage_data = pytest.importorskip("skimage.data")

# The cup (rim, coffee and red body), outlined with twelve vertices [px].
CUP = [
    (172, 110),
    (185, 55),
    (240, 25),
    (330, 22),
    (395, 50),
    (410, 110),
    (400, 200),
    (365, 240),
    (300, 262),
    (240, 258),
    (200, 235),
    (182, 180),
]


@pytest.fixture(scope="module")
def coffee():
    rgb = skimage_data.coffee()
    return np.ascontiguousarray(rgb[..., ::-1])


def test_back_projection_separates_the_cup(coffee):
    layout = HistogramLayout()
    mask = polygon_mask(coffee.shape[:2], CUP)
    learned = learn([Sample(coffee, mask, "coffee")], layout)
    bp = back_projection(coffee, learned.object_probability(), layout)
    ratio = bp[mask].mean() / bp[~mask].mean()
    assert ratio >= 3.0, ratio
    assert abs(learned.values.sum() - 1) < 1e-12 and len(learned.values) == layout.size()


def test_achromatic_pixels_have_their_own_bins():
    layout = HistogramLayout()
    img = np.zeros((10, 30, 3), np.uint8)
    img[:, :10] = (250, 250, 250)  # white
    img[:, 10:20] = (10, 10, 10)  # black
    img[:, 20:] = (30, 30, 200)  # saturated red (BGR)
    learned = learn([Sample(img, np.ones((10, 30), bool), "synthetic")], layout)
    n = layout.bins.h * layout.bins.s * layout.bins.v
    assert learned.values[n] == pytest.approx(1 / 3) and learned.values[n + 1] == pytest.approx(
        1 / 3
    )
    assert learned.values[:n].max() == pytest.approx(1 / 3)


def test_bad_regions(coffee):
    layout = HistogramLayout()
    with pytest.raises(InputFileError, match="mask is 10x10"):
        learn([Sample(coffee, np.ones((10, 10), bool), "x")], layout)
    with pytest.raises(InputFileError, match="empty"):
        learn([Sample(coffee, np.zeros(coffee.shape[:2], bool), "x")], layout)
    with pytest.raises(InputFileError, match="not inside"):
        rectangle_mask(coffee.shape[:2], (590, 10, 30, 30))
