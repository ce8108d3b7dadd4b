"""Layouts of the learning tasks: short feasible pushes (Push1/Push2) and pushing-pose targets.

``push_scenario`` draws axis-aligned boxes, each with a goal ``goal_distance_min`` to
``goal_distance_max`` away, and keeps a layout only if every box has a certificate push
(:func:`~relopush_gym.tasks.push_geometry.push_is_feasible`): a path of the planner's 1.55 m push
radius whose car-and-box footprints stay 2 cm inside the walls and clear of the other boxes'
starts and goals, so the boxes can be delivered one after the other in any order. Layouts
that the push radius makes impossible (a goal 30 cm beside its box, say) are never drawn.

``reach_target`` draws a pushing pose (the rear-axle pose behind a virtual box, facing it)
whose footprint fits the room, ``goal_distance_min`` to ``goal_distance_max`` from the start.
All randomness comes from the caller's ``np.random.Generator`` (the env's ``np_random``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from relopush_gym.geometry import rect_corners, to_local
from relopush_gym.specs import BoxSpec, CarSpec, Workspace
from relopush_gym.tasks.layouts import ScenarioGenerationError
from relopush_gym.tasks.push_geometry import push_footprints, push_is_feasible
from relopush_gym.tasks.scenario import Placement, Scenario, ScenarioError


@dataclass(frozen=True, slots=True)
class TaskParams:
    """Rules of the Push and Reach layouts.

    Attributes:
        n_boxes: Boxes (Push); 0 for Reach.
        distance_min: Smallest box-goal (Reach: start-target) distance [m].
        distance_max: Largest such distance [m].
        wall_margin: Footprints stay this far inside the walls [m].
        separation: Minimum distance between any two of the boxes' starts and goals [m].
        robot_clearance: Gap between the car's start footprint and any box [m].
        max_tries: Whole-layout attempts before :class:`ScenarioGenerationError`, and draws
            per item within one attempt.
    """

    n_boxes: int = 1
    distance_min: float = 0.5
    distance_max: float = 1.5
    wall_margin: float = 0.02
    separation: float = 0.5
    robot_clearance: float = 0.15
    max_tries: int = 100


def _draw_pair(rng: np.random.Generator, p: TaskParams, ws: Workspace, car: CarSpec,
               spec: BoxSpec, placed: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """One box and its goal, feasible and apart from the ``(K, 2)`` points ``placed``."""
    lo = spec.size / 2.0 + p.wall_margin
    for _ in range(p.max_tries):
        box = np.array([*rng.uniform((lo, lo), (ws.width - lo, ws.height - lo)), 0.0])
        d, a = rng.uniform(p.distance_min, p.distance_max), rng.uniform(-np.pi, np.pi)
        goal = box[:2] + d * np.array([np.cos(a), np.sin(a)])
        if not (lo <= goal[0] <= ws.width - lo and lo <= goal[1] <= ws.height - lo):
            continue
        pts = np.vstack([box[:2], goal])
        if len(placed) and (np.linalg.norm(placed[:, None] - pts[None], axis=-1)
                            < p.separation).any():
            continue
        others = np.column_stack([placed, np.zeros(len(placed))])
        if push_is_feasible(box, goal, car, spec, ws, p.wall_margin, obstacles=others):
            return box, goal
    return None


def _robot_start(rng: np.random.Generator, p: TaskParams, ws: Workspace, car: CarSpec,
                 spec: BoxSpec, boxes: np.ndarray) -> np.ndarray | None:
    reach = spec.size * np.sqrt(0.5) + p.robot_clearance
    for _ in range(p.max_tries):
        robot = np.array([*rng.uniform((0.5, 0.5), (ws.width - 0.5, ws.height - 0.5)),
                          rng.uniform(-np.pi, np.pi)])
        local = to_local(robot, boxes[:, :2])[0]
        inside = ((local[:, 0] > -car.back - reach) & (local[:, 0] < car.front + reach)
                  & (np.abs(local[:, 1]) < car.half_width + reach))
        corners = rect_corners(robot, car.front, car.back, car.half_width)[0]
        fits = (corners.min(axis=0) >= p.wall_margin).all() and (
            corners.max(axis=0) <= [ws.width - p.wall_margin, ws.height - p.wall_margin]).all()
        if not inside.any() and fits:
            return robot
    return None


def _all_clear(boxes: list[np.ndarray], goals: list[np.ndarray], p: TaskParams, ws: Workspace,
               car: CarSpec, spec: BoxSpec) -> bool:
    """Whether every box's push clears the other boxes' starts and goals (any order works)."""
    if len(boxes) < 2:
        return True
    for i, (b, g) in enumerate(zip(boxes, goals, strict=True)):
        others = [q for j, (bj, gj) in enumerate(zip(boxes, goals, strict=True)) if j != i
                  for q in (bj[:2], gj)]
        obstacles = np.column_stack([np.array(others), np.zeros(len(others))])
        if not push_is_feasible(b, g, car, spec, ws, p.wall_margin, obstacles=obstacles):
            return False
    return True


def _attempt(rng: np.random.Generator, p: TaskParams, ws: Workspace, car: CarSpec,
             spec: BoxSpec) -> Scenario | None:
    boxes, goals, placed = [], [], np.zeros((0, 2))
    for _ in range(p.n_boxes):
        pair = _draw_pair(rng, p, ws, car, spec, placed)
        if pair is None:
            return None
        boxes.append(pair[0])
        goals.append(pair[1])
        placed = np.vstack([placed, pair[0][:2], pair[1]])
    if not _all_clear(boxes, goals, p, ws, car, spec):
        return None
    robot = _robot_start(rng, p, ws, car, spec, np.array(boxes))
    if robot is None:
        return None
    try:
        return Scenario(
            tuple(Placement(f"b{i + 1}", float(b[0]), float(b[1])) for i, b in enumerate(boxes)),
            tuple(Placement(f"d{i + 1}", float(g[0]), float(g[1])) for i, g in enumerate(goals)),
            tuple((f"b{i}", f"d{i}") for i in range(1, p.n_boxes + 1)),
            (float(robot[0]), float(robot[1]), float(robot[2])), ws, car, spec)
    except ScenarioError:
        return None


def push_scenario(rng: np.random.Generator, params: TaskParams, workspace: Workspace,
                  car: CarSpec, box_spec: BoxSpec) -> Scenario:
    """A Push layout (see the module docstring).

    Raises:
        ScenarioGenerationError: No feasible layout within ``params.max_tries`` attempts
            (e.g. a room too small for the distance range).
    """
    for _ in range(params.max_tries):
        s = _attempt(rng, params, workspace, car, box_spec)
        if s is not None:
            return s
    raise ScenarioGenerationError(params.n_boxes, params.max_tries)


def reach_target(rng: np.random.Generator, params: TaskParams, workspace: Workspace,
                 car: CarSpec, box_spec: BoxSpec) -> tuple[np.ndarray, np.ndarray]:
    """A car start pose and a pushing-pose target ``(3,)`` each, drawn as the docstring says.

    Raises:
        ScenarioGenerationError: Nothing fits within ``params.max_tries`` attempts.
    """
    p, ws = params, workspace
    for _ in range(p.max_tries):
        start = _robot_start(rng, p, ws, car, box_spec, np.zeros((0, 3)))
        if start is None:
            break
        for _ in range(p.max_tries):
            d, a = rng.uniform(p.distance_min, p.distance_max), rng.uniform(-np.pi, np.pi)
            target = np.array([start[0] + d * np.cos(a), start[1] + d * np.sin(a),
                               rng.choice(4) * np.pi / 2.0 - np.pi])
            feet = push_footprints(target, car, box_spec)[0]
            if ((feet.min(axis=0) >= p.wall_margin).all()
                    and (feet.max(axis=0) <= [ws.width - p.wall_margin,
                                              ws.height - p.wall_margin]).all()):
                return start, target
    raise ScenarioGenerationError(0, p.max_tries)
