"""Corrective pushes: move a box that rests just outside its goal tolerance onto its goal.

A real car leaves boxes a few centimetres off: the box slides on after the stop, the floor
is uneven, the poses are noisy. The full planner cannot help there (no push-graph edge is a
few centimetres long), so :func:`plan_correction` builds a short repair in the world as it
is, every other box in place as an obstacle:

* the car backs off the box (when it touches one), drives to a standoff behind one face of
  the box (Hybrid A*) and pushes in (the planner's own verified approach);
* it then pushes **straight** along that face's normal by the goal error's component, or
  along a **Dubins push** (gently curved, at the push radius) that also turns the box when
  the error is mostly in yaw; every face of the box is tried, so a yaw error is fixed from
  whichever face gives the shortest curve (a face change);
* when a single straight push leaves too much sideways error, two straight pushes from two
  perpendicular faces are tried (and, last of all, the single push alone when what it leaves
  is still inside the tolerance: the other face may be against a wall);
* when the face to push back from is out of reach (a box that overshot towards a wall), a
  detour: a gently curved push to a staging pose a little behind the goal, then a straight
  push onto the goal from the open side.

A correction is kept only if the car can then back off and drive back to where it started
(a correction near a wall can leave the car in a pocket no plan gets it out of).

Every motion goes through :class:`planners.relopush.episode.Mover`, so it is swept-checked
against the walls and the other boxes (with the planner's margins) as it is built, pushes only
go forward, and the result is an ordinary :class:`~planners.plan.Plan` that
:func:`planners.validate.validate_plan` checks like any other. :class:`CorrectionPlanner`
corrects every box outside the tolerance, one after the other, behind the ``plan(scenario,
time_budget_s)`` interface, so the expert, the hardware runner and DAgger's take-over can all
use it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from planners.config import PlannerConfig
from planners.geometry import dubins
from planners.plan import FailureReason, Plan, PlanFailure, SegmentKind, compute_metrics
from planners.relopush.episode import BudgetExceeded, EpisodeState, MotionFailed, Mover
from planners.relopush.push_poses import straight_poses
from planners.search.hybrid_astar import SearchStatus
from relopush_gym.geometry import wrap_to_pi, yaw_error_mod
from relopush_gym.tasks.scenario import Scenario

FloatArray = NDArray[np.float64]
#: A candidate correction: applied to a copy of the state, raises MotionFailed if unbuildable.
Build = Callable[[EpisodeState], None]


@dataclass(frozen=True, slots=True)
class CorrectionConfig:
    """How far a correction may reach and how precisely it aims (SI units).

    Attributes:
        planner: Margins, push radius, standoff and sampling of the motions (a
            :class:`~planners.config.PlannerConfig`; its goal tolerance is the success test).
        max_error: Corrections are only planned for boxes this close to their goal [m]
            (further away is the full planner's job).
        max_push: Longest corrective push [m].
        min_push: Shortest push worth making [m]; smaller error components are left.
        aim: A candidate must leave at most this fraction of the position tolerance (its
            prediction; the box slides a little afterwards) to be offered.
        second_push_cost: Extra cost [m] of a two-push correction (one more approach).
        time_budget_s: Default planning budget of one correction [s].
        detour_distances: Staging distances [m] behind the goal of the two-push detours.
        detours: At most this many detours are offered per box (the shortest).
        partial: A single straight push that leaves up to this fraction of the tolerance
            sideways is offered last (the other face may be against a wall).
        partial_cost: Extra cost [m] that puts those partial corrections last.
    """

    planner: PlannerConfig = field(default_factory=PlannerConfig)
    max_error: float = 0.4
    max_push: float = 0.8
    min_push: float = 0.005
    aim: float = 0.4
    second_push_cost: float = 1.0
    time_budget_s: float = 3.0
    detour_distances: tuple[float, ...] = (0.4, 0.6)
    detours: int = 6
    partial: float = 0.95
    partial_cost: float = 3.0

    def __post_init__(self) -> None:
        for name in ("max_error", "max_push", "min_push", "aim", "time_budget_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"CorrectionConfig.{name} must be finite and > 0, got {v!r}")


@dataclass(frozen=True, slots=True)
class Candidate:
    """One way to correct a box: its cost [m], predicted residual error [m] and builder."""

    cost: float
    residual: float
    build: Build = field(compare=False)


def goal_error(scenario: Scenario, boxes: FloatArray, box: int) -> tuple[float, float]:
    """Position error [m] and yaw error mod 90 deg [rad] of box ``box`` at ``boxes``."""
    g = scenario.goal_poses()[box]
    b = boxes[box]
    return float(math.hypot(g[0] - b[0], g[1] - b[1])), float(yaw_error_mod(b[2], g[2]))


def _heading(v: float) -> FloatArray:
    return np.array([math.cos(v), math.sin(v)])


def _straight(mover: Mover, box: int, heading: float, dist: float) -> Build:
    def build(state: EpisodeState) -> None:
        mover.straight_push(state, box, SegmentKind.DELIVER, heading, dist)
    return build


def _curved(mover: Mover, box: int, heading: float, goal_yaw: float) -> Build:
    """A Dubins push of ``box`` from its face along ``heading`` onto its goal (a delivery)."""
    goal = mover.scenario.goal_poses()[box]
    return _curved_to(mover, box, heading, goal, goal_yaw, SegmentKind.DELIVER)


def _twice(first: Build, second: Callable[[EpisodeState], Build]) -> Build:
    def build(state: EpisodeState) -> None:
        first(state)
        second(state)(state)
    return build


def candidates(mover: Mover, cfg: CorrectionConfig, boxes: FloatArray,
               box: int) -> list[Candidate]:
    """Every offered correction of box ``box`` from ``boxes``, cheapest first.

    Straight pushes along each face's normal (one face, or two perpendicular ones), and a
    Dubins push from each face to the goal pose with the goal heading nearest that face's.
    """
    goal = mover.scenario.goal_poses()[box]
    pose = boxes[box]
    err = goal[:2] - pose[:2]
    tol = cfg.planner.goal_tolerance * cfg.aim
    yaw_ok = yaw_error_mod(pose[2], goal[2]) <= cfg.planner.yaw_tolerance
    out: list[Candidate] = []
    for k in range(4):
        psi = float(wrap_to_pi(pose[2] + k * math.pi / 2.0))
        along = float(err @ _heading(psi))
        side = float(abs(err @ _heading(psi + math.pi / 2.0)))
        if yaw_ok and cfg.min_push <= along <= cfg.max_push:
            if side <= tol:
                out.append(Candidate(along, side, _straight(mover, box, psi, along)))
            elif cfg.min_push <= side <= cfg.max_push:  # then the perpendicular face
                out.append(Candidate(along + side + cfg.second_push_cost, 0.0,
                                     _twice(_straight(mover, box, psi, along),
                                            _second(mover, box, psi, err))))
                if side <= cfg.partial * cfg.planner.goal_tolerance:  # the last resort
                    out.append(Candidate(along + cfg.partial_cost, side,
                                         _straight(mover, box, psi, along)))
        goal_yaw = float(goal[2] + round(float(wrap_to_pi(psi - goal[2])) / (math.pi / 2.0))
                         * math.pi / 2.0)
        start, end = mover.contact(pose[:2], psi), mover.contact(goal[:2], goal_yaw)
        length = dubins.shortest_one(start, end, mover.config.r_push)[0]
        if length <= cfg.max_push and along > 0.0:
            out.append(Candidate(length, 0.0, _curved(mover, box, psi, goal_yaw)))
    out += sorted(_detours(mover, cfg, pose, goal, box), key=lambda c: c.cost)[:cfg.detours]
    return sorted(out, key=lambda c: (c.cost + 5.0 * c.residual))


def _detours(mover: Mover, cfg: CorrectionConfig, pose: FloatArray, goal: FloatArray,
             box: int) -> Iterator[Candidate]:
    """Two pushes through a staging pose ``d`` behind the goal along one of its axes.

    For a box that overshot towards a wall or a neighbour (the face to push it back from is
    out of reach): a gently curved push to the staging pose, then a straight push onto the
    goal from the open side.
    """
    for j in range(4):
        phi = float(goal[2] + j * math.pi / 2.0)
        for d in cfg.detour_distances:
            stage = np.array([goal[0] - d * math.cos(phi), goal[1] - d * math.sin(phi), goal[2]])
            for k in range(4):
                psi = float(wrap_to_pi(pose[2] + k * math.pi / 2.0))
                end_yaw = float(goal[2] + round(float(wrap_to_pi(psi - goal[2]))
                                                / (math.pi / 2.0)) * math.pi / 2.0)
                start, end = mover.contact(pose[:2], psi), mover.contact(stage[:2], end_yaw)
                length = dubins.shortest_one(start, end, mover.config.r_push)[0]
                if length <= cfg.max_push + d:
                    yield Candidate(length + d + cfg.second_push_cost, 0.0,
                                    _twice(_curved_to(mover, box, psi, stage, end_yaw),
                                           _final(mover, box, phi, d)))


def _curved_to(mover: Mover, box: int, heading: float, target: FloatArray,
               end_yaw: float, kind: SegmentKind = SegmentKind.PRERELOCATE) -> Build:
    """A Dubins push of ``box`` from its face along ``heading`` to the box pose ``target``."""
    def build(state: EpisodeState) -> None:
        start = mover.contact(state.boxes[box, :2], heading)
        end = mover.contact(target[:2], end_yaw)
        mover.approach(state, box, start)
        path = dubins.path(start, end, mover.config.r_push, mover.config.sample_step)
        path[-1] = end
        mover.push(state, box, kind, path)
    return build


def _final(mover: Mover, box: int, heading: float, dist: float) -> Callable[[EpisodeState],
                                                                           Build]:
    def make(state: EpisodeState) -> Build:
        return _straight(mover, box, heading, dist)
    return make


def _second(mover: Mover, box: int, psi: float, err: FloatArray) -> Callable[[EpisodeState],
                                                                            Build]:
    """The second straight push, along the face perpendicular to ``psi`` facing the goal."""
    def make(state: EpisodeState) -> Build:
        goal = mover.scenario.goal_poses()[box]
        rest = goal[:2] - state.boxes[box, :2]
        sign = 1.0 if float(err @ _heading(psi + math.pi / 2.0)) > 0 else -1.0
        heading = float(wrap_to_pi(psi + sign * math.pi / 2.0))
        return _straight(mover, box, heading, float(rest @ _heading(heading)))
    return make


def _correct(mover: Mover, cfg: CorrectionConfig, state: EpisodeState, box: int) -> EpisodeState:
    """``state`` with box ``box`` corrected by the first candidate that builds.

    Raises:
        MotionFailed: No candidate could be built.
    """
    reasons = []
    home = state.robot.copy()
    for cand in candidates(mover, cfg, state.boxes, box):
        trial = state.copy()
        try:
            cand.build(trial)
            _check_exit(mover, trial, box, home)
        except MotionFailed as exc:
            reasons.append(exc.detail)
            continue
        pos, yaw = goal_error(mover.scenario, trial.boxes, box)
        if pos <= cfg.planner.goal_tolerance and yaw <= cfg.planner.yaw_tolerance:
            trial.delivered[box] = True
            trial.order.append(mover.scenario.boxes[box].name)
            return trial
        reasons.append(f"ends {pos:.3f} m / {math.degrees(yaw):.1f} deg off")
    detail = "; ".join(dict.fromkeys(reasons)) or "no corrective push fits"
    raise MotionFailed(FailureReason.NO_PUSH_EDGE, f"box {box}: {detail}")


def _check_exit(mover: Mover, state: EpisodeState, box: int, home: FloatArray) -> None:
    """Raise unless the car can leave the corrected box: back off, then drive ``home``.

    A correction near a wall can leave the car in a pocket between the box and the walls
    that no plan gets it out of; ``home`` (where the correction started) is the check's
    goal when the car fits there.

    Raises:
        MotionFailed: The back-off or the drive home is blocked.
    """
    world = mover.world(state.boxes)
    if not world.poses_free(home, mover.car_fp)[0]:
        return  # started jammed (touching a box): no reference to return to
    back = straight_poses(state.robot, -mover.config.retreat, mover.config.sample_step)
    if not world.trusted_path_free(back[1:], mover.car_fp, [box]):
        raise MotionFailed(FailureReason.APPROACH_FAILED, "no room to back off the box")
    res = mover.plan_reach(np.ascontiguousarray(back[-1]), home, state.boxes)
    if res.status is not SearchStatus.FOUND:
        raise MotionFailed(FailureReason.APPROACH_FAILED,
                           f"the car could not leave the box ({res.status.name})")


def _start(scenario: Scenario, cfg: CorrectionConfig) -> EpisodeState:
    boxes = scenario.box_poses().astype(np.float64).copy()
    done = np.array([goal_error(scenario, boxes, i)[0] <= cfg.planner.goal_tolerance
                     and goal_error(scenario, boxes, i)[1] <= cfg.planner.yaw_tolerance
                     for i in range(len(boxes))])
    return EpisodeState(boxes, np.asarray(scenario.robot, dtype=np.float64).copy(), done)


def _order(scenario: Scenario, state: EpisodeState, cfg: CorrectionConfig,
           boxes: list[int] | None) -> Iterator[int]:
    todo = [i for i in range(len(state.boxes)) if not state.delivered[i]] if boxes is None \
        else list(boxes)
    near = np.asarray(scenario.robot)[:2]
    while todo:  # nearest to the car first: the shortest drives between corrections
        todo.sort(key=lambda i: float(np.hypot(*(state.boxes[i, :2] - near))))
        i = todo.pop(0)
        yield i
        near = state.boxes[i, :2]


def plan_corrections(scenario: Scenario, boxes: list[int] | None = None,
                     config: CorrectionConfig | None = None,
                     time_budget_s: float | None = None) -> Plan | PlanFailure:
    """Corrective pushes for ``boxes`` (default: every box off goal within ``max_error``).

    The other boxes stay where they are, as obstacles (boxes far from their goals too: the
    full planner delivers those). Boxes already within the goal tolerance are left alone
    (when named, they are skipped).

    Returns:
        A :class:`Plan` whose every segment is an approach or a corrective push, or a
        :class:`PlanFailure` (a box too far from its goal: ``NO_SOLUTION``; no corrective
        push could be built: ``NO_PUSH_EDGE``; out of time: ``TIME_BUDGET_EXCEEDED``).
    """
    cfg = config or CorrectionConfig()
    t0 = time.perf_counter()
    budget = cfg.time_budget_s if time_budget_s is None else float(time_budget_s)
    state = _start(scenario, cfg)
    mover = Mover(scenario, cfg.planner, t0 + budget)
    if boxes is None:  # the boxes off goal that a correction can reach
        boxes = [i for i in range(len(state.boxes)) if not state.delivered[i]
                 and goal_error(scenario, state.boxes, i)[0] <= cfg.max_error]
        if not boxes:
            return PlanFailure(FailureReason.NO_SOLUTION, "no box rests near its goal "
                               "outside the tolerance", time.perf_counter() - t0)
    for i in boxes:
        if goal_error(scenario, state.boxes, i)[0] > cfg.max_error:
            return PlanFailure(FailureReason.NO_SOLUTION, f"box {i} is "
                               f"{goal_error(scenario, state.boxes, i)[0]:.3f} m from its "
                               f"goal, beyond a correction's {cfg.max_error} m",
                               time.perf_counter() - t0)
    try:
        for i in _order(scenario, state, cfg, boxes):
            if not state.delivered[i]:
                state = _correct(mover, cfg, state, i)
    except MotionFailed as exc:
        return PlanFailure(exc.reason, exc.detail, time.perf_counter() - t0)
    except BudgetExceeded:
        return PlanFailure(FailureReason.TIME_BUDGET_EXCEEDED, "correction out of time",
                           time.perf_counter() - t0)
    if not state.segments:
        return PlanFailure(FailureReason.INVALID_SCENARIO, "no box needs a correction",
                           time.perf_counter() - t0)
    segs = tuple(state.segments)
    return Plan(segs, compute_metrics(segs, time.perf_counter() - t0), state.boxes,
                tuple(state.order))


def plan_correction(scenario: Scenario, box: int, config: CorrectionConfig | None = None,
                    time_budget_s: float | None = None) -> Plan | PlanFailure:
    """A corrective plan for box ``box`` of ``scenario`` alone (see :func:`plan_corrections`)."""
    return plan_corrections(scenario, [box], config, time_budget_s)


@dataclass(frozen=True, slots=True)
class CorrectionPlanner:
    """The ``plan(scenario, time_budget_s)`` planner of corrections of every box off goal.

    Attributes:
        config: The correction settings.
    """

    config: CorrectionConfig = field(default_factory=CorrectionConfig)
    fallbacks: tuple[PlannerConfig, ...] = ()

    def plan(self, scenario: Scenario, time_budget_s: float = 3.0) -> Plan | PlanFailure:
        """Corrections for every box near but outside its goal (others left in place).

        ``config`` is tried first, then its copies with each of ``fallbacks`` as the motion
        settings (smaller margins, a shorter standoff), sharing the budget; planning times add.
        """
        t0 = time.perf_counter()
        result: Plan | PlanFailure | None = None
        for planner in (self.config.planner, *self.fallbacks):
            left = time_budget_s - (time.perf_counter() - t0)
            if left <= 0:
                break
            cfg = replace(self.config, planner=planner)
            result = plan_corrections(scenario, None, cfg, left)
            if isinstance(result, Plan) or result.reason in _FINAL:
                break
        spent = time.perf_counter() - t0
        if result is None:
            return PlanFailure(FailureReason.TIME_BUDGET_EXCEEDED, "no time to correct", spent)
        if isinstance(result, PlanFailure):
            return replace(result, planning_time_s=spent)
        return replace(result, metrics=replace(result.metrics, planning_time_s=spent))


#: Failures that no other motion setting can change (the box is too far off, none to fix).
_FINAL = (FailureReason.NO_SOLUTION, FailureReason.INVALID_SCENARIO)
