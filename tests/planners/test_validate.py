"""validate_plan: a hand-built valid plan passes; each kind of invalid plan is rejected with
the right reason; the validator is independent of the planners' helpers."""

from __future__ import annotations

import ast
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from planners.config import PlannerConfig
from planners.plan import Plan, Segment, SegmentKind, compute_metrics
from planners.validate import (
    ValidationRules,
    Violation,
    env_goal_tolerance,
    fill_in,
    validate_plan,
)
from relopush_gym.tasks.scenario import Placement, Scenario

REACH = 0.375  # car front 0.30 + half the 0.15 m box: where the held box's centre is


def _line(start: np.ndarray, length: float, step: float = 0.05) -> np.ndarray:
    n = max(1, int(np.ceil(abs(length) / step)))
    s = np.linspace(0.0, length, n + 1)
    return np.column_stack([start[0] + s * np.cos(start[2]), start[1] + s * np.sin(start[2]),
                            np.full(n + 1, start[2])])


def _held(path: np.ndarray) -> np.ndarray:
    return np.column_stack([path[:, 0] + REACH * np.cos(path[:, 2]),
                            path[:, 1] + REACH * np.sin(path[:, 2]), path[:, 2]])


def _scenario(extra_box: tuple[float, float] | None = None, goal_y: float = 3.5) -> Scenario:
    boxes, goals, assign = [Placement("b1", 2.0, 2.0)], [Placement("d1", 2.0, goal_y)], \
        [("b1", "d1")]
    if extra_box is not None:  # a second box already at its goal
        boxes.append(Placement("b2", *extra_box))
        goals.append(Placement("d2", *extra_box))
        assign.append(("b2", "d2"))
    return Scenario(tuple(boxes), tuple(goals), tuple(assign), (2.0, 1.375, np.pi / 2))


def _plan(push: float = 1.5, scenario: Scenario | None = None,
          approach: np.ndarray | None = None) -> Plan:
    start = np.array([2.0, 1.375, np.pi / 2])
    app = _line(start, 0.25) if approach is None else approach
    push_path = _line(app[-1], push)
    segs = (Segment(SegmentKind.APPROACH, "b1", app, np.ones(len(app), np.int8), False),
            Segment(SegmentKind.DELIVER, "b1", push_path, np.ones(len(push_path), np.int8),
                    True, _held(push_path)))
    final = _held(push_path[-1:])
    if scenario is not None and len(scenario.boxes) > 1:
        final = np.vstack([final, scenario.box_poses()[1:]])
    return Plan(segs, compute_metrics(segs, 0.0), final, ("b1",))


def _with_push(plan: Plan, path: np.ndarray, direction: np.ndarray | None = None,
               box_path: np.ndarray | None = None) -> Plan:
    d = np.ones(len(path), np.int8) if direction is None else direction
    seg = Segment(SegmentKind.DELIVER, "b1", path, d, True,
                  _held(path) if box_path is None else box_path)
    return replace(plan, segments=(plan.segments[0], seg),
                   final_box_poses=_held(path[-1:]))


def test_valid_straight_push_passes() -> None:
    report = validate_plan(_scenario(), _plan())
    assert report.ok, [str(p) for p in report.problems]
    np.testing.assert_allclose(report.final_box_poses[0, :2], [2.0, 3.5], atol=1e-9)
    assert report.max_penetration_m == 0.0
    assert report.n_poses >= 175  # 1.75 m filled in every 1 cm


def test_fill_in_spacing_and_arcs() -> None:
    r = 1.5496
    th = np.linspace(0.0, 1.0, 6)  # 0.2 rad steps on a circle of radius r
    path = np.column_stack([r * np.sin(th), r * (1 - np.cos(th)), th])
    filled = fill_in(path, ValidationRules())
    d = np.diff(filled, axis=0)
    assert np.hypot(d[:, 0], d[:, 1]).max() <= 0.01 + 1e-12
    assert np.abs(d[:, 2]).max() <= 0.01 + 1e-12
    # every filled-in pose lies on the circle: the arc model is exact for arcs
    np.testing.assert_allclose(np.hypot(filled[:, 0], filled[:, 1] - r), r, atol=1e-9)


def test_drive_through_a_box_is_rejected() -> None:
    # two poses 2.6 m apart: both free, the straight motion between them goes through b2
    sc = _scenario(extra_box=(3.0, 1.0))
    through = np.array([[1.0, 1.0, 0.0], [3.6, 1.0, 0.0]])
    plan = _plan(scenario=sc)
    app = Segment(SegmentKind.APPROACH, "b1", through, np.ones(2, np.int8), False)
    bad = replace(plan, segments=(app,) + plan.segments[1:])
    report = validate_plan(replace(sc, robot=tuple(through[0])), bad)
    assert Violation.OVERLAP in report.violations
    assert report.max_penetration_m > 0.1
    assert validate_plan(sc, _plan(scenario=sc)).ok


def test_reversing_push_is_rejected() -> None:
    plan = _plan()
    start = plan.segments[1].path[0]
    back = _line(start, -0.3)
    report = validate_plan(_scenario(), _with_push(plan, back, -np.ones(len(back), np.int8)))
    assert Violation.REVERSE_PUSH in report.violations
    # claiming forward while moving backwards is also caught
    report = validate_plan(_scenario(), _with_push(plan, back))
    assert {Violation.REVERSE_PUSH, Violation.DIRECTION} <= report.violations


def test_too_tight_curve_is_rejected() -> None:
    plan = _plan()
    q = plan.segments[1].path[0]
    r = 1.2  # tighter than the push limit 0.29 / tan(0.185) = 1.55 m
    th = np.linspace(0.0, 0.8, 21)
    path = np.column_stack([q[0] - r * (1 - np.cos(th)), q[1] + r * np.sin(th), q[2] + th])
    report = validate_plan(_scenario(), _with_push(plan, path))
    assert Violation.CURVATURE in report.violations
    wide = 1.6
    ok = np.column_stack([q[0] - wide * (1 - np.cos(th)), q[1] + wide * np.sin(th), q[2] + th])
    assert Violation.CURVATURE not in validate_plan(_scenario(),
                                                    _with_push(plan, ok)).violations


def test_box_off_the_bumper_is_rejected() -> None:
    plan = _plan()
    path = plan.segments[1].path
    bp = _held(path)
    bp[5:, 0] += 0.05  # the box slides sideways along the bumper
    report = validate_plan(_scenario(), _with_push(plan, path, box_path=bp))
    assert Violation.BOX_OFF_BUMPER in report.violations
    # a push that starts 5 cm short of the box
    short = _line(path[0] - np.array([0.0, 0.05, 0.0]), 1.55)
    app = plan.segments[0].path[:-1]
    seg0 = replace(plan.segments[0], path=app, direction=np.ones(len(app), np.int8))
    bad = replace(_with_push(plan, short), segments=(seg0, _with_push(plan, short).segments[1]))
    assert Violation.BOX_OFF_BUMPER in validate_plan(_scenario(), bad).violations


def test_car_outside_the_walls_is_rejected() -> None:
    # the goal centre is inside, but its cube pokes 5 mm through the top wall
    sc = _scenario(goal_y=5.13)
    report = validate_plan(sc, _plan(push=3.13))
    assert Violation.WALL in report.violations
    assert Violation.OFF_GOAL not in report.violations


def test_collision_with_parked_box_is_rejected() -> None:
    sc = _scenario(extra_box=(2.1, 2.8))
    assert Violation.OVERLAP in validate_plan(sc, _plan(scenario=sc)).violations
    clear = _scenario(extra_box=(3.0, 2.8))
    assert validate_plan(clear, _plan(scenario=clear)).ok


def test_jump_sideways_and_goal_are_rejected() -> None:
    plan = _plan()
    app = plan.segments[0]
    shifted = app.path.copy()
    shifted[:, 0] += 0.05
    report = validate_plan(_scenario(), replace(plan, segments=(replace(app, path=shifted),)
                                                + plan.segments[1:]))
    assert Violation.JOINT in report.violations
    side = app.path.copy()
    side[3:, 0] += 0.02  # a 2 cm sideways step inside the segment
    report = validate_plan(_scenario(), replace(plan, segments=(replace(app, path=side),)
                                                + plan.segments[1:]))
    assert Violation.SIDEWAYS in report.violations
    short = validate_plan(_scenario(), _plan(push=1.3))
    assert Violation.OFF_GOAL in short.violations


def test_goal_tolerance_is_the_envs_and_config_is_refused() -> None:
    from relopush_gym.envs.config import EnvConfig

    tol, cfg = env_goal_tolerance(), EnvConfig()
    assert (tol.position, tol.yaw) == (cfg.position_tolerance, cfg.yaw_tolerance)
    near = validate_plan(_scenario(), _plan(push=1.5 - 0.8 * tol.position))  # short, within
    assert near.ok
    far = validate_plan(_scenario(), _plan(push=1.5 - 1.5 * tol.position))
    assert not far.ok
    with pytest.raises(TypeError, match="GoalTolerance"):
        validate_plan(_scenario(), _plan(), PlannerConfig())  # type: ignore[arg-type]


def test_validator_imports_no_planner_helpers() -> None:
    """The validator uses the plan type and its own geometry, nothing the planners use."""
    allowed = {"replay.py": {"planners.plan", "planners.validate.geometry"},
               "geometry.py": set(), "__init__.py": {"planners.validate.replay"}}
    for name, expected in allowed.items():
        src = Path(__file__).parents[2] / "planners" / "validate" / name
        mods = {n.module for n in ast.walk(ast.parse(src.read_text()))
                if isinstance(n, ast.ImportFrom) and n.module}
        assert {m for m in mods if m.startswith("planners")} == expected, name


def test_segment_rejects_bad_shapes() -> None:
    with pytest.raises(ValueError):
        Segment(SegmentKind.APPROACH, None, np.zeros((3, 2)), np.ones(3, np.int8), False)
    with pytest.raises(ValueError):
        Segment(SegmentKind.DELIVER, "b1", np.zeros((3, 3)), np.ones(3, np.int8), True)
    seg = Segment(SegmentKind.APPROACH, None, np.zeros((3, 3)), np.ones(3, np.int8), False)
    with pytest.raises(ValueError):
        seg.path[0, 0] = 1.0
