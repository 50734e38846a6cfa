"""kbtool.knowledge.urdf: safe parsing with lines, and kinematics."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.errors import FileTooLargeError, InputFileError, UnsafeInputError
from kbtool.io.limits import Limits
from kbtool.knowledge.urdf import parse_urdf

from .conftest import KITCHEN, ROBOTS


def test_kitchen_outlet():
    info = parse_urdf(KITCHEN / "urdf" / "water_outlet.urdf")
    assert info.root_link == "outlet_base"
    assert {"lever", "spout_tip", "column"} <= set(info.links)
    assert info.joints["lever_joint"].type == "revolute"
    assert info.links["lever"] > info.links["outlet_base"]
    assert not info.problems
    T0 = info.link_transforms()["lever"]
    T1 = info.link_transforms({"lever_joint": 0.5})["lever"]
    np.testing.assert_allclose(T0[:3, 3], T1[:3, 3])
    assert not np.allclose(T0[:3, :3], T1[:3, :3])
    tip = info.link_transforms()["spout_tip"][:3, 3]
    np.testing.assert_allclose(tip, [-0.24, 0.0, 0.03 + 0.20 - 0.0125])


def test_humanoid_urdf_indexes_every_joint():
    info = parse_urdf(ROBOTS / "kbhumanoid" / "kbhumanoid.urdf")
    movable = [j for j in info.joints.values() if j.type != "fixed"]
    assert len(movable) == 34  # 30, and two grippers of a joint and its mimic
    assert info.root_link == "base_link"
    assert {"l_sole", "r_sole", "left_camera_optical_frame"} <= info.frames()


@pytest.mark.parametrize(
    "doctype",
    [
        '<!DOCTYPE robot [<!ENTITY x SYSTEM "file:///etc/passwd">]>',
        '<!DOCTYPE robot [<!ENTITY x "hello">]>',
        '<!DOCTYPE robot SYSTEM "http://example.invalid/robot.dtd">',
    ],
)
def test_entities_and_external_dtds_are_refused(tmp_path, doctype):
    p = tmp_path / "r.urdf"
    p.write_text(f'<?xml version="1.0"?>\n{doctype}\n<robot name="r"><link name="a"/></robot>\n')
    with pytest.raises(UnsafeInputError) as e:
        parse_urdf(p)
    assert e.value.line == 2


def test_malformed_xml_has_a_line(tmp_path):
    p = tmp_path / "r.urdf"
    p.write_text('<robot name="r">\n  <link name="a">\n</robot>\n')
    with pytest.raises(InputFileError) as e:
        parse_urdf(p)
    assert e.value.line == 3


def test_not_a_robot(tmp_path):
    p = tmp_path / "r.urdf"
    p.write_text("<sdf/>")
    with pytest.raises(InputFileError, match="not <robot>"):
        parse_urdf(p)


def test_size_cap(tmp_path):
    p = tmp_path / "r.urdf"
    p.write_text('<robot name="r"><link name="a"/></robot>')
    with pytest.raises(FileTooLargeError):
        parse_urdf(p, Limits(max_urdf_bytes=10))


def test_structural_problems_have_lines_and_columns(tmp_path):
    p = tmp_path / "r.urdf"
    p.write_text(
        '<robot name="r">\n'
        '  <link name="a"/>\n'
        '  <link name="a"/>\n'
        '  <joint name="j" type="fixed">\n'
        '    <parent link="a"/>\n'
        '    <child link="b"/>\n'
        "  </joint>\n"
        "</robot>\n"
    )
    info = parse_urdf(p)
    got = {(pr.line, pr.column, pr.problem) for pr in info.problems}
    assert (3, 3, "duplicate link name 'a'") in got
    assert (6, 5, "unknown link 'b'") in got


def _chain(n: int, extra: str = "") -> str:
    links = "".join(f'<link name="l{i}"/>\n' for i in range(n))
    joints = "".join(
        f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
        f'<origin xyz="0 0 0.1" rpy="0.1 0 0"/><axis xyz="0 0 1"/></joint>\n'
        for i in range(n - 1)
    )
    return f'<robot name="c">\n{links}{joints}{extra}</robot>\n'


def test_urdf_300_link_chain_is_linear(tmp_path):
    """Issue 12 item 2: 300 links took > 60 s (a cubic matrix-chain search in the scene graph)."""
    p = tmp_path / "chain.urdf"
    p.write_text(_chain(300))
    info = parse_urdf(p)
    assert not info.problems and info.root_link == "l0"
    T = info.link_transforms({f"j{i}": 0.01 for i in range(299)})
    assert len(T) == 300
    # every joint adds 0.1 m along its parent's z after a 0.1 rad roll: compare with a plain loop
    ref = np.eye(4)
    for _ in range(299):
        step = np.eye(4)
        step[:3, 3] = [0, 0, 0.1]
        c, s = np.cos(0.1), np.sin(0.1)
        step[:3, :3] = [[1, 0, 0], [0, c, -s], [0, s, c]]
        rz = np.eye(4)
        rz[:2, :2] = [[np.cos(0.01), -np.sin(0.01)], [np.sin(0.01), np.cos(0.01)]]
        ref = ref @ step @ rz
    np.testing.assert_allclose(T["l299"], ref, atol=1e-9)


def test_urdf_link_and_joint_counts_are_capped(tmp_path):
    p = tmp_path / "chain.urdf"
    p.write_text(_chain(20))
    with pytest.raises(InputFileError, match="over the cap of 10") as e:
        parse_urdf(p, Limits(max_urdf_links=10))
    assert e.value.code == "too-large" and e.value.line == 12
    with pytest.raises(InputFileError, match="19 joints"):
        parse_urdf(p, Limits(max_urdf_joints=5))


def test_urdf_joint_cycle_is_a_cycle_at_its_line(tmp_path):
    """Issue 12 item 16: a cycle was 'Iteration limit exceeded' on the object file."""
    p = tmp_path / "cyc.urdf"
    ring = (
        '<link name="r0"/>\n<link name="r1"/>\n'
        '<joint name="fwd" type="fixed"><parent link="r0"/><child link="r1"/></joint>\n'
        '<joint name="back" type="fixed"><parent link="r1"/><child link="r0"/></joint>\n'
    )
    text = _chain(3).replace("</robot>", ring + "</robot>")
    p.write_text(text)
    info = parse_urdf(p)
    (pr,) = info.problems
    assert pr.problem == "the joints form a cycle: fwd -> back"
    assert pr.line == next(i for i, ln in enumerate(text.splitlines(), 1) if 'name="fwd"' in ln)
    assert info.root_link == "l0"


def test_urdf_pure_cycle_has_no_root(tmp_path):
    p = tmp_path / "ring.urdf"
    p.write_text(
        '<robot name="r">\n<link name="a"/>\n<link name="b"/>\n'
        '<joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>\n'
        '<joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint>\n</robot>\n'
    )
    info = parse_urdf(p)
    (pr,) = info.problems
    assert pr.line == 4 and "cycle: ab -> ba" in pr.problem
    assert info.link_transforms() == {}


@pytest.mark.parametrize(
    "element",
    [
        '<origin xyz="nan 0 0"/>',
        '<origin xyz="0 0 0" rpy="0 inf 0"/>',
        '<limit lower="-1" upper="nan" effort="1" velocity="1"/>',
        '<axis xyz="0 0 0"/>',
        '<origin xyz="1 2"/>',
    ],
)
def test_urdf_nan_origins_and_limits_are_problems(tmp_path, element):
    """Issue 12 items 9/10: NaN/inf in URDF origins and limits were accepted or crashed."""
    p = tmp_path / "r.urdf"
    p.write_text(
        '<robot name="r">\n<link name="a"/>\n<link name="b"/>\n'
        '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>\n'
        f"  {element}\n</joint>\n</robot>\n"
    )
    info = parse_urdf(p)
    assert [pr.line for pr in info.problems] == [5]
    for T in info.link_transforms().values():
        assert np.isfinite(T).all()


def test_link_transforms_match_yourdfpy():
    """The linear walk against yourdfpy's scene graph (the slow reference)."""
    import yourdfpy

    rng = np.random.default_rng(0)
    for path in (KITCHEN / "urdf" / "water_outlet.urdf", ROBOTS / "kbhumanoid" / "kbhumanoid.urdf"):
        info = parse_urdf(path)
        ref = yourdfpy.URDF.load(str(path), load_meshes=False, build_collision_scene_graph=False)
        names = ref.actuated_joint_names
        q = rng.uniform(-0.5, 0.5, len(names))
        ref.update_cfg(q)
        got = info.link_transforms(dict(zip(names, q, strict=True)))
        for link in info.links:
            np.testing.assert_allclose(
                got[link], ref.get_transform(link, info.root_link), atol=1e-9
            )


def test_urdf_mesh_without_filename_is_a_problem(tmp_path):
    """Found by the 10,000-example fuzz run: ``<mesh />`` used to reach the loader as None."""
    p = tmp_path / "r.urdf"
    p.write_text(
        '<robot name="r"><link name="a"><visual><geometry><mesh /></geometry></visual></link>'
        "</robot>"
    )
    info = parse_urdf(p, Limits())
    assert [(q.key, q.problem) for q in info.problems] == [
        ("link a", "<mesh> has no filename attribute")
    ]
