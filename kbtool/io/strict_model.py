"""The pydantic base of every file kbtool reads, and the finite-float type.

:class:`StrictModel` refuses unknown keys and checks values on assignment;
:data:`Finite` refuses NaN and infinities.  Knowledge schemas, calibrations
and other on-disk formats build on these; nothing here knows a file kind.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

Finite = Annotated[float, Field(allow_inf_nan=False)]


class StrictModel(BaseModel):
    """Base of every knowledge model: unknown keys are errors, values are checked on assignment."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, frozen=False)
