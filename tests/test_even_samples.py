"""kbtool.vision.even_samples: trimesh's "only got N/300 samples!" goes to the log only."""

from __future__ import annotations

import logging
import subprocess
import sys
from pathlib import Path

import numpy as np
import trimesh

from kbtool.vision.even_samples import even_surface_samples

REPO = Path(__file__).resolve().parents[1]


def test_even_samples_are_trimesh_s_and_seeded():
    mesh = trimesh.creation.box([0.1, 0.2, 0.3])
    pts, face = even_surface_samples(mesh, 300, seed=0)
    ref, ref_face = trimesh.sample.sample_surface_even(mesh, 300, seed=0)
    np.testing.assert_array_equal(pts, ref)
    np.testing.assert_array_equal(face, ref_face)
    assert pts.shape[1] == 3 and len(face) == len(pts)


def test_trimesh_sampling_message_goes_to_the_log_not_the_terminal(caplog):
    thin = trimesh.creation.cylinder(radius=0.001, height=0.5)
    with caplog.at_level(logging.INFO, logger="kbtool"):
        pts, _ = even_surface_samples(thin, 300)
    assert len(pts) < 300
    mine = [r for r in caplog.records if r.name == "kbtool.vision.even_samples"]
    assert mine and "only got" in mine[0].getMessage() and mine[0].levelno == logging.INFO
    assert not [r for r in caplog.records if r.name.startswith("trimesh")]


def test_no_sampling_message_on_the_terminal_of_a_process_without_logging():
    code = (
        "import trimesh\n"
        "from kbtool.vision.even_samples import even_surface_samples\n"
        "thin = trimesh.creation.cylinder(radius=0.001, height=0.5)\n"
        "print(len(even_surface_samples(thin, 300)[0]))\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO)
    assert r.returncode == 0 and int(r.stdout) < 300
    assert "only got" not in r.stderr


def test_kbtool_never_calls_trimesh_s_even_sampler_directly():
    for path in (REPO / "kbtool").rglob("*.py"):
        if path.name != "even_samples.py":
            assert "sample_surface_even(" not in path.read_text(), path
