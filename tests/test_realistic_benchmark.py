"""The realistic benchmark's pure parts: scene layout, Kinect-like depth noise, BOP writing.

The Blender side (``benchmarks/realistic/blender_scene.py``) is only imported when
``bpy`` is installed; everything else runs without it.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from benchmarks.realistic import bop_writer, depth_noise, layout


def _projector_shadow_reference(depth: np.ndarray, fx: float, b: float) -> np.ndarray:
    """One pixel at a time: shadowed if any pixel to its right lands at or left of it."""
    H, W = depth.shape
    out = np.zeros((H, W), bool)
    for v in range(H):
        for u in range(W):
            if depth[v, u] <= 0:
                continue
            up = u - fx * b / depth[v, u]
            for j in range(u + 1, W):
                if depth[v, j] > 0 and j - fx * b / depth[v, j] <= up + 1e-9:
                    out[v, u] = True
                    break
    return out


# ---- layout -------------------------------------------------------------------------


def test_objects_stand_on_the_counter_top_apart_and_in_sight() -> None:
    rng = np.random.default_rng(3)
    cx, cy = layout.COUNTER_XY
    hx, hy = layout.COUNTER_SIZE[0] / 2, layout.COUNTER_SIZE[1] / 2
    for _ in range(20):
        poses = layout.place_objects(rng)
        assert set(poses) == {*layout.TARGETS, *layout.CLUTTER}
        for name, T in poses.items():
            x, y, z = T[:3, 3]
            r = layout.FOOTPRINT[name]
            assert z == layout.COUNTER_TOP
            assert cx - hx < x - r and x + r < cx + hx and cy - hy < y - r and y + r < cy + hy
            np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-12)
        names = list(poses)
        for i, a in enumerate(names):
            for b in names[i + 1 :]:
                gap = np.linalg.norm(poses[a][:2, 3] - poses[b][:2, 3])
                assert gap > layout.FOOTPRINT[a] + layout.FOOTPRINT[b]
        xy = {n: (T[0, 3], T[1, 3]) for n, T in poses.items()}
        assert layout._targets_in_sight(xy)


def test_in_sight_rejects_clutter_in_front_of_a_target() -> None:
    xy = {
        "cup": (0.9, 0.6),
        "tea_bottle": (0.9, 0.9),
        "red_mug": (0.85, 0.62),
        "red_can": (1.2, 0.3),
        "red_bowl": (1.2, 1.1),
    }
    assert not layout._targets_in_sight(xy)
    xy["red_mug"] = (1.0, 0.62)  # behind the cup: seen past
    assert layout._targets_in_sight(xy)


def test_camera_sequence_looks_at_the_targets_from_in_front() -> None:
    scene = layout.draw_scene(np.random.default_rng(5), 6)
    assert scene.cameras.shape == (6, 4, 4)
    target = (scene.poses["cup"][:3, 3] + scene.poses["tea_bottle"][:3, 3]) / 2
    K = layout.intrinsics(320, 240)
    for T in scene.cameras:
        np.testing.assert_allclose(np.linalg.det(T[:3, :3]), 1.0, atol=1e-9)
        assert T[0, 3] < layout.COUNTER_XY[0] - layout.COUNTER_SIZE[0] / 2  # in front
        for name in layout.TARGETS:
            p = np.linalg.inv(T) @ scene.poses[name] @ [0, 0, 0.05, 1]
            u, v = (K @ p[:3])[:2] / p[2]
            assert p[2] > 0.3 and 0 < u < 320 and 0 < v < 240
    assert np.linalg.norm(scene.cameras[-1][:3, 3] - scene.cameras[0][:3, 3]) > 0.2
    assert target[2] == pytest.approx(layout.COUNTER_TOP)


def test_layout_is_seeded_and_the_prior_is_exactly_5cm_3deg_wrong() -> None:
    a = layout.draw_scene(np.random.default_rng(11), 3)
    b = layout.draw_scene(np.random.default_rng(11), 3)
    np.testing.assert_array_equal(a.cameras, b.cameras)
    np.testing.assert_array_equal(a.prior_offset, b.prior_offset)
    assert np.linalg.norm(a.prior_offset[:3]) == pytest.approx(0.05)
    assert np.linalg.norm(a.prior_offset[3:]) == pytest.approx(3.0)
    spec = json.loads(json.dumps(layout.scene_spec(a, "dim", 160, 120, 8)))
    assert spec["light"]["name"] == "dim" and np.array(spec["cameras"]).shape == (3, 4, 4)
    assert spec["K"][0][0] == pytest.approx(112.5)  # 450 px at 640 px wide


# ---- depth noise --------------------------------------------------------------------


def test_projector_shadow_matches_the_reference() -> None:
    rng = np.random.default_rng(0)
    depth = np.full((6, 40), 1.5)
    depth[:, 15:22] = 0.7  # a near box casts a shadow on the wall to its left
    depth += rng.uniform(0, 0.01, depth.shape)
    depth[2, 5] = 0.0  # no depth: shadows nothing
    fast = depth_noise.projector_shadow(depth, 100.0, 0.075)
    np.testing.assert_array_equal(fast, _projector_shadow_reference(depth, 100.0, 0.075))
    assert fast[:, 10:15].all() and not fast[:, :5].any() and not fast[:, 15:22].any()


def test_kinect_noise_grows_with_distance_and_zero_stays_zero() -> None:
    K = layout.intrinsics(160, 120)
    labels = np.zeros((120, 160), int)
    stds = []
    for z in (1.0, 2.5):
        flat = np.full((120, 160), z)
        flat[:5] = 0.0
        out = depth_noise.kinect_depth(flat, labels, K, np.random.default_rng(1))
        assert out.dtype == np.float32 and (out[:5] == 0).all()
        valid = out[10:-10, 10:-10]
        assert (valid > 0).mean() > 0.95  # only speckle drops on a flat wall
        stds.append(float(np.std(valid[valid > 0] - z)))
        # every value lies on the 1/8 px disparity grid of the IR camera
        p = depth_noise.KinectNoise()
        d = p.f_ir * p.projector_baseline / valid[valid > 0]
        np.testing.assert_allclose(d * 8, np.round(d * 8), atol=1e-3)
    assert 0.0005 < stds[0] < 0.004 and stds[1] > 2 * stds[0]


def test_kinect_drops_glass_grazing_and_out_of_range() -> None:
    K = layout.intrinsics(160, 120)
    depth = np.full((120, 160), 1.2)
    labels = np.zeros((120, 160), int)
    labels[40:80, 60:100] = 2
    depth[:, :20] = 0.3  # too near
    noise = depth_noise.KinectNoise(label_dropout={2: 0.6})
    out = depth_noise.kinect_depth(depth, labels, K, np.random.default_rng(2), noise)
    assert (out[:, :20] == 0).all()
    assert 0.5 < (out[40:80, 60:100] == 0).mean() < 0.7


def test_incidence_cosine_of_a_tilted_plane() -> None:
    K = layout.intrinsics(160, 120)
    v, u = np.mgrid[0:120, 0:160].astype(float)
    x, y = (u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1]
    for a in (0.0, 2.0, 8.0):  # the plane z = 1 + a * Y (camera frame) [m]
        z = 1.0 / (1.0 - a * y)
        ok = (1.0 - a * y) > 0.3
        expected = np.abs(1.0 - a * y) / (np.sqrt(1 + a * a) * np.sqrt(x * x + y * y + 1))
        got = depth_noise.incidence_cosine(np.where(ok, z, 0.0), K)
        inner = ok.copy()
        inner[:5] = inner[-5:] = False
        inner[:, :5] = inner[:, -5:] = False
        inner[1:] &= ok[:-1]
        inner[:-1] &= ok[1:]
        np.testing.assert_allclose(got[inner], expected[inner], atol=0.02)


# ---- BOP writing --------------------------------------------------------------------


def test_write_sets_round_trips_through_kbtool_readers(tmp_path) -> None:
    from kbtool.sensors.image_sets import Frame, open_image_set
    from kbtool.vision.self_localization import offset_camera

    rng = np.random.default_rng(4)
    scene = layout.draw_scene(rng, 2)
    K = layout.intrinsics(64, 48)
    frames = []
    for T in scene.cameras:
        labels = np.zeros((48, 64), np.uint8)
        labels[10:20, 10:20] = 1
        frames.append(
            {
                "left": rng.integers(0, 255, (48, 64, 3), dtype=np.uint8),
                "right": rng.integers(0, 255, (48, 64, 3), dtype=np.uint8),
                "depth": rng.uniform(0.6, 2.0, (48, 64)).astype(np.float32),
                "labels": labels,
                "T_world_cam": T,
            }
        )
    sets = bop_writer.write_sets(
        tmp_path,
        frames,
        K,
        layout.BASELINE,
        scene.poses,
        layout.TARGETS,
        scene.prior_offset,
        {"test": True},
    )
    for name, d in sets.items():
        got = [f for f in open_image_set(d) if isinstance(f, Frame)]
        assert len(got) == 2
        for f, src in zip(got, frames, strict=True):
            np.testing.assert_allclose(f.T_world_cam, src["T_world_cam"], atol=1e-9)
            world = {g.instance: f.T_world_cam @ g.T_m2c for g in f.gt}
            for inst in layout.TARGETS:
                np.testing.assert_allclose(world[inst], scene.poses[inst], atol=1e-6)
            if name == "rgbd":
                np.testing.assert_allclose(f.depth, src["depth"], atol=1e-4)
        prior = json.loads((d / "camera_prior.json").read_text())
        off = np.array(prior["offset_m_deg"])
        c = prior["cameras"]["0"]
        T_cw = np.eye(4)
        T_cw[:3, :3] = np.reshape(c["cam_R_w2c"], (3, 3))
        T_cw[:3, 3] = np.array(c["cam_t_w2c"]) / 1000.0
        # the recorded prior is the one kbtool's --camera-prior-offset makes
        expected = offset_camera(frames[0]["T_world_cam"], (*off[:3], *np.radians(off[3:])))
        np.testing.assert_allclose(np.linalg.inv(T_cw), expected, atol=1e-9)
    rig = (sets["stereo"] / "right.yaml").read_text()
    assert repr(float(-K[0, 0] * layout.BASELINE)) in rig


def test_depth_png_units_and_clipping() -> None:
    d = np.array([[0.0, 1.0, 7.0]])
    np.testing.assert_array_equal(bop_writer.depth_png(d), [[0, 10000, 65535]])


def test_blender_camera_pose_flips_to_blender_axes() -> None:
    pytest.importorskip("bpy")
    from benchmarks.realistic import blender_scene

    T = layout.look_at(np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 1.0]))
    M = np.array(blender_scene.blender_pose(T))
    np.testing.assert_allclose(-M[:3, 2], [1.0, 0.0, 0.0], atol=1e-9)  # looks along -z
    np.testing.assert_allclose(M[:3, 1], [0.0, 0.0, 1.0], atol=1e-9)  # y up


def test_the_figures_say_why_a_frame_was_withheld():
    from benchmarks.realistic.run import object_figures, withheld_because

    noise = "a second hypothesis at [1.1, 0.5, 0.9] scores 0.46 of the estimate (> 0.1; per cue"
    within = f"{noise}; against each cue's noise: shape -0.36 +- 0.16 (within noise))"
    missing = f"{noise}; against each cue's noise: shape missing (no depth under one hypothesis)"
    liked = f"{noise}; against each cue's noise: color +0.87 +- 0.28 (prefers the rival)"
    assert withheld_because(within) == "rival, every cue within noise"
    assert withheld_because(missing) == "rival, shape missing"
    assert withheld_because(liked) == "rival"
    assert withheld_because("position std 0.028 m > 0.015 m") == "other"
    T = np.eye(4)
    result = {
        "frames": [
            {
                "objects": [
                    {"instance": n, "T_world_object": T.tolist(), "recognized": r, "reason": why}
                    for n in ("cup", "tea_bottle")
                ]
            }
            for r, why in ((True, ""), (False, within), (False, within))
        ]
    }
    fig = object_figures(result, {"cup": T, "tea_bottle": T})
    assert fig["cup"]["withheld_because"] == {"rival, every cue within noise": 2}
    assert fig["cup"]["recognized_and_right_pct"] == pytest.approx(33.3)
    assert fig["cup"]["confident_over_3cm"] == 0
