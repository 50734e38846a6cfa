"""Tests for kbtool.planning.plan_attempts: the order of a plan's attempts and its hint."""

from kbtool.planning.feasibility import PlanningError


def test_a_held_object_is_taken_on_its_far_side_only_after_the_robot_side():
    from kbtool.planning.plan_attempts import held_grips

    assert held_grips([None]) == [(None, False)]  # nothing held: one attempt per handle
    assert held_grips(["body", "rim"]) == [
        ("body", False),
        ("body", True),
        ("rim", False),
        ("rim", True),
    ]


def test_the_hint_lists_the_other_attempts_by_spot_turned_over_apart():
    from kbtool.planning.plan_attempts import TURNED, failed_elsewhere

    def err(why: str, key: str) -> PlanningError:
        return PlanningError("no plan", keyframe=key, reason=why, residual=0.0)

    failures = [
        ("front", "body", err("collision", "reach:pregrasp")),
        ("front", "neck", err("balance", "manipulate[0]")),
        ("front", "body" + TURNED, err("joint limit", "manipulate[1]")),
        ("back", "body", err("balance", "reach:pregrasp")),
    ]
    first = failed_elsewhere(failures, "front", True)
    assert first == (
        ". The other handles fail too ('neck': balance at manipulate[0])"
        ". Turned over too ('body (turned over)': joint limit at manipulate[1])"
    )
    assert failed_elsewhere(failures, "back", False) == (
        ". From back too ('body': balance at reach:pregrasp)"
    )
    assert failed_elsewhere(failures[:1], "front", True) == ""  # the first is the error itself
