"""kbtool.tasks.counted_frames: an input that reports each frame as it is iterated."""

from __future__ import annotations

from kbtool.sensors.image_sets import open_image_set
from kbtool.tasks.counted_frames import CountedFrames, counted

from .conftest import SAMPLE


def test_each_frame_is_reported_after_it_is_read_and_the_rest_is_the_sets():
    s = open_image_set(SAMPLE)
    calls = []
    wrapped = counted(s, lambda done, total: calls.append((done, total)))
    assert isinstance(wrapped, CountedFrames)
    assert len(wrapped) == len(s) and wrapped.root == s.root and wrapped.gt is s.gt
    ids = [f.im_id for f in wrapped]
    assert ids == s.im_ids
    assert calls == [(i, len(s)) for i in range(len(s) + 1)]


def test_without_a_callback_the_set_is_returned_as_it_is():
    s = open_image_set(SAMPLE)
    assert counted(s, None) is s
