"""kbtool.planning.hand_fit: grasps fitted to the handle's geometry (kbhumanoid's parallel jaw)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from kbtool.planning.feasibility import PlanningError
from kbtool.planning.hand_fit import OPEN_CLEARANCE, PRESHAPE, TOUCH, fit_grasp
from kbtool.planning.robot_model import load_robot_model

# kbhumanoid's jaws are 2 * (q + 5 mm) apart; its palm is 42 mm behind the grasp frame
JAW_GAP, PALM = 0.005, 0.042


@pytest.fixture(scope="module")
def rm(humanoid):
    return load_robot_model(humanoid)


def _cylinder(radius: float, length: float = 0.1) -> trimesh.Trimesh:
    """A cylinder along z centred on the handle frame (x: the approach, z: its axis)."""
    return trimesh.creation.cylinder(radius=radius, height=length, sections=64)


def _fit(rm, mesh, margin=0.0):
    return fit_grasp(rm, "right", mesh, np.eye(4), np.eye(4), "a cylinder", margin=margin)


def test_the_fingers_close_on_the_object_s_own_width(rm):
    fit = _fit(rm, _cylinder(0.04))
    # the 4 cm radius is 2 mm from the 42 mm palm: at most one 2 mm step back
    assert 0.0 <= fit.shift[0] <= 0.002 and fit.shift[1] == 0.0
    # the jaws stop where they touch the 8 cm cylinder (64 facets: within 0.1 mm)
    assert 2 * (fit.close + JAW_GAP) == pytest.approx(0.08, abs=2 * TOUCH + 2e-4)
    # and open only PRESHAPE wider on each side before the grasp
    assert 2 * (fit.open + JAW_GAP) == pytest.approx(0.08 + 2 * PRESHAPE, abs=2e-3)
    assert set(fit.contacts) == {"r_finger_link", "r_finger2_link"}
    assert fit.clearance >= OPEN_CLEARANCE


def test_a_wide_object_moves_the_palm_back(rm):
    fit = _fit(rm, _cylinder(0.05))  # 10 cm wide: its near side 8 mm past the palm
    assert fit.shift[1] == 0.0
    assert (
        0.05 - PALM + OPEN_CLEARANCE - 2e-3 <= fit.shift[0] <= 0.05 - PALM + OPEN_CLEARANCE + 2e-3
    )
    assert 2 * (fit.close + JAW_GAP) == pytest.approx(0.10, abs=1.5e-3)


def test_the_perception_margin_opens_the_hand_wider(rm):
    plain, wary = _fit(rm, _cylinder(0.03)), _fit(rm, _cylinder(0.03), margin=0.004)
    assert wary.open - plain.open == pytest.approx(0.004, abs=5e-4)
    assert wary.close == pytest.approx(plain.close, abs=1e-4)


def test_what_the_gripper_cannot_hold_is_refused(rm):
    with pytest.raises(PlanningError) as e:
        _fit(rm, _cylinder(0.07))  # 14 cm: wider than the open jaws
    assert e.value.reason == "grasp" and "cannot grasp a cylinder" in e.value.problem
    assert "wider than the open gripper" in e.value.problem
    with pytest.raises(PlanningError) as e:
        _fit(rm, _cylinder(0.0003))  # a 0.6 mm wire: the jaws close 2 mm apart
    assert "too thin" in e.value.problem


def test_a_hand_without_a_gripper_refuses_to_grasp(humanoid):
    profile = humanoid.profile.model_copy(
        update={"hands": [h.model_copy(update={"gripper": None}) for h in humanoid.profile.hands]}
    )
    from dataclasses import replace

    rm = load_robot_model(replace(humanoid, profile=profile))
    with pytest.raises(PlanningError) as e:
        _fit(rm, _cylinder(0.04))
    assert e.value.reason == "grasp" and "has no gripper" in e.value.problem
    assert "gripper" in e.value.hint


def test_the_closing_matches_a_plain_scan(rm):
    """The bisection against the slow way: every 0.1 mm of the gripper, the first touch."""
    import coal

    from kbtool.planning.collision import mesh_bvh
    from kbtool.planning.hand_fit import _Hand

    mesh = _cylinder(0.035)
    fit = _fit(rm, mesh)
    hand = _Hand(rm, next(h for h in rm.robot.profile.hands if h.name == "right"))
    shapes = rm.collision_model.geom.geometryObjects
    bvh = mesh_bvh(mesh)
    for q in np.arange(0.05, -0.004, -1e-4):
        placed = hand.placed(float(q))
        d = min(
            coal.distance(
                shapes[i].geometry,
                placed[i],
                bvh,
                coal.Transform3s(),
                coal.DistanceRequest(),
                coal.DistanceResult(),
            )
            for i in hand.pads
        )
        if d <= TOUCH:
            break
    assert fit.close == pytest.approx(q, abs=1.5e-4)


def test_the_closed_fingers_clear_what_is_beside_the_handle(rm):
    """A lever's fingertips over the spout under it: the closed fingers may touch only the
    handle's link.  A sleeve round a 2 cm rod, 3 mm thick, is clear of the pre-shaped
    fingers (1 cm off the rod) but where they close they would be inside it."""
    rod = _cylinder(0.01)
    sleeve = trimesh.creation.annulus(r_min=0.0101, r_max=0.013, height=0.1, sections=64)
    whole = trimesh.util.concatenate([rod, sleeve])
    plain = fit_grasp(rm, "right", whole, np.eye(4), np.eye(4), "a rod", rod)
    assert plain.close < plain.open  # the sleeve unseen, the fingers close on the rod
    with pytest.raises(PlanningError) as e:
        fit_grasp(rm, "right", whole, np.eye(4), np.eye(4), "a rod", rod, beside=sleeve)
    assert "the fingers touch it beside the handle" in e.value.problem


def test_the_links_beside_a_handle(kitchen_kb):
    from kbtool.planning.hand_fit import links_beside

    assert links_beside(kitchen_kb.geometry("cup"), "base") is None  # one link, the handle's
    outlet = kitchen_kb.geometry("water_outlet")
    beside = links_beside(outlet, "lever")
    assert beside is not None
    assert len(beside.faces) == len(outlet.mesh.faces) - len(outlet.links["lever"].faces)
    assert beside.bounds[1][2] < outlet.mesh.bounds[1][2]  # the lever, on top, left out


def test_a_free_grasp_that_does_not_fit_where_it_faces_is_turned_about_its_axis(
    rm, kitchen_kb, monkeypatch
):
    """The bottle's 32 facets: whether the pads meet a corner or a flat decides a tight fit."""
    from kbtool.planning import hand_fit
    from kbtool.planning.grip import grip, twist_angle

    entry = kitchen_kb.instance("tea_bottle")
    body = next(h for h in entry.knowledge.handles if h.name == "body")
    T0 = entry.T_world_object
    g = grip(kitchen_kb, "tea_bottle", body, T0, T0[:3, 3] + np.array([-0.4, 0.0, 0.2]))
    tried = []

    def fits_past_5_deg(rm, hand, mesh, T_obj, T_grasp, what, *args):
        turn = twist_angle(g.T_grasp[:3, :3].T @ T_grasp[:3, :3], g.free_axis)
        tried.append(turn)
        if abs(turn) < np.radians(5.0):
            raise PlanningError(
                f"cannot grasp {what}", keyframe="grasp", reason="grasp", residual=0.0
            )
        return fit_grasp(rm, hand, mesh, T_obj, T_grasp, what, *args)

    monkeypatch.setattr(hand_fit, "fit_grasp", fits_past_5_deg)
    mesh = kitchen_kb.geometry("tea_bottle").mesh
    fit, turned = hand_fit.fit_free_grasp(rm, "left", mesh, T0, g, "the bottle")
    # tried where it faces, then 3 deg either way, then 6 deg: the first that fits
    np.testing.assert_allclose(np.degrees(tried), [0.0, 3.0, -3.0, 6.0], atol=1e-6)
    assert turned.free_axis is not None and fit.hand == "left"
    np.testing.assert_allclose(turned.T_grasp[:3, 3], g.T_grasp[:3, 3])
    np.testing.assert_allclose(
        turned.T_grasp[:3, :3].T @ turned.approach, g.T_grasp[:3, :3].T @ g.approach, atol=1e-12
    )

    # a grip that fits nowhere keeps the error of the untouched one
    def fits_nowhere(*args):
        tried.append(len(tried))
        raise PlanningError(f"try {len(tried)}", keyframe="grasp", reason="grasp", residual=0.0)

    monkeypatch.setattr(hand_fit, "fit_grasp", fits_nowhere)
    tried.clear()
    with pytest.raises(PlanningError, match="try 1$"):
        hand_fit.fit_free_grasp(rm, "left", mesh, T0, g, "the bottle")
    assert len(tried) == 1 + len(hand_fit.FREE_TURNS)
