"""kbtool.knowledge.checks.units: millimetres, degrees and duplicate bop_ids, named with a fix."""

from __future__ import annotations

import trimesh

from kbtool.knowledge.validate import validate


def _replace(path, old, new):
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))


def test_a_mesh_in_millimetres_is_named_first_with_its_scale(kitchen_copy):
    stl = kitchen_copy / "meshes" / "kitchen_counter.stl"
    mesh = trimesh.load(stl, force="mesh")
    mesh.apply_scale(1000.0)  # as a CAD tool exports it
    mesh.export(stl)
    report = validate(kitchen_copy)
    first = report.sorted()[0]
    assert first.code == "implausible-size"
    assert first.path.name == "kitchen_counter.yaml" and first.key.startswith("shape")
    assert "kitchen_counter.stl" in first.problem and "at scale 1.0" in first.problem
    assert "scale: 0.001" in first.hint
    # the spot errors the wrong size causes point at it too
    spots = [d for d in report.diagnostics if d.code == "spot-in-footprint"]
    assert spots and all("scale" in d.hint for d in spots)
    # the fix the hint gives makes the knowledge valid again
    _replace(kitchen_copy / "objects" / "kitchen_counter.yaml", "stl\n", "stl\n  scale: 0.001\n")
    assert validate(kitchen_copy).exit_code() == 0


def test_a_tiny_mesh_is_a_warning_at_its_scale(kitchen_copy):
    _replace(kitchen_copy / "objects" / "kitchen_counter.yaml", "stl\n", "stl\n  scale: 0.001\n")
    diags = [d for d in validate(kitchen_copy).diagnostics if d.code == "implausible-size"]
    assert len(diags) == 1 and diags[0].key == "shape.scale" and "mm across" in diags[0].problem


def test_a_pose_in_millimetres_and_an_angle_in_degrees_are_warnings(kitchen_copy):
    env = kitchen_copy / "environment.yaml"
    _replace(
        env, "pose: {xyz: [0.90, 0.72, 0.90]}", "pose: {xyz: [900, 720, 900], rpy: [0, 0, 90]}"
    )
    report = validate(kitchen_copy)
    far = [d for d in report.diagnostics if d.code == "implausible-distance"]
    assert len(far) == 1 and far[0].path.name == "environment.yaml"
    assert far[0].key.endswith("pose.xyz") and "metres" in far[0].hint
    assert far[0].severity.value == "warning"
    deg = [d for d in report.diagnostics if d.code == "angle-not-radians"]
    assert len(deg) == 1 and deg[0].key.endswith("pose.rpy") and "1.5708 rad" in deg[0].hint
    assert report.sorted()[0].code in ("implausible-distance", "angle-not-radians")


def test_a_yaw_in_degrees_is_a_warning(kitchen_copy):
    _replace(
        kitchen_copy / "objects" / "kitchen_counter.yaml",
        "yaw: 0.0, description: Facing the sink",
        "yaw: 180, description: Facing the sink",
    )
    deg = [d for d in validate(kitchen_copy).diagnostics if d.code == "angle-not-radians"]
    assert len(deg) == 1 and deg[0].key == "spots[0].yaw" and "3.1416 rad" in deg[0].hint


def test_a_duplicate_bop_id_is_an_error_naming_both_files(kitchen_copy):
    _replace(kitchen_copy / "objects" / "cup.yaml", "bop_id: 1", "bop_id: 2")
    report = validate(kitchen_copy)
    dup = [d for d in report.errors if d.code == "duplicate-bop-id"]
    assert len(dup) == 1 and dup[0].key == "bop_id"
    names = {dup[0].path.name} | {n for n in ("cup.yaml", "tea_bottle.yaml") if n in dup[0].problem}
    assert names == {"cup.yaml", "tea_bottle.yaml"}
    assert report.exit_code() != 0


def test_the_bundled_knowledge_has_no_unit_warnings(kitchen_kb):
    from .conftest import KITCHEN

    codes = {d.code for d in validate(KITCHEN).diagnostics}
    assert not codes & {"implausible-size", "implausible-distance", "angle-not-radians"}
