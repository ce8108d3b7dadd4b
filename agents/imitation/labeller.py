"""The expert as a labeller of states it did not visit itself (DAgger's oracle).

The ReloPush expert re-plans from any world state (``scenario.with_state``), so it can say
what it would do wherever the learner drove the car. Planning at every step would cost a
plan per label; the labeller instead keeps the expert's plan as a cache along the learner's
trajectory and re-plans only when the plan no longer applies:

* the expert's own closed loop re-plans on a contact loss, drift, a moved bystander or a
  missed goal (backing off and letting the boxes settle first, as it does when it drives);
* the labeller starts the same re-plan (back off if a box is at the bumper, let the boxes
  settle, plan from the true state) when the car is more than ``off_path`` from every pose of
  the plan or its heading is more than ``off_heading`` off the nearest pose (the tracker's
  labels would then steer back to a stale path), and ``retry_steps`` labels after a plan
  failed. Planning straight from a state with a box on the bumper fails, which is why the
  expert's own back-off is used rather than a bare re-plan.

:class:`LabelCost` counts labels, plan calls and planning time: plans per second and labels
per plan are the price of a DAgger round (docs/imitation.md).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from agents.expert.config import ExpertConfig
from agents.expert.controller import ExpertController
from agents.expert.planning import Planner, execution_planner
from planners.plan import Plan, PlanFailure
from relopush_gym.envs.state_source import EnvStateSource
from relopush_gym.geometry import wrap_to_pi
from relopush_gym.tasks.scenario import Scenario

__all__ = ["CountingPlanner", "ExpertLabeller", "LabelCost"]


@dataclass(slots=True)
class LabelCost:
    """Counters of what labelling cost.

    Attributes:
        labels: Actions asked for.
        plans: Planner calls.
        plan_time_s: Wall-clock time spent in the planner [s].
        reanchors: Re-plans started by the labeller (off the plan, or after a failed plan).
        failed_plans: Planner calls that found no plan.
    """

    labels: int = 0
    plans: int = 0
    plan_time_s: float = 0.0
    reanchors: int = 0
    failed_plans: int = 0

    @property
    def plans_per_second(self) -> float:
        """Planner throughput [plans/s of planning time]."""
        return self.plans / self.plan_time_s if self.plan_time_s > 0 else float("nan")

    @property
    def labels_per_plan(self) -> float:
        """How many labels one plan served (the cache's hit ratio, roughly)."""
        return self.labels / self.plans if self.plans else float("nan")


class CountingPlanner:
    """A planner that counts its calls and their time into a :class:`LabelCost`."""

    def __init__(self, planner: Planner, cost: LabelCost) -> None:
        self.planner, self.cost = planner, cost

    def plan(self, scenario: Scenario, time_budget_s: float = 10.0) -> Plan | PlanFailure:
        """The wrapped planner's answer, counted."""
        start = time.perf_counter()
        result = self.planner.plan(scenario, time_budget_s=time_budget_s)
        self.cost.plan_time_s += time.perf_counter() - start
        self.cost.plans += 1
        self.cost.failed_plans += isinstance(result, PlanFailure)
        return result


class ExpertLabeller:
    """What the expert would do in the env's current state, for any state.

    Args:
        env: The env the learner drives (possibly wrapped).
        planner: The expert's planner (default: ReloPush set up for execution).
        config: Expert settings.
        off_path: Re-plan when the car is farther than this from the plan [m].
        off_heading: ... or its heading differs from the nearest plan pose by more [rad].
        retry_steps: After the expert gave up, wait this many labels before re-planning
            again (an unsolvable state would otherwise cost a plan per step).
    """

    def __init__(self, env: Any, planner: Planner | None = None,
                 config: ExpertConfig | None = None, off_path: float = 0.2,
                 off_heading: float = 0.6, retry_steps: int = 10) -> None:
        # A learner causes many re-plans; the labeller never gives up on an episode.
        self.config = replace(config or ExpertConfig(), max_replans=1_000_000)
        self.cost = LabelCost()
        self.source = EnvStateSource(env)
        planner = planner or execution_planner("relopush", self.config,
                                               self.source.goal_tolerance)
        self.controller = ExpertController(self.source, CountingPlanner(planner, self.cost),
                                           self.config)
        self.off_path, self.off_heading = off_path, off_heading
        self._plan_id, self._poses = -1, np.zeros((0, 3))
        self.retry_steps, self._retry_at = retry_steps, 0
        self._triggered_plan = -1

    def label(self, episode_start: bool = False) -> np.ndarray:
        """The expert's normalised action ``(2,)`` for the current world state."""
        if episode_start:
            self.controller.new_episode()
            self._retry_at, self._triggered_plan = 0, -1
        elif self._should_replan():
            self._replan()
        # Labels are rate-limited from what the car does, not from the expert's last label.
        self.controller.sync_to_car()
        self.cost.labels += 1
        return self.controller.act()

    @property
    def valid(self) -> bool:
        """Whether the last label says what to do here (a label to learn from).

        Not a failed plan's stop, nor a command of a re-plan in progress (stopping, backing
        off, waiting for the boxes): learning those taught a learner to stall or reverse
        wherever the labeller had re-planned.
        """
        return not (self.controller.failed or self.controller.replanning)

    def _should_replan(self) -> bool:
        if self.controller.failed:
            return self.cost.labels >= self._retry_at
        # After a re-plan started, wait for its plan (the back-off itself leaves the path).
        return id(self.controller.plan) != self._triggered_plan and self._off_plan()

    def _replan(self) -> None:
        """The expert's own re-plan: back off, settle, plan from the current state."""
        c = self.controller
        self.cost.reanchors += 1
        self._retry_at = self.cost.labels + self.retry_steps
        self._triggered_plan = id(c.plan)
        c.replan("labeller")

    def _off_plan(self) -> bool:
        plan = self.controller.plan
        if plan is None:
            return False
        if id(plan) != self._plan_id:
            self._plan_id = id(plan)
            self._poses = np.concatenate([s.path for s in plan.segments])
        robot = self.source.world_state.robot
        d = np.hypot(self._poses[:, 0] - robot[0], self._poses[:, 1] - robot[1])
        i = int(d.argmin())
        heading = abs(float(wrap_to_pi(self._poses[i, 2] - robot[2])))
        return bool(d[i] > self.off_path or heading > self.off_heading)
