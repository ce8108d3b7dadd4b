"""The ReloPush expert: plan from the env's true state, track the plan, re-plan when pushing fails.

:class:`ReloPushExpert` has SB3's ``predict`` signature, so it runs wherever an SB3 model does
(``evaluate_policy``, demonstration collection, the hardware runner). It never parses
observations: it reads ``env.unwrapped.scenario`` and ``env.unwrapped.world_state``.

Closed loop (beyond the paper, whose robot ran the plan open loop): during a push the box
must sit on the bumper, ``car.front + size / 2`` ahead of the rear axle, and follow the planned
box path. When it leaves the bumper (a contact loss), drifts from the plan, a box that is not
being pushed gets moved, or a delivered box misses its goal, the expert backs off and re-plans
from the current world state with ``scenario.with_state(robot, boxes)``.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from planners.plan import FailureReason, Plan, PlanFailure, Segment, SegmentKind
from planners.tracker import PathTracker, TrackerConfig, run_slices
from relopush_gym.geometry import (
    offset_poses,
    outside_depth,
    polygons_overlap_depth,
    square_corners,
    to_local,
    yaw_error_mod,
)
from relopush_gym.scenario import Scenario, robot_corners
from relopush_gym.state import DriveCommand, WorldState

logger = logging.getLogger(__name__)
FloatArray = NDArray[np.float64]


class Planner(Protocol):
    """Anything with the planners' ``plan(scenario, time_budget_s)`` method."""

    def plan(self, scenario: Scenario, time_budget_s: float = ...) -> Plan | PlanFailure:
        """Plan a scenario."""
        ...


@dataclass(frozen=True, slots=True)
class ExpertConfig:
    """Closed-loop settings of :class:`ReloPushExpert`.

    Attributes:
        tracker: Path tracker settings.
        time_budget_s: Planning budget per plan call [s].
        contact_gap: The box counts as off the bumper when it is this far ahead of contact [m].
        contact_lateral: ... or this far sideways from the bumper's centre [m].
        drift_tolerance: Re-plan when a pushed box is this far from its planned pose [m].
        bystander_tolerance: Re-plan when a box not being pushed moved this far [m].
        retreat: How far to back off before a re-plan that interrupts a push [m].
        max_replans: Give up (stop the car) after this many re-plans in one episode.
    """

    tracker: TrackerConfig = field(default_factory=TrackerConfig)
    time_budget_s: float = 10.0
    contact_gap: float = 0.03
    contact_lateral: float = 0.06
    drift_tolerance: float = 0.08
    bystander_tolerance: float = 0.03
    retreat: float = 0.2
    max_replans: int = 8

    def __post_init__(self) -> None:
        for name in ("time_budget_s", "contact_gap", "contact_lateral", "drift_tolerance",
                     "bystander_tolerance", "retreat"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"ExpertConfig.{name} must be finite and > 0, got {value!r}")
        if self.max_replans < 0:
            raise ValueError(f"ExpertConfig.max_replans must be >= 0, got {self.max_replans}")


@dataclass(slots=True)
class ExecutionStats:
    """Live counters of one episode (reset at every new episode).

    Attributes:
        n_replans: Plan calls after the first one.
        n_contact_losses: Times a box left the bumper during a push.
        planning_time_s: Sum of the planning times of every plan call [s].
        max_box_error_m: Largest distance of a pushed box from its planned pose [m].
        replan_reasons: Why each re-plan happened ("contact", "drift", "bystander", "goal").
        failure: The planner's failure that stopped the expert, if any.
    """

    n_replans: int = 0
    n_contact_losses: int = 0
    planning_time_s: float = 0.0
    max_box_error_m: float = 0.0
    replan_reasons: list[str] = field(default_factory=list)
    failure: PlanFailure | None = None


@dataclass(frozen=True, slots=True)
class _Run:
    """A constant-direction piece of a segment, as the tracker follows it."""

    poses: FloatArray
    direction: int
    segment: Segment | None
    box_path: FloatArray | None
    last_of_segment: bool


def _runs_of(segment: Segment) -> list[_Run]:
    slices = run_slices(segment.direction)
    runs = []
    for k, (a, b, d) in enumerate(slices):
        poses = segment.path[a:b + 1]
        if np.hypot(*np.diff(poses[:, :2], axis=0).T).sum() <= 1e-9 and k < len(slices) - 1:
            continue
        box = None if segment.box_path is None else segment.box_path[a:b + 1]
        runs.append(_Run(poses, d, segment, box, k == len(slices) - 1))
    return runs


class ReloPushExpert:
    """Plan-and-track policy with SB3's ``predict``; closed loop over contact and drift.

    Args:
        env: The env it acts in (a Gymnasium env, possibly wrapped, or an SB3 ``DummyVecEnv``
            of one env); only ``unwrapped.scenario``, ``world_state``, ``car`` and ``config``
            are read.
        planner: Any object with ``plan(scenario, time_budget_s)``; default ReloPush.
        config: Closed-loop settings.
    """

    def __init__(self, env: Any, planner: Planner | None = None,
                 config: ExpertConfig | None = None) -> None:
        self._env = env
        self.config = config or ExpertConfig()
        if planner is None:
            from planners import make_planner  # lazy: the planner pulls in numba kernels

            planner = make_planner("relopush")
        self.planner = planner
        self.stats = ExecutionStats()
        self.plan: Plan | None = None
        self._scenario: Scenario | None = None
        self._runs: list[_Run] = []
        self._tracker: PathTracker | None = None
        self._expected = np.zeros((0, 3))
        self._last_t = math.inf
        self._episode_start = True

    @property
    def base(self) -> Any:
        """The unwrapped env."""
        env = self._env.envs[0] if hasattr(self._env, "envs") else self._env
        return env.unwrapped

    @property
    def failed(self) -> bool:
        """Whether the expert gave up this episode (planning failed or too many re-plans)."""
        return self.stats.failure is not None

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """SB3 ``predict``: the action for the env's current state.

        Args:
            observation: Ignored except for its shape: a batched observation (leading
                dimension of 1, from a VecEnv) gets a batched action ``(1, 2)``.
            state: Passed through (the expert keeps its own state).
            episode_start: SB3's per-env episode-start flags; a true flag forces a new plan.
            deterministic: Ignored; the expert is deterministic.

        Returns:
            ``(action, state)`` with action float32 ``(2,)`` or ``(1, 2)``.
        """
        if episode_start is not None and bool(np.any(episode_start)):
            self._episode_start = True
        action = self.act()
        return (action[None, :] if self._is_batched(observation) else action), state

    def act(self) -> np.ndarray:
        """The normalised action ``(2,)`` for the env's current world state."""
        base = self.base
        world: WorldState = base.world_state
        if self._episode_start or base.scenario is not self._scenario or world.t < self._last_t:
            self._start_episode(base.scenario)
        self._episode_start = False
        self._last_t = world.t
        return self._control(world).to_action(base.car)

    def _is_batched(self, observation: Any) -> bool:
        space = self.base.observation_space
        if isinstance(observation, dict):
            key = next(iter(observation))
            return bool(np.ndim(observation[key]) == len(space[key].shape) + 1)
        return bool(np.ndim(observation) == len(space.shape) + 1)

    def _start_episode(self, scenario: Scenario) -> None:
        self._scenario = scenario
        self.stats = ExecutionStats()
        self.plan, self._runs = None, []
        self._tracker = PathTracker(scenario.car, self._tracker_config())
        self._expected = scenario.box_poses()
        self._plan_from(scenario, [])

    def _tracker_config(self) -> TrackerConfig:
        return replace(self.config.tracker, control_dt=float(self.base.config.control_dt))

    def _plan_from(self, scenario: Scenario, prefix: list[_Run]) -> bool:
        result = self.planner.plan(scenario, time_budget_s=self.config.time_budget_s)
        if isinstance(result, PlanFailure):
            self.stats.planning_time_s += result.planning_time_s
            logger.info("planning failed: %s (%s)", result.reason.value, result.detail)
            self.stats.failure = result
            self._runs = []
            return False
        self.stats.planning_time_s += result.metrics.planning_time_s
        self.plan = result
        self._runs = prefix + [r for s in result.segments for r in _runs_of(s)]
        self._next_run(None)
        return True

    # ---- control -------------------------------------------------------------------------

    def _control(self, world: WorldState) -> DriveCommand:
        tracker = self._tracker
        if tracker is None or self.failed:
            return DriveCommand(0.0, 0.0)
        reason = self._monitor(world)
        if reason is not None:
            self._replan(world, reason)
        for _ in range(len(self._runs) + 2):
            if self.failed:
                return DriveCommand(0.0, 0.0)
            cmd = tracker.command(world.robot)
            if not tracker.done:
                return cmd
            reason = self._finish_run(world)
            if reason is not None:
                self._replan(world, reason)
            elif not self._next_run(cmd):
                return cmd
        return DriveCommand(0.0, 0.0)

    def _next_run(self, last: DriveCommand | None) -> bool:
        if not self._runs or self._tracker is None:
            return False
        run = self._runs[0]
        pushing = run.segment is not None and run.segment.pushing
        self._tracker.reset(run.poses, run.direction, pushing, self._end_speed(run), last)
        return True

    def _end_speed(self, run: _Run) -> float:
        nxt = self._runs[1] if len(self._runs) > 1 else None
        if nxt is None or nxt.direction != run.direction:
            return 0.0
        same_mode = (nxt.segment is not None and nxt.segment.pushing) == (
            run.segment is not None and run.segment.pushing)
        return self.config.tracker.creep_speed * 3 if same_mode else 0.0

    def _finish_run(self, world: WorldState) -> str | None:
        """Book-keeping when the tracker ends a run; returns a re-plan reason or None."""
        run = self._runs.pop(0)
        seg = run.segment
        if seg is not None and seg.pushing and run.last_of_segment:
            i = self._box_index(seg.box)
            self._expected[i] = world.boxes[i]
            if seg.kind is SegmentKind.DELIVER and not self._at_goal(world, i):
                return "goal"
        if not self._runs and not self._all_at_goal(world):
            return "goal"
        return None

    # ---- closed loop ---------------------------------------------------------------------

    def _monitor(self, world: WorldState) -> str | None:
        """A re-plan reason when the world departs from the plan, else None."""
        active = -1
        run = self._runs[0] if self._runs else None
        if run is not None and run.box_path is not None and run.segment is not None:
            active = self._box_index(run.segment.box)
            reason = self._check_push(world, run, active)
            if reason is not None:
                return reason
        moved = np.hypot(*(world.boxes[:, :2] - self._expected[:, :2]).T)
        if active >= 0:
            moved[active] = 0.0
        return "bystander" if moved.max(initial=0.0) > self.config.bystander_tolerance else None

    def _check_push(self, world: WorldState, run: _Run, box: int) -> str | None:
        assert run.box_path is not None and self._tracker is not None
        cfg, spec = self.config, self.base.car
        i = min(self._tracker.index, len(run.box_path) - 1)
        planned = run.box_path[i]
        actual = world.boxes[box]
        err = float(np.hypot(*(actual[:2] - planned[:2])))
        self.stats.max_box_error_m = max(self.stats.max_box_error_m, err)
        contact = spec.front + self._scenario_box_size() / 2.0
        planned_local = to_local(run.poses[i], planned[None, :2])[0, 0]
        if abs(planned_local[0] - contact) < 0.02:  # the plan has the box on the bumper here
            local = to_local(world.robot, actual[None, :2])[0, 0]
            if local[0] - contact > cfg.contact_gap or abs(local[1]) > cfg.contact_lateral:
                return "contact"
        return "drift" if err > cfg.drift_tolerance else None

    def _replan(self, world: WorldState, reason: str) -> None:
        self.stats.replan_reasons.append(reason)
        self.stats.n_contact_losses += reason == "contact"
        self.stats.n_replans += 1
        logger.info("re-plan %d at t=%.1f s: %s", self.stats.n_replans, world.t, reason)
        if self.stats.n_replans > self.config.max_replans:
            self.stats.failure = PlanFailure(FailureReason.NO_SOLUTION, "too many re-plans", 0.0)
            self._runs = []
            return
        assert self._scenario is not None
        prefix, start = self._retreat(world)
        self._expected = world.boxes.copy()
        scenario = self._scenario.with_state(start, world.boxes)
        self._plan_from(scenario, prefix)

    def _retreat(self, world: WorldState) -> tuple[list[_Run], FloatArray]:
        """A straight reverse run that clears the bumper, as long as the walls allow."""
        for dist in (self.config.retreat, self.config.retreat / 2):
            poses = np.array([offset_poses(world.robot, -s)[0]
                              for s in np.linspace(0.0, dist, 9)])
            if self._free(poses, world):
                return [_Run(poses, -1, None, None, True)], poses[-1]
        return [], np.asarray(world.robot, dtype=np.float64)

    def _free(self, poses: FloatArray, world: WorldState) -> bool:
        assert self._scenario is not None
        ws, car = self._scenario.workspace, self._scenario.car
        corners = robot_corners(poses, car)
        if outside_depth(corners, ws.width, ws.height).max() > 0.0:
            return False
        boxes = square_corners(world.boxes, self._scenario_box_size())
        return all(polygons_overlap_depth(c, b) <= 0.005 for c in corners[1:] for b in boxes)


    def _scenario_box_size(self) -> float:
        assert self._scenario is not None
        return self._scenario.box_spec.size

    def _box_index(self, name: str | None) -> int:
        assert self._scenario is not None
        return [b.name for b in self._scenario.boxes].index(str(name))

    def _goal_errors(self, world: WorldState) -> tuple[FloatArray, FloatArray]:
        assert self._scenario is not None
        goals = self._scenario.goal_poses()
        pos = np.hypot(*(world.boxes[:, :2] - goals[:, :2]).T)
        return pos, yaw_error_mod(world.boxes[:, 2], goals[:, 2])

    def _at_goal(self, world: WorldState, i: int) -> bool:
        pos, yaw = self._goal_errors(world)
        cfg = self.base.config
        return bool(pos[i] <= cfg.position_tolerance and yaw[i] <= cfg.yaw_tolerance)

    def _all_at_goal(self, world: WorldState) -> bool:
        return all(self._at_goal(world, i) for i in range(world.n_boxes))


