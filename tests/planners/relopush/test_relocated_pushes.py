"""Relocated pushes (issue 9 item 4): face changes found by the box-pose search, then delivery."""

from __future__ import annotations

import numpy as np

from planners import Plan, PlannerConfig, ReloPushPlanner
from planners.plan import SegmentKind
from planners.relopush.driver import SearchPass
from planners.validate import validate_plan
from relopush_gym.scenario import Placement, Scenario, fit_goals

# seed-9 random_7 #5, box b3 alone: it sits 0.57 m below the top wall, too close for the car
# to stand above it, and its goal lies 0.81 m lower and 0.49 m to the left. No push on one face
# gets there at r_push = 1.55 m; pushing it left first, then down from above, does.
_ALONE = Scenario((Placement("b3", 2.431986, 4.626216),), (Placement("d3", 1.945574, 3.819515),),
                  (("b3", "d3"),), (1.452000, 3.094581, 0.072667))


def test_a_box_that_needs_a_face_change_is_delivered_and_the_plan_validates() -> None:
    scenario = fit_goals(_ALONE)
    plan = ReloPushPlanner(PlannerConfig()).plan(scenario, 30.0)
    assert isinstance(plan, Plan)
    kinds = [s.kind for s in plan.segments if s.pushing]
    assert kinds[-1] is SegmentKind.DELIVER and kinds.count(SegmentKind.PRERELOCATE) >= 1
    report = validate_plan(scenario, plan)
    assert report.ok, report.problems
    goal = scenario.goal_poses()[0]
    assert np.hypot(*(report.final_box_poses[0, :2] - goal[:2])) <= 0.05


def test_without_relocation_search_the_same_box_fails() -> None:
    plan = ReloPushPlanner(PlannerConfig(relocation_search=False)).plan(fit_goals(_ALONE), 30.0)
    assert not isinstance(plan, Plan)


def test_relocated_pushes_come_in_two_passes_only_when_switched_on() -> None:
    """One cheap pass in place of the parking pass, one last pass with the searched pushes."""
    on = ReloPushPlanner(PlannerConfig()).passes()
    off = ReloPushPlanner(PlannerConfig(relocation_search=False)).passes()
    assert [p.relocate for p in on] == [False, True] + [False] * (len(on) - 3) + [True]
    assert on[1] == SearchPass(park=True, relocate=True) and off[1] == SearchPass(park=True)
    assert on[-1].push and [p for p in on if not p.relocate] == [off[0]] + off[2:]
