"""The shared search driver of the graph planners: budget, passes, backtracking, restarts.

A subclass yields a round's options (deliveries to try, cheapest first); the driver tries
them depth first in copies of the live state (``episode.EpisodeState``). An option whose
motions cannot be built is crossed out on its own; a round with no workable option is a dead
end. With ``retry_orders`` a dead end backtracks to an earlier round's next option (at most
N + 1 times per attempt) and restarts with the stuck boxes first (at most N restarts). When
all attempts fail, later passes search further, each only after the ones before have
failed, so none changes a plan that an earlier pass finds: relocated pushes with parking
(``relocation_search``: face-changing pushes from the box-pose search; parking alone
without it), a deep pass
(``deep_backtracks`` times the backtracking allowance), searched pushes with parking
(``last_resort``), merged rounds with parking (``merged_rounds``: the subclass offers all its
entries of a round in one priority order), then searched and relocated pushes with parking
(``relocation_search`` with ``push_search``).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from planners.clock import planning_clock
from planners.config import PlannerConfig
from planners.plan import FailureReason, Plan, PlanFailure, compute_metrics
from planners.relopush.episode import (
    BudgetExceeded,
    EpisodeState,
    MotionFailed,
    Mover,
    Option,
    reach_search,
)
from planners.relopush.last_resort import push_searcher
from planners.relopush.push_graph import PushGraph
from planners.relopush.push_poses import delivered_mask, fit_arrivals, vertex_poses
from relopush_gym.geometry import square_corners
from relopush_gym.tasks.scenario import Scenario

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class SearchPass:
    """One pass of the search: backtracking allowance multiplier, last resorts offered.

    ``merged``: a round offers all its entries in one order (``ReloPushPlanner``).
    ``relocate``: relocated pushes are offered after a round's other options (after the
    searched ones with ``push``), and after a restart the stuck boxes' relocated pushes open
    each round (``ReloPushPlanner``).
    """

    backtracks: int = 1
    park: bool = False
    push: bool = False
    merged: bool = False
    relocate: bool = False


class _DeadEnd(Exception):  # noqa: N818
    def __init__(self, reason: FailureReason, detail: str) -> None:
        super().__init__(detail)
        self.reason, self.detail = reason, detail


def scenario_problem(scenario: Scenario) -> str | None:
    """Why a scenario cannot be planned at all (a goal square crossing a wall), else None."""
    ws, size = scenario.workspace, scenario.box_spec.size
    h = size / math.sqrt(2.0) + 1e-9  # every corner lies within h of the centre: inside
    near = [g for g in scenario.goals
            if not (h <= g.x <= ws.width - h and h <= g.y <= ws.height - h)]
    if not near:
        return None
    poses = np.array([g.pose for g in near]).reshape(-1, 3)
    for g, c in zip(near, square_corners(poses, size).tolist(), strict=True):
        xs, ys = [p[0] for p in c], [p[1] for p in c]  # all goals' corners in one call
        if min(xs) < 0 or min(ys) < 0 or max(xs) > ws.width or max(ys) > ws.height:
            return f"goal {g.name} at ({g.x:.3f}, {g.y:.3f}) crosses a wall (see fit_goals)"
    return None


class GraphPlanner:
    """Shared driver: budget, state, backtracking search and plan assembly."""

    name = "graph"

    def __init__(self, config: PlannerConfig | None = None) -> None:
        self.config = config or PlannerConfig()
        self._reach = reach_search(self.config)
        self._push_search = push_searcher(self.config)
        # per-plan search state, reset by _setup / _search
        self._goal_sides = np.zeros((0, 3))
        self._priority: list[int] = []
        self._stuck: list[int] = []
        self._graphs: dict[tuple[bytes, bytes, bool], PushGraph] = {}
        self._backtracks = 0
        self._pass = SearchPass()  # the running pass

    # --- subclass hooks -------------------------------------------------------------------
    def options(self, mover: Mover, state: EpisodeState) -> Iterator[Option]:
        """Deliveries to try this round, cheapest first."""
        raise NotImplementedError

    # --- driver ---------------------------------------------------------------------------
    def plan(self, scenario: Scenario, time_budget_s: float | None = None) -> Plan | PlanFailure:
        """Plan ``scenario``; never raises for expected failures, stops at the time budget."""
        t0 = planning_clock()
        budget = self.config.time_budget_s if time_budget_s is None else float(time_budget_s)
        problem = scenario_problem(scenario)
        if problem or not np.isfinite(budget) or budget <= 0:
            detail = problem or f"time budget must be > 0, got {budget!r}"
            return PlanFailure(FailureReason.INVALID_SCENARIO, detail, planning_clock() - t0)
        mover = Mover(scenario, self.config, planning_clock() + budget, self._reach)
        state = self._setup(scenario)
        try:
            final = self._search(mover, state)
        except BudgetExceeded:
            return PlanFailure(FailureReason.TIME_BUDGET_EXCEEDED,
                               f"no plan within {budget:.3g} s", planning_clock() - t0)
        except _DeadEnd as e:
            return PlanFailure(e.reason, e.detail, planning_clock() - t0)
        segs = tuple(final.segments)
        return Plan(segs, compute_metrics(segs, planning_clock() - t0), final.boxes,
                    tuple(final.order))

    def _setup(self, scenario: Scenario) -> EpisodeState:
        """Per-plan goal data and the initial state."""
        sc, cfg = scenario, self.config
        goals = sc.goal_poses()
        boxes = sc.box_poses().astype(np.float64)
        done = delivered_mask(boxes, goals, cfg.goal_tolerance, cfg.yaw_tolerance)
        self._priority, self._graphs = [], {}
        # on the final arc the car's outer rear corner swings this much wider than when straight
        hw = sc.car.half_width
        swing = float(np.hypot(cfg.r_push + hw, sc.car.back) - (cfg.r_push + hw))
        swing += cfg.fit_clearance
        self._goal_sides = fit_arrivals(vertex_poses(goals), sc.car, sc.box_spec,
                                        sc.workspace.width, sc.workspace.height,
                                        cfg.wall_margin + swing,
                                        cfg.goal_tolerance - cfg.fit_safety)
        return EpisodeState(boxes, np.asarray(sc.robot, dtype=np.float64), done)

    def passes(self) -> list[SearchPass]:
        """The search passes in order (each runs only after the ones before dead-ended).

        Plain; relocated pushes and parking (parking alone without ``relocation_search``);
        deep backtracking; searched pushes and parking; merged rounds and parking; searched
        and relocated pushes and parking.
        """
        cfg = self.config
        out = [SearchPass()]
        if not cfg.use_retry_orders:
            return out
        if cfg.relocation_search:  # cheap: relocated pushes without the Hybrid A* pushes
            out.append(SearchPass(park=cfg.max_parks > 0, relocate=True))
        elif cfg.max_parks > 0:
            out.append(SearchPass(park=True))
        if cfg.deep_backtracks > 1:
            out.append(SearchPass(backtracks=cfg.deep_backtracks))
        if cfg.push_search:
            out.append(SearchPass(park=cfg.max_parks > 0, push=True))
        if cfg.merged_rounds:
            out.append(SearchPass(park=cfg.max_parks > 0, merged=True))
        if cfg.push_search and cfg.relocation_search:
            out.append(SearchPass(park=cfg.max_parks > 0, push=True, relocate=True))
        return out

    def _search(self, mover: Mover, state: EpisodeState) -> EpisodeState:
        """Each pass of :meth:`passes` in turn, each only after the one before dead-ended.

        So a later pass can add solutions but never changes a plan an earlier one finds.
        """
        passes = self.passes()
        for k, this in enumerate(passes):
            self._pass, self._priority = this, []
            try:
                return self._attempts(mover, state)
            except _DeadEnd:
                if k == len(passes) - 1:
                    raise
            finally:
                self._pass = SearchPass()
        raise AssertionError("unreachable")

    def _attempts(self, mover: Mover, state: EpisodeState) -> EpisodeState:
        """Greedy search; with retries, restart with the stuck boxes delivered first."""
        restarts = len(state.delivered) if self.config.use_retry_orders else 0
        for attempt in range(restarts + 1):
            self._backtracks, self._stuck = 0, []
            try:
                return self._solve(mover, state.copy())
            except _DeadEnd:
                new = [b for b in self._stuck if b not in self._priority]
                if attempt == restarts or not new:
                    raise
                self._priority = new + self._priority
        raise AssertionError("unreachable")

    def _solve(self, mover: Mover, state: EpisodeState) -> EpisodeState:
        if state.delivered.all():
            return state
        err: MotionFailed | _DeadEnd | None = None
        for option in self.options(mover, state):
            trial = state.copy()
            try:
                option(trial)
            except MotionFailed as e:
                err = e
                continue
            if not self.config.use_retry_orders:
                return self._solve(mover, trial)
            try:
                return self._solve(mover, trial)
            except _DeadEnd as e:
                err = e
                self._backtracks += 1
                if self._backtracks > self._pass.backtracks * (len(state.delivered) + 1):
                    raise
        if not self._stuck:
            self._stuck = [int(b) for b in np.flatnonzero(~state.delivered)]
        if err is None:
            raise _DeadEnd(FailureReason.NO_PUSH_EDGE,
                           f"no push edge reaches a goal ({int((~state.delivered).sum())} left)")
        raise _DeadEnd(err.reason, err.detail)


__all__ = ["GraphPlanner", "Option", "SearchPass", "scenario_problem"]
