"""kbtool.io.confine: no symbolic link leaves the root."""

from __future__ import annotations

import pytest

from kbtool.errors import InputFileError, PathEscapeError
from kbtool.io.confine import confine, read_confined


def test_inside_is_read_and_links_inside_are_fine(tmp_path):
    root = tmp_path / "root"
    (root / "sub").mkdir(parents=True)
    (root / "sub" / "a.yaml").write_text("a: 1\n")
    (root / "link.yaml").symlink_to(root / "sub" / "a.yaml")
    assert read_confined(root / "link.yaml", root, 100) == b"a: 1\n"
    assert confine(root / "sub" / ".." / "link.yaml", root) == (root / "sub" / "a.yaml").resolve()


def test_a_link_out_of_the_root_is_refused_without_reading_it(tmp_path):
    root = tmp_path / "root"
    root.mkdir()
    outside = tmp_path / "secret.yaml"
    outside.write_text("password: hunter2\n")
    (root / "evil.yaml").symlink_to(outside)
    (root / "passwd.yaml").symlink_to("/etc/passwd")
    for name in ("evil.yaml", "passwd.yaml"):
        with pytest.raises(PathEscapeError) as e:
            read_confined(root / name, root, 1000)
        assert e.value.code == "path-escape"
        assert "hunter2" not in str(e.value) and "root:" not in str(e.value)


def test_loops_are_diagnosed(tmp_path):
    (tmp_path / "a").symlink_to(tmp_path / "b")
    (tmp_path / "b").symlink_to(tmp_path / "a")
    with pytest.raises(InputFileError) as e:
        confine(tmp_path / "a", tmp_path)
    assert e.value.code == "symlink"


def test_error_names_the_path_as_given(tmp_path):
    (tmp_path / "d").mkdir()
    with pytest.raises(InputFileError) as e:
        read_confined(tmp_path / "d", tmp_path, 10)
    assert e.value.path == tmp_path / "d" and str(tmp_path / "d") in str(e.value)
