"""Frozen scenario types: the single problem description read by the env and the planner.

A :class:`Scenario` holds the workspace, the car's start pose (rear axle), the boxes, the goal
locations and the fixed box -> goal assignment. It is validated on construction: every problem
raises :class:`ScenarioError`, whose ``problems`` name the field and value.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field, replace

import numpy as np

from relopush_gym.geometry import (
    outside_depth,
    polygons_overlap_depth,
    rect_corners,
    square_corners,
    wrap_to_pi,
)
from relopush_gym.specs import BoxSpec, CarSpec, Workspace
from relopush_gym.tasks.push_geometry import arrival_shift

_log = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class Problem:
    """One reason a scenario is invalid: where (``line``, ``field``), the value and why."""

    field: str
    value: str
    reason: str
    line: int | None = None
    path: str | None = None

    def __str__(self) -> str:
        where = f"{self.path or '<input>'}:{self.line}: " if self.line is not None else ""
        return f"{where}{self.field}={self.value}: {self.reason}"


class ScenarioError(ValueError):
    """A scenario or instance file is invalid; ``problems`` lists every reason found."""

    def __init__(self, problems: list[Problem]) -> None:
        self.problems = list(problems)
        shown = "; ".join(str(p) for p in self.problems[:5])
        more = f" (+{len(self.problems) - 5} more)" if len(self.problems) > 5 else ""
        super().__init__(f"invalid scenario: {shown}{more}")


@dataclass(frozen=True, slots=True)
class Placement:
    """A named box or goal: centre ``(x, y)`` [m], yaw ``th`` [rad], ``n_sides`` pushing sides."""

    name: str
    x: float
    y: float
    th: float = 0.0
    n_sides: int = 4

    @property
    def pose(self) -> np.ndarray:
        """The pose ``(x, y, th)`` as a float64 array."""
        return np.array([self.x, self.y, self.th])


@dataclass(frozen=True, slots=True)
class Scenario:
    """A rearrangement problem.

    Attributes:
        boxes: The boxes in their start placements.
        goals: The goal locations.
        assignment: ``(box name, goal name)`` pairs, a bijection between boxes and goals.
        robot: Start pose of the car's rear axle ``(x, y, yaw)``.
        workspace: The walled rectangle.
        car: The car; its footprint must start inside the walls and clear of boxes.
        box_spec: The cubes.
        overlap_tolerance: Overlaps and wall crossings deeper than this [m] are rejected. 1 mm
            for problem files (physics resolves anything smaller); :meth:`with_state` uses the
            simulator's own contact tolerance (1 cm) so a mid-episode snapshot is accepted.
    """

    boxes: tuple[Placement, ...]
    goals: tuple[Placement, ...]
    assignment: tuple[tuple[str, str], ...]
    robot: tuple[float, float, float]
    workspace: Workspace = field(default_factory=Workspace)
    car: CarSpec = field(default_factory=CarSpec)
    box_spec: BoxSpec = field(default_factory=BoxSpec)
    overlap_tolerance: float = 1e-3

    def __post_init__(self) -> None:
        problems = validate(self)
        if problems:
            raise ScenarioError(problems)

    @property
    def n_boxes(self) -> int:
        """Number of boxes."""
        return len(self.boxes)

    def box_poses(self) -> np.ndarray:
        """``(N, 3)`` box poses in ``boxes`` order."""
        return np.array([(b.x, b.y, b.th) for b in self.boxes], dtype=np.float64).reshape(-1, 3)

    def goal_poses(self) -> np.ndarray:
        """``(N, 3)`` goal poses ordered like ``boxes`` (the goal assigned to each box)."""
        goals = {g.name: g for g in self.goals}
        target = dict(self.assignment)
        picked = [goals[target[b.name]] for b in self.boxes]
        return np.array([(g.x, g.y, g.th) for g in picked], dtype=np.float64).reshape(-1, 3)

    def with_state(
        self, robot: np.ndarray, box_poses: np.ndarray, overlap_tolerance: float = 0.01
    ) -> Scenario:
        """The same problem from another world state (for re-planning mid-episode)."""
        boxes = tuple(
            replace(b, x=float(p[0]), y=float(p[1]), th=float(p[2]))
            for b, p in zip(self.boxes, np.asarray(box_poses), strict=True)
        )
        r = np.asarray(robot, dtype=np.float64)
        robot_pose = (float(r[0]), float(r[1]), float(r[2]))
        return replace(self, boxes=boxes, robot=robot_pose, overlap_tolerance=overlap_tolerance)


def robot_corners(pose: np.ndarray, car: CarSpec) -> np.ndarray:
    """``(N, 4, 2)`` corners of the car body (rear axle frame) at ``(N, 3)`` poses."""
    return rect_corners(pose, car.front, car.back, car.half_width)


def _finite_problems(s: Scenario) -> list[Problem]:
    out = []
    for kind, items in (("boxes", s.boxes), ("goals", s.goals)):
        for p in items:
            for attr in ("x", "y", "th"):
                v = getattr(p, attr)
                if not isinstance(v, (int, float)) or not math.isfinite(v):
                    out.append(Problem(f"{kind}.{p.name}.{attr}", repr(v), "not a finite number"))
            if p.n_sides < 1:
                out.append(Problem(f"{kind}.{p.name}.n_sides", str(p.n_sides), "must be >= 1"))
    for i, v in enumerate(s.robot):
        if not isinstance(v, (int, float)) or not math.isfinite(v):
            out.append(Problem(f"robot[{i}]", repr(v), "not a finite number"))
    return out


def _assignment_problems(s: Scenario) -> list[Problem]:
    out = []
    box_names = [b.name for b in s.boxes]
    goal_names = [g.name for g in s.goals]
    for kind, names in (("boxes", box_names), ("goals", goal_names)):
        dups = sorted({n for n in names if names.count(n) > 1})
        if dups:
            out.append(Problem(kind, ",".join(dups), "duplicate names"))
    srcs = [a for a, _ in s.assignment]
    dsts = [b for _, b in s.assignment]
    if sorted(srcs) != sorted(set(box_names)) or len(srcs) != len(box_names):
        out.append(Problem("assign", repr(s.assignment), "must assign every box exactly once"))
    if len(set(dsts)) != len(dsts) or not set(dsts) <= set(goal_names):
        out.append(Problem("assign", repr(s.assignment), "goals must be distinct, known names"))
    return out


def _geometry_problems(s: Scenario) -> list[Problem]:
    out = []
    ws, size = s.workspace, s.box_spec.size
    bodies = [(f"boxes.{b.name}", square_corners(b.pose, size)[0]) for b in s.boxes]
    bodies.append(("robot", robot_corners(np.array(s.robot), s.car)[0]))
    for name, poly in bodies:
        depth = float(outside_depth(poly[None], ws.width, ws.height)[0])
        if depth > s.overlap_tolerance:
            out.append(Problem(name, f"{depth:.4f} m", "sticks out of the workspace"))
    polys = np.array([poly for _, poly in bodies])
    centres = polys.mean(axis=1)
    radii = np.linalg.norm(polys - centres[:, None], axis=-1).max(axis=1)
    apart = np.linalg.norm(centres[:, None] - centres[None], axis=-1) > radii[:, None] + radii
    for i in range(len(bodies)):
        for j in range(i + 1, len(bodies)):
            if apart[i, j]:  # bounding circles apart: the exact SAT test cannot find overlap
                continue
            depth = polygons_overlap_depth(bodies[i][1], bodies[j][1])
            if depth > s.overlap_tolerance:
                out.append(Problem(f"{bodies[i][0]}|{bodies[j][0]}", f"{depth:.4f} m", "overlap"))
    for g in s.goals:
        if not ws.contains_point(g.x, g.y):
            out.append(Problem(f"goals.{g.name}", f"({g.x}, {g.y})", "centre outside workspace"))
    return out


def validate(s: Scenario) -> list[Problem]:
    """Every problem with ``s``: non-finite numbers, names, assignment, bounds and overlaps."""
    problems = _finite_problems(s) + _assignment_problems(s)
    if problems:
        return problems
    return _geometry_problems(s)


def fit_goals(s: Scenario, margin: float = 0.02) -> Scenario:
    """Move each goal only as far as needed for one pushing pose to deliver its box there.

    A goal counts as deliverable when, for at least one of the box's four push headings, the
    car standing at the pushing pose with the box on its bumper lies ``margin`` [m] inside the
    walls. Otherwise the goal moves by the smallest world-axis shift that makes one heading
    fit (:func:`~relopush_gym.tasks.push_geometry.arrival_shift`). Every move is logged (INFO).

    The paper's ``data_2o1r`` puts goal d1 in the room corner: a cube could sit 8.5 cm from
    both walls, but the 0.285 m wide car pushing it could not, so d1 moves to about
    ``(0.095, 0.1625)`` or ``(0.1625, 0.095)``, whichever is nearer (docs/env.md).
    """
    goals = []
    for g in s.goals:
        shift, heading = arrival_shift(g.pose, s.car, s.box_spec, s.workspace, margin)
        if not np.isfinite(shift).all():
            _log.warning("goal %s at (%.3f, %.3f): no pushing pose fits the room", g.name,
                         g.x, g.y)
            goals.append(g)
            continue
        if float(np.hypot(*shift)) > 1e-9:  # rounding-level shifts keep fit_goals idempotent
            moved = replace(g, x=float(g.x + shift[0]), y=float(g.y + shift[1]))
            _log.info("goal %s moved %.3f m from (%.3f, %.3f) to (%.3f, %.3f) so the car can "
                      "push its box there (heading %.0f deg)", g.name, float(np.hypot(*shift)),
                      g.x, g.y, moved.x, moved.y, math.degrees(heading))
            g = moved
        goals.append(g)
    return replace(s, goals=tuple(goals))


def normalized(s: Scenario) -> Scenario:
    """``s`` with the robot yaw wrapped to [-pi, pi)."""
    x, y, yaw = s.robot
    return replace(s, robot=(x, y, float(wrap_to_pi(yaw))))
