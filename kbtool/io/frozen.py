"""Read-only containers and arrays: what makes a loaded value a value all the way down.

:class:`FrozenList` and :class:`FrozenDict` are ``list`` and ``dict`` subclasses
(so they compare, serialise and type-check as their bases) that refuse every
change; :func:`read_only` makes an array read-only.  :func:`deep_freeze` turns a
nest of lists and dicts into these.  All three pickle (Dask sends them).
Nothing here knows a file kind.
"""

from __future__ import annotations

from typing import Any, NoReturn

import numpy as np


def _refuse(self: object, *args: object, **kwargs: object) -> NoReturn:
    raise TypeError(
        f"this {type(self).__name__} belongs to a loaded, immutable value; "
        "copy it first (list(x), dict(x)) or build a new model with model_copy(update=...)"
    )


class FrozenList(list[Any]):
    """A list that refuses changes (``append``, item assignment, ``+=`` ...)."""

    __setitem__ = __delitem__ = __iadd__ = __imul__ = _refuse
    append = extend = insert = pop = remove = clear = sort = reverse = _refuse

    def __hash__(self) -> int:  # type: ignore[override]
        return hash(tuple(self))

    def __reduce__(self) -> tuple[Any, ...]:
        return (FrozenList, (list(self),))

    def __copy__(self) -> FrozenList:
        return self

    def __deepcopy__(self, memo: dict[int, Any]) -> FrozenList:
        return self


class FrozenDict(dict[Any, Any]):
    """A dict that refuses changes (item assignment, ``update``, ``pop`` ...)."""

    __setitem__ = __delitem__ = __ior__ = _refuse
    update = pop = popitem = setdefault = clear = _refuse

    def __hash__(self) -> int:  # type: ignore[override]
        return hash(tuple(sorted(self.items(), key=repr)))

    def __reduce__(self) -> tuple[Any, ...]:
        return (FrozenDict, (dict(self),))

    def __copy__(self) -> FrozenDict:
        return self

    def __deepcopy__(self, memo: dict[int, Any]) -> FrozenDict:
        return self


def deep_freeze(value: Any) -> Any:
    """``value`` with nested lists and dicts made frozen, arrays read-only (others as they are)."""
    if isinstance(value, FrozenList | FrozenDict):
        return value
    if isinstance(value, list):
        return FrozenList(deep_freeze(v) for v in value)
    if isinstance(value, dict):
        return FrozenDict({k: deep_freeze(v) for k, v in value.items()})
    if isinstance(value, np.ndarray):
        return read_only(value)
    return value


def read_only(a: np.ndarray) -> np.ndarray:
    """``a`` itself, made read-only (in-place writes raise ``ValueError``)."""
    a.flags.writeable = False
    return a
