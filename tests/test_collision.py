"""Robot-environment and robot self-collision checks."""

from __future__ import annotations

import pytest

from kbtool.knowledge.robot_loading import load_robot
from kbtool.planning.barriers.collision_barrier import MIN_DISTANCE
from kbtool.planning.collision import SELF_SKIP_HOPS, CollisionChecker, _hops
from kbtool.planning.ik import IkSettings
from kbtool.planning.plan_request import PlanRequest
from kbtool.planning.robot_model import load_robot_model

from .conftest import ROBOTS, erd_available


def _set(rm, q, name, value):
    q[rm.full.joints[rm.full.getJointId(name)].idx_q] = value


@pytest.fixture(scope="module")
def checker(kitchen_kb, humanoid):
    return CollisionChecker(load_robot_model(humanoid), kitchen_kb)


def test_reference_posture_is_clear(checker):
    c = checker.clearance(checker.rm.q_ref_full)
    assert not c.self_collision and c.distance > 0.1


def test_arm_rolled_into_the_chest_collides_with_itself(checker):
    q = checker.rm.q_ref_full.copy()
    _set(checker.rm, q, "l_shoulder_roll", -0.5)  # the left arm swings into the body
    c = checker.clearance(q)
    assert c.self_collision and c.distance == 0.0
    parts = {c.robot_part, c.obstacle}
    assert any(n.startswith(("l_shoulder", "l_elbow", "l_wrist")) for n in parts)
    assert parts & {"chest_pitch_link_0", "base_link_0"}


def test_arm_rolled_outwards_is_clear(checker):
    q = checker.rm.q_ref_full.copy()
    _set(checker.rm, q, "l_shoulder_roll", 0.5)
    assert checker.self_collision(q) is None


def test_checked_pairs_skip_neighbours_and_reference_contacts(checker):
    import pinocchio as pin

    model, geom = checker.rm.full, checker.geom
    assert len(checker.self_pairs) > 100
    data, gdata = model.createData(), geom.createData()
    pin.computeDistances(model, data, geom, gdata, checker.rm.q_ref_full)
    for k, (a, b) in enumerate(checker.self_pairs):
        ja, jb = geom.geometryObjects[a].parentJoint, geom.geometryObjects[b].parentJoint
        assert _hops(model, ja, jb) > SELF_SKIP_HOPS
        assert gdata.distanceResults[k].min_distance >= 0.005


def test_hops_along_the_tree(checker):
    model = checker.rm.full
    j = model.getJointId
    assert _hops(model, j("l_elbow"), j("l_elbow")) == 0
    assert _hops(model, j("l_elbow"), j("l_shoulder_yaw")) == 1
    assert _hops(model, j("l_wrist_yaw"), j("l_wrist_roll")) == 2
    # across the chest: l_shoulder_pitch -> chest_pitch <- r_shoulder_pitch
    assert _hops(model, j("l_shoulder_pitch"), j("r_shoulder_pitch")) == 2


def test_random_postures_agree_with_pinocchio_on_every_pair(checker):
    """The filtered check finds a collision whenever a checked pair is in contact."""
    import pinocchio as pin

    rm, geom = checker.rm, checker.geom
    data, gdata = rm.full.createData(), geom.createData()
    hits = 0
    pin.seed(0)
    for _ in range(60):
        q = pin.randomConfiguration(rm.full)
        q[:7] = rm.q_ref_full[:7]
        pin.computeCollisions(rm.full, data, geom, gdata, q, False)
        any_pair = any(r.isCollision() for r in gdata.collisionResults)
        assert (checker.self_collision(q) is not None) == any_pair
        hits += any_pair
    assert hits > 5  # random joint values often fold the robot into itself


def test_tipping_the_cup_towards_the_chest(kitchen_copy, humanoid):
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.planning.planner import PlanningError, plan

    cup = kitchen_copy / "objects" / "cup.yaml"
    text = cup.read_text()
    assert "rpy: [-0.9, 0.0, 0.0]" in text
    text = text.replace("rpy: [-0.9, 0.0, 0.0]", "rpy: [0.9, 0.0, 0.0]")
    cup.write_text(text.replace("    - name: wash\n", "    - name: wash\n      handles: [body]\n"))
    rm = load_robot_model(humanoid)
    with pytest.raises(PlanningError) as e:
        plan(
            load_knowledge(kitchen_copy),
            rm,
            PlanRequest(instance="cup", motion="wash"),
            settings=IkSettings(avoid_collisions=False),
        )
    # without the barrier the trajectory to the pre-grasp already grazes the counter
    assert e.value.reason == "collision"
    # solved again with the collision barrier, the arm finds a way round the chest
    p = plan(load_knowledge(kitchen_copy), rm, PlanRequest(instance="cup", motion="wash"))
    tip = next(k for k in p.keys if k.label == "manipulate[3]")
    assert tip.clearance >= MIN_DISTANCE - 1e-3 and max(tip.position_error.values()) < 1e-3


@pytest.mark.robots
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
def test_talos_reference_posture_has_no_self_collision(kitchen_kb):
    c = CollisionChecker(load_robot_model(load_robot(ROBOTS / "talos.yaml")), kitchen_kb)
    assert len(c.self_pairs) > 500
    assert c.self_collision(c.rm.q_ref_full) is None


def test_carried_object_clearance(checker, kitchen_kb):
    mesh = kitchen_kb.geometry("cup").mesh
    T = kitchen_kb.instance("cup").T_world_object.copy()  # on the bar counter's top
    T[2, 3] += 0.01
    clear = checker.object_clearance("cup", mesh, T)
    assert clear.obstacle == "bar_counter" and clear.distance == pytest.approx(0.01, abs=1e-4)
    T[2, 3] -= 0.2  # sunk into the counter
    assert checker.object_clearance("cup", mesh, T).distance < 0


def test_a_motion_that_drags_the_cup_through_the_counter_is_refused(kitchen_copy, humanoid):
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.planning.planner import PlanningError, plan

    cup = kitchen_copy / "objects" / "cup.yaml"
    text = cup.read_text()
    assert "{t: 1.0, pose: {xyz: [0.02, 0.0, 0.03]}}" in text
    cup.write_text(
        text.replace(
            "{t: 1.0, pose: {xyz: [0.02, 0.0, 0.03]}}", "{t: 1.0, pose: {xyz: [0.02, 0.0, -0.03]}}"
        )
    )
    with pytest.raises(PlanningError) as e:
        plan(
            load_knowledge(kitchen_copy),
            load_robot_model(humanoid),
            PlanRequest(instance="cup", motion="wash"),
        )
    assert e.value.reason == "collision" and e.value.keyframe == "manipulate[1]"
    assert (
        "the carried cup is inside bar_counter" in e.value.problem
        or "the carried cup touches bar_counter" in e.value.problem
    )


def test_culled_clearance_matches_every_pair(kitchen_kb, humanoid):
    """The box broad phase skips only pairs that cannot be the closest: same answer."""
    import numpy as np

    from kbtool.planning.plan_builder import choose_spot
    from kbtool.planning.stance import stance_at

    rm = load_robot_model(humanoid)
    checker = CollisionChecker(rm, kitchen_kb)
    rng = np.random.default_rng(3)
    spot = choose_spot(kitchen_kb, kitchen_kb.instance("tea_bottle").T_world_object)
    base = rm.full_configuration(stance_at(rm, spot, kitchen_kb.spot(spot)).q)
    lo, hi = rm.full.lowerPositionLimit[7:], rm.full.upperPositionLimit[7:]
    seen = set()
    for _ in range(25):
        q = base.copy()
        q[7:] = np.clip(q[7:] + rng.uniform(-0.6, 0.6, len(q) - 7), lo, hi)
        q[0] += rng.uniform(-0.3, 0.3)
        fast, plain = checker.clearance(q), checker.clearance_reference(q)
        assert fast.distance == pytest.approx(plain.distance, abs=1e-9)
        assert (fast.robot_part, fast.obstacle) == (plain.robot_part, plain.obstacle)
        seen.add(np.sign(plain.distance))
    assert len(seen) >= 2  # both clear and touching postures were compared
