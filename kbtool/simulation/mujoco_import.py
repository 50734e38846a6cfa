"""Importing MuJoCo on first use, with the extra to install when it is missing.

Before MuJoCo is first imported, its OpenGL platform is chosen
(:func:`kbtool.simulation.gl_backend.choose_gl`): ``MUJOCO_GL`` when it is set
(with ``PYOPENGL_PLATFORM`` made to agree), MuJoCo's default with a
``DISPLAY``, else EGL, or OSMesa where EGL cannot render (logged as a warning
that says why).
"""

from __future__ import annotations

import importlib.util
import logging
import os
import sys
from types import ModuleType

from kbtool.errors import MissingExtraError
from kbtool.simulation.gl_backend import choose_gl

log = logging.getLogger(__name__)


def _choose_platform() -> None:
    """Set MUJOCO_GL and PYOPENGL_PLATFORM for the MuJoCo import to come."""
    choice = choose_gl(os.environ, opengl_imported="OpenGL" in sys.modules)
    if choice.mujoco_gl is not None:
        os.environ["MUJOCO_GL"] = choice.mujoco_gl
    if choice.pyopengl_platform is not None:
        os.environ["PYOPENGL_PLATFORM"] = choice.pyopengl_platform
    if choice.note:
        log.warning("offscreen rendering with %s: %s", choice.mujoco_gl, choice.note)


def import_mujoco() -> ModuleType:
    """The ``mujoco`` module.

    Raises:
        MissingExtraError: MuJoCo is not installed (the hint names the ``sim`` extra).
        KbError: ``MUJOCO_GL`` disagrees with an already imported PyOpenGL (code ``no-gl``).
    """
    if "mujoco" not in sys.modules and importlib.util.find_spec("mujoco") is not None:
        _choose_platform()
    try:
        import mujoco
    except ImportError as e:
        raise MissingExtraError(
            "physics simulation needs MuJoCo, which is not installed",
            hint="pip install 'kbtool[sim]'",
        ) from e
    return mujoco
