"""Pure helpers of plan execution: runs of a plan, push checks, retreats and goal errors.

:class:`~agents.expert.controller.ExpertController` composes these; they hold no state and read only
poses, so they are unit-testable without an env.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from agents.expert.tracker import run_slices
from planners.plan import Segment, SegmentKind
from relopush_gym.envs.state_source import GoalTolerance
from relopush_gym.geometry import (
    offset_poses,
    outside_depth,
    polygons_overlap_depth,
    square_corners,
    to_local,
    yaw_error_mod,
)
from relopush_gym.sim.state import DriveCommand
from relopush_gym.sim.vehicle import bicycle_step
from relopush_gym.specs import CarSpec
from relopush_gym.tasks.scenario import Scenario, robot_corners

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Run:
    """A constant-direction piece of a plan segment (or a retreat), as the tracker follows it.

    Attributes:
        poses: ``(k, 3)`` rear-axle poses.
        direction: +1 forward, -1 reverse.
        segment: The plan segment it belongs to; None for a retreat before a re-plan.
        box_path: ``(k, 3)`` planned box poses while pushing, else None.
        last_of_segment: Whether the segment ends with this run.
    """

    poses: FloatArray
    direction: int
    segment: Segment | None
    box_path: FloatArray | None
    last_of_segment: bool

    @property
    def pushing(self) -> bool:
        """Whether a box rides on the bumper during this run."""
        return self.segment is not None and self.segment.pushing


def runs_of(segment: Segment) -> list[Run]:
    """Split a segment at its cusps; zero-length runs are dropped (except the last)."""
    slices = run_slices(segment.direction)
    runs = []
    for k, (a, b, d) in enumerate(slices):
        poses = segment.path[a:b + 1]
        last = k == len(slices) - 1
        if np.hypot(*np.diff(poses[:, :2], axis=0).T).sum() <= 1e-9 and not last:
            continue
        box = None if segment.box_path is None else segment.box_path[a:b + 1]
        runs.append(Run(poses, d, segment, box, last))
    return runs


def box_in_car_frame(robot: FloatArray, box: FloatArray) -> FloatArray:
    """Box centre in the rear-axle frame ``(x ahead [m], y left [m])``."""
    return to_local(robot, np.asarray(box, dtype=np.float64)[None, :2])[0, 0]


def box_near_bumper(robot: FloatArray, boxes: FloatArray, scenario: Scenario) -> bool:
    """Whether any box is in front of the bumper, within 5 cm (a retreat is needed first)."""
    car, size = scenario.car, scenario.box_spec.size
    local = to_local(robot, boxes[:, :2])[0]
    near = (local[:, 0] > 0.0) & (local[:, 0] < car.front + size + 0.05)
    return bool((near & (np.abs(local[:, 1]) < car.half_width + size / 2 + 0.02)).any())


def drift_from_path(box: FloatArray, box_path: FloatArray, index: int) -> float:
    """Distance [m] from the box centre to the planned box path near ``index``.

    The nearest of the planned poses ``index - 3 .. index + 6`` counts, so a small lag of the
    progress index behind the car does not read as drift.
    """
    lo, hi = max(0, index - 3), min(len(box_path), index + 7)
    d = np.hypot(box_path[lo:hi, 0] - box[0], box_path[lo:hi, 1] - box[1])
    return float(d.min())


def retreat_poses(robot: FloatArray, distance: float, scenario: Scenario,
                  boxes: FloatArray, n: int = 9) -> FloatArray | None:
    """Poses of a straight reverse move of ``distance`` [m], or None when it would collide.

    The car must stay inside the walls and clear of every box (beyond 5 mm of contact, which
    the box it just pushed may still have).
    """
    poses = np.concatenate([offset_poses(robot, -s) for s in np.linspace(0.0, distance, n)])
    ws = scenario.workspace
    corners = robot_corners(poses, scenario.car)
    if outside_depth(corners, ws.width, ws.height).max() > 0.0:
        return None
    squares = square_corners(boxes, scenario.box_spec.size)
    for c in corners[1:]:
        if any(polygons_overlap_depth(c, sq) > 0.005 for sq in squares):
            return None
    return poses


def goal_errors(scenario: Scenario, boxes: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Per-box position error [m] and yaw error mod 90 degrees [rad] to the assigned goals."""
    goals = scenario.goal_poses()
    pos = np.hypot(boxes[:, 0] - goals[:, 0], boxes[:, 1] - goals[:, 1])
    return np.asarray(pos), yaw_error_mod(boxes[:, 2], goals[:, 2])


def boxes_at_goal(scenario: Scenario, boxes: FloatArray,
                  tolerance: GoalTolerance) -> NDArray[np.bool_]:
    """Per box of ``boxes (N, 3)``: within the goal tolerance of its goal (pose only)."""
    pos, yaw = goal_errors(scenario, boxes)
    return np.asarray((pos <= tolerance.position) & (yaw <= tolerance.yaw))


def delivers(segment: Segment, box: int, boxes: FloatArray, scenario: Scenario,
             tolerance: GoalTolerance) -> bool:
    """Whether ``segment`` puts box ``box`` at its goal (the others at ``boxes``).

    Some deliveries stop short on purpose (e.g. before pushing on from another face).
    """
    if segment.kind is not SegmentKind.DELIVER or segment.box_path is None:
        return False
    moved = np.array(boxes, dtype=np.float64)
    moved[box] = segment.box_path[-1]
    return bool(boxes_at_goal(scenario, moved, tolerance)[box])


def predict_pose(pose: FloatArray, in_flight: Iterable[DriveCommand], car: CarSpec,
                 dt: float) -> FloatArray:
    """Rear-axle pose ``(3,)`` once the commands still in flight have acted (latency).

    Each command drives the bicycle model for one control period ``dt`` [s].
    """
    for cmd in in_flight:
        pose = bicycle_step(pose, cmd.speed, cmd.steer, car.wheelbase, dt)[0]
    return pose
