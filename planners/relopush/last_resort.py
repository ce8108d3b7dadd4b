"""Last resorts of a dead-end round: searched, relocated and parking pushes.

They are offered only after the plain search (graph deliveries, backtracking, restarts) has
failed, so they add solutions but never change a plan found without them.

- *Searched pushes.* A box the round's PT graph cannot deliver at all (no finite entry in its
  cost matrix) gets forward Hybrid A* pushes (r_push, the pushing footprint, the live world)
  from each side the car can stand behind to each of its goal's 4 arrivals, capped at
  ``push_search_expansions``. The graph's Dubins edges only go via other boxes' sides; a
  search finds the multi-turn routes around obstacles that a box next to a wall needs.
- *Relocated pushes.* A box that still has no delivery gets the exhaustive box-pose search
  of ``planners.push_reach.search`` in the live world: pushes on any face, any number of face
  changes (each with a free standoff), nearest the goal first, until a pose is reached from
  which a free Dubins push reaches one of its goal's arrivals, or the pushes put the box on
  its goal themselves. Each run of pushes on one face becomes an approach and a
  prerelocation, the last push the delivery. It finds the routes that need the box turned
  round first, as a box near a wall with its goal behind it (``relocation_cells`` caps it).
  When the car cannot drive to one of its face changes, the search runs again with that face
  closed there (``relocation_retries``). A stuck box with no relocation at all gets the
  parkings of the nearest box without which it would have one (*clearing parkings*).
- *Parking.* One remaining box is pushed straight to one of its ``park_targets`` nearest
  targets that keep ``blocker_clearance`` from the other boxes and from every remaining goal;
  the search goes on from there (the box stays undelivered).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import replace
from functools import partial

import numpy as np
from numpy.typing import NDArray

from planners.config import PlannerConfig
from planners.geometry import dubins
from planners.geometry.collision import CollisionWorld
from planners.plan import FailureReason, SegmentKind
from planners.push_reach import (
    Opening,
    PushReachConfig,
    PushReachSearch,
    closed_mask,
    opening,
)
from planners.relopush.blockers import blocker_targets
from planners.relopush.episode import EpisodeState, MotionFailed, Mover, Option, same_pose
from planners.relopush.push_poses import axle_behind, box_ahead, delivered_mask, vertex_poses
from planners.search.hybrid_astar import HybridAStar, HybridAStarConfig, SearchStatus

FloatArray = NDArray[np.float64]
#: A relocation: the pushes (rear-axle samples each) and the final Dubins delivery path
#: (None when the last pushes put the box on its goal).
Relocation = tuple[tuple[FloatArray, ...], FloatArray | None]
#: ``_shots`` bound to one search: box poses -> (starts, ends, box rows) of the free pushes.
Shots = Callable[[FloatArray], tuple[FloatArray, FloatArray, NDArray[np.intp]]]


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
    _delivered(mover, state, box)


def _delivered(mover: Mover, state: EpisodeState, box: int) -> None:
    state.delivered[box] = True
    state.order.append(mover.scenario.boxes[box].name)


def relocated_pushes(mover: Mover, state: EpisodeState, goal_sides: FloatArray,
                     boxes: list[int]) -> Iterator[Option]:
    """Deliveries of ``boxes`` after face-changing pushes (see the module doc), one per box."""
    for n in boxes:
        if _relocation(mover, state, goal_sides, n, ()) is not None:
            yield partial(deliver_relocated, mover, goal_sides=goal_sides, box=n)


def clearing_parkings(mover: Mover, state: EpisodeState, goal_sides: FloatArray,
                      boxes: list[int]) -> Iterator[Option]:
    """Parkings of the box that keeps each of ``boxes`` from any relocation.

    For a box with no relocation, the other remaining boxes are tried nearest first: the
    first one without which it would have a relocation gets its parking pushes.
    """
    for n in boxes:
        if _relocation(mover, state, goal_sides, n, ()) is not None:
            continue
        rest = np.flatnonzero(~state.delivered)
        rest = rest[rest != n]
        d = np.hypot(*(state.boxes[rest, :2] - state.boxes[n, :2]).T)
        for b in rest[np.argsort(d, kind="stable")].tolist():
            if _relocation(mover, state, goal_sides, n, (), without=b) is not None:
                yield from parkings(mover, state, [b])
                break


def _relocation(mover: Mover, state: EpisodeState, goal_sides: FloatArray, n: int,
                closed: tuple[Opening, ...], without: int | None = None) -> Relocation | None:
    """The pushes and final Dubins delivery of box ``n``, or None if none is found.

    The final delivery is None where the pushes themselves put the box on its goal.
    ``without``: a box treated as absent (``clearing_parkings``). Memoised per plan by box
    layout, box, ``closed`` and ``without``: restarts and backtracks come back to the same
    layouts, and a search that finds nothing runs to its cell cap.
    """
    key = (state.boxes.tobytes(), n, closed, without)
    if key not in mover.relocations:
        mover.relocations[key] = _search(mover, state, goal_sides, n, closed, without)
    return mover.relocations[key]


def _search(mover: Mover, state: EpisodeState, goal_sides: FloatArray, n: int,
            closed: tuple[Opening, ...], without: int | None) -> Relocation | None:
    ignore = [n] if without is None else [n, without]
    cfg, lattice = mover.config, PushReachConfig()
    search = PushReachSearch(mover.offset, cfg.r_push, mover.push_fp, mover.car_fp,
                             cfg.standoff, replace(lattice, max_cells=cfg.relocation_cells,
                                                   samples=math.ceil(lattice.step
                                                                     / cfg.sample_step)))
    world = mover.world(state.boxes)
    arrivals = axle_behind(goal_sides[4 * n: 4 * n + 4], mover.offset)
    goal = mover.scenario.goal_poses()[n]
    shots = partial(_shots, mover, world, ignore, arrivals, closed, search.config)
    res = search.run(state.boxes[n], world, partial(_accept, mover, goal, shots),
                     ignore=ignore, check=mover.check_time,
                     toward=box_ahead(arrivals[:1], mover.offset)[0], closed=closed)
    if not res.reached or res.box is None:
        return None
    if _on_goal(mover, goal, res.box[None])[0]:
        return (res.pushes, None) if res.pushes else None
    q0, q1, _ = shots(res.box[None])
    return res.pushes, dubins.path(q0[0], q1[0], cfg.r_push, cfg.sample_step)


def _on_goal(mover: Mover, goal: FloatArray, boxes: FloatArray) -> NDArray[np.bool_]:
    """Which box poses the pushes themselves deliver.

    Within the goal tolerance less ``fit_safety`` (the margin a fitted arrival keeps too) and
    half the yaw tolerance.
    """
    cfg = mover.config
    return delivered_mask(boxes, np.broadcast_to(goal, boxes.shape),
                          cfg.goal_tolerance - cfg.fit_safety, cfg.yaw_tolerance / 2.0)


def _accept(mover: Mover, goal: FloatArray, shots: Shots, boxes: FloatArray
            ) -> NDArray[np.bool_]:
    """Box poses on the goal, or else those with a free final Dubins push (``_shots``)."""
    hit = _on_goal(mover, goal, boxes)
    if hit.any():
        return hit
    hit[shots(boxes)[2]] = True
    return hit


def _shots(mover: Mover, world: CollisionWorld, ignore: list[int], arrivals: FloatArray,
           closed: tuple[Opening, ...], lattice: PushReachConfig, boxes: FloatArray
           ) -> tuple[FloatArray, FloatArray, NDArray[np.intp]]:
    """The free Dubins pushes (starts, ends, box rows) from free-standoff sides to arrivals.

    Only the ``relocation_shots`` boxes nearest the goal are tried: each try costs a whole
    edge check, and a layer holds up to tens of thousands of poses. A side whose opening is
    ``closed`` (in the cells of the search's ``lattice``) is not tried.
    """
    cfg = mover.config
    goal = box_ahead(arrivals[:1], mover.offset)[0]
    dist = np.hypot(boxes[:, 0] - goal[0], boxes[:, 1] - goal[1])
    near = np.sort(np.argsort(dist, kind="stable")[:cfg.relocation_shots])
    q0 = axle_behind(vertex_poses(boxes[near]), mover.offset)
    stand = world.trusted_poses_free(axle_behind(q0, cfg.standoff), mover.car_fp, ignore)
    stand &= ~closed_mask(q0, mover.offset, closed, lattice)
    a, b = np.repeat(q0[stand], 4, axis=0), np.tile(arrivals, (int(stand.sum()), 1))
    skip = np.tile(np.asarray(ignore, dtype=np.int64), (len(a), 1))
    free = dubins.edges_free_trusted(a, b, cfg.r_push, cfg.sample_step, world, mover.push_fp,
                                     skip)[0]
    rows = np.repeat(np.repeat(near, 4)[stand], 4)
    return a[free], b[free], rows[free]


def deliver_relocated(mover: Mover, state: EpisodeState, *, goal_sides: FloatArray,
                      box: int) -> None:
    """Push ``box`` along its relocation (one prerelocation per face), then deliver it.

    When the approach to a run or to the final push, or the push itself, fails in the live
    world (the search checks only the standoff pose and samples of each push), the search
    runs again with that opening closed, at most ``relocation_retries`` times.
    """
    closed: tuple[Opening, ...] = ()
    err = MotionFailed(FailureReason.NO_SOLUTION, f"no relocation of box {box}")
    for _ in range(mover.config.relocation_retries + 1):
        found = _relocation(mover, state, goal_sides, box, closed)
        if found is None:
            break
        trial = state.copy()
        try:
            _drive(mover, trial, box, found)
        except _RunFailed as e:
            closed, err = closed + (e.opening,), e.cause
            continue
        state.__dict__.update(trial.__dict__)
        return
    raise err


class _RunFailed(Exception):  # noqa: N818 - a control-flow signal
    def __init__(self, opening: Opening, cause: MotionFailed) -> None:
        super().__init__(cause.detail)
        self.opening, self.cause = opening, cause


def _drive(mover: Mover, state: EpisodeState, box: int, found: Relocation) -> None:
    """Each run of pushes (the last one delivers when there is no final push), the final."""
    pushes, final = found
    runs = _runs(pushes)
    for k, run in enumerate(runs):
        kind = SegmentKind.DELIVER if final is None and k == len(runs) - 1 \
            else SegmentKind.PRERELOCATE
        try:
            mover.approach(state, box, run[0])
            mover.push(state, box, kind, run)
        except MotionFailed as e:
            raise _RunFailed(opening(run[0], mover.offset), e) from e
    if final is None:
        _delivered(mover, state, box)
        return
    try:
        deliver_along(mover, state, box=box, path=final)
    except MotionFailed as e:
        raise _RunFailed(opening(final[0], mover.offset), e) from e


def _runs(pushes: tuple[FloatArray, ...]) -> list[FloatArray]:
    """Consecutive pushes that continue each other (one face), joined into one path each."""
    runs: list[list[FloatArray]] = []
    for p in pushes:
        if runs and same_pose(runs[-1][-1][-1], p[0], 1e-6):
            runs[-1].append(p[1:])
        else:
            runs.append([p])
    return [np.concatenate(r) for r in runs]


def parkings(mover: Mover, state: EpisodeState, boxes: list[int] | None = None
             ) -> Iterator[Option]:
    """Each remaining box's (or each of ``boxes``') ``park_targets`` nearest parking pushes."""
    cfg, sc = mover.config, mover.scenario
    keep_clear = sc.goal_poses()[~state.delivered, :2]
    for b in np.flatnonzero(~state.delivered) if boxes is None else boxes:
        targets = blocker_targets(state.boxes, int(b), keep_clear, sc.workspace,
                                  sc.box_spec.size, cfg.blocker_clearance, cfg.blocker_step,
                                  cfg.wall_margin, cfg.blocker_spread)
        for heading, dist in targets[:cfg.park_targets]:
            yield partial(park, mover, box=int(b), heading=heading, dist=dist)


def park(mover: Mover, state: EpisodeState, *, box: int, heading: float, dist: float) -> None:
    """Push ``box`` straight ``dist`` [m] along ``heading`` (it stays undelivered)."""
    mover.straight_push(state, box, SegmentKind.CLEAR_BLOCKER, heading, dist)
    state.parks += 1


__all__ = ["clearing_parkings", "deliver_along", "deliver_relocated", "park", "parkings",
           "push_searcher",
           "relocated_pushes", "searched_pushes"]
