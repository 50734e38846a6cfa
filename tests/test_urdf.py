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
    assert len(movable) == 32
    assert info.root_link == "base_link"
    assert {"l_sole", "r_sole", "left_camera_optical_frame"} <= info.frames()


@pytest.mark.parametrize("doctype", [
    '<!DOCTYPE robot [<!ENTITY x SYSTEM "file:///etc/passwd">]>',
    '<!DOCTYPE robot [<!ENTITY x "hello">]>',
    '<!DOCTYPE robot SYSTEM "http://example.invalid/robot.dtd">',
])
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
