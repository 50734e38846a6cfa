"""The single error hierarchy of kbtool, rooted at :class:`KbError`.

Every error carries structured fields (path, line, column, key, expected value)
and a hint, so that a caller can inspect a failure instead of parsing a message.
The CLI maps each class to a stderr message and an exit code; the library
never prints.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any


class KbError(Exception):
    """Root of every error kbtool raises on purpose.

    Attributes:
        problem: what is wrong, in one sentence.
        path: the file concerned, if any.
        line: 1-based line in ``path``, if known.
        column: 1-based column in ``path``, if known.
        key: the dotted field name concerned (``handles[0].link``), if any.
        expected: what would have been valid, if it can be said briefly.
        hint: how to fix it.
        code: a stable, short identifier of the problem (``not-a-regular-file``);
            the class's ``default_code`` when none was given.
        exit_code: the process exit code the CLI uses for this error.
    """

    exit_code: int = 1
    default_code: str = "error"

    def __init__(
        self,
        problem: str,
        *,
        path: Path | str | None = None,
        line: int | None = None,
        column: int | None = None,
        key: str | None = None,
        expected: Any = None,
        hint: str = "",
        code: str | None = None,
    ) -> None:
        self.problem = problem
        self._explicit_code = code is not None
        self.code = code if code is not None else self.default_code
        self.path = Path(path) if path is not None else None
        self.line = line
        self.column = column
        self.key = key
        self.expected = expected
        self.hint = hint
        super().__init__(self.format())

    def __str__(self) -> str:
        return self.format()

    def location(self) -> str:
        """``path:line:column`` with the unknown parts left out."""
        if self.path is None:
            return ""
        loc = str(self.path)
        if self.line is not None:
            loc += f":{self.line}"
            if self.column is not None:
                loc += f":{self.column}"
        return loc

    def format(self) -> str:
        """One line: ``path:line:col: key: problem; hint: ...``."""
        parts = []
        loc = self.location()
        if loc:
            parts.append(loc)
        if self.key:
            parts.append(self.key)
        parts.append(self.problem)
        text = ": ".join(parts)
        if self.hint:
            text += f"; hint: {self.hint}"
        if self._explicit_code:
            text += f" [{self.code}]"
        return text

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready view of the structured fields."""
        return {
            "error": type(self).__name__,
            "code": self.code,
            "problem": self.problem,
            "path": str(self.path) if self.path else None,
            "line": self.line,
            "column": self.column,
            "key": self.key,
            "expected": self.expected,
            "hint": self.hint,
        }


class UsageError(KbError):
    """The command or function was called with arguments that cannot work."""

    default_code = "usage"
    exit_code = 2


class InputFileError(KbError):
    """A file could not be read: missing, unreadable, too large or malformed."""

    default_code = "input-file"


class FileTooLargeError(InputFileError):
    """A file is over the size cap set in :class:`kbtool.io.limits.Limits`."""

    default_code = "too-large"


class PathEscapeError(InputFileError):
    """A referenced path is absolute or escapes the knowledge root."""

    default_code = "path-escape"


class UnsafeInputError(InputFileError):
    """An input uses a feature refused for safety (XML entities, external DTDs)."""

    default_code = "unsafe-input"


class KnowledgeError(KbError):
    """The knowledge base is invalid.

    Attributes:
        diagnostics: every problem found, when the error stands for a whole report.
    """

    default_code = "knowledge"

    def __init__(self, problem: str, *, diagnostics: list[Any] | None = None, **kw: Any) -> None:
        self.diagnostics = list(diagnostics or [])
        super().__init__(problem, **kw)


class LookupKbError(KbError):
    """A name (object, instance, motion, handle, frame) is not in the knowledge."""

    default_code = "unknown-name"


class MissingExtraError(KbError):
    """An optional dependency is not installed; the hint names the extra."""

    default_code = "missing-extra"
    exit_code = 3


class WriteError(KbError):
    """An output could not be written; nothing was half-written."""

    default_code = "write-failed"


__all__ = [
    "FileTooLargeError",
    "InputFileError",
    "KbError",
    "KnowledgeError",
    "LookupKbError",
    "MissingExtraError",
    "PathEscapeError",
    "UnsafeInputError",
    "UsageError",
    "WriteError",
]
