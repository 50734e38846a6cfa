"""docs/simulate_figure.py: the simulation figure, composed from a simulate --out folder."""

from __future__ import annotations

import importlib.util
import json

import numpy as np
from PIL import Image

from .conftest import REPO


def load_script():
    spec = importlib.util.spec_from_file_location(
        "simulate_figure", REPO / "docs/simulate_figure.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def fake_run(root, moments):
    """A simulate --out folder: one step, a 10 fps GIF whose frame k is grey level 10 k."""
    step = root / "01_pour_tea"
    for side in ("left", "right"):
        (step / "camera" / side).mkdir(parents=True)
        Image.new("RGB", (64, 48), (200, 0, 0)).save(step / "camera" / side / "000001.png")
    frames = [Image.new("RGB", (32, 24), (10 * k, 10 * k, 10 * k)) for k in range(25)]
    frames[0].save(step / "simulation.gif", save_all=True, append_images=frames[1:], duration=100)
    keys = [{"label": label, "t": 0.5 * (i + 1)} for i, label in enumerate(moments)]
    (step / "plan.json").write_text(json.dumps({"keyframes": keys}))
    samples = [
        {"t": 0.05 * i, "held": {"cup": {"shift_m": 0.01, "turn_deg": 3.0}}, "pour": None}
        for i in range(50)
    ]
    report = {
        "steps": [{"plan": str(step), "samples": samples, "recognised_error_m": {"cup": 0.001}}]
    }
    (root / "simulation.json").write_text(json.dumps(report))


def test_the_figure_shows_the_frames_at_their_keyframes_and_both_cameras(tmp_path):
    script = load_script()
    fake_run(tmp_path, list(script.MOMENTS))
    image = np.asarray(script.figure(tmp_path))
    w, h = script.TILE
    assert image.shape == (2 * h, 3 * w, 3)
    for i in range(4):  # keyframe i at 0.5 (i + 1) s: frame 5 (i + 1), grey 50 (i + 1)
        r, c = divmod(i, 3)
        assert abs(int(image[r * h + h // 2, c * w + w // 2, 0]) - 50 * (i + 1)) <= 3
        assert image[r * h + 2, c * w + w - 2].max() < 40  # the caption band
    for c in (1, 2):  # the left and right camera images
        assert tuple(image[h + h // 2, c * w + w // 2]) == (200, 0, 0)


def test_the_committed_figure_is_small_enough_for_the_readme():
    path = REPO / "docs/images/simulate_frames.jpg"
    assert path.stat().st_size < load_script().MAX_BYTES
    assert Image.open(path).size == (960, 480)
