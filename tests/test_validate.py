"""kbtool.knowledge.validate: every check, every input rule, the bundled kitchen mutated."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from kbtool.errors import UsageError
from kbtool.io.limits import Limits
from kbtool.knowledge.diagnostics import Severity
from kbtool.knowledge.validate import validate

from .conftest import DATA, KITCHEN, ROBOTS

BROKEN = DATA / "broken"

# fixture folder, file (relative to it), line, column, code, text in the message
EXPECTED = [
    # -- section 4: checks -------------------------------------------------------------
    ("unknown_key", "cup.yaml", 8, 3, "unknown-key", "did you mean 'color'"),
    ("missing_key", "cup.yaml", 1, 1, "missing-key", "missing required key 'shape'"),
    ("unknown_kind", "thing.yaml", 1, 7, "unknown-type", "unknown kind 'objekt'"),
    (
        "duplicate_key",
        "cup.yaml",
        5,
        1,
        "duplicate-key",
        "duplicate key 'mobility' (first at line 3)",
    ),
    ("missing_object_file", "environment.yaml", 5, 13, "missing-file", "objects/mug.yaml"),
    (
        "missing_mesh",
        "bottle.yaml",
        6,
        9,
        "missing-file",
        "mesh 'meshes/bottle.stl' does not exist",
    ),
    ("missing_urdf", "lever.yaml", 4, 27, "missing-file", "URDF 'lever.urdf' does not exist"),
    ("urdf_unknown_link", "lever.urdf", 6, 26, "urdf", "unknown link 'leverr'"),
    ("handle_unknown_link", "lever.yaml", 10, 11, "unknown-link", "did you mean 'lever'"),
    ("handle_unknown_link", "lever.yaml", 7, 32, "unknown-joint", "unknown joint 'lever_jiont'"),
    ("handle_link_primitive", "cup.yaml", 7, 11, "unknown-link", "unknown link 'rim'"),
    ("unknown_parent", "environment.yaml", 8, 24, "unknown-instance", "did you mean 'counter'"),
    ("duplicate_names", "cup.yaml", 7, 11, "duplicate-name", "duplicate handle name 'body'"),
    ("parent_cycle", "environment.yaml", 6, 24, "parent-cycle", "a -> b -> a"),
    ("mesh_corrupt", "bottle.yaml", 6, 9, "mesh-load", "mesh cannot be loaded"),
    ("mesh_empty", "bottle.yaml", 5, 3, "mesh-empty", "no triangles"),
    ("mesh_open", "bottle.yaml", 5, 3, "not-watertight", "not watertight"),
    ("bad_quaternion", "cup.yaml", 8, 37, "invalid-rotation", "quaternion norm is 0.7071"),
    ("rpy_and_quat", "cup.yaml", 8, 7, "invalid-rotation", "both rpy and quat are given"),
    ("nonpositive_dimension", "box.yaml", 6, 15, "non-positive", "greater than 0"),
    ("histogram_shape", "cup.yaml", 12, 17, "histogram-shape", "has 2 values, but bins 2x1x1"),
    ("histogram_norm", "cup.normal.yaml", 6, 9, "histogram-norm", "sums to 1.4"),
    ("edge_off_surface", "box.yaml", 10, 9, "edge-off-surface", "0.2000 m off the mesh surface"),
    ("handle_far", "cup.yaml", 7, 11, "handle-far", "outside the object's bounds"),
    ("spot_in_footprint", "environment.yaml", 4, 23, "spot-in-footprint", "inside the footprint"),
    ("robot_missing_frame", "robot.yaml", 7, 26, "unknown-frame", "unknown frame 'r_hand'"),
    ("robot_missing_frame", "robot.yaml", 10, 17, "unknown-joint", "unknown joint 'l_finger'"),
    # -- section 5: security of inputs ----------------------------------------------
    ("truncated", "cup.yaml", 5, 1, "yaml-syntax", "invalid YAML"),
    ("unsafe_yaml_tag", "cup.yaml", 2, 7, "unsafe-input", "python/object/apply:os.system"),
    ("urdf_entity", "lever.urdf", 2, 1, "unsafe-input", "refuses to resolve"),
    ("urdf_malformed", "lever.urdf", 5, 9, "urdf-syntax", "not well-formed XML"),
    ("absolute_path", "bottle.yaml", 6, 9, "path-escape", "absolute path '/etc/passwd'"),
    ("dotdot_escape", "objects/bottle.yaml", 6, 9, "path-escape", "outside the knowledge root"),
]

WARNINGS = {"handle-far", "not-watertight"}  # an open mesh: a warning (issue 10)


def test_fixture_table_covers_at_least_15_fixtures():
    assert len({row[0] for row in EXPECTED}) >= 15
    on_disk = {p.name for p in BROKEN.iterdir() if p.is_dir()}
    assert {row[0] for row in EXPECTED} | {"too_large"} == on_disk


@pytest.mark.parametrize(
    ("fixture", "file", "line", "column", "code", "text"),
    EXPECTED,
    ids=[f"{r[0]}-{r[4]}" for r in EXPECTED],
)
def test_broken_fixture_reports_expected_location(fixture, file, line, column, code, text):
    folder = BROKEN / fixture
    report = validate(folder)
    target = (folder / file).resolve()
    hits = [d for d in report.diagnostics if d.code == code and d.path.resolve() == target]
    assert hits, f"no {code} in {file}; got: " + "\n".join(d.format() for d in report.diagnostics)
    d = hits[0]
    assert (d.line, d.column) == (line, column), d.format()
    assert text in d.format(), d.format()
    expected_severity = Severity.warning if code in WARNINGS else Severity.error
    assert d.severity is expected_severity
    assert d.hint, "every diagnostic suggests a fix"
    if expected_severity is Severity.error:
        assert report.exit_code() == 1
    formatted = d.format()
    assert re.match(rf"^.*{re.escape(file)}:{line}:{column}: ", formatted)


def test_too_large_file_is_refused_with_lowered_cap():
    report = validate(BROKEN / "too_large", limits=Limits(max_yaml_bytes=64))
    (d,) = report.errors
    assert d.code == "too-large"
    assert "over the 64-byte cap" in d.problem
    assert d.path.name == "cup.yaml"
    # and with the default cap the same file is fine
    assert validate(BROKEN / "too_large").ok


def test_oversized_mesh_is_refused(kitchen_copy: Path):
    report = validate(kitchen_copy, limits=Limits(max_mesh_bytes=1000))
    codes = {(d.code, d.path.name) for d in report.errors}
    assert ("too-large", "tea_bottle.yaml") in codes
    assert ("too-large", "kettle.yaml") in codes


def test_allow_outside_lifts_the_root_rule(tmp_path: Path):
    mesh_dir = tmp_path / "shared_meshes"
    mesh_dir.mkdir()
    import trimesh

    trimesh.creation.box(extents=[0.1, 0.1, 0.1]).export(mesh_dir / "box.stl")
    kb = tmp_path / "kb"
    kb.mkdir()
    (kb / "box.yaml").write_text(
        "kind: object\nname: box\nmobility: fixed\n"
        "shape: {type: mesh, file: ../shared_meshes/box.stl}\n"
    )
    assert [d.code for d in validate(kb).errors] == ["path-escape"]
    assert validate(kb, allow_outside=True).ok


def test_bundled_knowledge_is_clean():
    for folder in (KITCHEN.parent, ROBOTS):
        report = validate(folder)
        # example-robot-data's Talos and G1 give a few links visual meshes only, and
        # iCub's hands no gripper (warned of)
        found = [d for d in report.diagnostics if d.code != "visual-only-link"]
        found = [d for d in found if not (d.code == "no-gripper" and d.path.name == "icub.yaml")]
        assert found == [], "\n".join(d.format() for d in found)
        assert report.errors == []


def test_missing_path_is_a_usage_error(tmp_path: Path):
    with pytest.raises(UsageError) as e:
        validate(tmp_path / "nope")
    assert e.value.exit_code == 2


def test_folder_without_yaml_is_a_usage_error(tmp_path: Path):
    with pytest.raises(UsageError, match="no YAML files"):
        validate(tmp_path)


def test_every_problem_is_reported_in_one_run(kitchen_copy: Path):
    cup = kitchen_copy / "objects" / "cup.yaml"
    cup.write_text(
        cup.read_text()
        .replace("radius: 0.04", "radius: -0.04")
        .replace("link: base\n    pose", "link: rim\n    pose")
    )
    bottle = kitchen_copy / "objects" / "tea_bottle.yaml"
    bottle.write_text(
        bottle.read_text().replace("mobility: movable", "mobility: movable\nweight: 1")
    )
    (kitchen_copy / "meshes" / "kettle.ply").unlink()
    codes = sorted(d.code for d in validate(kitchen_copy).errors)
    assert codes == ["missing-file", "non-positive", "unknown-key"]


# -- the kitchen mutated as in the acceptance list ---------------------------------


def _line_of(path: Path, needle: str) -> int:
    for i, line in enumerate(path.read_text().splitlines(), start=1):
        if needle in line:
            return i
    raise AssertionError(needle)


def _only_error(report, code):
    errs = [d for d in report.errors if d.code == code]
    assert errs, "\n".join(d.format() for d in report.diagnostics)
    assert report.exit_code() == 1
    return errs[0]


def test_mutation_duplicated_key(kitchen_copy: Path):
    cup = kitchen_copy / "objects" / "cup.yaml"
    cup.write_text(cup.read_text().replace("bop_id: 1\n", "bop_id: 1\nbop_id: 3\n"))
    d = _only_error(validate(kitchen_copy), "duplicate-key")
    assert d.path == cup.resolve() and d.line == _line_of(cup, "bop_id: 3")


def test_mutation_deleted_mesh(kitchen_copy: Path):
    (kitchen_copy / "meshes" / "kitchen_counter.stl").unlink()
    d = _only_error(validate(kitchen_copy), "missing-file")
    obj = kitchen_copy / "objects" / "kitchen_counter.yaml"
    assert d.path == obj.resolve() and d.line == _line_of(
        obj, "file: ../meshes/kitchen_counter.stl"
    )


def test_mutation_mesh_path_to_etc_passwd(kitchen_copy: Path):
    obj = kitchen_copy / "objects" / "tea_bottle.yaml"
    obj.write_text(obj.read_text().replace("../meshes/tea_bottle.obj", "../../../etc/passwd"))
    d = _only_error(validate(kitchen_copy), "path-escape")
    assert d.path == obj.resolve() and d.line == _line_of(obj, "etc/passwd")


def test_mutation_truncated_yaml(kitchen_copy: Path):
    obj = kitchen_copy / "objects" / "cup.yaml"
    text = obj.read_text()
    cut = text.index("conditions:")
    obj.write_text(text[: cut + len("conditions:\n      - {name: normal, file: ../hist")])
    d = _only_error(validate(kitchen_copy), "yaml-syntax")
    assert d.path == obj.resolve() and d.line > 1


def test_mutation_urdf_with_external_entity(kitchen_copy: Path):
    urdf = kitchen_copy / "urdf" / "water_outlet.urdf"
    text = urdf.read_text().replace(
        '<robot name="water_outlet">',
        '<!DOCTYPE robot [<!ENTITY x SYSTEM "file:///etc/passwd">]>\n<robot name="&x;">',
    )
    urdf.write_text(text)
    d = _only_error(validate(kitchen_copy), "unsafe-input")
    assert d.path == urdf.resolve() and d.line == _line_of(urdf, "<!DOCTYPE")


def test_validation_of_500_objects(tmp_path: Path):
    """A smoke version of benchmarks/validate_500.py (the benchmark reports the time)."""
    from benchmarks.validate_500 import make_knowledge

    folder = make_knowledge(tmp_path, 500)
    report = validate(folder)
    assert report.ok, report.errors[:3]
    assert len(report.files) == 501


def test_visual_none_is_an_occluder_only_object_without_a_no_cue_warning(kitchen_copy):
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.vision.recognition import RecognitionOptions, Recognizer

    kettle = kitchen_copy / "objects" / "kettle.yaml"
    text = kettle.read_text()
    start = text.index("visual:")
    end = text.index("\n\n", start)
    kettle.write_text(text[:start] + "visual: none" + text[end:])
    report = validate(kitchen_copy)
    assert not report.errors and "no-cue" not in {d.code for d in report.diagnostics}
    kb = load_knowledge(kitchen_copy)
    assert kb.instance("kettle").knowledge.visual.occluder_only
    # never searched for by default, but still a known object that occludes
    assert "kettle" not in Recognizer(kb, RecognitionOptions()).targets


# -- issue 12: hostile and broken knowledge folders ------------------------------------


def test_symlink_outside_root_is_not_followed(kitchen_copy, tmp_path):
    """Item 7: symlinks in the knowledge folder were followed outside the root, content echoed."""
    outside = tmp_path / "outside.yaml"
    outside.write_text("kind: object\nsecret_outside_key: 1\n")
    (kitchen_copy / "objects" / "passwd.yaml").symlink_to("/etc/passwd")
    (kitchen_copy / "objects" / "leak.yaml").symlink_to(outside)
    (kitchen_copy / "outdir").symlink_to(tmp_path, target_is_directory=True)
    report = validate(kitchen_copy)
    text = "\n".join(d.format() for d in report.diagnostics)
    assert "secret_outside_key" not in text and "root:" not in text
    escapes = {d.path.name for d in report.errors if d.code == "path-escape"}
    assert {"passwd.yaml", "leak.yaml"} <= escapes
    assert report.exit_code() == 1


@pytest.mark.parametrize(
    ("ref", "code", "text"),
    [
        ("loop.yaml", "symlink", "loops"),
        ("x" * 300 + ".yaml", "bad-path", "too long"),
        ("a\0b.yaml", "bad-path", "NUL byte"),
        ("pipe.yaml", "not-a-regular-file", "FIFO"),
        ("objects", "not-a-file", "folder"),
    ],
)
def test_bad_references_are_diagnostics(kitchen_copy, ref, code, text):
    """Items 9/16: symlink loops, 300-char names, NUL bytes exited 70; a FIFO 'did not exist'."""
    import os

    (kitchen_copy / "loop.yaml").symlink_to("loop.yaml")
    os.mkfifo(kitchen_copy / "pipe.yaml")
    env = kitchen_copy / "environment.yaml"
    quoted = ref.replace("\0", "\\0")
    env.write_text(env.read_text().replace("object: objects/kettle.yaml", f'object: "{quoted}"'))
    d = _only_error(validate(kitchen_copy), code)
    assert text in d.problem and d.path == env.resolve()
    assert d.line == _line_of(env, 'object: "')


def test_dev_zero_is_named_for_what_it_is(kitchen_copy):
    env = kitchen_copy / "environment.yaml"
    env.write_text(env.read_text().replace("object: objects/kettle.yaml", "object: /dev/zero"))
    d = _only_error(validate(kitchen_copy, allow_outside=True), "not-a-regular-file")
    assert "character device" in d.problem


def test_world_state_moving_a_fixed_instance_is_an_error(kitchen_copy):
    """Item 10: a world-state entry that moved a fixed instance was applied silently."""
    state = kitchen_copy / "state" / "world_state.yaml"
    state.parent.mkdir()
    state.write_text(
        "kind: world_state\nenvironment: kitchen\ninstances:\n"
        "  kitchen_counter:\n    pose: {xyz: [5, 5, 0]}\n"
        "  cup:\n    pose: {xyz: [0.9, 0.7, 0.9]}\n"
    )
    d = _only_error(validate(kitchen_copy), "world-state-fixed")
    assert "kitchen_counter" in d.problem and (d.line, d.column) == (4, 3)


def test_edge_cue_without_edges_fails_validate(kitchen_copy):
    """Item 10: an edge cue with no edges passed validate, but recognize refused it."""
    cup = kitchen_copy / "objects" / "cup.yaml"
    on = "edges: {enabled: true, feature_angle: 3.0}"  # nothing of the cylinder is that sharp
    cup.write_text(cup.read_text().replace("edges: {enabled: false}", on))
    d = _only_error(validate(kitchen_copy), "no-edges")
    assert d.key == "visual.edges" and d.line == _line_of(cup, on)
    cup.write_text(cup.read_text().replace(on, "edges: {enabled: true, segments: []}"))
    assert "segments is empty" in _only_error(validate(kitchen_copy), "no-edges").problem


def test_urdf_cycle_is_reported_at_the_urdf_line(kitchen_copy):
    """Item 16: a URDF joint cycle was 'Iteration limit exceeded' on the object file."""
    urdf = kitchen_copy / "urdf" / "water_outlet.urdf"
    text = urdf.read_text()
    ring = (
        '  <link name="r0"/>\n  <link name="r1"/>\n'
        '  <joint name="ring_a" type="fixed"><parent link="r0"/><child link="r1"/></joint>\n'
        '  <joint name="ring_b" type="fixed"><parent link="r1"/><child link="r0"/></joint>\n'
    )
    urdf.write_text(text.replace("</robot>", ring + "</robot>"))
    report = validate(kitchen_copy)
    (d,) = [d for d in report.errors if d.path == urdf.resolve()]
    assert "cycle: ring_a -> ring_b" in d.problem and d.line == _line_of(urdf, 'name="ring_a"')
    assert "Iteration limit" not in "\n".join(x.format() for x in report.diagnostics)


def test_urdf_mesh_without_triangles_is_refused(kitchen_copy):
    """Item 10: a URDF mesh file with no triangles gave a link silently without geometry."""
    urdf = kitchen_copy / "urdf" / "water_outlet.urdf"
    (kitchen_copy / "urdf" / "points.ply").write_text(
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
    )
    text = urdf.read_text()
    first = text.index("<geometry>", text.index("<collision>"))  # collision geometry is used
    end = text.index("</geometry>", first)
    urdf.write_text(text[:first] + '<geometry><mesh filename="points.ply"/>' + text[end:])
    d = _only_error(validate(kitchen_copy), "mesh-empty")
    assert "no triangles" in d.problem


@pytest.mark.parametrize("kind", ["[object]", "{a: 1}", "7", "null"])
def test_kind_that_is_not_a_name_is_a_diagnostic(tmp_path, kind):
    """Item 9: 'kind: [object]' exited 70 (an unhashable list looked up in the kinds)."""
    p = tmp_path / "o.yaml"
    p.write_text(f"kind: {kind}\nname: x\n")
    d = _only_error(validate(p), "unknown-type")
    assert (d.line, d.column) == (1, 7) and "unknown kind" in d.problem
