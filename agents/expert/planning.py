"""How the expert gets its plans: the :class:`Planner` protocol and the execution planner.

The expert plans with clearance first (obstacle and wall margins) and falls back to the plain
planner, so it never solves fewer instances than the planner does. On the Reach task
(:class:`TargetPlanner`) it plans a free drive to the env's target pose.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Protocol

import numpy as np
from numpy.typing import NDArray

from agents.expert.config import ExpertConfig
from planners.plan import Plan, PlanFailure
from relopush_gym.envs.state_source import GoalTolerance
from relopush_gym.tasks.scenario import Scenario

if TYPE_CHECKING:  # the planner pulls in numba kernels: imported where it is built
    from planners.reach_planner import ReachPlanner


class Planner(Protocol):
    """Anything with the planners' ``plan(scenario, time_budget_s)`` method."""

    def plan(self, scenario: Scenario, time_budget_s: float = ...) -> Plan | PlanFailure:
        """Plan a scenario."""
        ...


@dataclass(frozen=True, slots=True)
class FallbackPlanner:
    """Try planners in order; the first success wins. Failed attempts' time is added on.

    Attributes:
        planners: The planners, strictest first.
    """

    planners: tuple[Planner, ...]

    def plan(self, scenario: Scenario, time_budget_s: float = 10.0) -> Plan | PlanFailure:
        """The first successful plan, or the last failure (planning times summed)."""
        spent, result = 0.0, None
        for planner in self.planners:
            result = planner.plan(scenario, time_budget_s=time_budget_s)
            if isinstance(result, PlanFailure):
                spent += result.planning_time_s
                continue
            metrics = replace(result.metrics,
                              planning_time_s=result.metrics.planning_time_s + spent)
            return replace(result, metrics=metrics)
        assert isinstance(result, PlanFailure)
        return replace(result, planning_time_s=spent)


def execution_planner(name: str, config: ExpertConfig,
                      tolerance: GoalTolerance | None = None) -> Planner:
    """The planner ``name`` set up for execution: clearance first, the plain planner last.

    Tries, in order: obstacles inflated by ``planner_margin`` with walls ``planner_wall_margin``
    away; the same without the wall margin; the planner's own defaults (no margins), so the
    expert never solves fewer instances than the planner does.

    Args:
        name: ``relopush``, ``npr`` or ``mp``.
        config: The expert's settings (margins).
        tolerance: The env's success test (``StateSource.goal_tolerance``); the planner
            plans deliveries to it. None keeps ``PlannerConfig``'s defaults.
    """
    from planners import make_planner  # lazy: the planner pulls in numba kernels
    from planners.config import PlannerConfig

    margins = [(config.planner_margin, config.planner_wall_margin),
               (config.planner_margin, 0.0), (0.0, 0.0)]
    unique = list(dict.fromkeys(margins))
    base = PlannerConfig()
    if tolerance is not None:
        base = base.with_(goal_tolerance=tolerance.position, yaw_tolerance=tolerance.yaw)
    planners = tuple(make_planner(name, base.with_(obstacle_margin=o, wall_margin=w))
                     for o, w in unique)
    return planners[0] if len(planners) == 1 else FallbackPlanner(planners)


@dataclass(frozen=True, slots=True)
class TargetPlanner:
    """The :class:`Planner` of a task whose goal is a car pose read at plan time (Reach).

    Attributes:
        planner: Plans a free drive to a pose.
        target: Returns the current episode's target rear-axle pose (``env.target``).
    """

    planner: ReachPlanner
    target: Callable[[], NDArray[np.float64]]

    def plan(self, scenario: Scenario, time_budget_s: float = 10.0) -> Plan | PlanFailure:
        """A drive from the scenario's robot pose to the current target."""
        return self.planner.plan_to(scenario, self.target(), time_budget_s)
