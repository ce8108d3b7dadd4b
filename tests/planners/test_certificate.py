"""Failure certificates: a box stuck in a corner is provably infeasible; paper boxes are not."""

from __future__ import annotations

import numpy as np
import pytest

from planners.certificate import Certifier, FailureClass, alone
from relopush_gym.tasks.instances import load_scenarios
from relopush_gym.tasks.scenario import Placement, Scenario


def _corner() -> Scenario:
    # b1 sits 0.41 m from the left wall and 0.52 m from the top: the car can only push it
    # down or into the walls, and no push at r_push = 1.55 m reaches d1 from there
    boxes = (Placement("b1", 0.41, 4.68), Placement("b2", 2.99, 4.78))
    goals = (Placement("d1", 2.72, 3.59), Placement("d2", 3.51, 4.16))
    return Scenario(boxes, goals, (("b1", "d1"), ("b2", "d2")), (0.98, 3.76, -3.07))


def test_box_in_corner_is_provably_infeasible() -> None:
    cert = Certifier().certify(_corner())
    assert cert.failure_class is FailureClass.PROVABLY_INFEASIBLE
    assert cert.box == "b1"
    assert "exhausted" in cert.detail


def test_paper_instance_boxes_are_feasible_alone() -> None:
    sc = load_scenarios("m4", (4.0, 5.2))[0]
    cert = Certifier().certify(sc)
    assert cert.failure_class is FailureClass.PLANNER_FAILURE
    assert cert.box is None


@pytest.mark.parametrize(("name", "index"), [("m4", 0), ("m8", 3)])
def test_the_search_reaches_every_goal_the_planner_delivers(name: str, index: int) -> None:
    """The proof's search over-approximates the planner: where ReloPush delivers a box alone,
    the search (run without step 1) comes near its goal too."""
    sc, cert = load_scenarios(name, (4.0, 5.2))[index], Certifier()
    for k in range(0, sc.n_boxes, 2):
        assert cert._planner.plan(alone(sc, k)).success
        res = cert.search(sc, k)
        assert res.reached, (name, index, k, res)


def test_alone_keeps_one_box_and_its_goal() -> None:
    one = alone(_corner(), 1)
    assert [b.name for b in one.boxes] == ["b2"] and [g.name for g in one.goals] == ["d2"]
    np.testing.assert_allclose(one.robot, _corner().robot)
