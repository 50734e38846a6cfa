"""kbtool.reports.legend: legends in a corner, labels beside their objects and clear of them."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from kbtool.reports.legend import _overlap, draw_legend, place_labels


def test_a_label_goes_above_its_object_when_that_is_free():
    boxes = [(100, 100, 160, 200)]
    (label,) = place_labels(boxes, [(50, 14)], 640, 480)
    assert label[3] <= 100 and _overlap(label, boxes[0]) == 0


def test_labels_avoid_other_objects_and_each_other():
    # two objects side by side, a third right above the first: its label must go elsewhere
    boxes = [(100, 100, 160, 200), (165, 100, 225, 200), (100, 60, 160, 96)]
    labels = place_labels(boxes, [(60, 14)] * 3, 640, 480)
    for i, a in enumerate(labels):
        assert all(_overlap(a, b) == 0 for b in boxes), (i, a)
        assert all(_overlap(a, b) == 0 for b in labels[:i])


@settings(max_examples=200, deadline=None)
@given(
    st.lists(
        st.tuples(st.integers(0, 600), st.integers(0, 440), st.integers(1, 80), st.integers(1, 80)),
        min_size=1,
        max_size=6,
    )
)
def test_labels_stay_in_the_image(raw):
    boxes = [(x, y, x + w, y + h) for x, y, w, h in raw]
    for x0, y0, x1, y1 in place_labels(boxes, [(40, 12)] * len(boxes), 640, 480):
        assert 0 <= x0 < x1 <= 640 and 0 <= y0 < y1 <= 480


def test_the_legend_draws_its_swatches():
    img = np.full((240, 320, 3), 200, np.uint8)
    draw_legend(img, [((0, 0, 255), "cup: found"), ((255, 80, 0), "particles")])
    bottom_left = img[180:, :120]
    assert (bottom_left == [0, 0, 255]).all(axis=2).sum() > 50  # the red swatch
    assert (bottom_left == [255, 80, 0]).all(axis=2).sum() > 50
    assert (img[:100, 200:] == 200).all()  # the rest untouched
