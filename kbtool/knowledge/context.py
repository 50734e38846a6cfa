"""The state of one validation run: the root, caches of what was read, and the report.

Checks never raise for bad knowledge: they report a :class:`Diagnostic` through
the context and go on, so one run finds every problem.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from kbtool.errors import FileTooLargeError, KbError, PathEscapeError
from kbtool.io.bounded_read import check_regular_file
from kbtool.io.confine import confine
from kbtool.io.limits import DEFAULT_LIMITS, DEFAULT_TOLERANCES, Limits, Tolerances
from kbtool.io.yaml_budget import YamlBudgetError
from kbtool.io.yaml_source import SourceDoc, YamlSyntaxError, format_path, read_yaml
from kbtool.knowledge.diagnostics import Diagnostic, Report, Severity
from kbtool.knowledge.paths import resolve_reference
from kbtool.knowledge.schema import KINDS


def _all_field_names() -> set[str]:
    names: set[str] = set()
    seen: set[type] = set()

    def walk(model: type[BaseModel]) -> None:
        if model in seen:
            return
        seen.add(model)
        for name, info in model.model_fields.items():
            names.add(name)
            for sub in _submodels(info.annotation):
                walk(sub)

    for model in KINDS.values():
        walk(model)
    return names


def _submodels(annotation: Any) -> list[type[BaseModel]]:
    out = []
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        out.append(annotation)
    for arg in getattr(annotation, "__args__", ()) or ():
        out.extend(_submodels(arg))
    meta = getattr(annotation, "__metadata__", None)
    if meta is not None:
        out.extend(_submodels(getattr(annotation, "__origin__", None)))
    return out


_FIELD_NAMES = _all_field_names()

_CODES = {
    "extra_forbidden": "unknown-key",
    "missing": "missing-key",
    "greater_than": "non-positive",
    "greater_than_equal": "out-of-range",
    "less_than_equal": "out-of-range",
    "union_tag_invalid": "unknown-type",
    "union_tag_not_found": "missing-key",
    "literal_error": "bad-value",
}


def error_code(err: KbError) -> str:
    """The diagnostic code of an error met while reading a file."""
    if isinstance(err, FileTooLargeError | YamlBudgetError):
        return "too-large"
    if isinstance(err, YamlSyntaxError):
        return "yaml-syntax"
    if err.code not in ("error", "input-file"):
        return err.code
    return "unreadable"


def _short(value: Any) -> str:
    """A value quoted for a message, cut to 40 characters."""
    text = repr(value) if not isinstance(value, str) else f"'{value}'"
    return text if len(text) <= 40 else text[:37] + "..."


@dataclass
class Context:
    """One validation run.

    Attributes:
        root: the knowledge root; references must stay inside it.
        report: where diagnostics go.
        allow_outside: lift the inside-the-root rule.
        limits: size caps.
        tol: tolerances of the geometric checks.
        docs: file -> parsed YAML (``None`` when it could not be read).
        models: file -> validated model (``None`` when invalid).
        cache: other per-file results of checks (URDFs, geometry), keyed by name.
    """

    root: Path
    report: Report
    allow_outside: bool = False
    limits: Limits = DEFAULT_LIMITS
    tol: Tolerances = DEFAULT_TOLERANCES
    docs: dict[Path, SourceDoc | None] = field(default_factory=dict)
    models: dict[Path, BaseModel | None] = field(default_factory=dict)
    cache: dict[tuple[str, Path], Any] = field(default_factory=dict)

    # -- reporting -----------------------------------------------------------------

    def add(
        self,
        code: str,
        where: SourceDoc | Path,
        loc: tuple[Any, ...],
        problem: str,
        hint: str = "",
        *,
        severity: Severity = Severity.error,
        at_key: bool = False,
        line: int | None = None,
        column: int | None = None,
    ) -> None:
        """Report a problem at ``loc`` in a document, or at ``line`` in a plain file."""
        if isinstance(where, SourceDoc):
            mark = where.mark(loc, key=at_key)
            path = where.path
            ln, col = line or mark.line, column or mark.column
            key = format_path(loc)
        else:
            path, ln, col, key = where, line or 0, column or 0, format_path(loc)
        self.report.add(Diagnostic(code, severity, path, ln, col, key, problem, hint))

    def warn(
        self,
        code: str,
        where: SourceDoc | Path,
        loc: tuple[Any, ...],
        problem: str,
        hint: str = "",
        **kw: Any,
    ) -> None:
        """Report a warning."""
        self.add(code, where, loc, problem, hint, severity=Severity.warning, **kw)

    def add_error(
        self, code: str, err: KbError, doc: SourceDoc | None = None, loc: tuple[Any, ...] = ()
    ) -> None:
        """Report a :class:`KbError`, at its own file and line when it has them."""
        if err.path is not None and (doc is None or err.line is not None):
            self.report.add(
                Diagnostic(
                    code,
                    Severity.error,
                    err.path,
                    err.line or 0,
                    err.column or 0,
                    err.key or format_path(loc),
                    err.problem,
                    err.hint,
                )
            )
        elif doc is not None:
            self.add(code, doc, loc, err.problem, err.hint)

    def add_validation(self, doc: SourceDoc, err: ValidationError, kind: str = "") -> None:
        """Report every error of a pydantic validation, each at its own place."""
        for e in err.errors():
            loc = tuple(e["loc"])
            etype = e["type"]
            code = _CODES.get(etype, "schema")
            msg = str(e["msg"]).removeprefix("Value error, ")
            hint = ""
            path = doc.resolve(loc)
            shown = path
            if etype == "missing" and loc:
                shown = path + (loc[-1],)
                msg = f"missing required key '{loc[-1]}'"
                hint = "add it (see the schema for its form)"
            elif etype == "extra_forbidden":
                name = str(loc[-1]) if loc else ""
                close = difflib.get_close_matches(name, _FIELD_NAMES, n=1)
                msg = f"unknown key '{name}'"
                hint = f"did you mean '{close[0]}'?" if close else "remove it"
            elif etype == "greater_than":
                hint = "dimensions and scales are in SI units (m) and must be positive"
            elif etype in ("union_tag_invalid", "union_tag_not_found"):
                ctx = e.get("ctx") or {}
                hint = f"use one of {ctx.get('expected_tags', '')}".strip()
            elif etype == "value_error" and "; " in msg:
                msg, hint = msg.split("; ", 1)
                if "quaternion" in msg or "rpy and quat" in msg or "axis has zero" in msg:
                    code = "invalid-rotation"
            if not hint and etype in ("float_parsing", "float_type", "int_parsing"):
                hint = "write a plain number in SI units"
            if not hint:
                hint = f"see the schema, schemas/{kind}.schema.json" if kind else "see the schema"
            mark = doc.mark(path, key=etype == "extra_forbidden")
            self.report.add(
                Diagnostic(
                    code,
                    Severity.error,
                    doc.path,
                    mark.line,
                    mark.column,
                    format_path(shown),
                    msg,
                    hint,
                )
            )

    # -- reading -------------------------------------------------------------------

    def confined(self, path: Path) -> Path | None:
        """``path`` resolved inside the root, or None after reporting why it is not.

        A file that resolves outside the root (a symbolic link leading out) is
        reported once and never opened, so nothing of it is echoed.
        """
        shown = path.absolute()
        try:
            return confine(path, Path("/") if self.allow_outside else self.root)
        except KbError as e:
            if shown not in self.docs:
                self.report.files.append(shown)
                if isinstance(e, PathEscapeError):
                    e = PathEscapeError(
                        f"'{shown.name}' is a symbolic link leading outside the knowledge root",
                        path=shown,
                        hint="copy the file into the knowledge folder, or pass --allow-outside",
                    )
                self.add_error(error_code(e), e)
                self.docs[shown] = None
            return None

    def read(self, path: Path) -> SourceDoc | None:
        """Parse a YAML file once; syntax errors and duplicate keys are reported."""
        real = self.confined(path)
        if real is None:
            return None
        path = real
        if path in self.docs:
            return self.docs[path]
        self.report.files.append(path)
        try:
            doc = read_yaml(path, self.limits)
        except KbError as e:
            self.add_error(error_code(e), e)
            self.docs[path] = None
            return None
        for dup in doc.duplicates:
            self.add(
                "duplicate-key",
                doc,
                dup.path,
                f"duplicate key '{dup.path[-1]}' (first at line {dup.first.line})",
                "YAML keeps only one of them silently; remove or rename one",
                line=dup.mark.line,
                column=dup.mark.column,
            )
        self.docs[path] = doc
        return doc

    def model(self, path: Path, expect: str | None = None) -> tuple[SourceDoc | None, Any]:
        """Parse and validate a knowledge file once; returns ``(doc, model or None)``."""
        path = path.resolve()
        doc = self.read(path)
        if doc is None:
            return None, None
        if path in self.models:
            return doc, self.models[path]
        model = None
        data = doc.data
        if not isinstance(data, dict):
            self.add(
                "schema",
                doc,
                (),
                "the file is not a YAML mapping of keys to values",
                "start from a bundled example under knowledge/",
            )
        elif "kind" not in data:
            self.add(
                "missing-key",
                doc,
                (),
                "missing 'kind'",
                f"add kind: {expect or 'object'} (one of {', '.join(KINDS)})",
                line=1,
                column=1,
            )
        elif not isinstance(data["kind"], str) or data["kind"] not in KINDS:
            self.add(
                "unknown-type",
                doc,
                ("kind",),
                f"unknown kind {_short(data['kind'])}",
                f"use one of {', '.join(KINDS)}",
            )
        elif expect is not None and data["kind"] != expect:
            self.add(
                "wrong-kind",
                doc,
                ("kind",),
                f"this file is a '{data['kind']}', but a '{expect}' is referred to here",
                "point the reference at the right file",
            )
        else:
            try:
                model = KINDS[data["kind"]].model_validate(data)
            except ValidationError as e:
                self.add_validation(doc, e, data["kind"])
        self.models[path] = model
        return doc, model

    def reference(
        self, doc: SourceDoc, loc: tuple[Any, ...], ref: str, what: str, must_exist: bool = True
    ) -> Path | None:
        """Resolve a path written at ``loc`` of ``doc``; report escapes and missing files."""
        try:
            target = resolve_reference(ref, doc.path, self.root, allow_outside=self.allow_outside)
        except KbError as e:
            code = e.code if e.code not in ("error", "input-file") else "path-escape"
            self.add(code, doc, loc, e.problem, e.hint)
            return None
        if must_exist:
            try:
                check_regular_file(target, what)
            except KbError as e:
                if e.code == "missing-file":
                    self.add(
                        "missing-file",
                        doc,
                        loc,
                        f"{what} '{ref}' does not exist",
                        f"looked for {target}; fix the path (relative to this file)",
                    )
                else:
                    self.add(e.code, doc, loc, e.problem, e.hint)
                return None
        return target
