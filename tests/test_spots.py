"""kbtool.knowledge.spots: the spots facing a target, nearest first."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.errors import LookupKbError
from kbtool.knowledge.spots import facing_spots, nearest_spot


def test_the_spots_facing_the_bottle_nearest_first(kitchen_kb):
    bottle = kitchen_kb.instance("tea_bottle").T_world_object[:3, 3]
    spots = facing_spots(kitchen_kb, bottle)
    assert spots[:2] == ["bar_counter/front", "bar_counter/back"]  # 30, then 37 cm off
    assert nearest_spot(kitchen_kb, bottle) == spots[0]
    distances = [np.hypot(*(bottle[:2] - kitchen_kb.spot(s)[:2])) for s in spots]
    assert distances == sorted(distances)
    # the sink's spots face +x: the bottle, 1.5 m to their left, is behind their 60 deg
    assert not any(s.startswith("kitchen_counter/") for s in spots)


def test_no_spot_faces_a_target_behind_them_all(kitchen_kb):
    with pytest.raises(LookupKbError, match="no spot faces the target") as e:
        facing_spots(kitchen_kb, np.array([-3.0, 0.0, 1.0]))
    assert "--spot" in e.value.hint


def test_a_stepped_in_spot_is_the_spot_moved_along_its_heading(kitchen_kb):
    from kbtool.knowledge.spot_names import split_stepped, stepped_in

    name = stepped_in("bar_counter/front", 0.08)
    assert split_stepped(name) == ("bar_counter/front", 0.08)
    x, y, yaw = kitchen_kb.spot("bar_counter/front")
    np.testing.assert_allclose(
        kitchen_kb.spot(name), (x + 0.08 * np.cos(yaw), y + 0.08 * np.sin(yaw), yaw), atol=1e-12
    )
    np.testing.assert_allclose(kitchen_kb.spot(stepped_in("bar_counter/front", 0.0)), (x, y, yaw))


@pytest.mark.parametrize("bad", ["bar_counter/front+near", "bar_counter/front+nan", "front+inf"])
def test_a_stepped_spot_needs_a_finite_distance(kitchen_kb, bad):
    from kbtool.errors import UsageError

    with pytest.raises(UsageError, match="spot"):
        kitchen_kb.spot(bad)
