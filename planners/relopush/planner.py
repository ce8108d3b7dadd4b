"""The ReloPush planner: PT graph + prerelocation + blocker removal + greedy delivery order.

Each round (``relopush_reference.md`` section 8) builds the PT graph of the remaining boxes,
takes the 4 x 4 shortest-cost matrix of every box to its goal and tries the entries cheapest
first; an entry whose motions cannot be built (Hybrid A* approach, blocker placement, a push
that collides in the live world) is crossed out on its own. A delivery runs: blocker
relocations, then for each graph edge an optional prerelocation push, the approach and the
Dubins push. With ``retry_orders`` a dead end backtracks to an earlier round's next entry.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from functools import partial

import numpy as np
from numpy.typing import NDArray

from planners.config import PlannerConfig
from planners.geometry import dubins
from planners.plan import FailureReason, Plan, PlanFailure, SegmentKind, compute_metrics
from planners.relopush.blockers import blocker_targets, path_blockers
from planners.relopush.episode import (
    BudgetExceeded,
    EpisodeState,
    MotionFailed,
    Mover,
    reach_search,
)
from planners.relopush.prerelocation import PreRelocator
from planners.relopush.push_graph import EdgeMotion, PushGraph, Repair, build_graph
from planners.relopush.push_poses import (
    axle_behind,
    box_ahead,
    delivered_mask,
    fit_arrivals,
    straight_poses,
    vertex_poses,
)
from relopush_gym.geometry import square_corners
from relopush_gym.scenario import Scenario

FloatArray = NDArray[np.float64]
Option = Callable[[EpisodeState], None]


class _DeadEnd(Exception):  # noqa: N818
    def __init__(self, reason: FailureReason, detail: str) -> None:
        super().__init__(detail)
        self.reason, self.detail = reason, detail


def scenario_problem(scenario: Scenario) -> str | None:
    """Why a scenario cannot be planned at all (a goal square crossing a wall), else None."""
    ws, size = scenario.workspace, scenario.box_spec.size
    for g in scenario.goals:
        c = square_corners(g.pose, size)[0]
        if c[:, 0].min() < 0 or c[:, 1].min() < 0 or c[:, 0].max() > ws.width or \
                c[:, 1].max() > ws.height:
            return f"goal {g.name} at ({g.x:.3f}, {g.y:.3f}) crosses a wall (see fit_goals)"
    return None


class GraphPlanner:
    """Shared driver: budget, state, backtracking search and plan assembly."""

    name = "graph"

    def __init__(self, config: PlannerConfig | None = None) -> None:
        self.config = config or PlannerConfig()
        self._reach = reach_search(self.config)
        # per-plan search state, reset by _setup / _search
        self._goal_sides = np.zeros((0, 3))
        self._priority: list[int] = []
        self._stuck: list[int] = []
        self._graphs: dict[tuple[bytes, bytes, bool], PushGraph] = {}
        self._backtracks = 0
        self._allow_parks = False

    # --- subclass hooks -------------------------------------------------------------------
    def options(self, mover: Mover, state: EpisodeState) -> Iterator[Option]:
        """Deliveries to try this round, cheapest first."""
        raise NotImplementedError

    # --- driver ---------------------------------------------------------------------------
    def plan(self, scenario: Scenario, time_budget_s: float | None = None) -> Plan | PlanFailure:
        """Plan ``scenario``; never raises for expected failures, stops at the time budget."""
        t0 = time.perf_counter()
        budget = self.config.time_budget_s if time_budget_s is None else float(time_budget_s)
        problem = scenario_problem(scenario)
        if problem or not np.isfinite(budget) or budget <= 0:
            detail = problem or f"time budget must be > 0, got {budget!r}"
            return PlanFailure(FailureReason.INVALID_SCENARIO, detail, time.perf_counter() - t0)
        mover = Mover(scenario, self.config, time.perf_counter() + budget, self._reach)
        state = self._setup(scenario)
        try:
            final = self._search(mover, state)
        except BudgetExceeded:
            return PlanFailure(FailureReason.TIME_BUDGET_EXCEEDED,
                               f"no plan within {budget:.3g} s", time.perf_counter() - t0)
        except _DeadEnd as e:
            return PlanFailure(e.reason, e.detail, time.perf_counter() - t0)
        segs = tuple(final.segments)
        return Plan(segs, compute_metrics(segs, time.perf_counter() - t0), final.boxes,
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

    def _search(self, mover: Mover, state: EpisodeState) -> EpisodeState:
        """The attempts without parking; if all dead-end, the same again with parking.

        Parking comes only after the plain search has failed, so it can add solutions but
        never change a plan the plain search finds.
        """
        try:
            return self._attempts(mover, state)
        except _DeadEnd:
            if not (self.config.use_retry_orders and self.config.max_parks > 0):
                raise
        self._allow_parks, self._priority = True, []
        try:
            return self._attempts(mover, state)
        finally:
            self._allow_parks = False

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
                if self._backtracks > len(state.delivered) + 1:
                    raise
        if not self._stuck:
            self._stuck = [int(b) for b in np.flatnonzero(~state.delivered)]
        if err is None:
            raise _DeadEnd(FailureReason.NO_PUSH_EDGE,
                           f"no push edge reaches a goal ({int((~state.delivered).sum())} left)")
        raise _DeadEnd(err.reason, err.detail)


class ReloPushPlanner(GraphPlanner):
    """ReloPush (Ahn & Mavrogiannis, ICRA 2025) with the corrections of docs/planner.md."""

    name = "relopush"

    def repair(self, mover: Mover, state: EpisodeState, extended: bool) -> Repair | None:
        """The invalid-edge repair of this planner (prerelocation)."""
        if not self.config.prerelocation:
            return None
        return PreRelocator(state.boxes, mover.world(state.boxes), mover.car_fp, mover.push_fp,
                            self.config, mover.offset, mover.scenario.box_spec.size, extended)

    def options(self, mover: Mover, state: EpisodeState) -> Iterator[Option]:
        """Graph round: every finite (box, side, arrival) entry, cheapest first.

        With ``extended_prereloc``, once the paper's graph is exhausted the round rebuilds the
        graph with the extended prerelocation repair and offers its untried paths.
        """
        tried: dict[tuple[int, ...], PushGraph] = {}
        for extended in (False, True)[: 2 if self.config.use_extended_prereloc else 1]:
            for verts, graph in self._round(mover, state, extended):
                if tuple(verts) not in tried:
                    tried[tuple(verts)] = graph
                    yield partial(self.deliver, mover, graph=graph, verts=verts)
        if not self.config.use_retry_orders:
            return
        for choice in (1, 2):  # the same paths with other blocker placements
            for key, graph in tried.items():
                if path_blockers(graph, list(key)):
                    yield partial(self.deliver, mover, graph=graph, verts=list(key),
                                  choice=choice)
        if self._allow_parks and state.parks < self.config.max_parks:
            yield from self.parkings(mover, state)

    def parkings(self, mover: Mover, state: EpisodeState) -> Iterator[Option]:
        """Last resort of a round: push one remaining box straight out of the way.

        Every remaining box gets its ``park_targets`` nearest straight targets that keep
        ``blocker_clearance`` from the other boxes and from every remaining goal; the search
        then goes on from the new state (at most ``max_parks`` parkings per attempt).
        """
        cfg, sc = self.config, mover.scenario
        keep_clear = sc.goal_poses()[~state.delivered, :2]
        for b in np.flatnonzero(~state.delivered):
            targets = blocker_targets(state.boxes, int(b), keep_clear, sc.workspace,
                                      sc.box_spec.size, cfg.blocker_clearance, cfg.blocker_step,
                                      cfg.wall_margin, cfg.blocker_spread)
            for heading, dist in targets[:cfg.park_targets]:
                yield partial(self.park, mover, box=int(b), heading=heading, dist=dist)

    def park(self, mover: Mover, state: EpisodeState, *, box: int, heading: float,
             dist: float) -> None:
        """Push ``box`` straight ``dist`` [m] along ``heading`` (it stays undelivered)."""
        mover.straight_push(state, box, SegmentKind.CLEAR_BLOCKER, heading, dist)
        state.parks += 1

    def _graph(self, mover: Mover, state: EpisodeState, extended: bool) -> PushGraph:
        """The round's graph, cached by world state (restarts and backtracks revisit states)."""
        key = (state.boxes.tobytes(), state.delivered.tobytes(), extended)
        if key in self._graphs:
            return self._graphs[key]
        remaining = np.flatnonzero(~state.delivered).astype(np.int64)
        graph = build_graph(state.boxes, self._goal_sides, remaining, mover.offset,
                            mover.world(state.boxes), mover.push_fp, self.config.r_push,
                            self.config.sample_step, self.repair(mover, state, extended),
                            (mover.car_fp, self.config.standoff),
                            self.config.through_penalty if extended else None)
        self._graphs[key] = graph
        return graph

    def _round(self, mover: Mover, state: EpisodeState, extended: bool
               ) -> Iterator[tuple[list[int], PushGraph]]:
        mover.check_time()
        graph = self._graph(mover, state, extended)
        entries = []
        for r in range(graph.m):
            cost = graph.cost_matrix(r)
            entries += [(float(cost[i, j]), r, i, j) for j in range(4) for i in range(4)
                        if np.isfinite(cost[i, j])]
        rank = {b: k for k, b in enumerate(self._priority)}
        order = sorted(entries, key=lambda e: (rank.get(int(graph.remaining[e[1]]), len(rank)),
                                               e[0]))
        for _, r, i, j in order:
            yield graph.delivery_path(r, i, j), graph

    # --- executing one delivery --------------------------------------------------------
    def deliver(self, mover: Mover, state: EpisodeState, *, graph: PushGraph,
                verts: list[int], choice: int = 0) -> None:
        """Blockers aside, then drive every edge of ``verts``; marks the box delivered.

        ``choice`` skips that many of each blocker's nearest workable targets (retries).
        """
        box = int(graph.owner[verts[0]])
        motions = [graph.motions[(u, v)] for u, v in zip(verts[:-1], verts[1:], strict=True)]
        blockers = path_blockers(graph, verts)
        if blockers and not self.config.blocker_removal:
            raise MotionFailed(FailureReason.NO_SOLUTION, "path needs blocker removal")
        corridor = self.corridor(mover, motions)
        for b in blockers:
            self.clear_blocker(mover, state, b, corridor, choice)
        for mo in motions:
            self.drive_edge(mover, state, box, mo)
        state.delivered[box] = True
        state.order.append(mover.scenario.boxes[box].name)

    def edge_path(self, mo: EdgeMotion) -> FloatArray:
        """Rear-axle path of an edge's main push."""
        if mo.path is not None:
            return mo.path
        return dubins.path(mo.q0, mo.q1, self.config.r_push, self.config.sample_step)

    def drive_edge(self, mover: Mover, state: EpisodeState, box: int, mo: EdgeMotion) -> None:
        """Optional prerelocation, approach to ``mo.q0``, then the push to ``mo.q1``."""
        if mo.prereloc is not None:
            mover.straight_push(state, box, SegmentKind.PRERELOCATE, mo.prereloc.heading,
                                mo.prereloc.distance)
        mover.approach(state, box, mo.q0)
        mover.push(state, box, SegmentKind.DELIVER, self.edge_path(mo))

    def corridor(self, mover: Mover, motions: list[EdgeMotion]) -> FloatArray:
        """``(P, 2)`` points a delivery sweeps (the blocker targets keep clear of them).

        Box centres and rear axle along its pushes, plus where the car stands to start each
        push and each prerelocation push.
        """
        pts, back = [], self.config.standoff
        for mo in motions:
            axle = self.edge_path(mo)[::2]
            pts += [axle[:, :2], box_ahead(axle, mover.offset)[:, :2],
                    axle_behind(mo.q0, back)[:, :2]]
            if mo.prereloc is not None:
                pre = mo.prereloc
                u = np.array([np.cos(pre.heading), np.sin(pre.heading)])
                start = mover.contact(pre.centre - pre.distance * u, pre.heading)
                line = straight_poses(axle_behind(start, back)[0], back + pre.distance
                                      + mover.offset, 0.1)
                pts.append(line[:, :2])
        return np.vstack(pts)

    def clear_blocker(self, mover: Mover, state: EpisodeState, b: int,
                      corridor: FloatArray, choice: int = 0) -> None:
        """Push blocker ``b`` straight to the nearest target whose motions all check out.

        With ``choice`` k > 0 the first k workable targets are passed over.
        """
        cfg, sc = self.config, mover.scenario
        spread = np.inf if cfg.paper_mode else cfg.blocker_spread
        targets = blocker_targets(state.boxes, b, corridor, sc.workspace, sc.box_spec.size,
                                  cfg.blocker_clearance, cfg.blocker_step, cfg.wall_margin,
                                  spread)
        for heading, dist in targets:
            trial = state.copy()
            try:
                mover.straight_push(trial, b, SegmentKind.CLEAR_BLOCKER, heading, dist)
            except MotionFailed:
                continue
            if choice > 0:
                choice -= 1
                continue
            state.__dict__.update(trial.__dict__)
            return
        raise MotionFailed(FailureReason.NO_SOLUTION, f"no free place for blocker {b}")


__all__ = ["GraphPlanner", "ReloPushPlanner", "scenario_problem"]
