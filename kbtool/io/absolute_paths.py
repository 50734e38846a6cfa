"""Every relative path inside a value made absolute, for values sent to other processes.

A worker of a Dask cluster runs in its own folder (on another machine, in
another working directory), so a relative ``Path`` sent to it names another
file there, or none.  :func:`absolute_paths` returns a copy of a value with
every relative :class:`~pathlib.PurePath` in it joined to one base folder (the
current one by default): inside dataclasses (frozen or not), pydantic models,
lists, tuples, sets and dicts, at any depth.  Everything without a relative
path is shared, not copied; arrays, strings and other objects are left as they
are.  ``Path.absolute()`` does not resolve links or ``..``, so a path made
absolute and taken back relative to the base is the path given.
"""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path, PurePath
from typing import Any, TypeVar

from pydantic import BaseModel

T = TypeVar("T")


def absolute_paths(value: T, base: Path | None = None) -> T:
    """``value`` with every relative path in it made absolute against ``base``.

    Args:
        value: any value (typically a job and the image sets it reads).
        base: the folder relative paths are relative to (None: the current one).

    Returns:
        The value itself when it holds no relative path, else a copy that
        shares everything else.
    """
    root = Path(base).absolute() if base is not None else Path.cwd()
    return _walk(value, root, {})


def _walk(value: Any, root: Path, memo: dict[int, Any]) -> Any:
    key = id(value)
    if key in memo:
        return memo[key]
    memo[key] = value  # a cycle sees the original (it is rebuilt only if a path changes)
    out = _rebuild(value, root, memo)
    memo[key] = out
    return out


def _rebuild(value: Any, root: Path, memo: dict[int, Any]) -> Any:
    if isinstance(value, PurePath):
        return value if value.is_absolute() else type(value)(root) / value
    if isinstance(value, str | bytes | int | float | bool | type(None)):
        return value
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        changed = {}
        for f in dataclasses.fields(value):
            old = getattr(value, f.name)
            new = _walk(old, root, memo)
            if new is not old:
                changed[f.name] = new
        if not changed:
            return value
        out = copy.copy(value)
        for name, new in changed.items():
            object.__setattr__(out, name, new)  # frozen dataclasses too
        return out
    if isinstance(value, BaseModel):
        updates = {}
        for name in type(value).model_fields:
            old = getattr(value, name)
            new = _walk(old, root, memo)
            if new is not old:
                updates[name] = new
        return value.model_copy(update=updates) if updates else value
    if type(value) in (list, tuple, set, frozenset):
        items = [_walk(v, root, memo) for v in value]
        if all(a is b for a, b in zip(items, value, strict=True)):
            return value
        return type(value)(items)
    if type(value) is dict:
        pairs = [(_walk(k, root, memo), _walk(v, root, memo)) for k, v in value.items()]
        if all(k is k0 and v is v0 for (k, v), (k0, v0) in zip(pairs, value.items(), strict=True)):
            return value
        return dict(pairs)
    return value


__all__ = ["absolute_paths"]
