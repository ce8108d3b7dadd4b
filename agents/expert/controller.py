"""The expert's control loop for one env: plan, track the plan, re-plan when pushing fails.

Closed loop (beyond the paper, whose robot ran the plan open loop): during a push the box
must sit on the bumper, ``car.front + size / 2`` ahead of the rear axle, and follow the planned
box path. When it leaves the bumper (a contact loss), drifts from the plan, a box that is not
being pushed gets moved, or a delivered box misses its goal, the controller backs off and
re-plans from the current world state with ``scenario.with_state(robot, boxes)``. It reads
the world only through a :class:`~relopush_gym.state_source.StateSource`, so the same loop
drives the simulator and the real car.
"""

from __future__ import annotations

import logging
import math
from collections import deque
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from agents.expert.config import ExecutionStats, ExpertConfig
from agents.expert.execution import (
    Run,
    box_in_car_frame,
    box_near_bumper,
    drift_from_path,
    goal_errors,
    retreat_poses,
    runs_of,
)
from agents.expert.planning import Planner
from agents.expert.tracker import PathTracker, TrackerConfig
from planners.plan import FailureReason, Plan, PlanFailure, Segment, SegmentKind
from relopush_gym.geometry import yaw_error_mod
from relopush_gym.scenario import Scenario
from relopush_gym.state import DriveCommand, WorldState
from relopush_gym.state_source import StateSource
from relopush_gym.vehicle import bicycle_step

logger = logging.getLogger(__name__)
FloatArray = NDArray[np.float64]


class ExpertController:
    """One episode stream of the expert: plan from a state source, track, re-plan on failure.

    Args:
        source: Where the world is read from (the env, a VecEnv index, motion capture).
        planner: Any object with ``plan(scenario, time_budget_s)``.
        config: Closed-loop settings.
    """

    def __init__(self, source: StateSource, planner: Planner, config: ExpertConfig) -> None:
        self.source = source
        self.config = config
        self.planner = planner
        self.stats = ExecutionStats()
        self.plan: Plan | None = None
        self._scenario: Scenario | None = None
        self._runs: list[Run] = []
        self._tracker: PathTracker | None = None
        self._expected = np.zeros((0, 3))
        self._prev_boxes = np.zeros((0, 3))
        self._pending, self._pending_since = False, 0.0
        self._lost_segment: Segment | None = None
        self._released = self._verified = False
        self._coasting, self._coast_since = -1, 0.0
        self._last_t = math.inf
        self._episode_start = True
        self._in_flight: deque[DriveCommand] = deque(maxlen=max(config.latency_steps, 1))
        self._robot = np.zeros(3)

    @property
    def push_progress(self) -> tuple[Segment, float] | None:
        """The push segment being driven and the fraction [0, 1] of its current run done."""
        run = self._runs[0] if self._runs and not self._pending else None
        if run is None or not run.pushing or run.segment is None or self._tracker is None:
            return None
        return run.segment, self._tracker.index / max(len(run.poses) - 1, 1)

    @property
    def finished(self) -> bool:
        """Whether the plan is used up and nothing is pending (open loop: the episode's end)."""
        tracker = self._tracker
        return (self.plan is not None and not self._runs and not self._pending
                and tracker is not None and tracker.done)

    @property
    def failed(self) -> bool:
        """Whether the expert gave up this episode (planning failed or too many re-plans)."""
        return self.stats.failure is not None

    def new_episode(self) -> None:
        """Forget the current plan: the next :meth:`act` plans afresh (SB3's episode start)."""
        self._episode_start = True

    def act(self) -> np.ndarray:
        """The normalised action ``(2,)`` for the source's current world state."""
        source = self.source
        world: WorldState = source.world_state
        if self._episode_start or world.t < self._last_t:
            self._start_episode(source.scenario)
        elif source.scenario is not self._scenario:
            self._start_episode(source.scenario)
        self._episode_start = False
        self._last_t = world.t
        self._robot = self._predicted_robot(world)
        cmd = self._control(world)
        self._prev_boxes = world.boxes.copy()
        if self.config.latency_steps:
            self._in_flight.append(cmd.clipped(source.car))
        return cmd.to_action(source.car)

    def _predicted_robot(self, world: WorldState) -> FloatArray:
        """Where the car will be when the next command takes effect [rear-axle pose (3,)].

        With ``latency_steps`` the commands still in flight are driven forward through the
        bicycle model; without latency this is the measured pose.
        """
        pose = world.robot
        car, dt = self.source.car, self.source.control_dt
        for cmd in self._in_flight:
            pose = bicycle_step(pose, cmd.speed, cmd.steer, car.wheelbase, dt)[0]
        return pose

    def _start_episode(self, scenario: Scenario) -> None:
        self._scenario = scenario
        self.stats = ExecutionStats()
        self.plan, self._runs, self._pending = None, [], False
        self._lost_segment = None
        self._released = self._verified = False
        self._coasting = -1
        self._in_flight.clear()
        self._tracker = PathTracker(scenario.car, self._tracker_config())
        self._expected = scenario.box_poses()
        self._prev_boxes = self._expected.copy()
        self._plan_from(scenario)

    def _tracker_config(self) -> TrackerConfig:
        return replace(self.config.tracker, control_dt=self.source.control_dt)

    def _plan_from(self, scenario: Scenario) -> bool:
        result = self.planner.plan(scenario, time_budget_s=self.config.time_budget_s)
        if isinstance(result, PlanFailure):
            self.stats.planning_time_s += result.planning_time_s
            logger.info("planning failed: %s (%s)", result.reason.value, result.detail)
            self.stats.failure = result
            self._runs = []
            return False
        self.stats.planning_time_s += result.metrics.planning_time_s
        self.plan = result
        self._released = False
        self._runs = [r for s in result.segments for r in runs_of(s)]
        self._next_run(None)
        return True

    # ---- control -------------------------------------------------------------------------

    def _control(self, world: WorldState) -> DriveCommand:
        if self._tracker is None or self.failed:
            return _STOP
        if not self._pending:
            reason = self._monitor(world)
            if reason is not None and self.config.closed_loop:
                self._trigger(world, reason)
            elif reason == "contact":
                self._count_open_loop_loss()
        return self._while_pending(world) if self._pending else self._track(world)

    def _count_open_loop_loss(self) -> None:
        """Open loop: count a lost box once per push segment and carry on with the plan."""
        seg = self._runs[0].segment if self._runs else None
        if seg is not None and seg is not self._lost_segment:
            self._lost_segment = seg
            self.stats.n_contact_losses += 1

    def _track(self, world: WorldState) -> DriveCommand:
        tracker = self._tracker
        assert tracker is not None
        for _ in range(len(self._runs) + 2):
            cmd = tracker.command(self._robot)
            if not tracker.done or not self._runs:
                if tracker.done and self._released and not self._verified:
                    return self._verify(world) or cmd
                return cmd
            reason = self._finish_run(world)
            if reason is not None:
                self._trigger(world, reason)
                return self._while_pending(world) if self._pending else _STOP
            if not self._next_run(cmd):
                return self._release(world) or cmd
        return _STOP

    def _verify(self, world: WorldState) -> DriveCommand | None:
        """Once backed off: re-plan if a box slid out of tolerance (else wait for success)."""
        self._verified = True
        if not self.config.closed_loop or self._at_goal(world.boxes).all():
            return None
        self._trigger(world, "goal")
        return self._while_pending(world) if self._pending else _STOP

    def _release(self, world: WorldState) -> DriveCommand | None:
        """After the plan's last run: back off the box on the bumper, once, then wait.

        A box counts as delivered only at rest and clear of the car (the env's success
        test), so the car must not end the episode leaning on its last box.
        """
        tracker = self._tracker
        if self._released or tracker is None or self._scenario is None:
            return None
        self._released, self._verified = True, False
        if not box_near_bumper(world.robot, world.boxes, self._scenario):
            return None
        for dist in (self.config.retreat, self.config.retreat / 2.0, 0.05):
            poses = retreat_poses(world.robot, dist, self._scenario, world.boxes)
            if poses is not None:
                tracker.reset(poses, -1, False)
                return tracker.command(self._robot)
        logger.info("no room to back off the last box at t=%.1f s", world.t)
        return None

    def _while_pending(self, world: WorldState) -> DriveCommand:
        """Retreat, wait for the boxes to come to rest, then plan from the true state."""
        tracker = self._tracker
        assert tracker is not None and self._scenario is not None
        if not tracker.done:
            cmd = tracker.command(self._robot)
            if not tracker.done:
                return cmd
        waited = world.t - self._pending_since
        if self._boxes_moving(world) and waited < self.config.settle_time_s:
            return tracker.command(self._robot)  # a rate-limited stop
        self._pending = False
        self._expected = world.boxes.copy()
        if not self._plan_from(self._scenario.with_state(world.robot, world.boxes)):
            return _STOP
        return self._track(world)

    def _next_run(self, last: DriveCommand | None) -> bool:
        if not self._runs or self._tracker is None:
            return False
        run = self._runs[0]
        self._tracker.reset(run.poses, run.direction, run.pushing, self._end_speed(run), last)
        return True

    def _end_speed(self, run: Run) -> float:
        nxt = self._runs[1] if len(self._runs) > 1 else None
        if nxt is None or nxt.direction != run.direction or nxt.pushing != run.pushing:
            return 0.0
        return self.config.tracker.creep_speed * 3.0

    def _finish_run(self, world: WorldState) -> str | None:
        """Book-keeping when the tracker ends a run; returns a re-plan reason or None."""
        run = self._runs.pop(0)
        seg = run.segment
        if not self.config.closed_loop:
            return None
        if seg is not None and seg.pushing and run.last_of_segment:
            i = self._box_index(seg.box)
            self._expected[i] = world.boxes[i]
            self._coasting, self._coast_since = i, world.t
            if self._ends_at_goal(seg, i) and not self._at_goal(world.boxes)[i]:
                return "goal"
        if not self._runs and not self._at_goal(world.boxes).all():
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
        self._follow_coasting_box(world)
        moved = np.hypot(*(world.boxes[:, :2] - self._expected[:, :2]).T)
        turned = yaw_error_mod(world.boxes[:, 2], self._expected[:, 2])
        if active >= 0:
            moved[active] = turned[active] = 0.0
        cfg = self.config
        if (moved > cfg.bystander_tolerance).any() or (turned > cfg.yaw_tolerance).any():
            logger.debug("bystander: box %d moved %.3f m; run %s, index %s/%s, robot %s",
                         int(moved.argmax()), moved.max(), None if run is None or
                         run.segment is None else run.segment.kind, self._tracker and
                         self._tracker.index, None if run is None else len(run.poses),
                         world.robot)
            return "bystander"
        return None

    def _follow_coasting_box(self, world: WorldState) -> None:
        """A box just released from a push is expected where it comes to rest.

        A released box slides on for a few centimetres (its momentum against floor
        friction, more with a late command), so until it first stops (or ``settle_time_s``
        passes) its motion is its own push's follow-through, not a bystander moved; where it
        stops is checked against its goal as usual.
        """
        i = self._coasting
        if i < 0 or self._prev_boxes.shape != world.boxes.shape:
            return
        step = float(np.abs(world.boxes[i] - self._prev_boxes[i]).max())
        if step > self.config.settle_step and \
                world.t - self._coast_since < self.config.settle_time_s:
            self._expected[i] = world.boxes[i]
        else:
            self._coasting = -1

    def _check_push(self, world: WorldState, run: Run, box: int) -> str | None:
        assert run.box_path is not None and self._tracker is not None
        cfg, contact = self.config, self._contact_offset()
        i = min(self._tracker.index, len(run.box_path) - 1)
        err = drift_from_path(world.boxes[box], run.box_path, i)
        self.stats.max_box_error_m = max(self.stats.max_box_error_m, err)
        planned = box_in_car_frame(run.poses[i], run.box_path[i])
        if abs(planned[0] - contact) < 0.02:  # the plan has the box on the bumper here
            local = box_in_car_frame(world.robot, world.boxes[box])
            turned = yaw_error_mod(world.boxes[box, 2] - world.robot[2],
                                   run.box_path[i, 2] - run.poses[i, 2])
            if (local[0] - contact > cfg.contact_gap or abs(local[1]) > cfg.contact_lateral
                    or turned > cfg.yaw_tolerance):
                return "contact"
        return "drift" if err > cfg.drift_tolerance else None

    def _trigger(self, world: WorldState, reason: str) -> None:
        """Start a re-plan: count it, back off if a box is at the bumper, plan when settled."""
        assert self._tracker is not None and self._scenario is not None
        self.stats.replan_reasons.append(reason)
        self.stats.n_contact_losses += reason == "contact"
        self.stats.n_replans += 1
        logger.info("re-plan %d at t=%.1f s: %s", self.stats.n_replans, world.t, reason)
        self._runs = []
        if self.stats.n_replans > self.config.max_replans:
            self.stats.failure = PlanFailure(FailureReason.NO_SOLUTION, "too many re-plans", 0.0)
            return
        self._tracker.stop()
        if box_near_bumper(world.robot, world.boxes, self._scenario):
            for dist in (self.config.retreat, self.config.retreat / 2.0):
                poses = retreat_poses(world.robot, dist, self._scenario, world.boxes)
                if poses is not None:
                    self._tracker.reset(poses, -1, False)
                    break
        self._pending, self._pending_since = True, world.t

    def _boxes_moving(self, world: WorldState) -> bool:
        prev = self._prev_boxes
        if prev.shape != world.boxes.shape:
            return False
        return bool(np.abs(world.boxes - prev).max(initial=0.0) > self.config.settle_step)

    def _contact_offset(self) -> float:
        assert self._scenario is not None
        return self._scenario.car.front + self._scenario.box_spec.size / 2.0

    def _box_index(self, name: str | None) -> int:
        assert self._scenario is not None
        return [b.name for b in self._scenario.boxes].index(str(name))

    def _ends_at_goal(self, segment: Segment, box: int) -> bool:
        """Whether the plan puts the box at its goal with this segment.

        Some deliveries stop short on purpose (e.g. before pushing on from another face).
        """
        if segment.kind is not SegmentKind.DELIVER or segment.box_path is None:
            return False
        boxes = self._expected.copy()
        boxes[box] = segment.box_path[-1]
        return bool(self._at_goal(boxes)[box])

    def _at_goal(self, boxes: FloatArray) -> NDArray[np.bool_]:
        assert self._scenario is not None
        pos, yaw = goal_errors(self._scenario, boxes)
        tol = self.source.goal_tolerance
        return np.asarray((pos <= tol.position) & (yaw <= tol.yaw))


_STOP = DriveCommand(0.0, 0.0)
