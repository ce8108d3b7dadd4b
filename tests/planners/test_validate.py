"""validate_plan accepts a hand-built valid plan and rejects each kind of corruption."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from planners.plan import Plan, Segment, SegmentKind, compute_metrics
from planners.relopush.push_poses import box_ahead, straight_poses
from planners.validate import validate_plan
from relopush_gym.scenario import Placement, Scenario


def _scenario(extra_box: tuple[float, float] | None = None) -> Scenario:
    boxes = [Placement("b1", 2.0, 2.0)]
    goals = [Placement("d1", 2.0, 3.5)]
    assign = [("b1", "d1")]
    if extra_box is not None:  # a second box already at its goal
        boxes.append(Placement("b2", *extra_box))
        goals.append(Placement("d2", *extra_box))
        assign.append(("b2", "d2"))
    return Scenario(tuple(boxes), tuple(goals), tuple(assign), (2.0, 1.375, np.pi / 2))


def _plan(push: float = 1.5, approach: np.ndarray | None = None) -> Plan:
    start = np.array([2.0, 1.375, np.pi / 2])
    app = straight_poses(start, 0.25, 0.05) if approach is None else approach
    push_path = straight_poses(app[-1], push, 0.05)
    segs = (Segment(SegmentKind.APPROACH, "b1", app, np.ones(len(app), np.int8), False),
            Segment(SegmentKind.DELIVER, "b1", push_path, np.ones(len(push_path), np.int8),
                    True, box_ahead(push_path, 0.375)))
    final = box_ahead(push_path[-1], 0.375)
    return Plan(segs, compute_metrics(segs, 0.0), final, ("b1",))


def _with_final(plan: Plan, scenario: Scenario) -> Plan:
    """Pad final_box_poses with the boxes the plan does not move."""
    rest = scenario.box_poses()[1:]
    return replace(plan, final_box_poses=np.vstack([plan.final_box_poses, rest]))


def test_valid_straight_push_passes() -> None:
    report = validate_plan(_scenario(), _plan())
    assert report.ok, report.problems
    np.testing.assert_allclose(report.final_box_poses[0, :2], [2.0, 3.5], atol=1e-9)
    assert _plan().metrics.total_length_m == pytest.approx(1.75)
    assert _plan().metrics.push_length_m == pytest.approx(1.5)


def test_box_left_off_goal_is_rejected() -> None:
    report = validate_plan(_scenario(), _plan(push=1.2))
    assert not report.ok
    assert any("off its goal" in p for p in report.problems)


def test_jump_between_segments_is_rejected() -> None:
    plan = _plan()
    app = plan.segments[0]
    shifted = app.path.copy()
    shifted[:, 0] += 0.05
    segs = (replace(app, path=shifted),) + plan.segments[1:]
    report = validate_plan(_scenario(), replace(plan, segments=segs))
    assert any("jump" in p for p in report.problems)


def test_pose_in_wall_is_rejected() -> None:
    # the goal centre is inside, but its cube pokes 5 mm through the top wall
    base = _scenario()
    sc = replace(base, goals=(Placement("d1", 2.0, 5.13),))
    report = validate_plan(sc, _plan(push=3.13))
    assert not any("off its goal" in p for p in report.problems)
    assert any("wall" in p for p in report.problems)


def test_collision_with_parked_box_is_rejected() -> None:
    sc = _scenario(extra_box=(2.1, 2.8))
    report = validate_plan(sc, _with_final(_plan(), sc))
    assert any("overlaps box" in p for p in report.problems)
    clear = _scenario(extra_box=(3.0, 2.8))
    assert validate_plan(clear, _with_final(_plan(), clear)).ok


def test_sharp_turn_and_sideways_motion_are_rejected() -> None:
    plan = _plan()
    app = plan.segments[0].path.copy()
    app[2:, 2] += 0.3  # heading jumps 0.3 rad over 5 cm: curvature 6 1/m
    seg = replace(plan.segments[0], path=app)
    report = validate_plan(_scenario(), replace(plan, segments=(seg,) + plan.segments[1:]))
    assert any("curvature" in p for p in report.problems)
    assert any("sideways" in p for p in report.problems)


def test_box_not_rigid_with_bumper_is_rejected() -> None:
    plan = _plan()
    push = plan.segments[1]
    assert push.box_path is not None
    bp = push.box_path.copy()
    bp[5:, 0] += 0.02
    report = validate_plan(_scenario(), replace(plan, segments=(
        plan.segments[0], replace(push, box_path=bp))))
    assert any("rigidly" in p for p in report.problems)


def test_segment_rejects_bad_shapes() -> None:
    with pytest.raises(ValueError):
        Segment(SegmentKind.APPROACH, None, np.zeros((3, 2)), np.ones(3, np.int8), False)
    with pytest.raises(ValueError):
        Segment(SegmentKind.DELIVER, "b1", np.zeros((3, 3)), np.ones(3, np.int8), True)
    seg = Segment(SegmentKind.APPROACH, None, np.zeros((3, 3)), np.ones(3, np.int8), False)
    with pytest.raises(ValueError):
        seg.path[0, 0] = 1.0
