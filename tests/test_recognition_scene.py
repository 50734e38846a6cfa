"""kbtool.viewer.recognition_scene: ``kbtool recognize --dump-particles`` frames as primitives."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from kbtool.errors import InputFileError
from kbtool.sensors.image_sets import FrameError, open_image_set
from kbtool.viewer.primitives import Frustum, Mesh, Points, ViewerScene
from kbtool.viewer.recognition_scene import (
    FrameCamera,
    read_particle_dump,
    read_results_folder,
    recognition_scene,
    weight_colors,
)
from tests.conftest import SAMPLE


@pytest.fixture(scope="module")
def frames(cup_results):
    return read_results_folder(cup_results)


def test_frames_carry_camera_estimates_particles_and_points(frames, cup_results):
    data = json.loads((cup_results / "results.json").read_text())
    assert len(frames) == len(data["frames"]) > 1
    for fr, raw in zip(frames, data["frames"], strict=True):
        assert fr.camera is not None and fr.camera.width > 0
        (name, ok, score, T) = fr.estimates[0]
        o = raw["objects"][0]
        # the world estimate agrees with the camera-frame one through the written camera pose
        T_cam_obj = np.eye(4)
        T_cam_obj[:3, :3] = np.reshape(o["R_m2c"], (3, 3))
        T_cam_obj[:3, 3] = o["t_m2c"]
        np.testing.assert_allclose(fr.camera.T_world_cam @ T_cam_obj, T, atol=1e-6)
        pos, w = fr.particles["cup"]
        assert pos.shape == (300, 3) and w.sum() == pytest.approx(1.0, abs=1e-4)
        # the estimate sits inside the particle cloud
        assert np.linalg.norm(pos.mean(0) - T[:3, 3]) < 0.05
        assert fr.feature_points is not None and len(fr.feature_points) > 10


def test_camera_pose_matches_the_image_set(frames):
    truth = {f.im_id: f for f in open_image_set(SAMPLE) if not isinstance(f, FrameError)}
    for fr in frames:
        f = truth[fr.im_id]
        np.testing.assert_allclose(fr.camera.T_world_cam, f.T_world_cam, atol=1e-6)
        np.testing.assert_allclose(fr.camera.K, f.camera.K)


def test_scene_per_frame(kitchen_kb, frames):
    scene = ViewerScene()
    img = np.zeros((480, 640, 3), np.uint8)
    img[..., 2] = 255  # BGR red
    recognition_scene(kitchen_kb, frames, scene, {frames[0].im_id: (img, None)})
    assert scene.frames == [f.im_id for f in frames]
    base = f"/recognition/{frames[0].im_id:06d}"
    cam = scene.find(f"{base}/camera")
    assert isinstance(cam, Frustum) and cam.frame == 0
    K = frames[0].camera.K
    assert cam.fov == pytest.approx(2 * np.arctan(frames[0].camera.height / 2 / K[1, 1]))
    assert cam.image is not None and cam.image.shape[1] <= 320
    assert np.all(cam.image[..., 0] == 255) and np.all(cam.image[..., 2] == 0)  # shown as RGB
    assert scene.find(f"/recognition/{frames[1].im_id:06d}/camera").image is None  # type: ignore
    est = scene.find(f"{base}/estimates/cup")
    assert isinstance(est, Mesh) and est.opacity < 1
    parts = scene.find(f"{base}/particles/cup")
    assert isinstance(parts, Points) and len(parts.colors) == len(parts.points)
    shown = [p.name for p in scene.primitives if p.visible_at(0.0, 1)]
    assert not any(n.startswith(base) for n in shown)


def test_weight_colors_run_from_dark_blue_to_yellow():
    c = weight_colors(np.array([0.0, 0.5, 1.0, 0.25]))
    np.testing.assert_array_equal(c[0], [40, 20, 120])
    np.testing.assert_array_equal(c[2], [250, 230, 30])
    assert c.dtype == np.uint8 and c[1].sum() > c[0].sum()
    assert np.all(weight_colors(np.full(4, 0.25)) == [40, 20, 120])  # flat weights: no NaN


def test_malformed_results_are_located(cup_results, tmp_path):
    dst = tmp_path / "r"
    shutil.copytree(cup_results, dst)
    js = dst / "results.json"
    data = json.loads(js.read_text())
    data["frames"][1]["camera"]["K"][0][0] = None
    js.write_text(json.dumps(data))
    with pytest.raises(InputFileError) as e:
        read_results_folder(dst)
    assert e.value.key == "frames[1].camera.K"
    data["frames"][1]["camera"] = {
        "T_world_cam": np.eye(4).tolist(),
        "K": np.eye(3).tolist(),
        "width": 0,
        "height": 10,
    }
    js.write_text(json.dumps(data))
    with pytest.raises(InputFileError, match="camera size"):
        read_results_folder(dst)
    js.write_text(json.dumps({"frames": "x"}))
    with pytest.raises(InputFileError, match="frames"):
        read_results_folder(dst)
    js.unlink()
    with pytest.raises(InputFileError, match="no results.json"):
        read_results_folder(dst)


def test_bad_particle_dumps(tmp_path):
    p = tmp_path / "d.npz"
    np.savez(p, **{"cup/positions": np.zeros((3, 3)), "cup/weights": np.ones(2)})
    with pytest.raises(InputFileError, match="do not match"):
        read_particle_dump(p)
    np.savez(p, **{"cup/positions": np.full((2, 3), np.nan), "cup/weights": np.ones(2)})
    with pytest.raises(InputFileError, match="non-finite"):
        read_particle_dump(p)
    p.write_bytes(b"not a zip")
    with pytest.raises(InputFileError, match="cannot read"):
        read_particle_dump(p)
    obj = tmp_path / "o.npz"
    np.savez(obj, **{"cup/positions": np.array([None, None], dtype=object)})
    with pytest.raises(InputFileError):
        read_particle_dump(obj)  # object arrays are never unpickled


def test_frame_camera_fov():
    cam = FrameCamera(np.eye(4), np.diag([500.0, 500.0, 1.0]), 640, 480)
    assert cam.fov == pytest.approx(2 * np.arctan(240 / 500))


def _declaring_dump(path, shape, body=b"\0" * 4096):
    """An .npz whose positions header declares ``shape`` float64 but holds only ``body``."""
    import io
    import zipfile

    head = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        head, {"descr": "<f8", "fortran_order": False, "shape": shape}
    )
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("cup/positions.npy", head.getvalue() + body)
        w = io.BytesIO()
        np.lib.format.write_array(w, np.ones(3))
        z.writestr("cup/weights.npy", w.getvalue())


def test_viewer_refuses_oversized_particle_dump(tmp_path):
    """A small dump declaring (1e8, 3) float64 positions (2.4 GB) is refused from its header."""
    import time
    import tracemalloc

    from kbtool.errors import FileTooLargeError
    from kbtool.viewer.recognition_scene import MAX_PARTICLE_DUMP_ARRAY_BYTES

    p = tmp_path / "000000.npz"
    _declaring_dump(p, (100_000_000, 3))
    tracemalloc.start()
    t0 = time.perf_counter()
    with pytest.raises(FileTooLargeError) as e:
        read_particle_dump(p)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert time.perf_counter() - t0 < 2 and peak < 20_000_000
    assert e.value.key == "cup/positions" and e.value.path == p
    assert f"at most {MAX_PARTICLE_DUMP_ARRAY_BYTES / 1e6:,.0f} MB" in str(e.value)
    assert "2,400 MB" in str(e.value)
    assert "(100000000, 3)" in str(e.value)


def test_a_dump_shorter_than_its_header_is_located(tmp_path):
    p = tmp_path / "d.npz"
    _declaring_dump(p, (3, 3), body=b"\0" * 16)
    with pytest.raises(InputFileError, match="cannot read the particle dump") as e:
        read_particle_dump(p)
    assert e.value.path == p


def test_a_dump_of_strings_is_located(tmp_path):
    p = tmp_path / "d.npz"
    np.savez(p, **{"cup/positions": np.array([["a", "b", "c"]]), "cup/weights": np.ones(1)})
    with pytest.raises(InputFileError, match="not real numbers") as e:
        read_particle_dump(p)
    assert e.value.key == "cup/positions"


@pytest.fixture(scope="module")
def good_dump_bytes():
    import io

    buf = io.BytesIO()
    np.savez_compressed(
        buf,
        **{
            "cup/positions": np.zeros((20, 3)),
            "cup/weights": np.full(20, 0.05),
            "feature_points": np.ones((4, 3)),
        },
    )
    return buf.getvalue()


def test_fuzz_particle_dump_reader(good_dump_bytes, tmp_path_factory):
    """Mutated dumps: a result or a located InputFileError, never anything else."""
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    folder = tmp_path_factory.mktemp("fuzz")

    @settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(
        st.lists(
            st.tuples(st.integers(0, len(good_dump_bytes) - 1), st.integers(0, 255)),
            max_size=8,
        ),
        st.integers(0, len(good_dump_bytes)),
    )
    def check(flips, cut):
        data = bytearray(good_dump_bytes[:cut] if cut > 20 else good_dump_bytes)
        for i, b in flips:
            if i < len(data):
                data[i] = b
        p = folder / "d.npz"
        p.write_bytes(bytes(data))
        try:
            particles, pts = read_particle_dump(p)
        except InputFileError as e:
            assert e.path == p
            return
        for pos, w in particles.values():
            assert pos.ndim == 2 and pos.shape[1] == 3 and np.isfinite(pos).all()
            assert w.shape == (len(pos),)

    check()
