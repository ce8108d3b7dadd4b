"""The ReloPush planner: PT graph + prerelocation + blocker removal + greedy delivery order.

Each round (``relopush_reference.md`` section 8) builds the PT graph of the remaining boxes,
takes the 4 x 4 shortest-cost matrix of every box to its goal and tries the entries cheapest
first; an entry whose motions cannot be built (Hybrid A* approach, blocker placement, a push
that collides in the live world) is crossed out on its own. A delivery runs: blocker
relocations, then for each graph edge an optional prerelocation push, the approach and the
Dubins push. With ``retry_orders`` a dead end backtracks to an earlier round's next entry.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from functools import partial
from itertools import chain

import numpy as np
from numpy.typing import NDArray

from planners.config import PlannerConfig
from planners.geometry import dubins
from planners.plan import FailureReason, SegmentKind
from planners.relopush.blockers import blocker_targets, path_blockers
from planners.relopush.driver import GraphPlanner, Option, scenario_problem
from planners.relopush.episode import EpisodeState, MotionFailed, Mover
from planners.relopush.last_resort import (
    clearing_parkings,
    parkings,
    relocated_pushes,
    searched_pushes,
)
from planners.relopush.prerelocation import PreRelocator
from planners.relopush.push_graph import EdgeMotion, PushGraph, Repair, build_graph
from planners.relopush.push_poses import axle_behind, box_ahead, straight_poses
from relopush_gym.tasks.scenario import Scenario

FloatArray = NDArray[np.float64]


def direct_edges(graph: PushGraph) -> list[tuple[float, int, list[int]]]:
    """``(length, r, [u, v])`` of every startable single-edge delivery, side -> own arrival."""
    out = []
    for r in range(graph.m):
        for i in range(4):
            u = graph.box_vertex(r, i)
            for j in range(4):
                mo = graph.motions.get((u, graph.goal_vertex(r, j)))
                if mo is not None and (graph.approachable[u] or mo.prereloc is not None):
                    out.append((mo.length, r, [u, graph.goal_vertex(r, j)]))
    return out


class ReloPushPlanner(GraphPlanner):
    """ReloPush (Ahn & Mavrogiannis, ICRA 2025) with the corrections of docs/planner.md."""

    name = "relopush"

    def __init__(self, config: PlannerConfig | None = None) -> None:
        super().__init__(config)
        self._paths: dict[tuple[bytes, bytes], FloatArray] = {}  # edge_path's, per plan

    def repair(self, mover: Mover, state: EpisodeState, extended: bool) -> Repair | None:
        """The invalid-edge repair of this planner (prerelocation)."""
        if not self.config.prerelocation:
            return None
        return PreRelocator(state.boxes, mover.world(state.boxes), mover.car_fp, mover.push_fp,
                            self.config, mover.offset, mover.scenario.box_spec.size, extended)

    def options(self, mover: Mover, state: EpisodeState) -> Iterator[Option]:
        """Graph round: every finite (box, side, arrival) entry, cheapest first.

        With ``extended_prereloc``, once the paper's graph is exhausted the round rebuilds the
        graph with the extended prerelocation repair and offers its untried paths. In the
        merged pass both graphs' entries and the direct edges come in one order instead. In
        the relocation passes the stuck boxes' relocated pushes come first, then the parkings
        of a box that blocks every relocation of one of them.
        """
        if self._pass.relocate:  # the stuck boxes' relocated pushes come first here
            stuck = [b for b in self._priority if not state.delivered[b]]
            yield from relocated_pushes(mover, state, self._goal_sides, stuck)
            if self._pass.park and state.parks < self.config.max_parks:
                yield from clearing_parkings(mover, state, self._goal_sides, stuck)
        tried: dict[tuple[int, ...], PushGraph] = {}
        kinds = (False, True)[: 2 if self.config.use_extended_prereloc else 1]
        rounds = (self._merged_round(mover, state, kinds) if self._pass.merged
                  else chain.from_iterable(self._round(mover, state, e) for e in kinds))
        for verts, graph in rounds:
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
        if self._pass.park or self._pass.push or self._pass.relocate:
            yield from self.last_resorts(mover, state, {int(graph.owner[k[0]])
                                                        for k, graph in tried.items()})

    def last_resorts(self, mover: Mover, state: EpisodeState, routed: set[int]
                     ) -> Iterator[Option]:
        """Last resorts of a round (``planners.relopush.last_resort``).

        Searched pushes for the boxes without a graph delivery (``routed`` have one), then
        (``relocate``) relocated pushes for every remaining box, those first, except the
        priority boxes (offered already when the round opened), then parking.
        """
        cfg = self.config
        remaining = [int(b) for b in np.flatnonzero(~state.delivered)]
        todo = [b for b in remaining if b not in routed]
        if self._pass.push:
            yield from searched_pushes(mover, state, self._goal_sides, todo,
                                       self._push_search)
        if self._pass.relocate:  # also for boxes whose graph entries all failed
            rest = [b for b in remaining if b in routed]
            opened = set(self._priority)  # offered when the round opened (``options``)
            yield from relocated_pushes(mover, state, self._goal_sides,
                                        [b for b in todo + rest if b not in opened])
        if self._pass.park and state.parks < cfg.max_parks:
            yield from parkings(mover, state)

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
        for r, cost in enumerate(graph.cost_matrices().tolist()):
            entries += [(cost[i][j], r, i, j) for j in range(4) for i in range(4)
                        if math.isfinite(cost[i][j])]
        rank = {b: k for k, b in enumerate(self._priority)}
        order = sorted(entries, key=lambda e: (rank.get(int(graph.remaining[e[1]]), len(rank)),
                                               e[0]))
        for _, r, i, j in order:
            yield graph.delivery_path(r, i, j), graph

    def _merged_round(self, mover: Mover, state: EpisodeState, kinds: tuple[bool, ...]
                      ) -> Iterator[tuple[list[int], PushGraph]]:
        """The entries of both graphs and their direct edges in one order (priority, cost).

        The ``merged`` pass: a priority box whose only entries are in the extended graph, or
        whose cheapest path needs a blocker that cannot be placed, is still tried first.
        """
        mover.check_time()
        entries: list[tuple[float, int, PushGraph, list[int] | None, int]] = []
        for extended in kinds:
            graph = self._graph(mover, state, extended)
            for r, cost in enumerate(graph.cost_matrices().tolist()):
                entries += [(cost[i][j], r, graph, None, 4 * i + j) for j in range(4)
                            for i in range(4) if math.isfinite(cost[i][j])]
            entries += [(ln, r, graph, verts, 0) for ln, r, verts in direct_edges(graph)]
        rank = {b: k for k, b in enumerate(self._priority)}
        entries.sort(key=lambda e: (rank.get(int(e[2].remaining[e[1]]), len(rank)), e[0]))
        for _, r, graph, verts, ij in entries:
            yield (verts or graph.delivery_path(r, ij // 4, ij % 4)), graph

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
        """Rear-axle path of an edge's main push (read-only).

        Memoised per plan: the corridor and the push of a delivery, and every retry of it,
        sample the same curve.
        """
        if mo.path is not None:
            return mo.path
        key = (mo.q0.tobytes(), mo.q1.tobytes())
        hit = self._paths.get(key)
        if hit is None:
            hit = dubins.path(mo.q0, mo.q1, self.config.r_push, self.config.sample_step)
            hit.setflags(write=False)
            self._paths[key] = hit
        return hit

    def _setup(self, scenario: Scenario) -> EpisodeState:
        """The driver's per-plan setup, and a fresh edge-path memo."""
        self._paths = {}
        return super()._setup(scenario)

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


__all__ = ["GraphPlanner", "Option", "ReloPushPlanner", "scenario_problem"]
