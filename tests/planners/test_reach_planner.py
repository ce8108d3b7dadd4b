"""The Reach planner drives from the car's pose to exactly the target, or says why not."""

from __future__ import annotations

import numpy as np

from planners.plan import FailureReason, Plan, PlanFailure, SegmentKind
from planners.reach_planner import ReachPlanner
from relopush_gym.tasks.scenario import Scenario


def _empty_room(robot: tuple[float, float, float]) -> Scenario:
    return Scenario((), (), (), robot)


def test_plan_joins_start_and_target_with_one_approach() -> None:
    scenario = _empty_room((1.0, 1.0, 0.0))
    target = np.array([3.0, 4.0, np.pi / 2])
    plan = ReachPlanner().plan_to(scenario, target)
    assert isinstance(plan, Plan)
    (seg,) = plan.segments
    assert seg.kind is SegmentKind.APPROACH and not seg.pushing
    np.testing.assert_array_equal(seg.path[0], [1.0, 1.0, 0.0])
    np.testing.assert_array_equal(seg.path[-1], target)
    assert set(np.unique(seg.direction)) <= {-1, 1}
    # At least the straight-line distance is driven; the room is 4 x 5.2 m.
    assert plan.metrics.total_length_m >= np.hypot(2.0, 3.0)
    assert plan.delivery_order == () and plan.final_box_poses.shape == (0, 3)


def test_target_in_a_wall_is_a_typed_failure() -> None:
    failure = ReachPlanner().plan_to(_empty_room((1.0, 1.0, 0.0)), np.array([0.0, 2.0, 0.0]))
    assert isinstance(failure, PlanFailure)
    assert failure.reason is FailureReason.APPROACH_FAILED and "INVALID_GOAL" in failure.detail
