"""Importing MuJoCo on first use, with the extra to install when it is missing.

Offscreen rendering needs an OpenGL platform: without a display (no
``DISPLAY``) and with ``MUJOCO_GL`` unset, EGL is chosen before MuJoCo is first
imported (``MUJOCO_GL=osmesa`` selects Mesa's software renderer instead).
"""

from __future__ import annotations

import os
from types import ModuleType

from kbtool.errors import MissingExtraError


def import_mujoco() -> ModuleType:
    """The ``mujoco`` module.

    Raises:
        MissingExtraError: MuJoCo is not installed (the hint names the ``sim`` extra).
    """
    if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
        os.environ["MUJOCO_GL"] = "egl"
    if os.environ.get("MUJOCO_GL") == "osmesa":
        os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")  # PyOpenGL must agree
    try:
        import mujoco
    except ImportError as e:
        raise MissingExtraError(
            "physics simulation needs MuJoCo, which is not installed",
            hint="pip install 'kbtool[sim]'",
        ) from e
    return mujoco
