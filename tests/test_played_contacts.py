"""kbtool.planning.played_contacts: touches between rows as played, and their bridging."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from kbtool.planning import played_contacts
from kbtool.planning.collision import Clearance, local_boxes
from kbtool.planning.plan_types import KeyPosture, Plan
from kbtool.planning.played_contacts import played_touches, repair_played_contacts
from kbtool.planning.retiming import retime_plan
from kbtool.planning.robot_model import load_robot_model
from kbtool.planning.trajectory import Trajectory


@pytest.fixture(scope="module")
def rm(humanoid):
    return load_robot_model(humanoid)


class _Band:
    """A synthetic obstacle: the configuration touches while the left shoulder's pitch is
    in a band and the left elbow is not raised over it (depth: how far into the band, on a
    0.1 m lever).  Its shapes, for the bound of how far the robot moves, are the robot's."""

    def __init__(self, rm):
        self.a = rm.full.joints[rm.full.getJointId("l_shoulder_pitch")].idx_q
        self.b = rm.full.joints[rm.full.getJointId("l_elbow")].idx_q
        self.q0 = rm.q_ref_full.copy()
        self.geom = rm.collision_model.geom
        self.box_centres, self.box_halves = local_boxes(self.geom)

    def distance(self, q_full):
        into = 0.05 - abs(q_full[self.a] - self.q0[self.a] + 0.25)  # band around -0.25 rad
        raised = q_full[self.b] - self.q0[self.b] - 0.1
        return 0.1 * (max(-into, raised) if into > 0 else -into)

    def closest_pairs(self, q, limit=None, q_full=None):
        return [(self.distance(q_full), 0, None, None, None)]

    def clearance(self, q_full):
        return Clearance(self.distance(q_full), "l_finger", "shelf")


def _rows(rm, band):
    """Three rows clear of the band, the middle interval sweeping through it."""
    qs = np.repeat(rm.q_ref_full[None], 3, axis=0)
    qs[1, band.a] -= 0.1
    qs[2, band.a] -= 0.4
    return np.array([0.0, 1.0, 2.0]), qs


def test_a_touch_between_rows_is_found_where_the_rows_are_clear(rm):
    band = _Band(rm)
    times, qs = _rows(rm, band)
    assert all(band.distance(q) > 0 for q in qs)  # every row is clear
    touches = played_touches(rm, band, band, times, qs)
    assert [t.interval for t in touches] == [1]
    (t,) = touches
    assert 1.0 < t.t < 2.0 and t.depth == pytest.approx(0.005, abs=0.001)
    assert (t.robot_part, t.obstacle) == ("l_finger", "shelf")


def test_the_touching_interval_is_bridged_and_retimed_until_it_is_clear(rm, monkeypatch):
    """The solved samples bridged in (here: the elbow raised over the band) make the played
    motion clear; the plan is retimed with them and reports no played contact."""
    band = _Band(rm)
    times, qs = _rows(rm, band)

    def bridge(rm_, checker, barrier, settings, qa, qb, parts=4):
        out = []
        for k in range(1, parts):
            q = qa + (qb - qa) * k / parts
            q[band.b] = band.q0[band.b] + 0.2
            out.append(q)
        return out

    monkeypatch.setattr(played_contacts, "bridge_samples", bridge)
    plan = Plan("kbhumanoid", "x", "m", "left", "s", [])
    plan.keys = [KeyPosture("a", 0.0, qs[0]), KeyPosture("b", 2.0, qs[2])]
    plan.trajectory = Trajectory(times, qs, 20.0, 0.0, 0.1, np.inf)
    retime_plan(rm, plan)
    left = repair_played_contacts(rm, plan, band, None, 0.9, (), band)
    assert left == []
    tr = plan.trajectory
    assert len(tr.q) == 6 and tr.played_depth == 0.0
    assert played_touches(rm, band, band, tr.times, tr.q) == []
    assert plan.keys[-1].t == pytest.approx(tr.times[-1])


def test_a_touch_that_cannot_be_bridged_is_reported(rm, monkeypatch):
    band = _Band(rm)
    times, qs = _rows(rm, band)
    monkeypatch.setattr(played_contacts, "bridge_samples", lambda *a, **k: None)
    plan = Plan("kbhumanoid", "x", "m", "left", "s", [])
    plan.keys = [KeyPosture("a", 0.0, qs[0]), KeyPosture("b", 2.0, qs[2])]
    plan.trajectory = replace(Trajectory(times, qs, 20.0, 0.0, 0.1, np.inf))
    retime_plan(rm, plan)
    left = repair_played_contacts(rm, plan, band, None, 0.9, (), band)
    assert len(left) == 1 and plan.trajectory.played_depth == pytest.approx(left[0].depth)
    assert plan.trajectory.played_depth > 0.001
