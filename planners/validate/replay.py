"""Independent replay of a plan on poses the validator fills in itself.

It checks joins, kinematics, forward pushes, the box at the bumper, walls, overlaps and goals.

Nothing here comes from the planners: the geometry is the scenario's own ``CarSpec`` and
``BoxSpec`` (``relopush_gym.specs``), the turning limits are the paper's steering angles
(:class:`ValidationRules`), the goal tolerance is the env's (``GoalTolerance``), and the
motion between two stored poses is filled in every <= 1 cm and <= 0.01 rad along the
constant-curvature arc that joins them. So loosening a planner setting cannot loosen the
validator, and a bug in the planners' numba kernels cannot hide from it. The benchmark counts
a plan that fails validation as a failure.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from planners.plan import Plan, Segment
from planners.validate.geometry import arcs, bodies, rect_corners, sat_depth
from planners.validate.geometry import fill_in as fill_poses
from relopush_gym.envs.config import EnvConfig
from relopush_gym.envs.state_source import GoalTolerance
from relopush_gym.geometry import wrap_to_pi, yaw_error_mod
from relopush_gym.specs import contact_offset
from relopush_gym.tasks.scenario import Scenario

FloatArray = NDArray[np.float64]


class Violation(enum.Enum):
    """What a plan got wrong."""

    JOINT = "joint"  # a segment does not start where the previous one ended
    TURN_ON_SPOT = "turn_on_spot"
    CURVATURE = "curvature"  # tighter than the turning limit
    SIDEWAYS = "sideways"  # two poses no arc joins
    DIRECTION = "direction"  # the stored driving direction disagrees with the motion
    REVERSE_PUSH = "reverse_push"
    BOX_OFF_BUMPER = "box_off_bumper"
    UNKNOWN_BOX = "unknown_box"
    WALL = "wall"
    OVERLAP = "overlap"
    OFF_GOAL = "off_goal"
    FINAL_POSES = "final_poses"


@dataclass(frozen=True, slots=True)
class Problem:
    """One violation, where it happened (segment index, or None for the plan) and details."""

    violation: Violation
    segment: int | None
    detail: str

    def __str__(self) -> str:
        where = "plan" if self.segment is None else f"segment {self.segment}"
        return f"{where}: {self.violation.value}: {self.detail}"


def env_goal_tolerance() -> GoalTolerance:
    """The env's default goal tolerance (``EnvConfig``), the validator's default."""
    cfg = EnvConfig()
    return GoalTolerance(float(cfg.position_tolerance), float(cfg.yaw_tolerance))


@dataclass(frozen=True, slots=True)
class ValidationRules:
    """The validator's own limits (SI units); defaults are the paper's robot.

    Attributes:
        push_steer: Steering limit while pushing [rad] (the push-stable limit, 0.185).
        free_steer: Steering limit when not pushing [rad] (0.28).
        fill_step: Largest arc length between filled-in poses [m].
        fill_yaw: Largest heading change between filled-in poses [rad].
        overlap: Penetration [m] tolerated anywhere (the swept-check bound, < 0.5 mm).
        joint: Position gap [m] (and heading gap [rad]) tolerated where segments join.
        sideways: Largest distance [m] between a stored pose and the end of the arc from
            the pose before it (an arc spanning two curve pieces misses by ~ds^2 / 8r).
        curvature_slack: Relative slack on the curvature limit.
        bumper: Tolerance [m] and [rad] of the box pose relative to the bumper.
    """

    push_steer: float = 0.185
    free_steer: float = 0.28
    fill_step: float = 0.01
    fill_yaw: float = 0.01
    overlap: float = 0.0005
    joint: float = 1e-6
    sideways: float = 1e-3
    curvature_slack: float = 1e-6
    bumper: float = 1e-6


@dataclass(frozen=True, slots=True)
class ValidationReport:
    """Outcome of :func:`validate_plan`: ``ok`` iff ``problems`` is empty.

    ``max_penetration_m`` is the deepest overlap with a box or a wall found on any filled-in
    pose (0 when none); ``n_poses`` is how many poses were checked.
    """

    ok: bool
    problems: tuple[Problem, ...]
    final_box_poses: FloatArray
    max_penetration_m: float = 0.0
    n_poses: int = 0
    violations: frozenset[Violation] = field(default_factory=frozenset)


def fill_in(path: FloatArray, rules: ValidationRules) -> FloatArray:
    """``path (N, 3)`` filled in every <= ``rules.fill_step`` and ``rules.fill_yaw``."""
    return fill_poses(path, rules.fill_step, rules.fill_yaw)


def _kinematics(seg: Segment, radius: float, rules: ValidationRules) -> list[Problem]:
    p = seg.path
    out: list[tuple[Violation, str]] = []
    if len(p) < 2:
        return []
    kappa, sigma, dyaw, res = arcs(p)
    moving = np.abs(sigma) > 1e-9
    if np.any(~moving & (np.abs(dyaw) > 1e-9)):
        out.append((Violation.TURN_ON_SPOT, "turns without moving"))
    if np.any(np.abs(kappa) > (1.0 + rules.curvature_slack) / radius):
        out.append((Violation.CURVATURE, f"curvature {np.abs(kappa).max():.4f} 1/m exceeds "
                    f"1/{radius:.4f}"))
    miss = np.hypot(res[:, 0], res[:, 1])
    if np.any(miss > rules.sideways):
        out.append((Violation.SIDEWAYS, f"a pose lies {miss.max():.4f} m off any arc"))
    declared = seg.direction[:-1].astype(np.float64)
    if np.any(moving & (np.sign(sigma) != declared)):
        out.append((Violation.DIRECTION, "stored direction disagrees with the motion"))
    if seg.pushing and (np.any(seg.direction != 1) or np.any(moving & (sigma < 0.0))):
        out.append((Violation.REVERSE_PUSH, "a push drives backwards"))
    return [Problem(v, None, d) for v, d in out]


def _geometry(poses: FloatArray, others: FloatArray, names: list[str], scenario: Scenario,
              pushing: bool, rules: ValidationRules) -> tuple[list[Problem], float]:
    """Walls and overlaps at every filled-in pose; also the deepest penetration found [m]."""
    ws, size = scenario.workspace, scenario.box_spec.size
    out, worst = [], 0.0
    boxes = rect_corners(others[:, :2], others[:, 2], size / 2.0, size / 2.0) if len(others) \
        else None
    for corners in bodies(poses, scenario, pushing):
        over = np.stack([-corners[..., 0], corners[..., 0] - ws.width,
                         -corners[..., 1], corners[..., 1] - ws.height], -1).max(axis=(1, 2))
        worst = max(worst, float(over.max()))
        bad = np.flatnonzero(over > rules.overlap)
        if len(bad):
            out.append(Problem(Violation.WALL, None, f"the footprint crosses a wall by "
                               f"{over[bad].max():.4f} m at {np.round(poses[bad[0]], 3)}"))
        if boxes is not None:
            depth = sat_depth(corners, poses[:, 2], boxes, others[:, 2])
            worst = max(worst, float(depth.max()))
            hit = np.argwhere(depth > rules.overlap)
            if len(hit):
                k, m = hit[0]
                out.append(Problem(Violation.OVERLAP, None, f"overlaps box {names[m]} by "
                                   f"{depth[hit[:, 0], hit[:, 1]].max():.4f} m at "
                                   f"{np.round(poses[k], 3)}"))
    return out, max(worst, 0.0)


def _bumper(seg: Segment, box: FloatArray, scenario: Scenario,
            rules: ValidationRules) -> list[Problem]:
    """The pushed box starts where it lies and stays flat at the middle of the bumper."""
    if seg.box_path is None:
        return [Problem(Violation.BOX_OFF_BUMPER, None, "a push without a box path")]
    p, bp = seg.path, seg.box_path
    reach = contact_offset(scenario.car, scenario.box_spec)
    held = p[:, :2] + reach * np.stack([np.cos(p[:, 2]), np.sin(p[:, 2])], -1)
    off = np.hypot(*(bp[:, :2] - held).T)
    turn = yaw_error_mod(bp[:, 2], p[:, 2])
    out = []
    if off.max() > rules.bumper or turn.max() > rules.bumper:
        out.append(Problem(Violation.BOX_OFF_BUMPER, None, f"the box is {off.max():.4f} m / "
                           f"{turn.max():.4f} rad off the bumper"))
    start = float(np.hypot(*(held[0] - box[:2])))
    if start > rules.bumper or yaw_error_mod(box[2], p[0, 2]) > rules.bumper:
        out.append(Problem(Violation.BOX_OFF_BUMPER, None, f"the push starts {start:.4f} m "
                           "from the box, not touching it flat"))
    return out


def _joint(prev: FloatArray, start: FloatArray, rules: ValidationRules) -> list[Problem]:
    gap = float(np.hypot(*(start[:2] - prev[:2])))
    turn = abs(float(wrap_to_pi(start[2] - prev[2])))
    if gap > rules.joint or turn > rules.joint:
        return [Problem(Violation.JOINT, None, f"jump of {gap:.4f} m / {turn:.4f} rad")]
    return []


def _segment(seg: Segment, boxes: FloatArray, names: list[str], scenario: Scenario,
             rules: ValidationRules) -> tuple[list[Problem], float, int]:
    car = scenario.car
    steer = rules.push_steer if seg.pushing else rules.free_steer
    out = _kinematics(seg, car.turning_radius(steer), rules)
    keep = np.ones(len(boxes), dtype=bool)
    if seg.pushing:
        if seg.box not in names:
            return out + [Problem(Violation.UNKNOWN_BOX, None, f"pushes {seg.box!r}")], 0.0, 0
        b = names.index(str(seg.box))
        out += _bumper(seg, boxes[b], scenario, rules)
        keep[b] = False
    poses = fill_in(seg.path, rules)
    geo, worst = _geometry(poses, boxes[keep], [n for n, k in zip(names, keep, strict=True)
                                                if k], scenario, seg.pushing, rules)
    return out + geo, worst, len(poses)


def validate_plan(scenario: Scenario, plan: Plan,
                  goal_tolerance: GoalTolerance | None = None,
                  rules: ValidationRules | None = None) -> ValidationReport:
    """Replay ``plan`` from ``scenario`` and list every violation found.

    Checks: segments join, the first at the robot; every step is an arc no tighter than the
    turning limit (push or free) with its stored direction, pushes only forward; the pushed
    box starts where it lies and stays flat at the bumper; on poses filled in every
    <= 1 cm / 0.01 rad the car (and the held box) stays inside the walls and off every other
    box; every box ends within ``goal_tolerance`` (default: the env's) of its goal; and
    ``plan.final_box_poses`` equals the replay.

    Raises:
        TypeError: ``goal_tolerance`` is not a ``GoalTolerance`` (for example a planner
            config, which earlier versions accepted here).
    """
    goal = env_goal_tolerance() if goal_tolerance is None else goal_tolerance
    if not isinstance(goal, GoalTolerance):
        raise TypeError(f"validate_plan: goal_tolerance must be a GoalTolerance, got "
                        f"{type(goal).__name__}")
    rules = rules or ValidationRules()
    boxes = scenario.box_poses().astype(np.float64).copy()
    names = [b.name for b in scenario.boxes]
    prev = np.asarray(scenario.robot, dtype=np.float64)
    problems: list[Problem] = []
    worst, n_poses = 0.0, 0
    for i, seg in enumerate(plan.segments):
        found, w, n = _segment(seg, boxes, names, scenario, rules)
        found = _joint(prev, seg.path[0], rules) + found
        problems += [Problem(p.violation, i, p.detail) for p in found]
        worst, n_poses = max(worst, w), n_poses + n
        if seg.pushing and seg.box in names:
            p = seg.path[-1]
            reach = contact_offset(scenario.car, scenario.box_spec)
            boxes[names.index(str(seg.box))] = [p[0] + reach * math.cos(p[2]),
                                                p[1] + reach * math.sin(p[2]), p[2]]
        prev = seg.path[-1]
    goals = scenario.goal_poses()
    dist = np.hypot(*(boxes[:, :2] - goals[:, :2]).T)
    turn = yaw_error_mod(boxes[:, 2], goals[:, 2])
    problems += [Problem(Violation.OFF_GOAL, None, f"box {names[k]} ends {dist[k]:.3f} m / "
                         f"{math.degrees(turn[k]):.1f} deg from its goal")
                 for k in np.flatnonzero((dist > goal.position) | (turn > goal.yaw))]
    final = np.asarray(plan.final_box_poses)
    if final.shape != boxes.shape or np.abs(final[:, :2] - boxes[:, :2]).max() > 1e-6:
        problems.append(Problem(Violation.FINAL_POSES, None,
                                "final_box_poses disagree with the replay"))
    return ValidationReport(not problems, tuple(problems), boxes, worst, n_poses,
                            frozenset(p.violation for p in problems))
