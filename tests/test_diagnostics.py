"""kbtool.knowledge.diagnostics: formatting, ordering and exit codes of reports."""

from __future__ import annotations

from pathlib import Path

from kbtool.knowledge.diagnostics import Diagnostic, Report, Severity


def test_report():
    r = Report(root=Path("."))
    w = Diagnostic("handle-far", Severity.warning, Path("b.yaml"), 3, 1, "handles[0]", "far", "fix")
    e = Diagnostic(
        "missing-file", Severity.error, Path("a.yaml"), 9, 2, "shape.file", "gone", "fix"
    )
    r.add(w)
    r.add(e)
    r.add(e)
    assert r.sorted() == [e, w] and len(r.diagnostics) == 2
    assert r.exit_code() == 1 and not r.ok
    assert e.format() == "a.yaml:9:2: error: shape.file: gone; hint: fix [missing-file]"
    r2 = Report(root=Path("."), diagnostics=[w])
    assert r2.exit_code() == 0 and r2.exit_code(strict=True) == 1
    assert r2.to_dict()["warnings"] == 1
