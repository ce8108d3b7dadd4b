"""Corrective pushes: short repairs of a box resting near its goal, checked like any plan.

Every correction found must pass the independent validator, overlap nothing by more than
0.5 mm, keep the box inside the room and push only forwards; the other boxes stay put.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from planners.config import PlannerConfig
from planners.correction import (
    CorrectionConfig,
    CorrectionPlanner,
    goal_error,
    plan_correction,
)
from planners.plan import FailureReason, Plan, PlanFailure
from planners.validate import validate_plan
from relopush_gym.envs.state_source import GoalTolerance
from relopush_gym.geometry import outside_depth, square_corners
from relopush_gym.tasks.scenario import Placement, Scenario

TOL = GoalTolerance(0.05, math.radians(10.0))
CFG = CorrectionConfig(planner=PlannerConfig(goal_tolerance=TOL.position,
                                             yaw_tolerance=TOL.yaw, obstacle_margin=0.03))


def _scenario(offset: tuple[float, float, float], robot: tuple[float, float, float],
              goal: tuple[float, float] = (2.0, 2.6)) -> Scenario:
    """Box b1 ``offset`` (dx, dy, dyaw) off its goal; b2 and b3 on theirs, nearby."""
    gx, gy = goal
    boxes = [Placement("b1", gx + offset[0], gy + offset[1], offset[2]),
             Placement("b2", gx + 0.7, gy, 0.0), Placement("b3", gx - 0.7, gy - 0.4, 0.0)]
    goals = [Placement("d1", gx, gy), Placement("d2", gx + 0.7, gy),
             Placement("d3", gx - 0.7, gy - 0.4)]
    return Scenario(tuple(boxes), tuple(goals), (("b1", "d1"), ("b2", "d2"), ("b3", "d3")),
                    robot)


def _check(scenario: Scenario, plan: Plan | PlanFailure) -> Plan:
    assert isinstance(plan, Plan), plan
    report = validate_plan(scenario, plan, TOL)
    assert report.ok, report.problems
    assert report.max_penetration_m <= 0.0005
    for seg in plan.segments:
        if seg.pushing:  # forward only, the box inside the room throughout
            assert np.all(seg.direction == 1)
            step = np.diff(seg.path[:, :2], axis=0)
            heading = np.column_stack([np.cos(seg.path[:-1, 2]), np.sin(seg.path[:-1, 2])])
            assert np.all((step * heading).sum(axis=1) >= -1e-9)
            assert seg.box_path is not None
            ws = scenario.workspace
            out = outside_depth(square_corners(seg.box_path, scenario.box_spec.size),
                                ws.width, ws.height)
            assert float(out.max()) <= 0.0
    others = scenario.box_poses()[1:]
    np.testing.assert_allclose(plan.final_box_poses[1:], others)  # the others stay put
    return plan


@pytest.mark.parametrize("offset", [(0.0, 0.07, 0.0), (0.0, -0.08, 0.0), (0.06, 0.03, 0.0),
                                    (-0.05, -0.05, 0.02)])
def test_position_errors_are_corrected_and_validate(offset: tuple[float, float, float]) -> None:
    sc = _scenario(offset, (2.0, 1.2, math.pi / 2))
    plan = _check(sc, plan_correction(sc, 0, CFG))
    pos, yaw = goal_error(sc, plan.final_box_poses, 0)
    assert pos <= CFG.aim * TOL.position + 1e-9 and yaw <= TOL.yaw
    assert plan.delivery_order == ("b1",)


def test_a_yaw_error_is_corrected_by_a_curved_push() -> None:
    sc = _scenario((0.0, -0.22, math.radians(12.0)), (2.0, 1.2, math.pi / 2))
    plan = _check(sc, plan_correction(sc, 0, CFG))
    assert goal_error(sc, plan.final_box_poses, 0)[1] <= TOL.yaw
    push = [s for s in plan.segments if s.pushing][0]
    turn = np.unwrap(push.path[:, 2])
    assert abs(turn[-1] - turn[0]) > math.radians(5.0)  # it turned the box


def test_planner_corrects_every_near_box_and_skips_far_ones() -> None:
    sc = _scenario((0.0, 0.07, 0.0), (2.0, 1.2, math.pi / 2))
    boxes = sc.box_poses()
    boxes[1, 1] -= 0.06  # b2 also off, near its goal
    boxes[2, 0] -= 1.0  # b3 far from its goal: the full planner's job
    sc2 = sc.with_state(np.asarray(sc.robot), boxes)
    plan = CorrectionPlanner(CFG).plan(sc2, 3.0)
    assert isinstance(plan, Plan), plan
    assert sorted(plan.delivery_order) == ["b1", "b2"]
    report = validate_plan(sc2, plan, TOL)
    assert {p.violation.value for p in report.problems} == {"off_goal"}  # b3 only
    assert report.max_penetration_m <= 0.0005
    np.testing.assert_allclose(plan.final_box_poses[2], boxes[2])


def test_failures_are_typed() -> None:
    far = _scenario((0.0, 0.6, 0.0), (2.0, 1.0, math.pi / 2))
    res = plan_correction(far, 0, CFG)
    assert isinstance(res, PlanFailure) and res.reason is FailureReason.NO_SOLUTION
    done = _scenario((0.0, 0.01, 0.0), (2.0, 1.2, math.pi / 2))
    res = CorrectionPlanner(CFG).plan(done, 3.0)
    assert isinstance(res, PlanFailure) and res.reason is FailureReason.NO_SOLUTION


def test_a_box_pressed_against_a_wall_gets_no_correction() -> None:
    """Overshot to 10 cm from the wall: pushing it back needs the car between box and wall,
    and a detour along the wall sweeps the car into it; so no plan, a typed failure."""
    sc = _scenario((0.0, 0.07, 0.0), (2.0, 1.2, math.pi / 2), goal=(2.0, 4.95))
    res = plan_correction(sc, 0, CFG)
    assert isinstance(res, PlanFailure) and res.reason is FailureReason.NO_PUSH_EDGE
    assert "push-in blocked" in res.detail
