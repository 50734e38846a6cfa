"""PLY range scans: ASCII and binary vertices read in metres; bad files give a diagnostic."""

from __future__ import annotations

import random
from datetime import timedelta
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kbtool.errors import FileTooLargeError, InputFileError, KbError, UsageError
from kbtool.io.limits import Limits
from kbtool.sensors.point_cloud import read_point_cloud

POINTS = np.array([[-160.32, 129.02, -588.31], [1.5, 2.25, -3.0], [0.0, -7.0, 12.5]])
NORMALS = np.array([[0.0, 0.0, 1.0], [0.6, 0.8, 0.0], [-1.0, 0.0, 0.0]])
OPENCV_SCAN = Path("/usr/share/doc/opencv-doc/examples/surface_matching/data/rs1_normals.ply")


def _header(fmt: str, n: int, normals: bool = True, faces: int = 0) -> str:
    props = "".join(f"property float {a}\n" for a in ("x", "y", "z"))
    if normals:
        props += "".join(f"property float {a}\n" for a in ("nx", "ny", "nz"))
    face = f"element face {faces}\nproperty list uchar int vertex_indices\n" if faces else ""
    return f"ply\nformat {fmt} 1.0\ncomment test\nelement vertex {n}\n{props}{face}end_header\n"


def _ascii() -> bytes:
    rows = "".join(
        " ".join(f"{v:g}" for v in (*p, *n)) + " \n" for p, n in zip(POINTS, NORMALS, strict=True)
    )
    return (_header("ascii", 3, faces=1) + rows + "3 0 1 2\n").encode()


def _binary(order: str = "<") -> bytes:
    fmt = "binary_little_endian" if order == "<" else "binary_big_endian"
    data = np.hstack([POINTS, NORMALS]).astype(order + "f4").tobytes()
    return _header(fmt, 3).encode() + data


@pytest.mark.parametrize("make", [_ascii, _binary, lambda: _binary(">")])
def test_reads_vertices_in_metres(tmp_path, make):
    path = tmp_path / "scan.ply"
    path.write_bytes(make())
    cloud = read_point_cloud(path, scale=0.001)
    np.testing.assert_allclose(cloud.points, POINTS * 0.001, rtol=1e-6)
    assert cloud.normals is not None
    np.testing.assert_allclose(cloud.normals, NORMALS, rtol=1e-6)


def test_reads_a_real_scan_when_installed():
    if not OPENCV_SCAN.is_file():
        pytest.skip("Debian's opencv-doc is not installed")
    cloud = read_point_cloud(OPENCV_SCAN, scale=0.001)
    assert cloud.points.shape == (114373, 3)
    np.testing.assert_allclose(cloud.points[0], [-0.16032, 0.12902, -0.58831])
    assert np.all(np.abs(cloud.points) < 1.0)  # metres, not millimetres


def test_without_normals_there_are_none(tmp_path):
    path = tmp_path / "scan.ply"
    path.write_bytes(_header("ascii", 1, normals=False).encode() + b"1 2 3\n")
    cloud = read_point_cloud(path)
    assert cloud.normals is None and cloud.points.tolist() == [[1.0, 2.0, 3.0]]


@pytest.mark.parametrize(
    "data,match",
    [
        (b"not a ply", "not a PLY"),
        (_ascii().replace(b"element vertex 3", b"element vertex 5"), "vertex data|fewer than 5"),
        (_binary()[:-7], "too short"),
        (_ascii().replace(b"-588.31", b"nan"), "NaN"),
        (_ascii().replace(b"property float y\n", b""), "x, y, z"),
        (_ascii().replace(b"format ascii", b"format weird"), "unknown PLY format"),
        (_ascii().replace(b"element vertex 3", b"element vertex 0"), "no vertices"),
    ],
)
def test_bad_files_are_located_diagnostics(tmp_path, data, match):
    path = tmp_path / "bad.ply"
    path.write_bytes(data)
    with pytest.raises(InputFileError, match=match) as e:
        read_point_cloud(path)
    assert e.value.path == path


def test_caps_are_checked_before_reading(tmp_path):
    path = tmp_path / "scan.ply"
    path.write_bytes(_ascii())
    with pytest.raises(FileTooLargeError):
        read_point_cloud(path, limits=Limits(max_mesh_vertices=2))
    with pytest.raises(FileTooLargeError):
        read_point_cloud(path, limits=Limits(max_mesh_bytes=100))
    with pytest.raises(UsageError):
        read_point_cloud(path, scale=float("nan"))


def _mutate(data: bytes, r: random.Random) -> bytes:
    b = bytearray(data)
    for _ in range(1 + r.randrange(5)):
        pos = r.randrange(len(b) + 1)
        kind = r.randrange(4)
        if kind == 0:
            b[pos:pos] = r.choice(
                [b"nan ", b"1e400 ", b"-", b"\n", b"element vertex 99\n", b"\xff"]
            )
        elif kind == 1:
            del b[pos : pos + 1 + r.randrange(30)]
        elif kind == 2 and b:
            b[min(pos, len(b) - 1)] = r.randrange(256)
        else:
            b = b.replace(b"float", r.choice([b"uchar", b"double", b"list", b"flt"]), 1)
    return bytes(b)


@settings(max_examples=300, deadline=timedelta(seconds=5), derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip
@given(st.integers(0, 2**32 - 1), st.sampled_from(["ascii", "le", "be"]))
def test_fuzz_reader(tmp_path, seed, kind):
    base = {"ascii": _ascii, "le": _binary, "be": lambda: _binary(">")}[kind]()
    path = tmp_path / "fuzz.ply"
    path.write_bytes(_mutate(base, random.Random(seed)))
    try:
        cloud = read_point_cloud(path)
    except KbError:
        return
    assert cloud.points.ndim == 2 and cloud.points.shape[1] == 3 and len(cloud.points) > 0
    assert np.isfinite(cloud.points).all()
