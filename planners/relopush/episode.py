"""Motion building shared by all planners: the live world state and verified segments.

:class:`EpisodeState` is the mutable world while a plan is assembled (box poses, robot pose,
segments so far); :class:`Mover` appends motions to it after checking each against the live
world, so every stored segment is collision free when it is added. A failed check raises
:class:`MotionFailed`; the caller restores a :meth:`EpisodeState.copy` and crosses the option
out. Exceeding the deadline raises :class:`BudgetExceeded`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from planners.clock import planning_clock
from planners.config import PlannerConfig
from planners.geometry.collision import CollisionWorld, Footprint
from planners.plan import FailureReason, Segment, SegmentKind
from planners.relopush import _pose_kernels as PK
from planners.relopush.push_poses import axle_behind, box_ahead, straight_poses
from planners.search.hybrid_astar import (
    HybridAStar,
    HybridAStarConfig,
    HybridAStarResult,
    SearchStatus,
)
from relopush_gym.geometry import to_local
from relopush_gym.specs import BoxSpec, CarSpec, contact_offset
from relopush_gym.tasks.scenario import Scenario

FloatArray = NDArray[np.float64]


class MotionFailed(Exception):  # noqa: N818 - a control-flow signal, not an error for users
    """A motion could not be built; ``reason`` classifies it for the final PlanFailure."""

    def __init__(self, reason: FailureReason, detail: str) -> None:
        super().__init__(detail)
        self.reason = reason
        self.detail = detail


class BudgetExceeded(Exception):  # noqa: N818
    """The planning deadline passed."""


@dataclass
class EpisodeState:
    """The world while a plan is assembled (mutable; snapshot with :meth:`copy`)."""

    boxes: FloatArray
    robot: FloatArray
    delivered: NDArray[np.bool_]
    segments: list[Segment] = field(default_factory=list)
    tail: FloatArray | None = None
    order: list[str] = field(default_factory=list)
    parks: int = 0

    def copy(self) -> EpisodeState:
        """An independent snapshot (segments are immutable and shared)."""
        tail = None if self.tail is None else self.tail.copy()
        return EpisodeState(self.boxes.copy(), self.robot.copy(), self.delivered.copy(),
                            list(self.segments), tail, list(self.order), self.parks)


#: A round's candidate move: applied to a copy of the state, raises MotionFailed if unbuildable.
Option = Callable[[EpisodeState], None]


def same_pose(a: FloatArray, b: FloatArray, tol: float = 1e-9) -> bool:
    """Whether two poses agree in position [m] and yaw [rad] within ``tol``.

    The yaw wrap in scalar math (the values of ``wrap_to_pi``, without its arrays).
    """
    (ax, ay, ath), (bx, by, bth) = a.tolist(), b.tolist()
    yaw = (ath - bth + math.pi) % (2.0 * math.pi) - math.pi
    return bool(np.hypot(ax - bx, ay - by) <= tol) and abs(yaw) <= tol


def motion_directions(path: FloatArray) -> NDArray[np.int8]:
    """Per-step driving direction (+1/-1) of ``path`` from its geometry; last entry repeated."""
    if len(path) < 2:
        return np.ones(len(path), dtype=np.int8)
    out: NDArray[np.int8] = PK.directions_kernel(np.ascontiguousarray(path, dtype=np.float64))
    return out


def collision_world(scenario: Scenario, config: PlannerConfig,
                    boxes: FloatArray) -> CollisionWorld:
    """The scenario's walls plus boxes ``(N, 3)`` as obstacles, with ``config``'s margins."""
    return CollisionWorld(scenario.workspace, boxes, scenario.box_spec.size,
                          config.wall_margin, config.obstacle_margin, config.sweep_tolerance)


def reach_search(config: PlannerConfig) -> HybridAStar:
    """The free-driving Hybrid A* of ``config`` (reverse allowed, radius ``r_free``)."""
    hcfg = config.hybrid_astar or HybridAStarConfig(
        turning_radius=config.r_free, time_budget_s=config.reach_time_s,
        max_expansions=config.reach_expansions)
    return HybridAStar(hcfg)


@lru_cache(maxsize=16)
def _footprints(car: CarSpec, box: BoxSpec) -> tuple[Footprint, Footprint]:
    """The car's and the pushing footprint, built and checked once per pair of specs."""
    return Footprint.car(car), Footprint.pushing(car, box)


class Mover:
    """Builds verified motions in one scenario under one deadline."""

    def __init__(self, scenario: Scenario, config: PlannerConfig, deadline: float,
                 reach: HybridAStar | None = None) -> None:
        self.scenario, self.config, self.deadline = scenario, config, deadline
        self.offset = contact_offset(scenario.car, scenario.box_spec)
        self.car_fp, self.push_fp = _footprints(scenario.car, scenario.box_spec)
        self.reach = reach or reach_search(config)
        self._memo: dict[tuple[bytes, bytes, bytes, int, tuple], HybridAStarResult] = {}
        #: Per-plan results of the relocation searches (``last_resort``), by layout, box,
        #: closed openings and box treated as absent.
        self.relocations: dict[tuple[bytes, int, tuple[tuple[float, float, float, int], ...],
                                     int | None],
                               tuple[tuple[FloatArray, ...], FloatArray | None] | None] = {}
        self._worlds: dict[bytes, CollisionWorld] = {}

    def _released(self, state: EpisodeState, world: CollisionWorld) -> list[int]:
        """Boxes the car backs away from; the retreat check ignores them.

        They may be inflated by ``obstacle_margin``, and reversing away from them cannot hit
        them. After a push that is the pushed box. At the start of a plan (a mid-episode re-plan)
        the car may touch boxes ahead of it; it then backs straight out first.
        """
        last = state.segments[-1] if state.segments else None
        if last is not None and last.pushing:
            return [self._index(last.box)]
        if state.tail is not None or world.poses_free(state.robot, self.car_fp)[0]:
            return []
        local = to_local(state.robot, state.boxes[:, :2])[0]
        ahead = [k for k in range(len(state.boxes)) if local[k, 0] > 0.0
                 and not world.poses_free(state.robot, self.car_fp,
                                          ignore=np.delete(np.arange(len(state.boxes)), k))[0]]
        state.tail = straight_poses(state.robot, -self.config.retreat,
                                    self.config.sample_step)[::-1]
        return ahead

    def _index(self, name: str | None) -> int:
        """Scenario index of the box called ``name``."""
        return [b.name for b in self.scenario.boxes].index(str(name))

    def check_time(self) -> None:
        """Raise :class:`BudgetExceeded` once the deadline has passed."""
        if planning_clock() > self.deadline:
            raise BudgetExceeded

    def world(self, boxes: FloatArray) -> CollisionWorld:
        """Walls plus every box at ``boxes`` as obstacles.

        One world per box layout for the whole plan (restarts, backtracks and the rounds'
        motions revisit layouts), so its kernel arguments and query memo are reused.
        """
        key = boxes.tobytes()
        hit = self._worlds.get(key)
        if hit is None:
            sc, cfg = self.scenario, self.config  # a validated config and box spec
            hit = CollisionWorld.trusted(sc.workspace, boxes, sc.box_spec.size, cfg.wall_margin,
                                         cfg.obstacle_margin, cfg.sweep_tolerance)
            self._worlds[key] = hit
        return hit

    def contact(self, centre_xy: FloatArray, heading: float) -> FloatArray:
        """Rear-axle pose pushing a box at ``centre_xy`` along ``heading``."""
        v = np.array([centre_xy[0], centre_xy[1], heading])
        return axle_behind(v, self.offset)[0]

    def _retreat(self, state: EpisodeState) -> FloatArray:
        """Reverse along the last forward motion by ``config.retreat`` (poses from the robot)."""
        assert state.tail is not None
        back = np.ascontiguousarray(state.tail[::-1])
        return back[: PK.retreat_count(back, self.config.retreat)].copy()

    def plan_reach(self, start: FloatArray, goal: FloatArray, boxes: FloatArray,
                   fp: Footprint | None = None, planner: HybridAStar | None = None
                   ) -> HybridAStarResult:
        """One Hybrid A* query; a budget stop after the deadline raises BudgetExceeded.

        Results are memoised per plan: restarts and backtracks re-ask the same queries.
        """
        self.check_time()
        search, body = planner or self.reach, fp or self.car_fp
        key = (start.tobytes(), goal.tobytes(), boxes.tobytes(), id(search), body.rects)
        if key in self._memo:
            return self._memo[key]
        res = search.plan(start, goal, self.world(boxes), body, deadline=self.deadline)
        if res.status is SearchStatus.BUDGET_EXCEEDED and planning_clock() > self.deadline:
            raise BudgetExceeded
        self._memo[key] = res
        return res

    def approach(self, state: EpisodeState, box: int, contact: FloatArray) -> None:
        """Drive to ``contact`` (retreat, Hybrid A* to the standoff pose, straight push-in)."""
        if same_pose(state.robot, contact):
            return
        parts, start = [], state.robot
        world = self.world(state.boxes)
        released = self._released(state, world)
        if state.tail is not None:
            back = self._retreat(state)
            if len(back) > 1 and not world.trusted_path_free(back[1:], self.car_fp, released):
                raise MotionFailed(FailureReason.APPROACH_FAILED, "retreat blocked")
            parts.append(back)
            start = back[-1]
        pre = axle_behind(contact, self.config.standoff)[0]
        push_in = straight_poses(pre, self.config.standoff, self.config.sample_step)
        # checked first: it is cheap, and a blocked push-in makes the search pointless
        # driving straight at the target face cannot hit the target (it may be inflated)
        if not world.trusted_path_free(push_in, self.car_fp, [box]):
            raise MotionFailed(FailureReason.APPROACH_FAILED, "push-in blocked")
        res = self.plan_reach(start, pre, state.boxes)
        if res.status is not SearchStatus.FOUND:
            raise MotionFailed(FailureReason.APPROACH_FAILED,
                               f"Hybrid A* {res.status.name} reaching {np.round(pre, 3)}")
        reach = np.asarray(res.path, dtype=np.float64).copy()
        reach[0], reach[-1] = start, pre
        # the stored poses are what an executor follows: check their own motion as well
        if not world.trusted_path_free(reach, self.car_fp):
            raise MotionFailed(FailureReason.APPROACH_FAILED, "reaching path collides")
        parts += [reach, push_in]
        path = np.concatenate([parts[0]] + [p[1:] for p in parts[1:]])
        self._append(state, Segment.trusted(SegmentKind.APPROACH, self.scenario.boxes[box].name,
                                            path, motion_directions(path), False))
        state.tail = push_in

    def push(self, state: EpisodeState, box: int, kind: SegmentKind, path: FloatArray) -> None:
        """Push ``box`` along the rear-axle ``path`` (starting at the robot, box at the bumper)."""
        self.check_time()
        if not same_pose(state.robot, path[0], 1e-6):
            raise MotionFailed(FailureReason.NO_SOLUTION, "push does not start at the robot")
        path = path.copy()
        path[0] = state.robot
        if not self.world(state.boxes).trusted_path_free(path, self.push_fp, [box]):
            raise MotionFailed(FailureReason.NO_PUSH_EDGE, f"push of box {box} collides")
        box_path = box_ahead(path, self.offset)
        forward = np.empty(len(path), dtype=np.int8)
        forward.fill(1)  # np.ones without its wrapper
        self._append(state, Segment.trusted(kind, self.scenario.boxes[box].name, path, forward,
                                            True, box_path))
        state.boxes[box] = box_path[-1]
        tail = path if state.tail is None else np.concatenate([state.tail, path[1:]])
        state.tail = tail[-64:]

    def straight_push(self, state: EpisodeState, box: int, kind: SegmentKind,
                      heading: float, distance: float) -> None:
        """Approach ``box`` along ``heading`` and push it straight ``distance`` [m]."""
        start = self.contact(state.boxes[box, :2], heading)
        self.approach(state, box, start)
        path = straight_poses(start, distance, self.config.sample_step)
        self.push(state, box, kind, path)

    @staticmethod
    def _append(state: EpisodeState, seg: Segment) -> None:
        state.segments.append(seg)
        state.robot = seg.path[-1].copy()
