"""kbtool.viewer.primitives: visibility by time and frame, track sampling, look-up."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kbtool.viewer.primitives import Label, Mesh, ViewerScene


def test_visible_in_half_open_interval_and_own_frame():
    p = Label("/a", "a", interval=(1.0, 2.0), frame=3)
    assert p.visible_at(1.0, 3) and p.visible_at(1.99, 3)
    assert not p.visible_at(2.0, 3) and not p.visible_at(0.5, 3)
    assert not p.visible_at(1.5, 2)
    assert p.visible_at(1.5, None)  # no frame selected: every frame's primitives
    assert Label("/b", "b", interval=(1.0, math.inf)).visible_at(1e9, None)


def test_pose_at_takes_the_sample_at_or_before_t():
    track = np.tile(np.eye(4), (3, 1, 1))
    track[:, 0, 3] = [0.0, 1.0, 2.0]
    scene = ViewerScene(times=np.array([0.0, 0.5, 1.0]))
    m = Mesh("/m", track=track)
    scene.add(m)
    assert [scene.pose_at(m, t)[0, 3] for t in (-1.0, 0.0, 0.49, 0.5, 0.99, 7.0)] == [
        0.0,
        0.0,
        0.0,
        1.0,
        1.0,
        2.0,
    ]
    np.testing.assert_array_equal(scene.pose_at(Mesh("/still"), 0.7), np.eye(4))


def test_find_and_names():
    scene = ViewerScene()
    scene.add(Label("/x", "x"), Label("/y", "y"))
    assert scene.names() == ["/x", "/y"]
    assert scene.find("/y").text == "y"  # type: ignore[attr-defined]
    with pytest.raises(KeyError):
        scene.find("/z")


def test_primitives_are_frozen():
    with pytest.raises(AttributeError):
        Label("/x", "x").text = "y"  # type: ignore[misc]
