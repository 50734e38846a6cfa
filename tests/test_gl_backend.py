"""kbtool.simulation.gl_backend: MuJoCo's OpenGL platform, chosen before MuJoCo is imported."""

from __future__ import annotations

import ctypes.util
import os
import subprocess
import sys

import pytest

from kbtool.errors import KbError
from kbtool.simulation.gl_backend import choose_gl, probe_gl, render_hint

from .conftest import REPO


def probe(working: set[str]):
    """A probe under which only the platforms in ``working`` render."""
    calls: list[str] = []

    def run(platform: str) -> str | None:
        calls.append(platform)
        return None if platform in working else f"no {platform} here"

    run.calls = calls  # type: ignore[attr-defined]
    return run


def test_egl_first_without_a_display():
    p = probe({"egl", "osmesa"})
    assert choose_gl({}, p) == choose_gl({}, p) and choose_gl({}, p).mujoco_gl == "egl"
    assert choose_gl({}, p).pyopengl_platform == "egl" and choose_gl({}, p).note == ""


def test_osmesa_when_egl_cannot_render_and_the_note_says_why():
    p = probe({"osmesa"})
    got = choose_gl({}, p)
    assert (got.mujoco_gl, got.pyopengl_platform) == ("osmesa", "osmesa")
    assert "egl failed (no egl here)" in got.note and "libegl1" in got.note
    assert p.calls == ["egl", "osmesa"]


def test_neither_renders_egl_stays_and_both_fixes_are_named():
    got = choose_gl({}, probe(set()))
    assert got.mujoco_gl == "egl"
    assert "libegl1" in got.note and "libosmesa6" in got.note


def test_a_pyopengl_platform_already_set_is_tried_first():
    p = probe({"egl", "osmesa"})
    assert choose_gl({"PYOPENGL_PLATFORM": "osmesa"}, p).mujoco_gl == "osmesa"
    assert p.calls == ["osmesa"]


def test_mujoco_gl_given_is_used_without_probing_and_pyopengl_made_to_agree():
    p = probe(set())
    got = choose_gl({"MUJOCO_GL": "osmesa", "PYOPENGL_PLATFORM": "egl"}, p)
    assert (got.mujoco_gl, got.pyopengl_platform) == ("osmesa", "osmesa")
    assert "PYOPENGL_PLATFORM=egl disagreed" in got.note
    assert p.calls == []
    assert choose_gl({"MUJOCO_GL": "egl"}, p) == choose_gl({"MUJOCO_GL": "EGL "}, p)
    assert choose_gl({"MUJOCO_GL": "glfw"}, p).pyopengl_platform is None


def test_a_display_keeps_mujocos_default():
    p = probe(set())
    assert choose_gl({"DISPLAY": ":0"}, p).mujoco_gl is None and p.calls == []


def test_disagreeing_with_an_imported_pyopengl_is_an_error_naming_the_fix():
    with pytest.raises(KbError) as e:
        choose_gl({"MUJOCO_GL": "osmesa", "PYOPENGL_PLATFORM": "egl"}, opengl_imported=True)
    assert e.value.code == "no-gl" and "PYOPENGL_PLATFORM=osmesa" in (e.value.hint or "")


def test_the_render_hint_names_the_other_platform_and_its_package():
    hint = render_hint({"MUJOCO_GL": "egl"})
    assert "MUJOCO_GL=osmesa" in hint and "libosmesa6" in hint and "--no-video" in hint


def test_a_platform_mujoco_does_not_know_fails_its_probe():
    pytest.importorskip("mujoco")
    assert "invalid value" in (probe_gl("nosuchgl") or "")


_RENDER = """
import numpy as np
from kbtool.simulation.mujoco_import import import_mujoco
mujoco = import_mujoco()
m = mujoco.MjModel.from_xml_string(
    '<mujoco><worldbody><light pos="0 0 3"/><geom size="1" rgba="1 0 0 1"/>'
    '<camera name="c" pos="0 0 5"/></worldbody></mujoco>')
d = mujoco.MjData(m)
mujoco.mj_forward(m, d)
with mujoco.Renderer(m, 16, 16) as r:
    r.update_scene(d, camera="c")
    px = r.render()[8, 8]
import os
print(os.environ["MUJOCO_GL"], os.environ["PYOPENGL_PLATFORM"], int(px[0]), int(px[1]))
"""


@pytest.mark.skipif(ctypes.util.find_library("OSMesa") is None, reason="no libOSMesa")
def test_osmesa_renders_with_a_stale_egl_pyopengl_platform_in_the_environment():
    # what a CI script exporting PYOPENGL_PLATFORM=egl did to MUJOCO_GL=osmesa
    pytest.importorskip("mujoco")
    env = {**os.environ, "MUJOCO_GL": "osmesa", "PYOPENGL_PLATFORM": "egl", "PYTHONPATH": str(REPO)}
    done = subprocess.run(
        [sys.executable, "-c", _RENDER], env=env, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr[-2000:]
    gl, platform, red, green = done.stdout.split()
    assert (gl, platform) == ("osmesa", "osmesa") and int(red) > 200 and int(green) < 120
    assert "disagreed" in done.stderr


@pytest.mark.skipif(ctypes.util.find_library("OSMesa") is None, reason="no libOSMesa")
def test_without_a_working_egl_the_pictures_fall_back_to_osmesa_and_say_why():
    # EGL broken for real (libglvnd finds no vendor library), nothing set by the user
    pytest.importorskip("mujoco")
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    env.pop("PYOPENGL_PLATFORM", None)
    env.update(__EGL_VENDOR_LIBRARY_FILENAMES="/nonexistent.json", PYTHONPATH=str(REPO))
    done = subprocess.run(
        [sys.executable, "-c", _RENDER], env=env, capture_output=True, text=True, timeout=180
    )
    assert done.returncode == 0, done.stderr[-2000:]
    gl, platform, red, _ = done.stdout.split()
    assert (gl, platform) == ("osmesa", "osmesa") and int(red) > 200
    assert "egl failed" in done.stderr and "libegl1" in done.stderr
