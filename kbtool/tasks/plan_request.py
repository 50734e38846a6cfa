"""The plan request, where the CLI and older code import it (it lives in the planning layer).

See :mod:`kbtool.planning.plan_request`.
"""

from kbtool.planning.plan_defaults import DEFAULT_COM_MARGIN, DEFAULT_RATE, Hand
from kbtool.planning.plan_request import PlanRequest

__all__ = ["DEFAULT_COM_MARGIN", "DEFAULT_RATE", "Hand", "PlanRequest"]
