"""The defaults a plan request shares with the CLI's options (no pydantic, no numpy).

``kbtool plan``'s options take their defaults from here when the command is
declared, so ``kbtool --help`` never pays for the request's validation; see
:class:`~kbtool.planning.plan_request.PlanRequest`.
"""

from __future__ import annotations

from typing import Literal

Hand = Literal["left", "right"]
"""Which hand a request names."""

DEFAULT_RATE = 20.0
"""Trajectory rate of the written files [Hz]."""
DEFAULT_COM_MARGIN = 0.015
"""Required CoM margin inside the support polygon [m] (``IkSettings.com_margin``)."""
MAX_COM_MARGIN = 0.5
"""The largest CoM margin a request may ask for [m] (``--com-margin``'s bound)."""

__all__ = ["DEFAULT_COM_MARGIN", "DEFAULT_RATE", "MAX_COM_MARGIN", "Hand"]
