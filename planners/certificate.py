"""Failure certificates: whether a failed instance is provably infeasible.

An instance is ``provably_infeasible`` when some box cannot reach its goal even alone in the
empty room (walls only), which no planner can fix. The test of one box:

1. ReloPush plans the box alone (every pass, relocated pushes included); success means
   feasible.
2. The exhaustive box-pose search of ``planners.push_reach.search`` runs from the box in the empty
   room: forward pushes on any of the 4 faces, any number of face changes (each with the
   car's standoff pose free, where the planner's approach ends), arcs at 1, 1/2 and 0 times
   the largest pushing curvature, with no check of the drive to the standoff pose or between
   its samples (so it reaches a superset of what the planner's pushes reach). A reached pose
   within the goal tolerance plus ``goal_slack`` (position and ``yaw_cell``) means feasible;
   so does a search that stops at its cell cap (not proven).

Only when the search exhausts every reachable cell without coming near the goal is the box
certified. The proof is relative to the planner's motion model (pushes on faces with the box
held at the bumper, turning radius >= r_push) and to the search lattice, where two poses in
one cell count as one (see ``docs/planner.md``).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, replace
from functools import partial

import numpy as np
from numpy.typing import NDArray

from planners.config import PlannerConfig
from planners.geometry.collision import CollisionWorld, Footprint
from planners.push_reach import PushReach, PushReachConfig, PushReachSearch
from planners.relopush.push_poses import delivered_mask
from relopush_gym.specs import contact_offset
from relopush_gym.tasks.scenario import Scenario

FloatArray = NDArray[np.float64]


class FailureClass(enum.Enum):
    """Why an instance has no plan."""

    PROVABLY_INFEASIBLE = "provably_infeasible"
    PLANNER_FAILURE = "planner_failure"


@dataclass(frozen=True, slots=True)
class Certificate:
    """The class of a failure, the box that proves infeasibility (if any) and why."""

    failure_class: FailureClass
    box: str | None
    detail: str


def alone(scenario: Scenario, k: int) -> Scenario:
    """The scenario with box ``k`` and its goal only (the car where it starts)."""
    box = scenario.boxes[k]
    name = dict(scenario.assignment)[box.name]
    goal = next(g for g in scenario.goals if g.name == name)
    return replace(scenario, boxes=(box,), goals=(goal,), assignment=((box.name, goal.name),))


class Certifier:
    """Certificates for one planner configuration (keeps its planner warm).

    Args:
        config: The planner's settings (its radius, margins and tolerances are the proof's).
        lattice: The box-pose search lattice (``planners.push_reach.search``).
    """

    def __init__(self, config: PlannerConfig | None = None,
                 lattice: PushReachConfig | None = None) -> None:
        from planners.relopush.planner import ReloPushPlanner

        self.config = config or PlannerConfig()
        self.lattice = lattice or PushReachConfig()
        self._planner = ReloPushPlanner(self.config)

    def certify(self, scenario: Scenario) -> Certificate:
        """``PROVABLY_INFEASIBLE`` with the first box that cannot be delivered alone."""
        cfg = self.config
        done = delivered_mask(scenario.box_poses(), scenario.goal_poses(), cfg.goal_tolerance,
                              cfg.yaw_tolerance)
        for k in np.flatnonzero(~done):
            why = self.box_infeasible(scenario, int(k))
            if why is not None:
                return Certificate(FailureClass.PROVABLY_INFEASIBLE, scenario.boxes[k].name, why)
        return Certificate(FailureClass.PLANNER_FAILURE, None,
                           "every box reaches its goal alone in the empty room")

    def box_infeasible(self, scenario: Scenario, k: int) -> str | None:
        """Why box ``k`` cannot reach its goal alone, or None if it can (or is unproven)."""
        if self._planner.plan(alone(scenario, k)).success:
            return None
        res = self.search(scenario, k)
        if res.reached or not res.exhausted:
            return None
        return (f"box {scenario.boxes[k].name} alone: ReloPush fails, and the box-pose search "
                f"exhausted {res.cells} cells ({res.layers} pushes deep) without coming within "
                f"{self.config.goal_tolerance + self.lattice.goal_slack:.2f} m of its goal")

    def search(self, scenario: Scenario, k: int) -> PushReach:
        """Step 2 for box ``k``: the box-pose search in the empty room, to its goal's cells."""
        sc, cfg, lat = scenario, self.config, self.lattice
        world = CollisionWorld(sc.workspace, np.zeros((0, 3)), sc.box_spec.size,
                               cfg.wall_margin, cfg.obstacle_margin, cfg.sweep_tolerance)
        search = PushReachSearch(contact_offset(sc.car, sc.box_spec), cfg.r_push,
                                 Footprint.pushing(sc.car, sc.box_spec), Footprint.car(sc.car),
                                 cfg.standoff, lat)
        goal = sc.goal_poses()[k].astype(np.float64)
        return search.run(sc.box_poses()[k].astype(np.float64), world, partial(
            near_goal, goal=goal, tolerance=cfg.goal_tolerance + lat.goal_slack,
            yaw_tolerance=cfg.yaw_tolerance + lat.yaw_cell))


def near_goal(boxes: FloatArray, *, goal: FloatArray, tolerance: float,
              yaw_tolerance: float) -> NDArray[np.bool_]:
    """Which box poses ``(N, 3)`` are within the tolerances [m, rad mod 90 deg] of ``goal``."""
    return delivered_mask(boxes, np.broadcast_to(goal, boxes.shape), tolerance, yaw_tolerance)


__all__ = ["Certificate", "Certifier", "FailureClass", "alone", "near_goal"]
