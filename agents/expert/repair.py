"""Re-planning that finishes: the cheapest repair first, each with its own budget.

After a slide, a nudge or a failed push, the expert re-plans from the world as it is.
:class:`RepairPlanner` tries, in order:

* for a ``"goal"`` re-plan (a box rests outside the tolerance): corrective pushes
  (:mod:`planners.correction`) for the boxes near their goals, the other boxes in place, then
  the full planner for whatever is still undelivered, from where the corrections leave the
  world; when no correction applies, the full planner alone;
* for any other reason: the full planner, and when it fails, the same corrections-then-rest.

So a re-plan that the full planner solves is unchanged, except a ``"goal"`` re-plan, which a
short corrective push now answers (the full planner has no push a few centimetres long).
Each attempt has its own budget; planning times add up.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace

import numpy as np

from agents.expert.config import ExpertConfig
from agents.expert.execution import boxes_at_goal
from agents.expert.planning import Planner
from planners.plan import Plan, PlanFailure, compute_metrics
from relopush_gym.envs.state_source import GoalTolerance
from relopush_gym.tasks.scenario import Scenario

logger = logging.getLogger(__name__)


def correction_planner(config: ExpertConfig, tolerance: GoalTolerance) -> Planner:
    """The corrective-push planner with the expert's margins, then plainer settings.

    First the expert's obstacle and wall margins, then the obstacle margin alone, then a 1 cm
    obstacle margin with a shorter standoff (0.12 m, then 0.05 m with a longer approach
    search: a box near a wall or a neighbour leaves little room; with no margin at all, an
    approach squeezed past a box in a corner brushed it under the real car's tracking).
    Each Hybrid A* approach may take 2 s (the planner's 1 s ran out in a tight corner).
    """
    from planners.config import PlannerConfig  # lazy: the planners pull in numba kernels
    from planners.correction import CorrectionConfig, CorrectionPlanner

    base = PlannerConfig().with_(goal_tolerance=tolerance.position,
                                 yaw_tolerance=tolerance.yaw, reach_time_s=2.0)
    first = base.with_(obstacle_margin=config.planner_margin,
                       wall_margin=config.planner_wall_margin)
    rest = (base.with_(obstacle_margin=config.planner_margin),
            base.with_(obstacle_margin=config.planner_margin, standoff=0.12, retreat=0.12),
            base.with_(obstacle_margin=config.planner_margin, standoff=0.05, retreat=0.12,
                       reach_expansions=20_000))
    cfg = CorrectionConfig(planner=first, time_budget_s=config.correction_budget_s)
    return CorrectionPlanner(cfg, rest)


@dataclass(frozen=True, slots=True)
class RepairPlanner:
    """The expert's re-planning chain (see the module docstring).

    Attributes:
        planner: The full planner.
        corrector: The corrective-push planner, or None (no corrections).
        budget_s: The full planner's budget per call [s].
        correction_budget_s: The corrective planner's budget per call [s].
        tolerance: The env's goal tolerance (which boxes are delivered).
    """

    planner: Planner
    corrector: Planner | None
    budget_s: float
    correction_budget_s: float
    tolerance: GoalTolerance

    def plan(self, scenario: Scenario, reason: str | None) -> Plan | PlanFailure:
        """A plan from ``scenario`` for a re-plan of ``reason`` (None: the first plan)."""
        if self.corrector is None or reason is None:
            return self.planner.plan(scenario, time_budget_s=self.budget_s)
        spent = 0.0
        if reason != "goal":
            full = self.planner.plan(scenario, time_budget_s=self.budget_s)
            if isinstance(full, Plan):
                return full
            logger.info("full re-plan failed: %s (%s)", full.reason.value, full.detail)
            spent = full.planning_time_s
        fixed = self.corrector.plan(scenario, time_budget_s=self.correction_budget_s)
        if isinstance(fixed, Plan):
            return _timed(self._then_rest(scenario, fixed), spent)
        logger.info("no correction: %s (%s)", fixed.reason.value, fixed.detail)
        spent += fixed.planning_time_s
        if reason != "goal":
            return replace(fixed, planning_time_s=spent)
        return _timed(self.planner.plan(scenario, time_budget_s=self.budget_s), spent)

    def _then_rest(self, scenario: Scenario, fixed: Plan) -> Plan:
        """``fixed`` followed by the full planner's plan of the boxes still off goal.

        The corrections alone when the rest needs nothing or cannot be planned (the expert
        re-plans once they are done).
        """
        boxes = np.asarray(fixed.final_box_poses)
        if boxes_at_goal(scenario, boxes, self.tolerance).all():
            return fixed
        after = scenario.with_state(fixed.segments[-1].path[-1].copy(), boxes.copy())
        rest = self.planner.plan(after, time_budget_s=self.budget_s)
        if isinstance(rest, PlanFailure):
            return fixed
        segs = fixed.segments + rest.segments
        metrics = compute_metrics(segs, fixed.metrics.planning_time_s
                                  + rest.metrics.planning_time_s)
        return Plan(segs, metrics, rest.final_box_poses,
                    fixed.delivery_order + rest.delivery_order)


def _timed(result: Plan | PlanFailure, before: float) -> Plan | PlanFailure:
    """``result`` with ``before`` [s] of earlier attempts added to its planning time."""
    if isinstance(result, PlanFailure):
        return replace(result, planning_time_s=result.planning_time_s + before)
    return replace(result, metrics=replace(result.metrics, planning_time_s=result.metrics
                                           .planning_time_s + before))
