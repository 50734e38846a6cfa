"""validate: a handle must lie on or inside the part its link's shape gives it."""

from __future__ import annotations

from kbtool.knowledge.validate import validate


def test_a_handle_above_its_object_is_reported(kitchen_copy):
    kettle = kitchen_copy / "objects" / "kettle.yaml"
    text = kettle.read_text()
    assert "pose: {xyz: [0.0, 0.0, 0.26]," in text
    assert not [d for d in validate(kitchen_copy).diagnostics if d.code == "handle-off-surface"]
    # 4.6 cm over the bar (the kettle's old knowledge grasped air 6 cm over its mesh)
    kettle.write_text(
        text.replace("pose: {xyz: [0.0, 0.0, 0.26],", "pose: {xyz: [0.0, 0.0, 0.32],")
    )
    found = [d for d in validate(kitchen_copy).diagnostics if d.code == "handle-off-surface"]
    assert len(found) == 1 and found[0].path.name == "kettle.yaml"
    assert "handle 'top' is 54 mm from its link's surface" in found[0].problem
    assert "grasps air" in found[0].problem and found[0].hint


def test_handles_inside_their_objects_are_fine(kitchen_copy):
    # the cup is open: its body handle lies on its axis, in the hollow its wall closes
    # round, and its rim handle in the middle of the opening
    assert "wall: 0.004" in (kitchen_copy / "objects" / "cup.yaml").read_text()
    assert not [d for d in validate(kitchen_copy).diagnostics if d.code.startswith("handle")]


def test_a_handle_above_an_open_cup_is_reported(kitchen_copy):
    cup = kitchen_copy / "objects" / "cup.yaml"
    text = cup.read_text()
    old = "pose: {xyz: [0.0, 0.0, 0.10], rpy: [0.0, 1.5707963267948966, 0.0]}"
    assert old in text
    cup.write_text(text.replace(old, old.replace("0.10]", "0.13]")))
    found = [d for d in validate(kitchen_copy).diagnostics if d.code == "handle-off-surface"]
    assert len(found) == 1 and "handle 'rim' is 30 mm from its link's surface" in found[0].problem
