"""Planning a free drive to one rear-axle pose (the ReloPush-Reach task's planner).

The Reach task has no box: the car must park at a pushing pose. The plan is one
``APPROACH`` segment found by the same Hybrid A* (reverse allowed, free-driving radius,
swept collision checks against the walls) that ReloPush uses to reach its pushing poses,
so the expert that executes push plans executes this one too.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from planners.clock import planning_clock
from planners.config import PlannerConfig
from planners.geometry.collision import Footprint
from planners.plan import FailureReason, Plan, PlanFailure, Segment, SegmentKind, compute_metrics
from planners.relopush.episode import collision_world, motion_directions, reach_search
from planners.search.hybrid_astar import SearchStatus
from relopush_gym.tasks.scenario import Scenario

__all__ = ["ReachPlanner"]


class ReachPlanner:
    """Hybrid A* from the scenario's robot pose to a target pose in the empty room.

    Args:
        config: Planner settings (free-driving radius, wall margin, reaching caps).
    """

    def __init__(self, config: PlannerConfig | None = None) -> None:
        self.config = config or PlannerConfig()
        self._search = reach_search(self.config)

    def plan_to(self, scenario: Scenario, target: NDArray[np.float64],
                time_budget_s: float = 10.0) -> Plan | PlanFailure:
        """A plan whose only segment drives from ``scenario.robot`` to ``target``.

        Boxes in the scenario are obstacles (the Reach task has none).

        Args:
            scenario: The room, the car and its start pose.
            target: Rear-axle pose ``(x [m], y [m], yaw [rad])``.
            time_budget_s: Wall-clock cap [s] of the search.
        """
        t0 = planning_clock()
        world = collision_world(scenario, self.config, scenario.box_poses())
        start = np.asarray(scenario.robot, dtype=np.float64)
        goal = np.asarray(target, dtype=np.float64)
        res = self._search.plan(start, goal, world, Footprint.car(scenario.car),
                                deadline=t0 + time_budget_s)
        spent = planning_clock() - t0
        if res.status is not SearchStatus.FOUND:
            return PlanFailure(FailureReason.APPROACH_FAILED,
                               f"Hybrid A* {res.status.name} reaching {np.round(goal, 3)}",
                               spent)
        path = np.asarray(res.path, dtype=np.float64).copy()
        path[0], path[-1] = start, goal
        seg = Segment(SegmentKind.APPROACH, None, path, motion_directions(path), False)
        return Plan((seg,), compute_metrics((seg,), spent), np.zeros((0, 3)), ())
