"""kbtool.vision.shape_cue: the distance field path against brute force."""

from __future__ import annotations

import numpy as np
import trimesh

from kbtool.geometry.so3 import quat_exp
from kbtool.vision.poses import pose_matrices
from kbtool.vision.shape_cue import (
    DistanceField,
    coverage_log_likelihood,
    coverage_log_likelihood_reference,
    shape_log_likelihood,
    shape_log_likelihood_field_reference,
    shape_log_likelihood_reference,
)


def setup():
    mesh = trimesh.creation.cylinder(radius=0.04, height=0.1, sections=48)
    mesh.apply_translation([0, 0, 0.05])
    rng = np.random.default_rng(0)
    cam = np.array([-0.5, 0.0, 0.5])
    pts, _ = trimesh.sample.sample_surface(mesh, 300, seed=1)
    pts = pts[pts[:, 0] < 0] + rng.normal(0, 0.002, (np.sum(pts[:, 0] < 0), 3))
    n = 60
    pos = np.c_[rng.normal(0, 0.02, (n, 2)), np.zeros(n)]
    q = quat_exp(np.c_[np.zeros((n, 2)), rng.uniform(-3, 3, n)])
    return mesh, cam, pts, pose_matrices(pos, q)


def test_field_matches_brute_force():
    mesh, cam, pts, T = setup()
    field = DistanceField.build(mesh, 0.04)
    # the paper's term alone (support 0): distances agree within the field's resolution
    fast, count = shape_log_likelihood(T, pts, cam, field, 0.01, 0.03, support=0.0)
    ref = shape_log_likelihood_reference(T, pts, cam, mesh, 0.01, 0.03, support=0.0)
    assert np.max(np.abs(fast - ref)) < 0.3
    assert np.corrcoef(fast, ref)[0, 1] > 0.99
    assert count.shape == (len(T),)
    # with the support term, a point flipping across the gate moves the score a little
    fast, _ = shape_log_likelihood(T, pts, cam, field, 0.01, 0.03)
    ref = shape_log_likelihood_reference(T, pts, cam, mesh, 0.01, 0.03)
    assert np.median(np.abs(fast - ref)) < 0.1 and np.corrcoef(fast, ref)[0, 1] > 0.99


def test_depth_noise_weighting_matches_brute_force():
    mesh, cam, pts, T = setup()
    field = DistanceField.build(mesh, 0.04)
    for k in (0.0, 0.02, 0.05):  # sigma_z = k r^2: 0, ~10 mm and ~25 mm at 0.7 m
        fast, _ = shape_log_likelihood(T, pts, cam, field, 0.01, 0.03, support=0.0, depth_noise=k)
        ref = shape_log_likelihood_reference(
            T, pts, cam, mesh, 0.01, 0.03, support=0.0, depth_noise=k
        )
        assert np.max(np.abs(fast - ref)) < 0.3 and np.corrcoef(fast, ref)[0, 1] > 0.99
    # noisier points: the same distances cost less
    quiet, _ = shape_log_likelihood(T, pts, cam, field, 0.01, 0.03, support=0.0)
    noisy, _ = shape_log_likelihood(T, pts, cam, field, 0.01, 0.03, support=0.0, depth_noise=0.05)
    assert np.all(noisy >= quiet - 1e-9) and np.any(noisy > quiet + 0.1)


def test_point_weights_fall_with_the_square_of_the_range():
    from kbtool.vision.shape_cue import point_weights

    w = point_weights(np.array([0.5, 1.0, 2.0]), 0.006, 0.0)
    np.testing.assert_allclose(w, 1.0)
    k = 0.006  # sigma_z = sigma at 1 m
    w = point_weights(np.array([0.0, 1.0, 2.0]), 0.006, k)
    np.testing.assert_allclose(w, [1.0, 0.5, 1.0 / 17.0])


def test_truth_scores_best():
    mesh, cam, pts, T = setup()
    field = DistanceField.build(mesh, 0.04)
    T[0] = np.eye(4)
    ll, _ = shape_log_likelihood(T, pts, cam, field, 0.01, 0.03)
    assert np.argmax(ll) == 0


def test_field_distances():
    mesh = trimesh.creation.box(extents=[0.2, 0.2, 0.2])
    field = DistanceField.build(mesh, 0.05, step=0.004)
    d, n = field.lookup(np.array([[0.13, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0, 0]]))
    assert abs(d[0] - 0.03) < 0.004 and abs(d[1] - 0.1) < 0.004 and np.isinf(d[2])
    np.testing.assert_allclose(n[0], [1, 0, 0], atol=1e-6)


def test_no_points_scores_the_worst():
    mesh, cam, _, T = setup()
    field = DistanceField.build(mesh, 0.04)
    ll, c = shape_log_likelihood(T, np.zeros((0, 3)), cam, field, 0.01, 0.03)
    assert np.all(ll == -(0.03**2) / (2 * 0.01**2)) and np.all(c == 0)


def _seen_cylinder_points(cam, rng):
    """Points a stereo camera measures on the cup: 1.5 mm outside its wall, on the
    faces it sees and a little past the silhouette (where matching spills over)."""
    theta = rng.uniform(0, 2 * np.pi, 400)
    z = rng.uniform(0.005, 0.095, 400)
    normal = np.c_[np.cos(theta), np.sin(theta), np.zeros(400)]
    pts = 0.0415 * normal + np.c_[np.zeros((400, 2)), z]
    ray = pts - cam
    return pts[np.einsum("ij,ij->i", normal, ray) / np.linalg.norm(ray, axis=1) < 0.15]


def test_the_true_pose_scores_best_along_the_line_of_sight():
    """Points at the silhouette count at the true pose (faces a little past grazing
    are facing), so the best pose along the line of sight is the true one."""
    mesh, _, _, _ = setup()
    field = DistanceField.build(mesh, 0.04)
    cam = np.array([-0.9, 0.0, 0.6])
    pts = _seen_cylinder_points(cam, np.random.default_rng(3))
    offsets = np.linspace(-0.02, 0.02, 41)
    T = np.repeat(np.eye(4)[None], len(offsets), axis=0)
    T[:, 0, 3] = offsets  # along the floor direction from the camera to the cup
    ll, count = shape_log_likelihood(T, pts, cam, field, 0.006, 0.03)
    ref = shape_log_likelihood_reference(T, pts, cam, mesh, 0.006, 0.03)
    assert abs(offsets[np.argmax(ll)]) <= 0.003 and abs(offsets[np.argmax(ref)]) <= 0.003
    assert count[20] >= 0.95 * len(pts)  # at the truth nearly every point counts


def test_depth_coverage_is_full_at_the_true_pose_and_low_beside_it():
    import trimesh

    from kbtool.geometry.transforms import make_transform
    from kbtool.vision.shape_cue import coverage_log_likelihood

    mesh = trimesh.creation.cylinder(radius=0.04, height=0.1)
    pts, face = trimesh.sample.sample_surface_even(mesh, 300, seed=0)
    nrm = mesh.face_normals[face]
    K = np.array([[300.0, 0, 80], [0, 300, 60], [0, 0, 1]])
    T_true = make_transform(np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]), [0.0, 0.0, 0.6])
    # the depth image of the cylinder itself: ray cast with trimesh
    v, u = np.mgrid[0:120, 0:160]
    rays = np.stack([(u - 80) / 300.0, (v - 60) / 300.0, np.ones_like(u, float)], -1).reshape(-1, 3)
    m = mesh.copy()
    m.apply_transform(T_true)
    loc, idx, _ = m.ray.intersects_location(np.zeros_like(rays), rays, multiple_hits=False)
    depth = np.zeros(120 * 160)
    depth[idx] = loc[:, 2]
    depth = depth.reshape(120, 160)
    beside = T_true.copy()
    beside[0, 3] += 0.1  # clear of the cylinder
    ll, frac = coverage_log_likelihood(
        np.stack([T_true, beside]), np.asarray(pts), nrm, K, depth, None, sigma=0.006
    )
    assert frac[0] > 0.9 and frac[1] < 0.2
    assert ll[0] > ll[1] + 3.0
    # depth 1 cm too far: outside 1.5 sigma (9 mm) unless the depth noise widens it
    far = np.where(depth > 0, depth + 0.01, 0.0)
    _, frac = coverage_log_likelihood(T_true[None], np.asarray(pts), nrm, K, far, None, 0.006)
    assert frac[0] < 0.2
    _, frac = coverage_log_likelihood(
        T_true[None], np.asarray(pts), nrm, K, far, None, 0.006, depth_noise=0.03
    )  # sigma_z = 11 mm at 0.6 m
    assert frac[0] > 0.9


def test_field_path_matches_one_particle_at_a_time():
    """The batched pair search gives the very scores of a plain loop over the same field."""
    mesh, cam, pts, T = setup()
    field = DistanceField.build(mesh, 0.04)
    rng = np.random.default_rng(5)
    T[:, :3, 3] += rng.normal(0, 0.03, (len(T), 3))  # some particles lose most points
    for support, k in ((0.0, 0.0), (3.0, 0.0), (3.0, 0.03)):
        fast, count = shape_log_likelihood(T, pts, cam, field, 0.01, 0.03, support, k)
        slow, n = shape_log_likelihood_field_reference(T, pts, cam, field, 0.01, 0.03, support, k)
        np.testing.assert_array_equal(count, n)
        np.testing.assert_allclose(fast, slow, rtol=1e-9, atol=1e-12)
    assert np.min(count) < 10 < np.max(count)  # both kinds of particle were there


def test_depth_coverage_matches_one_sample_at_a_time():
    from kbtool.geometry.transforms import make_transform, rpy_to_matrix

    mesh = trimesh.creation.cylinder(radius=0.04, height=0.1)
    pts, face = trimesh.sample.sample_surface_even(mesh, 200, seed=0)
    nrm = mesh.face_normals[face]
    K = np.array([[300.0, 0, 80], [0, 300, 60], [0, 0, 1]])
    rng = np.random.default_rng(2)
    # poses in view, half out of the image, behind the camera
    T = np.stack(
        [
            make_transform(
                rpy_to_matrix(rng.normal(0, 1, 3)),
                [rng.normal(0, 0.15), rng.normal(0, 0.1), rng.uniform(-0.2, 0.8)],
            )
            for _ in range(40)
        ]
    )
    depth = np.where(rng.random((120, 160)) < 0.8, rng.uniform(0.3, 0.8, (120, 160)), 0.0)
    occ = np.where(rng.random((120, 160)) < 0.2, rng.uniform(0.2, 0.9, (120, 160)), 0.0)
    for o, k in ((None, 0.0), (occ, 0.02)):
        fast = coverage_log_likelihood(T, pts, nrm, K, depth, o, 0.05, depth_noise=k)
        slow = coverage_log_likelihood_reference(T, pts, nrm, K, depth, o, 0.05, depth_noise=k)
        np.testing.assert_allclose(fast[1], slow[1], rtol=0, atol=1e-12)
        np.testing.assert_allclose(fast[0], slow[0], rtol=1e-12)
    assert np.any(fast[1] > 0) and np.any(fast[1] == 0)


def _look_at(cam: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(4, 4) T_world_cam of a camera at ``cam`` looking at ``target`` (x right, y down)."""
    z = (target - cam) / np.linalg.norm(target - cam)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.c_[x, np.cross(z, x), z]
    T[:3, 3] = cam
    return T


def test_an_open_cup_is_explained_by_its_open_model_not_by_a_lid():
    """A camera above the rim sees into a cup: the inner wall and the inner bottom.
    The open model (with its self-occlusion table) covers that depth at the true
    pose, and prefers it to poses beside it; a closed cylinder expects a lid there."""
    from kbtool.knowledge.shapes import open_cylinder
    from kbtool.vision.sample_visibility import SampleVisibility

    cup = open_cylinder(0.04, 0.1, 0.004, 0.006)
    cup.apply_translation([0, 0, 0.05])
    lid = trimesh.creation.cylinder(radius=0.04, height=0.1, sections=48)
    lid.apply_translation([0, 0, 0.05])
    K = np.array([[300.0, 0, 80], [0, 300, 60], [0, 0, 1]])
    T_world_cam = _look_at(np.array([-0.35, 0.0, 0.45]), np.array([0.0, 0.0, 0.05]))
    v, u = np.mgrid[0:120, 0:160]
    rays_cam = np.stack([(u - 80) / 300.0, (v - 60) / 300.0, np.ones_like(u, float)], -1)
    rays = rays_cam.reshape(-1, 3) @ T_world_cam[:3, :3].T
    origin = np.broadcast_to(T_world_cam[:3, 3], rays.shape)
    hit, idx, _ = cup.ray.intersects_location(origin, rays, multiple_hits=False)
    depth = np.zeros(120 * 160)
    depth[idx] = (hit - T_world_cam[:3, 3]) @ T_world_cam[:3, 2]
    depth = depth.reshape(120, 160)
    inside = np.hypot(hit[:, 0], hit[:, 1]) < 0.038  # the inner wall and bottom
    assert inside.sum() > 100  # the camera does see into the cup
    T = np.repeat(np.eye(4)[None], 3, axis=0)
    T[1, 0, 3], T[2, 1, 3] = 0.03, 0.03  # 3 cm off, along the view and across it
    T_cam_obj = np.linalg.inv(T_world_cam)[None] @ T
    frac, ll_pts, counts = {}, {}, {}
    for name, mesh in (("open", cup), ("closed", lid)):
        pts, face = trimesh.sample.sample_surface_even(mesh, 400, seed=0)
        pts, nrm = np.asarray(pts), mesh.face_normals[face]
        vis = SampleVisibility.build(mesh, pts)
        visible = None if vis is None else vis.lookup(T_cam_obj)
        _, frac[name] = coverage_log_likelihood(
            T_cam_obj, pts, nrm, K, depth, None, 0.006, visible=visible
        )
        field = DistanceField.build(mesh, 0.04)
        ll_pts[name], counts[name] = shape_log_likelihood(
            T, hit, T_world_cam[:3, 3], field, 0.006, 0.03, support=0.0
        )
    assert frac["open"][0] > 0.9 and frac["open"][0] > frac["open"][1:].max() + 0.3
    assert frac["closed"][0] < frac["open"][0] - 0.2  # its lid hides the inside it measures
    # every measured point (the inside ones too) lies on a visible face of the open model
    assert counts["open"][0] >= 0.98 * len(hit)
    assert counts["closed"][0] < len(hit) - inside.sum() / 2
