"""kbtool learn-histogram through CliRunner: writes, round-trips, and refuses bad input."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from kbtool.cli.app import app
from kbtool.knowledge.validate import validate
from kbtool.sensors.images import write_color, write_mask

from .conftest import SAMPLE

runner = CliRunner()


def tree_digest(folder):
    h = hashlib.sha256()
    for p in sorted(folder.rglob("*")):
        if p.is_file():
            h.update(str(p.relative_to(folder)).encode())
            h.update(p.read_bytes())
    return h.hexdigest()


def test_pose_from_set_round_trips_and_keeps_comments(kitchen_copy, tmp_path):
    obj = kitchen_copy / "objects" / "cup.yaml"
    before = obj.read_text()
    plot = tmp_path / "cup.png"
    r = runner.invoke(
        app,
        [
            "learn-histogram",
            "cup",
            "--kb",
            str(kitchen_copy),
            "--pose-from",
            str(SAMPLE),
            "--condition",
            "spotlight",
            "--plot",
            str(plot),
            "--format",
            "json",
        ],
    )
    assert r.exit_code == 0, r.output
    data = json.loads(r.stdout)
    assert data["object_edited"] and data["separability"] > 0.5
    assert set(data["distances"]) == {"normal", "dim_warm"}
    after = obj.read_text()
    # one line more, everything else (comments included) unchanged
    assert after.splitlines() == [
        *before.splitlines()[
            : before.splitlines().index(
                "      - {name: dim_warm, file: ../histograms/cup.dim_warm.yaml}"
            )
            + 1
        ],
        "      - {name: spotlight, file: ../histograms/cup.spotlight.yaml}",
        *before.splitlines()[
            before.splitlines().index(
                "      - {name: dim_warm, file: ../histograms/cup.dim_warm.yaml}"
            )
            + 1 :
        ],
    ]
    assert "# The cup of the paper's experiments" in after
    report = validate(kitchen_copy)
    assert report.diagnostics == [], [d.format() for d in report.diagnostics]
    assert (kitchen_copy / "histograms" / "cup.spotlight.yaml").is_file()
    assert plot.is_file()
    # learning the same condition again rewrites the sidecar only
    r = runner.invoke(
        app,
        [
            "learn-histogram",
            "cup",
            "--kb",
            str(kitchen_copy),
            "--pose-from",
            str(SAMPLE),
            "--condition",
            "spotlight",
        ],
    )
    assert r.exit_code == 0 and obj.read_text() == after


def test_masks_and_roi(kitchen_copy, tmp_path):
    img = np.zeros((60, 80, 3), np.uint8)
    img[10:40, 20:50] = (30, 30, 200)
    write_color(tmp_path / "a.png", img)
    mask = np.zeros((60, 80), bool)
    mask[10:40, 20:50] = True
    write_mask(tmp_path / "a_mask.png", mask)
    r = runner.invoke(
        app,
        [
            "learn-histogram",
            "tea_bottle",
            "--kb",
            str(kitchen_copy),
            str(tmp_path / "a.png"),
            "--mask",
            str(tmp_path / "a_mask.png"),
            "--condition",
            "red_test",
        ],
    )
    assert r.exit_code == 0, r.output
    r = runner.invoke(
        app,
        [
            "learn-histogram",
            "tea_bottle",
            "--kb",
            str(kitchen_copy),
            str(tmp_path / "a.png"),
            "--roi",
            "20,10,30,30",
            "--condition",
            "red_test",
        ],
    )
    assert r.exit_code == 0, r.output
    assert validate(kitchen_copy).ok


@pytest.mark.parametrize(
    "case",
    ["mask_size", "empty_mask", "unreadable", "unknown_object", "roi_outside", "two_sources"],
)
def test_bad_input_leaves_the_knowledge_unchanged(kitchen_copy, tmp_path, case):
    img = np.zeros((60, 80, 3), np.uint8)
    write_color(tmp_path / "a.png", img)
    write_mask(tmp_path / "small.png", np.ones((30, 40), bool))
    write_mask(tmp_path / "empty.png", np.zeros((60, 80), bool))
    (tmp_path / "broken.png").write_bytes(b"\x89PNG\r\n\x1a\nnot really")
    base = ["learn-histogram", "cup", "--kb", str(kitchen_copy)]
    args = {
        "mask_size": [*base, str(tmp_path / "a.png"), "--mask", str(tmp_path / "small.png")],
        "empty_mask": [*base, str(tmp_path / "a.png"), "--mask", str(tmp_path / "empty.png")],
        "unreadable": [*base, str(tmp_path / "broken.png"), "--roi", "0,0,10,10"],
        "unknown_object": [
            "learn-histogram",
            "mugg",
            "--kb",
            str(kitchen_copy),
            str(tmp_path / "a.png"),
            "--roi",
            "0,0,10,10",
        ],
        "roi_outside": [*base, str(tmp_path / "a.png"), "--roi", "70,50,20,20"],
        "two_sources": [
            *base,
            str(tmp_path / "a.png"),
            "--roi",
            "0,0,5,5",
            "--mask",
            str(tmp_path / "small.png"),
        ],
    }[case]
    digest = tree_digest(kitchen_copy)
    r = runner.invoke(app, args)
    assert r.exit_code in (1, 2), r.output
    assert "kbtool: error:" in r.stderr and "Traceback" not in r.output
    expect = {
        "mask_size": "mask is 40x30 but the image is 80x60",
        "empty_mask": "empty",
        "unreadable": "broken.png",
        "unknown_object": "unknown object 'mugg'",
        "roi_outside": "not inside the 80x60 image",
        "two_sources": "exactly one",
    }[case]
    assert expect in r.stderr
    assert tree_digest(kitchen_copy) == digest


def test_issue12_item12_pose_from_a_set_whose_truth_lacks_the_object(kitchen_copy, tmp_path):
    """The ground truth has no cup: refused, and nothing written (not the nominal pose)."""
    import shutil

    s = tmp_path / "set"
    shutil.copytree(SAMPLE, s)
    gt = json.loads((s / "scene_gt.json").read_text())
    cup_id = 1
    gt = {
        k: [g for g in v if g.get("instance") != "cup" and g["obj_id"] != cup_id]
        for k, v in gt.items()
    }
    (s / "scene_gt.json").write_text(json.dumps(gt))
    before = tree_digest(kitchen_copy)
    r = runner.invoke(
        app,
        [
            "learn-histogram",
            "cup",
            "--kb",
            str(kitchen_copy),
            "--pose-from",
            str(s),
            "--condition",
            "spotlight",
            "--format",
            "json",
        ],
    )
    assert r.exit_code == 2, r.output
    err = json.loads(r.stdout)["error"]
    assert err["code"] == "not-in-ground-truth" and err["path"].endswith("scene_gt.json")
    assert tree_digest(kitchen_copy) == before


@pytest.mark.parametrize(
    "args,key",
    [
        (["--roi", "1,2,nan,inf"], "--roi"),
        (["--roi", "1,2,3"], "--roi"),
        (["--roi", "1.5,2,3,4"], "--roi"),
        (["--roi", "1,2,0,4"], "--roi"),
        (["--roi", "1,2," + "9" * 5000 + ",4"], "--roi"),
        (["--roi", "1,2,3,4", "--condition", "../../etc/x"], "--condition"),
        (["--roi", "1,2,3,4", "--condition", ""], "--condition"),
        (["--roi", "1,2,3,4", "--condition", "a b"], "--condition"),
        (["--roi", "1,2,3,4", "--condition", "x" * 65], "--condition"),
        (["--roi", "1,2,3,4", "--condition", "nul\x01"], "--condition"),
        (["--roi", "1,2,3,4", "--bins", "16,nan,1"], "--bins"),
    ],
)
def test_issue12_item9_odd_roi_bins_and_condition_are_located(kitchen_copy, tmp_path, args, key):
    img = tmp_path / "a.png"
    write_color(img, np.zeros((20, 20, 3), np.uint8))
    before = tree_digest(kitchen_copy)
    r = runner.invoke(
        app,
        ["learn-histogram", "cup", str(img), "--kb", str(kitchen_copy), *args, "--format", "json"],
    )
    assert r.exit_code == 2, r.output
    err = json.loads(r.stdout)["error"]
    assert err["key"] == key and err["code"] and err["hint"] is not None
    assert "Traceback" not in r.output and "kbtool: error:" in r.stderr
    assert tree_digest(kitchen_copy) == before


def _sample_with_clutter_in_front_of(tmp_path, instance="cup"):
    """The sample set with something unknown 30 % nearer over half of the object's pixels."""
    import shutil

    import numpy as np
    from PIL import Image

    copy = tmp_path / "cluttered"
    shutil.copytree(SAMPLE, copy)
    gt = json.loads((copy / "scene_gt.json").read_text())
    for im, poses in gt.items():
        k = next(i for i, g in enumerate(poses) if g.get("instance") == instance)
        mask = np.asarray(Image.open(copy / "mask_visib" / f"{int(im):06d}_{k:06d}.png")) > 0
        rows = np.flatnonzero(mask.any(axis=1))
        mask[rows[len(rows) // 2] :] = False  # the upper half of the object
        path = copy / "depth" / f"{int(im):06d}.png"
        depth = np.asarray(Image.open(path)).astype(np.float64)
        depth[mask] *= 0.7
        Image.fromarray(depth.astype(np.uint16)).save(path)
    return copy


def test_learn_histogram_pose_from_warns_when_unknown_clutter_is_in_the_mask(
    kitchen_copy, tmp_path
):
    def learn(images):
        r = runner.invoke(
            app,
            ["learn-histogram", "cup", "--kb", str(kitchen_copy), "--pose-from", str(images)]
            + ["--condition", "spotlight", "--format", "json"],
        )
        assert r.exit_code == 0, r.output
        return json.loads(r.stdout)["warnings"]

    assert not any("does not fit" in w for w in learn(SAMPLE))
    warnings = [w for w in learn(_sample_with_clutter_in_front_of(tmp_path)) if "does not fit" in w]
    assert len(warnings) == 1 and "10 of 10 training images" in warnings[0]


def test_learning_switches_on_a_colour_cue_that_was_off_and_says_so(kitchen_copy, tmp_path):
    from kbtool.knowledge.validate import validate

    obj = kitchen_copy / "objects" / "tea_bottle.yaml"
    text = obj.read_text()
    assert "  color:\n    enabled: true\n" in text
    obj.write_text(text.replace("  color:\n    enabled: true\n", "  color:\n    enabled: false\n"))
    img = np.zeros((60, 80, 3), np.uint8)
    img[10:40, 20:50] = (30, 30, 200)
    write_color(tmp_path / "a.png", img)
    mask = np.zeros((60, 80), bool)
    mask[10:40, 20:50] = True
    write_mask(tmp_path / "a_mask.png", mask)
    args = ["learn-histogram", "tea_bottle", "--kb", str(kitchen_copy), str(tmp_path / "a.png")]
    r = runner.invoke(app, [*args, "--mask", str(tmp_path / "a_mask.png"), "--condition", "lab"])
    assert r.exit_code == 0, r.output
    assert "switched on the colour cue of 'tea_bottle'" in r.output
    after = obj.read_text()
    assert "  color:\n    enabled: true\n" in after and "{name: lab, file:" in after
    assert after.count("\n") == text.count("\n") + 1  # one line more, the rest as it was
    assert validate(kitchen_copy).exit_code() == 0
    # learning again under the same cue (now on) says nothing about switching
    r = runner.invoke(app, [*args, "--mask", str(tmp_path / "a_mask.png"), "--condition", "lab"])
    assert r.exit_code == 0 and "switched on" not in r.output


def test_a_colour_cue_awaiting_its_first_histogram_is_a_warning(kitchen_copy):
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.knowledge.validate import validate
    from kbtool.vision.cue_models import build_models

    obj = kitchen_copy / "objects" / "cup.yaml"
    text = obj.read_text()
    start = text.index("    conditions:\n")
    end = text.index("  # A plain cylinder")
    obj.write_text(text[:start] + text[end:])
    report = validate(kitchen_copy)
    waiting = [d for d in report.diagnostics if d.code == "no-histogram"]
    assert report.exit_code() == 0 and len(waiting) == 1
    assert "awaits its first histogram" in waiting[0].problem
    models = build_models(load_knowledge(kitchen_copy), "cup")  # loads; colour left out
    assert models.color is None and models.shape is not None
