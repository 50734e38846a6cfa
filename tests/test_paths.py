"""kbtool.knowledge.paths: references stay inside the knowledge root."""

from __future__ import annotations

import os

import pytest

from kbtool.errors import InputFileError, PathEscapeError
from kbtool.knowledge.paths import find_root, resolve_reference


def test_relative_reference_inside_root(tmp_path):
    (tmp_path / "objects").mkdir()
    ref = tmp_path / "objects" / "cup.yaml"
    assert resolve_reference("../meshes/cup.stl", ref, tmp_path) == tmp_path / "meshes" / "cup.stl"


@pytest.mark.parametrize(
    "bad",
    [
        "/etc/passwd",
        "../../etc/passwd",
        "../outside.stl",
        "C:\\Windows\\win.ini",
        "package://x/y.stl",
        "file:///etc/passwd",
    ],
)
def test_escapes_are_refused(tmp_path, bad):
    root = tmp_path / "kb"
    root.mkdir()
    with pytest.raises(PathEscapeError):
        resolve_reference(bad, root / "obj.yaml", root)


def test_symlink_out_of_the_root_is_refused(tmp_path):
    root = tmp_path / "kb"
    root.mkdir()
    (tmp_path / "secret.stl").write_text("x")
    os.symlink(tmp_path / "secret.stl", root / "link.stl")
    with pytest.raises(PathEscapeError):
        resolve_reference("link.stl", root / "obj.yaml", root)


def test_allow_outside(tmp_path):
    root = tmp_path / "kb"
    root.mkdir()
    assert (
        resolve_reference("../x.stl", root / "o.yaml", root, allow_outside=True)
        == tmp_path / "x.stl"
    )
    assert resolve_reference("/etc/passwd", root / "o.yaml", root, allow_outside=True).is_absolute()


def test_find_root(tmp_path):
    (tmp_path / "kb" / "objects").mkdir(parents=True)
    (tmp_path / "kb" / "environment.yaml").write_text("kind: environment\n")
    obj = tmp_path / "kb" / "objects" / "cup.yaml"
    obj.write_text("")
    assert find_root(obj) == (tmp_path / "kb").resolve()
    assert find_root(tmp_path / "kb" / "objects") == (tmp_path / "kb" / "objects").resolve()
    lone = tmp_path / "lone.yaml"
    lone.write_text("")
    assert find_root(lone) == tmp_path.resolve()


def test_symlink_loop_and_bad_names_are_errors(tmp_path):
    (tmp_path / "loop.yaml").symlink_to("loop.yaml")
    ref = tmp_path / "env.yaml"
    for name, code in (("loop.yaml", "symlink"), ("y" * 300, "bad-path"), ("a\0b", "bad-path")):
        with pytest.raises(InputFileError) as e:
            resolve_reference(name, ref, tmp_path)
        assert e.value.code == code
