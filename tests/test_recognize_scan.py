"""``recognize_scan`` and ``kbtool recognize-scan``: a model mesh found in a PLY scan."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from kbtool.cli.app import app
from kbtool.geometry.transforms import make_transform, rotation_angle
from kbtool.tasks.recognize_scan import ScanRequest, recognize_scan

from .cloud_fixtures import T_TRUE, l_shape, scene

runner = CliRunner()
#: The model file's frame sits 0.2 m from the mesh's middle: the report must undo the centring.
FILE_OFFSET = np.array([0.2, -0.1, 0.05])


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("scan")
    mesh = l_shape()
    pts = scene(mesh) * 1000.0  # the scan in millimetres
    head = f"ply\nformat ascii 1.0\nelement vertex {len(pts)}\n"
    head += "property float x\nproperty float y\nproperty float z\nend_header\n"
    (root / "scan.ply").write_text(head + "\n".join(" ".join(f"{v:.3f}" for v in p) for p in pts))
    moved = mesh.copy()
    moved.apply_translation(FILE_OFFSET)
    moved.apply_scale(1000.0)
    moved.export(root / "model.stl")
    # the file frame's pose in the scan: the middle's pose, moved back by the offset
    return root, T_TRUE @ make_transform(None, -FILE_OFFSET)


def test_the_pose_is_in_the_model_files_frame(files):
    pytest.importorskip("open3d")
    root, T_file = files
    report = recognize_scan(ScanRequest(root / "scan.ply", root / "model.stl", scale=0.001,
                                        near=(0.07, -0.01, 0.62), spread=0.05))  # fmt: skip
    T = report.T_scan_model
    assert np.linalg.norm(T[:3, 3] - T_file[:3, 3]) < 0.005
    assert np.degrees(rotation_angle(T[:3, :3].T @ T_file[:3, :3])) < 3.0
    assert report.recognized, report.reason
    assert report.hypotheses and report.cpu_seconds > 0


def test_cli_prints_json_and_exits_by_the_verdict(files):
    pytest.importorskip("open3d")
    root, T_file = files
    args = ["recognize-scan", str(root / "scan.ply"), "--model", str(root / "model.stl"),
            "--scale", "0.001", "--format", "json"]  # fmt: skip
    result = runner.invoke(app, args)
    data = json.loads(result.stdout)
    assert result.exit_code == (0 if data["recognized"] else 1)
    phases = [x.split(" (")[0] for x in result.stderr.splitlines() if x.startswith("kbtool: ")]
    assert phases == [
        "kbtool: reading the scan and the model: 0/3",
        "kbtool: building the model: 1/3",
        "kbtool: searching: 2/3",
        "kbtool: searching: 3/3",
    ]  # piped: one line per phase, none silent
    assert np.linalg.norm(np.asarray(data["T_scan_model"])[:3, 3] - T_file[:3, 3]) < 0.005


def test_cli_bad_near_is_a_usage_error(files):
    root, _ = files
    result = runner.invoke(app, ["recognize-scan", str(root / "scan.ply"), "--model",
                                 str(root / "model.stl"), "--near", "1,2"])  # fmt: skip
    assert result.exit_code == 2 and "--near" in result.stderr


def test_a_missing_scan_is_a_located_error(tmp_path):
    result = runner.invoke(app, ["recognize-scan", str(tmp_path / "no.ply"), "--model", "m.stl"])
    assert result.exit_code == 1 and "no.ply" in result.stderr


def test_recognize_scan_scale_that_overflows_or_inflates_is_a_usage_error():
    import numpy as np

    from kbtool.errors import UsageError
    from kbtool.tasks.recognize_scan import check_scaled

    box = np.array([[0.0, 0, 0], [0.1, 0.1, 0.1]])
    check_scaled(box, box, 1.0)
    with np.errstate(over="ignore"):
        for scan, model in ((box * 1e308 * 1e3, box), (box, box * 1e308 * 1e3), (box, box * 1e4)):
            with pytest.raises(UsageError) as e:
                check_scaled(scan, model, 1e308)
            assert e.value.code == "bad-scale"
