"""Choosing MuJoCo's offscreen OpenGL platform before MuJoCo is first imported.

MuJoCo reads ``MUJOCO_GL`` once, when it is imported, and its EGL and OSMesa
contexts go through PyOpenGL, which reads ``PYOPENGL_PLATFORM`` once, when
``OpenGL`` is first imported: the two must agree (``MUJOCO_GL=osmesa`` with a
``PYOPENGL_PLATFORM=egl`` left in the environment, as a CI script may export,
fails at the first picture).  :func:`choose_gl` decides, from the environment
and a probe, and says why:

- ``MUJOCO_GL`` given: it is used; ``PYOPENGL_PLATFORM`` is set to agree when
  ``OpenGL`` is not imported yet (else the disagreement is an error that names
  the fix);
- no ``MUJOCO_GL`` and a ``DISPLAY``: MuJoCo's own default (GLFW);
- neither: EGL if a probe renders with it, else OSMesa (with a note saying
  why), else EGL, whose failure at the first picture names both packages.

:func:`probe_gl` tries a platform in a child process, so that a failed probe
leaves this process free to pick another (nothing here imports OpenGL).
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from kbtool.errors import KbError

#: Offscreen platforms tried, in order, when neither MUJOCO_GL nor a display is set.
OFFSCREEN = ("egl", "osmesa")
#: The packages (Debian) each offscreen platform needs.
PACKAGES = {"egl": "libegl1 libegl-mesa0 libgl1-mesa-dri", "osmesa": "libosmesa6"}
#: Seconds a probe may take (importing MuJoCo and making one context).
PROBE_TIMEOUT = 60.0

_PROBE = "import mujoco\nc = mujoco.GLContext(8, 8)\nc.make_current()\nc.free()\n"


@dataclass(frozen=True)
class GlChoice:
    """The OpenGL platform MuJoCo will use.

    Attributes:
        mujoco_gl: the ``MUJOCO_GL`` value, or None for MuJoCo's default (a display).
        pyopengl_platform: the ``PYOPENGL_PLATFORM`` to set, or None to leave it.
        note: why, when it is not what the environment asked for ("" otherwise).
    """

    mujoco_gl: str | None
    pyopengl_platform: str | None
    note: str = ""


def probe_gl(platform: str) -> str | None:
    """Try to make a MuJoCo GL context with ``platform`` in a child process.

    Returns:
        None if it works, else the reason (the child's last error line).
    """
    env = {**os.environ, "MUJOCO_GL": platform, "PYOPENGL_PLATFORM": platform}
    try:
        done = subprocess.run(
            [sys.executable, "-c", _PROBE],
            env=env,
            capture_output=True,
            text=True,
            timeout=PROBE_TIMEOUT,
            check=False,
        )
    except (OSError, subprocess.TimeoutExpired) as e:
        return str(e)
    if done.returncode == 0:
        return None
    lines = [line for line in done.stderr.strip().splitlines() if line.strip()]
    return lines[-1] if lines else f"exit code {done.returncode}"


def _agree(platform: str, environ: Mapping[str, str], opengl_imported: bool) -> GlChoice:
    """``platform`` for MuJoCo, with PyOpenGL's platform made to agree."""
    given = environ.get("PYOPENGL_PLATFORM", "")
    if platform not in OFFSCREEN or given.lower() in ("", platform):
        return GlChoice(platform, platform if platform in OFFSCREEN else None)
    if opengl_imported:
        raise KbError(
            f"MUJOCO_GL={platform} but PYOPENGL_PLATFORM={given}, and PyOpenGL is already "
            "imported with that platform",
            code="no-gl",
            hint=f"run with PYOPENGL_PLATFORM={platform} (or unset) and MUJOCO_GL={platform}",
        )
    return GlChoice(
        platform,
        platform,
        f"PYOPENGL_PLATFORM={given} disagreed with MUJOCO_GL={platform}; set to {platform}",
    )


def choose_gl(
    environ: Mapping[str, str],
    probe: Callable[[str], str | None] = probe_gl,
    opengl_imported: bool = False,
) -> GlChoice:
    """The OpenGL platform for MuJoCo (see the module's rules).

    Args:
        environ: the environment (``MUJOCO_GL``, ``PYOPENGL_PLATFORM``, ``DISPLAY``).
        probe: platform -> None if it renders, else the reason (:func:`probe_gl`).
        opengl_imported: whether PyOpenGL is already imported in this process.

    Raises:
        KbError: ``MUJOCO_GL`` and an already imported PyOpenGL disagree (code ``no-gl``).
    """
    asked = environ.get("MUJOCO_GL", "").strip().lower()
    if asked:
        return _agree(asked, environ, opengl_imported)
    if environ.get("DISPLAY"):
        return GlChoice(None, None)
    given = environ.get("PYOPENGL_PLATFORM", "").strip().lower()
    order = [given] if given in OFFSCREEN else []
    order += [p for p in OFFSCREEN if p not in order]
    reasons: list[str] = []
    for platform in order:
        reason = probe(platform)
        if reason is None:
            choice = _agree(platform, environ, opengl_imported)
            note = "; ".join(reasons + ([choice.note] if choice.note else []))
            return GlChoice(choice.mujoco_gl, choice.pyopengl_platform, note)
        reasons.append(f"{platform} failed ({reason}); install {PACKAGES[platform]}")
    choice = _agree(order[0], environ, opengl_imported)
    return GlChoice(choice.mujoco_gl, choice.pyopengl_platform, "; ".join(reasons))


def render_hint(environ: Mapping[str, str]) -> str:
    """What to do when MuJoCo cannot make a GL context with the platform in ``environ``."""
    platform = environ.get("MUJOCO_GL", "") or "the display's (GLFW)"
    others = " or ".join(
        f"MUJOCO_GL={p} (Debian: {PACKAGES[p]})" for p in OFFSCREEN if p != platform
    )
    return (
        f"MuJoCo could not render with {platform}: install {PACKAGES.get(platform, 'its GL')}, "
        f"or use {others} with PYOPENGL_PLATFORM unset or equal to it; or run with --no-video"
    )
