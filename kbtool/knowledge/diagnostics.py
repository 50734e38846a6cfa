"""Diagnostics: one problem found in the knowledge, located in a file, and a report of many."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any

#: Diagnostic codes that explain others (a wrong unit breaks every check after it):
#: :meth:`Report.sorted` puts them first.
CAUSE_CODES = ("implausible-size", "implausible-distance", "angle-not-radians")


class Severity(StrEnum):
    """How bad a diagnostic is: errors make ``validate`` exit 1, warnings do not."""

    error = "error"
    warning = "warning"


@dataclass(frozen=True)
class Diagnostic:
    """One problem, with its place and a hint.

    Attributes:
        code: stable identifier of the check, e.g. ``missing-file``.
        severity: error or warning.
        path: the file the problem is in.
        line: 1-based line, 0 when unknown.
        column: 1-based column, 0 when unknown.
        key: dotted field name (``handles[0].link``), empty for whole-file problems.
        problem: what is wrong.
        hint: how to fix it.
    """

    code: str
    severity: Severity
    path: Path
    line: int
    column: int
    key: str
    problem: str
    hint: str = ""

    def format(self, relative_to: Path | None = None) -> str:
        """``file:line:column: severity: key: problem; hint: ... [code]``.

        A whole-file problem (line 0) is shown as ``file: severity: ...``.
        """
        path = self.path
        if relative_to is not None:
            try:
                path = self.path.resolve().relative_to(relative_to.resolve())
            except ValueError:
                pass
        where = f"{path}:{self.line}:{self.column}" if self.line else f"{path}"
        text = f"{where}: {self.severity.value}: "
        if self.key:
            text += f"{self.key}: "
        text += self.problem
        if self.hint:
            text += f"; hint: {self.hint}"
        return text + f" [{self.code}]"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready view."""
        return {
            "code": self.code,
            "severity": self.severity.value,
            "path": str(self.path),
            "line": self.line,
            "column": self.column,
            "key": self.key,
            "problem": self.problem,
            "hint": self.hint,
        }


@dataclass
class Report:
    """Every diagnostic of one validation run, in the order found.

    Attributes:
        root: the knowledge root the run checked.
        diagnostics: the problems found.
        files: the files read.
    """

    root: Path
    diagnostics: list[Diagnostic] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)

    def add(self, diag: Diagnostic) -> None:
        """Record a diagnostic once (the same problem reached twice is kept once)."""
        if diag not in self.diagnostics:
            self.diagnostics.append(diag)

    @property
    def errors(self) -> list[Diagnostic]:
        """The error diagnostics."""
        return [d for d in self.diagnostics if d.severity is Severity.error]

    @property
    def warnings(self) -> list[Diagnostic]:
        """The warning diagnostics."""
        return [d for d in self.diagnostics if d.severity is Severity.warning]

    @property
    def ok(self) -> bool:
        """True when there is no error."""
        return not self.errors

    def exit_code(self, strict: bool = False) -> int:
        """0 clean, 1 errors (or warnings with ``strict``)."""
        if self.errors or (strict and self.warnings):
            return 1
        return 0

    def sorted(self) -> list[Diagnostic]:
        """Diagnostics ordered by file, line and column; likely causes (a wrong unit) first."""
        return sorted(
            self.diagnostics,
            key=lambda d: (d.code not in CAUSE_CODES, str(d.path), d.line, d.column, d.code),
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready view."""
        return {
            "root": str(self.root),
            "files": [str(p) for p in self.files],
            "errors": len(self.errors),
            "warnings": len(self.warnings),
            "diagnostics": [d.to_dict() for d in self.sorted()],
        }
