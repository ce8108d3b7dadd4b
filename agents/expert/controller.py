"""The expert's control loop for one env: plan, track the plan, re-plan when pushing fails.

Closed loop (beyond the paper, whose robot ran the plan open loop): during a push the box
must sit on the bumper, ``car.front + size / 2`` ahead of the rear axle, and follow the planned
box path. When it leaves the bumper (a contact loss), drifts from the plan, a box that is not
being pushed gets moved, or a delivered box misses its goal, the controller backs off and
re-plans from the current world state with ``scenario.with_state(robot, boxes)``. It reads
the world only through a :class:`~relopush_gym.envs.state_source.StateSource`, so the same loop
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
    box_near_bumper,
    boxes_at_goal,
    delivers,
    predict_pose,
    retreat_poses,
    runs_of,
)
from agents.expert.planning import Planner
from agents.expert.repair import RepairPlanner, correction_planner
from agents.expert.slide import (
    GRAVITY,
    PendingSlide,
    SlideEstimate,
    floor_model_slide,
    trim_run,
)
from agents.expert.tracker import PathTracker, TrackerConfig
from agents.expert.watch import BoxWatch, push_departure
from planners.plan import FailureReason, Plan, PlanFailure, Segment
from relopush_gym.envs.state_source import StateSource
from relopush_gym.sim.state import DriveCommand, WorldState
from relopush_gym.specs import contact_offset
from relopush_gym.tasks.scenario import Scenario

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
        self._episode_of: Scenario | None = None  # the source's problem this episode is of
        self._runs: list[Run] = []
        self._tracker: PathTracker | None = None
        self._watch = BoxWatch(config)
        self._pending, self._pending_since = False, 0.0
        self._lost_segment: Segment | None = None
        self._released = self._verified = False
        self._last_t = math.inf
        self._episode_start = True
        self._in_flight: deque[DriveCommand] = deque(maxlen=max(config.latency_steps, 1))
        self._robot = np.zeros(3)
        self._reason: str | None = None
        self._tolerance = config.goal_test(source.goal_tolerance)
        corrector = correction_planner(config, self._tolerance) \
            if config.corrections and config.closed_loop else None
        self._repair = RepairPlanner(planner, corrector, config.time_budget_s,
                                     config.correction_budget_s, self._tolerance)
        self._slide = self._new_slide()
        self._slid: PendingSlide | None = None
        self._trimmed = 0.0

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

    @property
    def replanning(self) -> bool:
        """Whether a re-plan is under way: the car stops, backs off or waits for the boxes.

        Those commands answer "a re-plan is under way" (the planner cannot start with a box
        on the bumper), not "what to do in this state", so a learner should not copy them.
        """
        return self._pending

    def new_episode(self) -> None:
        """Forget the current plan: the next :meth:`act` plans afresh (SB3's episode start)."""
        self._episode_start = True

    def replan(self, reason: str) -> None:
        """Re-plan from the current world: back off a box at the bumper, settle, then plan.

        The closed loop's own response to a contact loss, for a caller that decides the
        plan no longer applies (the DAgger labeller when a learner left the path). An
        explicit request also retries after a failed plan. No-op before the first action.
        """
        if self._tracker is None or self._scenario is None:
            return
        self.stats.failure = None
        self._trigger(self.source.world_state, reason)

    def start_here(self) -> None:
        """Take over mid-episode: plan from the world as it is now (someone else drove so far).

        The plan starts where the car and the boxes are, not at the episode's start, and the
        command rate limits start from the car's measured motion. It plans straight away,
        without a back-off: with a box at the bumper the planner fails and :attr:`failed` is
        set (DAgger's take-over rollouts then store nothing).
        """
        source = self.source
        world = source.world_state
        self._episode_of, self._episode_start, self._last_t = source.scenario, False, world.t
        self._start_episode(source.scenario.with_state(world.robot, world.boxes))
        self.sync_to_car()

    def sync_to_car(self) -> None:
        """Rate-limit the next command from the car's measured speed and steering.

        The tracker limits each command relative to its own previous one; when something
        else drove the car (a learner, a human), that is not what the car is doing.
        """
        if self._tracker is not None:
            world = self.source.world_state
            self._tracker.sync(DriveCommand(float(world.speed), float(world.steer)))

    def act(self) -> np.ndarray:
        """The normalised action ``(2,)`` for the source's current world state."""
        source = self.source
        world: WorldState = source.world_state
        if self._episode_start or world.t < self._last_t or source.scenario is not \
                self._episode_of:
            self._episode_of = source.scenario
            self._start_episode(source.scenario)
        self._episode_start = False
        self._last_t = world.t
        # Where the car will be when this command takes effect (the measured pose without
        # latency).
        self._robot = predict_pose(world.robot, self._in_flight, source.car,
                                   source.control_dt)
        cmd = self._control(world)
        self._measure_slide(world)
        self._watch.remember(world.boxes)
        if self.config.latency_steps:
            self._in_flight.append(cmd.clipped(source.car))
        return cmd.to_action(source.car)

    def _start_episode(self, scenario: Scenario) -> None:
        self._scenario = scenario
        self.stats = ExecutionStats()
        self.plan, self._runs, self._pending = None, [], False
        self._lost_segment = None
        self._released = self._verified = False
        self._in_flight.clear()
        self._reason, self._slide, self._slid = None, self._new_slide(), None
        self._tracker = PathTracker(scenario.car, self._tracker_config())
        self._watch.reset(scenario.box_poses())
        self._plan_from(scenario)

    def _tracker_config(self) -> TrackerConfig:
        return replace(self.config.tracker, control_dt=self.source.control_dt)

    def _plan_from(self, scenario: Scenario) -> bool:
        result = self._repair.plan(scenario, self._reason)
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
        if self._back_off(world, (self.config.retreat, self.config.retreat / 2.0, 0.05)):
            return tracker.command(self._robot)
        logger.info("no room to back off the last box at t=%.1f s", world.t)
        return None

    def _back_off(self, world: WorldState, distances: tuple[float, ...]) -> bool:
        """Start reversing the first of ``distances`` [m] that fits; whether one did."""
        assert self._tracker is not None and self._scenario is not None
        for dist in distances:
            poses = retreat_poses(world.robot, dist, self._scenario, world.boxes)
            if poses is not None:
                self._tracker.reset(poses, -1, False)
                return True
        return False

    def _while_pending(self, world: WorldState) -> DriveCommand:
        """Retreat, wait for the boxes to come to rest, then plan from the true state."""
        tracker = self._tracker
        assert tracker is not None and self._scenario is not None
        if not tracker.done:
            cmd = tracker.command(self._robot)
            if not tracker.done:
                return cmd
        waited = world.t - self._pending_since
        if self._watch.moving(world.boxes) and waited < self.config.settle_time_s:
            return tracker.command(self._robot)  # a rate-limited stop
        self._pending = False
        self._watch.rebase(world.boxes)
        if not self._plan_from(self._scenario.with_state(world.robot, world.boxes)):
            return _STOP
        return self._track(world)

    def _next_run(self, last: DriveCommand | None) -> bool:
        if not self._runs or self._tracker is None:
            return False
        end = self._end_speed(run := self._runs[0])
        if end == 0.0 and self._anticipates(run):
            self._trimmed = self._slide.value
            run = self._runs[0] = trim_run(run, self._trimmed)
        self._tracker.reset(run.poses, run.direction, run.pushing, end, last)
        return True

    def _end_speed(self, run: Run) -> float:
        nxt = self._runs[1] if len(self._runs) > 1 else None
        if nxt is None or nxt.direction != run.direction or nxt.pushing != run.pushing:
            return 0.0
        return self.config.tracker.creep_speed * 3.0

    def _finish_run(self, world: WorldState) -> str | None:
        """Book-keeping when the tracker ends a run; returns a re-plan reason or None."""
        run, scenario = self._runs.pop(0), self._scenario
        seg = run.segment
        if not self.config.closed_loop or scenario is None:
            return None
        if seg is not None and seg.pushing and run.last_of_segment:
            i = self._box_index(seg.box)
            self._watch.released(i, world.boxes[i], world.t)
            nxt = self._runs[0] if self._runs else None
            if nxt is None or nxt.direction != run.direction or nxt.pushing != run.pushing:
                end = np.array(seg.box_path[-1] if seg.box_path is not None else world.boxes[i])
                cut = self._trimmed if self._anticipates(run) else 0.0
                self._slid = PendingSlide(i, end, float(end[2]), world.t, cut,
                                          delivers(seg, i, self._watch.expected, scenario,
                                                   self.source.goal_tolerance))
                if cut > 0.0:  # the box is meant to stop short: judge it once at rest
                    return None if self._runs else self._end_goal(world)
            if delivers(seg, i, self._watch.expected, scenario, self.source.goal_tolerance) \
                    and not self._at_goal(world.boxes)[i]:
                return "goal"
        return self._end_goal(world)

    def _end_goal(self, world: WorldState) -> str | None:
        """"goal" when the plan is used up and a box is not at its goal (after its slide)."""
        if self._runs or self._at_goal(world.boxes).all():
            return None
        slid = self._slid
        if slid is not None and slid.trimmed > 0.0:
            return None  # a box still sliding onto its goal: ``_verify`` judges it at rest
        return "goal"

    # ---- closed loop ---------------------------------------------------------------------

    def _monitor(self, world: WorldState) -> str | None:
        """A re-plan reason when the world departs from the plan, else None."""
        active = -1
        run = self._runs[0] if self._runs else None
        if run is not None and run.box_path is not None and run.segment is not None:
            assert self._tracker is not None
            active = self._box_index(run.segment.box)
            reason, err = push_departure(world, run, self._tracker.index, active,
                                         self._contact_offset(), self.config)
            self.stats.max_box_error_m = max(self.stats.max_box_error_m, err)
            if reason is not None:
                return reason
        return "bystander" if self._watch.bystander(world, active) else None

    def _trigger(self, world: WorldState, reason: str) -> None:
        """Start a re-plan: count it, back off if a box is at the bumper, plan when settled."""
        assert self._tracker is not None and self._scenario is not None
        self.stats.replan_reasons.append(reason)
        self._reason = reason
        self.stats.n_contact_losses += reason == "contact"
        self.stats.n_replans += 1
        logger.info("re-plan %d at t=%.1f s: %s", self.stats.n_replans, world.t, reason)
        self._runs = []
        if self.stats.n_replans > self.config.max_replans:
            self.stats.failure = PlanFailure(FailureReason.NO_SOLUTION, "too many re-plans", 0.0)
            return
        self._tracker.stop()
        if box_near_bumper(world.robot, world.boxes, self._scenario):
            self._back_off(world, (self.config.retreat, self.config.retreat / 2.0))
        self._pending, self._pending_since = True, world.t

    # ---- slide anticipation --------------------------------------------------------------

    def _new_slide(self) -> SlideEstimate:
        """The slide's prior: braking from the slowest speed, plus half a step at it.

        Braking at the car's (or, if lower, the floor's) deceleration; the half control step
        at that speed is where, on average, the run's end falls.
        """
        t = self.config.tracker
        speed = t.min_speed if t.min_speed > 0.0 else t.creep_speed
        decel = min(t.max_accel, self.config.slide_friction * GRAVITY)
        return SlideEstimate(floor_model_slide(speed, decel / GRAVITY)
                             + speed * self.source.control_dt / 2.0)

    def _anticipates(self, run: Run) -> bool:
        """Whether ``run`` ends a push (to be cut short by the slide; called when it stops).

        Every push that stops is cut, not only deliveries: a prerelocation that overshoots
        starts the next push with the box off the middle of the bumper.
        """
        on = self.config.anticipate_slide
        on = self.config.tracker.min_speed > 0.0 if on is None else on
        return bool(on and run.pushing and run.last_of_segment and run.segment is not None)

    def _measure_slide(self, world: WorldState) -> None:
        """Learn the slide of the last push that stopped, once the box had time to rest."""
        slid = self._slid
        if slid is None or world.t - slid.t < self.config.slide_window_s:
            return
        self._slide.observe(slid.slide(world.boxes[slid.box]))
        self._slid = None
        if slid.trimmed > 0.0 and slid.delivers and not self._pending and not self.failed \
                and self._runs and not self._at_goal(world.boxes)[slid.box]:
            self._trigger(world, "goal")  # came to rest off its goal mid-plan

    def _contact_offset(self) -> float:
        assert self._scenario is not None
        return contact_offset(self._scenario.car, self._scenario.box_spec)

    def _box_index(self, name: str | None) -> int:
        assert self._scenario is not None
        return [b.name for b in self._scenario.boxes].index(str(name))

    def _at_goal(self, boxes: FloatArray) -> NDArray[np.bool_]:
        assert self._scenario is not None
        return boxes_at_goal(self._scenario, boxes, self._tolerance)


_STOP = DriveCommand(0.0, 0.0)
