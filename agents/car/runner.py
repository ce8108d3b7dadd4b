"""The hardware runner: one policy drives any :class:`~agents.car.CarInterface`.

The loop is the evaluation loop of :mod:`agents.evaluation` with the env replaced by a car:
at every tick of the env's control period the policy's ``predict`` gives a normalised
action, :func:`~agents.car.send_action` turns it into a
:class:`~relopush_gym.sim.state.DriveCommand` through the one conversion and sends it, and the
episode ends on success (the env's own goal test on the measured boxes), on the policy
giving up, on the time limit or on a latched car fault. The record is the same
:class:`~agents.evaluation.EpisodeMetrics` as ``relopush eval`` writes.

On a real-time car the policy runs in a worker thread: while it thinks longer than one
period (a re-plan), the runner sends zero "hold" commands, so the command stream never
stops and the car brakes instead of running on its last command. Whatever ends the loop,
the car is stopped.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from agents.car.interface import CarFaultError, CarInterface, Fault, send_action
from agents.car.interrupts import check, latched_interrupts
from agents.evaluation import EpisodeMetrics
from agents.policies import Policy
from relopush_gym.envs.config import EnvConfig
from relopush_gym.envs.observation import BoxView, box_features, goal_features, vector_observation
from relopush_gym.envs.reward import GoalStatus, goal_status
from relopush_gym.envs.state_source import StateSource
from relopush_gym.geometry import polygons_overlap_depth, square_corners
from relopush_gym.sim.state import DriveCommand, WorldState
from relopush_gym.tasks.scenario import robot_corners

logger = logging.getLogger(__name__)
HOLD = DriveCommand(0.0, 0.0)


@dataclass(frozen=True, slots=True)
class Tick:
    """What one control tick did (for a live status line).

    Attributes:
        step: Ticks so far.
        world: The measured world state the action was computed from.
        sent: The command sent after the safety limits.
        status: The goal test on ``world``.
        holds: Hold commands sent so far while the policy was thinking.
    """

    step: int
    world: WorldState
    sent: DriveCommand
    status: GoalStatus
    holds: int


@dataclass(slots=True)
class HardwareResult:
    """An episode on a car: the record and what happened beyond it.

    Attributes:
        metrics: The same per-episode record as ``relopush eval``.
        fault: The car's latched fault that ended the episode, if any.
        holds: Hold commands sent while the policy was thinking.
        robot_path: ``(T, 3)`` measured rear-axle poses, one per tick.
    """

    metrics: EpisodeMetrics
    fault: str | None = None
    holds: int = 0
    robot_path: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    def to_json(self) -> dict[str, Any]:
        """``metrics.to_json()`` followed by the hardware fields."""
        return self.metrics.to_json() | {"fault": self.fault, "hold_ticks": self.holds}


class Observer:
    """The env's observation and goal test from measured world states (not pixels).

    The same functions as the env build both (:func:`~relopush_gym.envs.reward.goal_status`,
    :func:`~relopush_gym.envs.observation.vector_observation`); what the env gets from pymunk is
    measured instead: a box is at rest when its mean speed and yaw rate since the previous
    world state are below the env's rest thresholds, and touches the car when its square,
    grown by ``touch_margin`` on every side, overlaps the car body.

    Args:
        config: The env's config (observation mode, tolerances, car and box specs).
        goal_poses: ``(N, 3)`` goals in box order.
        touch_margin: Gap [m] under which a box counts as touching (mocap noise).
    """

    def __init__(self, config: EnvConfig, goal_poses: np.ndarray,
                 touch_margin: float = 0.005) -> None:
        if config.obs_mode == "pixels":
            raise ValueError("pixel observations need the renderer; use a vector obs_mode")
        self.config, self.touch_margin = config, touch_margin
        self._goal_poses = np.asarray(goal_poses, dtype=np.float64)
        self._goal_feat = box_features(self._goal_poses)
        self._desired = goal_features(self._goal_feat, np.ones(len(self._goal_feat), bool))
        self._prev: WorldState | None = None
        self._touch = np.zeros(len(self._goal_feat), dtype=bool)

    def status(self, world: WorldState) -> GoalStatus:
        """The env's goal test on the measured boxes (rest from the last call's state)."""
        tol = self.config.goal_tolerance
        speed, rate = self._rates(world)
        self._touch = self._touching(world)
        settled = (speed < tol.rest_speed) & (rate < tol.rest_yaw_rate) & ~self._touch
        return goal_status(box_features(world.boxes), self._goal_feat, settled, self.config)

    def __call__(self, world: WorldState, status: GoalStatus) -> Any:
        """The observation the env would return in ``world``."""
        view = BoxView(status.features, status.settled, self._touch)
        return vector_observation(world, view, self._goal_poses, self._goal_feat, self.config,
                                  self._desired)

    def _rates(self, world: WorldState) -> tuple[np.ndarray, np.ndarray]:
        prev, self._prev = self._prev, world
        dt = world.t - prev.t if prev is not None else 0.0
        if prev is None or dt <= 0.0:
            inf = np.full(world.n_boxes, np.inf)  # unknown until two measurements
            return inf, inf.copy()
        d = world.boxes - prev.boxes
        turn = np.abs((d[:, 2] + np.pi) % (2.0 * np.pi) - np.pi)
        return np.hypot(d[:, 0], d[:, 1]) / dt, turn / dt

    def _touching(self, world: WorldState) -> np.ndarray:
        car = robot_corners(world.robot[None, :], self.config.car)[0]
        squares = square_corners(world.boxes, self.config.box_spec.size + 2 * self.touch_margin)
        return np.array([polygons_overlap_depth(car, sq) > 0.0 for sq in squares], dtype=bool)


def _predict(policy: Policy, obs: Any, first: bool) -> np.ndarray:
    action, _ = policy.predict(obs, episode_start=np.array([first]), deterministic=True)
    return np.asarray(action)


class _Thinker:
    """Runs ``predict`` in a worker thread on a real-time car; inline otherwise."""

    def __init__(self, realtime: bool) -> None:
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="policy") if realtime else None

    def start(self, policy: Policy, obs: Any, first: bool) -> Future[np.ndarray]:
        if self._pool is not None:
            return self._pool.submit(_predict, policy, obs, first)
        done: Future[np.ndarray] = Future()
        done.set_result(_predict(policy, obs, first))
        return done

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)


def run_on_car(car: CarInterface, source: StateSource, policy: Policy, observer: Observer,
               max_time_s: float, episode: int = 0,
               on_tick: Callable[[Tick], None] | None = None) -> HardwareResult:
    """Drive one episode of ``policy`` on ``car``; the car is stopped however it ends.

    Args:
        car: The car (armed).
        source: What the policy's planner reads (the car's measured world).
        policy: Anything with SB3's ``predict``; the expert's ``failed``/``finished`` and
            ``stats`` are used when present.
        observer: The env's observation and goal test for ``source``'s scenario.
        max_time_s: Time limit of the episode [s] (the env's episode length).
        episode: Episode number for the record.
        on_tick: Called after every tick.
    """
    start_wall, dt = time.perf_counter(), float(source.control_dt)
    thinker = _Thinker(car.realtime)
    path: list[np.ndarray] = []
    t0 = source.world_state.t
    n, holds, walls, fault, first, solved = 0, 0, 0, None, True, False
    world, status = source.world_state, observer.status(source.world_state)
    next_tick = start_tick = time.monotonic()
    with latched_interrupts() as interrupted:
        try:
            while not status.success and _elapsed(car, world.t - t0, start_tick) < max_time_s:
                future = thinker.start(policy, observer(world, status), first)
                while car.realtime and not _ready(future, next_tick + dt):
                    next_tick += dt
                    car.send(HOLD)
                    check(interrupted)
                    holds += 1
                action = future.result()
                if first:
                    solved, first = not getattr(policy, "failed", False), False
                if getattr(policy, "failed", False) or getattr(policy, "finished", False):
                    break
                sent = send_action(car, action)
                check(interrupted)
                n += 1
                walls += bool(getattr(car, "last_info", {}).get("car_wall_contact", False))
                path.append(np.array(world.robot))
                if on_tick is not None:
                    on_tick(Tick(n, world, sent, status, holds))
                if car.realtime:
                    next_tick += dt
                    time.sleep(max(0.0, next_tick - time.monotonic()))
                world = source.world_state
                status = observer.status(world)
        except CarFaultError as e:
            fault = str(e)
            logger.warning("episode ended by a car fault: %s", e)
        except KeyboardInterrupt:
            car.trip(Fault.SHUTDOWN, "interrupted (SIGINT/SIGTERM)")
            raise
        except Exception as e:
            car.trip(Fault.EXCEPTION, f"{type(e).__name__}: {e}")
            raise
        finally:
            thinker.close()
            car.stop()
    path.append(np.array(world.robot))
    metrics = _metrics(policy, world, status, t0, (n, walls), solved,
                       time.perf_counter() - start_wall, episode, np.asarray(path).reshape(-1, 3))
    return HardwareResult(metrics, fault, holds, np.asarray(path).reshape(-1, 3))


def _elapsed(car: CarInterface, world_s: float, start_tick: float) -> float:
    """Episode time [s]: the world's clock, and on a real-time car the wall clock too.

    A real car's state source may stall (motion capture lost, a frozen clock); the wall
    clock still ends the episode at its limit instead of driving on forever.
    """
    return max(world_s, time.monotonic() - start_tick) if car.realtime else world_s


def _ready(future: Future[np.ndarray], deadline: float) -> bool:
    """Wait for ``future`` until the monotonic ``deadline``; whether it finished."""
    try:
        future.exception(timeout=max(0.0, deadline - time.monotonic()))
    except TimeoutError:
        return False
    return True


def _metrics(policy: Policy, world: WorldState, status: GoalStatus, t0: float,
             steps: tuple[int, int], solved: bool, wall: float, episode: int,
             path: np.ndarray) -> EpisodeMetrics:
    stats = getattr(policy, "stats", None)
    driven = float(np.hypot(*np.diff(path[:, :2], axis=0).T).sum()) if len(path) > 1 else 0.0
    return EpisodeMetrics(
        success=status.success,
        execution_time_s=float(world.t - t0),
        n_contact_losses=int(getattr(stats, "n_contact_losses", 0)),
        n_replans=int(getattr(stats, "n_replans", 0)),
        driven_length_m=driven,
        max_box_error_m=float(getattr(stats, "max_box_error_m", 0.0)),
        planning_time_s=float(getattr(stats, "planning_time_s", 0.0)),
        planner_solved=solved,
        n_steps=steps[0],
        wall_contact_steps=steps[1],
        final_position_errors_m=tuple(float(v) for v in status.pos_err),
        final_yaw_errors_rad=tuple(float(v) for v in status.yaw_err),
        wall_time_s=float(wall),
        episode=episode,
        replan_reasons=tuple(getattr(stats, "replan_reasons", ())),
    )


def car_policy(spec: str, source: StateSource, expert: Any = None, planner: Any = None,
                env: Any = None) -> Policy:
    """Build the policy named by ``spec`` to act on ``source``.

    Args:
        spec: ``"expert"`` (the ReloPush expert, reading ``source``), or any spec of
            :func:`agents.policies.parse_policy` (``sac:PATH``, ``bc:PATH``, ``random``...),
            which acts on the observations the runner's :class:`Observer` builds.
        source: What the expert reads (the env's or the car's world).
        expert: ``ExpertConfig`` (default settings if None).
        planner: Planner for the expert (default: ReloPush with the expert's margin).
        env: An env made with the policy's ``env_kwargs`` (its spaces and observation mode);
            needed for every policy but the expert.

    Raises:
        agents.policies.PolicySpecError: A bad spec or a missing model file.
        ValueError: A learned policy without ``env``.
    """
    from agents.expert import ExpertConfig, ReloPushExpert

    if spec == "expert":
        return ReloPushExpert(planner=planner, config=expert or ExpertConfig(), source=source)
    from agents.policies import BuildContext, parse_policy

    loader = parse_policy(spec)
    if env is None:
        raise ValueError(f"--policy {spec!r} needs the env its observations come from")
    return loader.build(env, BuildContext())
