"""Last resorts of a dead-end round: searched pushes and parking (improvements, issue 9).

They are offered only after the plain search (graph deliveries, backtracking, restarts) has
failed, so they add solutions but never change a plan found without them.

- *Searched pushes.* A box the round's PT graph cannot deliver at all (no finite entry in its
  cost matrix) gets forward Hybrid A* pushes (r_push, the pushing footprint, the live world)
  from each side the car can stand behind to each of its goal's 4 arrivals, capped at
  ``push_search_expansions``. The graph's Dubins edges only go via other boxes' sides; a
  search finds the multi-turn routes around obstacles that a box next to a wall needs.
- *Parking.* One remaining box is pushed straight to one of its ``park_targets`` nearest
  targets that keep ``blocker_clearance`` from the other boxes and from every remaining goal;
  the search goes on from there (the box stays undelivered).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import replace
from functools import partial

import numpy as np
from numpy.typing import NDArray

from planners.config import PlannerConfig
from planners.plan import SegmentKind
from planners.relopush.blockers import blocker_targets
from planners.relopush.episode import EpisodeState, Mover, Option
from planners.relopush.push_poses import axle_behind, vertex_poses
from planners.search.hybrid_astar import HybridAStar, HybridAStarConfig, SearchStatus

FloatArray = NDArray[np.float64]


def push_searcher(config: PlannerConfig) -> HybridAStar:
    """Forward-only Hybrid A* at ``r_push`` capped at ``push_search_expansions``.

    The wall-clock cap (``push_search_time_s``) lies well above the expansion cap's cost, so
    the expansion count binds and results do not depend on machine load.
    """
    base = config.hybrid_astar or HybridAStarConfig()
    return HybridAStar(replace(base, turning_radius=config.r_push, allow_reverse=False,
                               max_expansions=config.push_search_expansions,
                               time_budget_s=config.push_search_time_s))


def searched_pushes(mover: Mover, state: EpisodeState, goal_sides: FloatArray,
                    boxes: list[int], search: HybridAStar) -> Iterator[Option]:
    """Deliveries of ``boxes`` along forward Hybrid A* pushes, shortest first.

    Args:
        mover: The plan's motion builder (its Hybrid A* results are memoised per plan).
        state: The round's state.
        goal_sides: ``(4 N, 3)`` fitted arrival vertices of every box's goal.
        boxes: Scenario indices of the boxes to search pushes for.
        search: The push search (:func:`push_searcher`).
    """
    cfg = mover.config
    world = mover.world(state.boxes)
    entries: list[tuple[float, int, FloatArray]] = []
    for n in boxes:
        keep = np.arange(len(state.boxes)) != n
        q0s = axle_behind(vertex_poses(state.boxes[n]), mover.offset)
        stand = world.poses_free(axle_behind(q0s, cfg.standoff), mover.car_fp, ignore=[n])
        q1s = axle_behind(goal_sides[4 * n: 4 * n + 4], mover.offset)
        for q0 in q0s[stand]:
            for q1 in q1s:
                res = mover.plan_reach(q0, q1, state.boxes[keep], mover.push_fp, search)
                if res.status is SearchStatus.FOUND:
                    path = np.asarray(res.path, dtype=np.float64).copy()
                    path[0], path[-1] = q0, q1
                    entries.append((float(res.length), int(n), path))
    for _, n, path in sorted(entries, key=lambda e: e[0]):
        yield partial(deliver_along, mover, box=n, path=path)


def deliver_along(mover: Mover, state: EpisodeState, *, box: int, path: FloatArray) -> None:
    """Approach ``box`` and push it along the rear-axle ``path``; marks it delivered."""
    mover.approach(state, box, path[0])
    mover.push(state, box, SegmentKind.DELIVER, path)
    state.delivered[box] = True
    state.order.append(mover.scenario.boxes[box].name)


def parkings(mover: Mover, state: EpisodeState) -> Iterator[Option]:
    """Every remaining box's ``park_targets`` nearest parking pushes (see the module doc)."""
    cfg, sc = mover.config, mover.scenario
    keep_clear = sc.goal_poses()[~state.delivered, :2]
    for b in np.flatnonzero(~state.delivered):
        targets = blocker_targets(state.boxes, int(b), keep_clear, sc.workspace,
                                  sc.box_spec.size, cfg.blocker_clearance, cfg.blocker_step,
                                  cfg.wall_margin, cfg.blocker_spread)
        for heading, dist in targets[:cfg.park_targets]:
            yield partial(park, mover, box=int(b), heading=heading, dist=dist)


def park(mover: Mover, state: EpisodeState, *, box: int, heading: float, dist: float) -> None:
    """Push ``box`` straight ``dist`` [m] along ``heading`` (it stays undelivered)."""
    mover.straight_push(state, box, SegmentKind.CLEAR_BLOCKER, heading, dist)
    state.parks += 1


__all__ = ["deliver_along", "park", "parkings", "push_searcher", "searched_pushes"]
