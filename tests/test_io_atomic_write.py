"""kbtool.io.atomic_write: replace files atomically, optionally keeping a backup."""

from __future__ import annotations

from kbtool.io.atomic_write import write_text_atomic


def test_write_and_backup(tmp_path):
    p = tmp_path / "sub" / "f.txt"
    write_text_atomic(p, "one")
    write_text_atomic(p, "two", backup_suffix=".bak")
    assert p.read_text() == "two"
    assert (tmp_path / "sub" / "f.txt.bak").read_text() == "one"
    assert sorted(x.name for x in p.parent.iterdir()) == ["f.txt", "f.txt.bak"]
