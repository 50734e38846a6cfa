"""The pydantic base of every file kbtool reads, and the finite-float type.

:class:`StrictModel` refuses unknown keys and is a value: frozen, and its
lists and dicts are read-only too (:mod:`kbtool.io.frozen`), so a loaded model
cannot be changed in place (``model_copy(update=...)`` builds a changed one).
:data:`Finite` refuses NaN and infinities.  Knowledge schemas, calibrations
and other on-disk formats build on these; nothing here knows a file kind.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, model_validator

from kbtool.io.frozen import FrozenDict, FrozenList, deep_freeze

Finite = Annotated[float, Field(allow_inf_nan=False)]


class StrictModel(BaseModel):
    """Base of every knowledge model: unknown keys are errors, the model is deeply frozen."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    @model_validator(mode="after")
    def _deep_freeze(self) -> StrictModel:
        # pydantic freezes the attributes; their lists and dicts are frozen here
        _freeze_fields(self)
        return self

    def model_copy(self, *, update: Mapping[str, Any] | None = None, deep: bool = False) -> Any:
        """A copy with ``update`` applied (unvalidated, as in pydantic), frozen too."""
        out = super().model_copy(update=update, deep=deep)
        _freeze_fields(out)
        return out


def _freeze_fields(model: BaseModel) -> None:
    for name, value in model.__dict__.items():
        if isinstance(value, list | dict) and not isinstance(value, FrozenList | FrozenDict):
            model.__dict__[name] = deep_freeze(value)
