"""Importing MuJoCo on first use, with the extra to install when it is missing."""

from __future__ import annotations

from types import ModuleType

from kbtool.errors import MissingExtraError


def import_mujoco() -> ModuleType:
    """The ``mujoco`` module.

    Raises:
        MissingExtraError: MuJoCo is not installed (the hint names the ``sim`` extra).
    """
    try:
        import mujoco
    except ImportError as e:
        raise MissingExtraError(
            "physics simulation needs MuJoCo, which is not installed",
            hint="pip install 'kbtool[sim]'",
        ) from e
    return mujoco
