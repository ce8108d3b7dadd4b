"""Path tracking for the car: a rear-axle path -> a (speed, steer) command, forward or reverse.

The planner's paths are rear-axle poses, and the rear axle of a bicycle model moves like a
unicycle whose curvature is ``tan(steer) / wheelbase``. Pure pursuit computes exactly that
curvature from a look-ahead point, so it is used for both directions: in reverse the car's
frame is turned by pi (the rear axle then leads), which gives the same unicycle with the sign
of the steering flipped. On a constant-curvature arc pure pursuit reproduces the arc's
curvature exactly, which matters for push arcs planned at the push-stable radius (1.55 m).
docs/expert.md compares it with a Stanley-type law on the same paths.

A path with cusps (Hybrid A* approaches) is split by :func:`split_runs` into runs of constant
direction; the tracker follows one run at a time and stops at its end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from relopush_gym.geometry import as_poses, wrap_to_pi
from relopush_gym.sim.state import DriveCommand
from relopush_gym.specs import CarSpec
from relopush_gym.validation import require_finite

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class TrackerConfig:
    """Gains, speeds and limits of :class:`PathTracker`.

    Attributes:
        push_max_steer: Steering limit while pushing [rad] (push-stable radius 1.55 m).
        free_max_steer: Steering limit when not pushing [rad] (the planner's 0.28 rad).
        push_speed: Cruise speed while pushing [m/s].
        free_speed: Cruise speed when driving forward without a box [m/s].
        reverse_speed: Cruise speed when reversing [m/s].
        creep_speed: Speed at which a run's end is approached [m/s]; sets stop precision.
        min_speed: Slowest speed the motor holds [m/s]; 0 for none. A motor with a deadband
            (the MuSHR VESC: 0.263 m/s) turns slower targets into this speed, so the
            profile rounds them: up to ``min_speed`` while at least half a step at it
            remains, else to a stop (the run ends within ``min_speed * control_dt / 2``).
        decel: Planned deceleration towards a run's end [m/s^2], well below the car's limit
            so the box (floor friction ~3.9 m/s^2) never slides off the bumper.
        lookahead_min: Look-ahead distance at standstill [m].
        lookahead_time: Look-ahead growth with speed [s] (distance = min + time * |v|).
        stop_tolerance: A run ends when the remaining distance is below this [m].
        max_accel: Speed rate limit of the command [m/s^2] (the car's 2.5).
        max_steer_rate: Steering rate limit of the command [rad/s] (the car's 3.2).
        control_dt: Time between commands [s]; must match the env's control period.
        law: Steering law: ``"pure_pursuit"`` (default, see the module docstring) or
            ``"rear_wheel"`` (rear-wheel feedback: path-curvature feed-forward plus heading
            and cross-track feedback), kept for the comparison in docs/expert.md.
        heading_gain: Heading-error gain of the rear-wheel law [1/m].
        lateral_gain: Cross-track gain of the rear-wheel law [1/m^2].
    """

    push_max_steer: float = 0.22
    free_max_steer: float = 0.40
    push_speed: float = 0.4
    free_speed: float = 0.6
    reverse_speed: float = 0.45
    creep_speed: float = 0.03
    min_speed: float = 0.0
    decel: float = 0.6
    lookahead_min: float = 0.12
    lookahead_time: float = 0.4
    stop_tolerance: float = 0.004
    max_accel: float = 2.5
    max_steer_rate: float = 3.2
    control_dt: float = 0.1
    law: str = "pure_pursuit"
    heading_gain: float = 4.0
    lateral_gain: float = 12.0

    def __post_init__(self) -> None:
        if self.law not in ("pure_pursuit", "rear_wheel"):
            raise ValueError(f"TrackerConfig.law must be pure_pursuit or rear_wheel: {self.law!r}")
        require_finite(self, (n for n in self.__slots__ if n not in ("law", "min_speed")))
        require_finite(self, ("min_speed",), strict=False)


def run_slices(direction: NDArray[np.int8]) -> list[tuple[int, int, int]]:
    """Index ranges of the constant-direction runs of a path.

    Args:
        direction: ``(K,)`` +1 forward / -1 reverse; entry ``k`` is the direction of the step
            from pose ``k`` to ``k + 1`` (the last entry is ignored), as in ``Segment``.

    Returns:
        ``(first, last, +1 | -1)`` per run: poses ``first..last`` inclusive. Consecutive runs
        share the cusp pose, so the car stops at a cusp and sets off the other way.
    """
    d = np.asarray(direction).reshape(-1)
    if d.shape[0] < 2:
        return []
    step_dir = np.where(d[:-1] < 0, -1, 1)
    cusps = np.flatnonzero(np.diff(step_dir)) + 1
    bounds = [0, *cusps.tolist(), step_dir.shape[0]]
    return [(a, b, int(step_dir[a])) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]


def split_runs(path: FloatArray, direction: NDArray[np.int8]) -> list[tuple[FloatArray, int]]:
    """Split a path into runs of constant driving direction (see :func:`run_slices`).

    Runs that do not move (zero length) are dropped.

    Returns:
        A list of ``(poses (k, 3), +1 | -1)``.
    """
    p = as_poses(path)
    if np.asarray(direction).reshape(-1).shape[0] != p.shape[0]:
        raise ValueError(f"direction has {np.size(direction)} entries for {p.shape[0]} poses")
    runs = [(p[a:b + 1].copy(), d) for a, b, d in run_slices(direction)]
    return [r for r in runs if _run_length(r[0]) > 1e-9]


def _run_length(poses: FloatArray) -> float:
    return float(np.hypot(*np.diff(poses[:, :2], axis=0).T).sum()) if len(poses) > 1 else 0.0


class PathTracker:
    """Pure pursuit with a speed profile and a stopping criterion, for one run at a time.

    Progress along the run (the nearest pose index) is explicit state that only moves
    forward; :meth:`reset` starts a new run. The tracker rate-limits its own commands so what
    it asks for is what the car can do.
    """

    def __init__(self, car: CarSpec, config: TrackerConfig | None = None) -> None:
        self.car = car
        self.config = config or TrackerConfig()
        self._poses: FloatArray = np.zeros((1, 3))
        self._s: FloatArray = np.zeros(1)
        self._dir = 1
        self._pushing = False
        self._end_speed = 0.0
        self._index = 0
        self._last = DriveCommand(0.0, 0.0)
        self.done = True

    def reset(self, poses: FloatArray, direction: int, pushing: bool,
              end_speed: float = 0.0, last: DriveCommand | None = None) -> None:
        """Start tracking a run.

        Args:
            poses: ``(k, 3)`` rear-axle poses of one constant-direction run (k >= 2).
            direction: +1 forward, -1 reverse.
            pushing: Whether a box is on the bumper (selects steering limit and speed).
            end_speed: Speed magnitude [m/s] to arrive with; 0 stops at the end. Use > 0 only
                when the next run continues in the same direction.
            last: The command currently applied (for rate limits); defaults to the previous
                command of this tracker.
        """
        p = as_poses(poses)
        if p.shape[0] < 2 or direction not in (1, -1):
            raise ValueError("a run needs >= 2 poses and direction +1 or -1")
        self._poses = p
        self._s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p[:, :2], axis=0).T))])
        self._dir, self._pushing, self._end_speed = direction, pushing, max(0.0, end_speed)
        self._index = 0
        if last is not None:
            self._last = last
        self.done = False

    def sync(self, command: DriveCommand) -> None:
        """Take ``command`` as the last one sent: the next is rate-limited from it."""
        self._last = command

    def stop(self) -> None:
        """Abandon the run: from now on :meth:`command` brings the car to a stop."""
        self.done = True

    @property
    def index(self) -> int:
        """Index of the run pose nearest to the car (monotone non-decreasing)."""
        return self._index

    @property
    def poses(self) -> FloatArray:
        """The run being tracked, ``(k, 3)``."""
        return self._poses

    def command(self, pose: FloatArray) -> DriveCommand:
        """The next command for the car at rear-axle ``pose`` ``(3,)``; updates progress."""
        if self.done:
            return self._limited(DriveCommand(0.0, self._last.steer))
        p = np.asarray(pose, dtype=np.float64).reshape(3)
        self._advance(p)
        remaining = self.remaining(p)
        if remaining <= self.config.stop_tolerance:
            self.done = True
            return self._limited(DriveCommand(self._dir * self._end_speed, self._last.steer))
        speed = self._deadband(self._speed_profile(remaining), remaining)
        if speed == 0.0:
            self.done = True
            return self._limited(DriveCommand(0.0, self._last.steer))
        steer = self._steer(p, speed)
        return self._limited(DriveCommand(self._dir * speed, steer))

    def remaining(self, pose: FloatArray) -> float:
        """Distance [m] still to drive to the run's end, measured along the end heading.

        Near the end this is the projection on the final pose's heading (in the driving
        direction), so an overshoot gives a negative value and stops the car.
        """
        p = np.asarray(pose, dtype=np.float64).reshape(3)
        along = self._s[-1] - self._s[self._index]
        end = self._poses[-1]
        heading = end[2] if self._dir > 0 else end[2] + math.pi
        proj = (end[0] - p[0]) * math.cos(heading) + (end[1] - p[1]) * math.sin(heading)
        return float(proj) if along < 0.5 else float(along)

    def cross_track_error(self, pose: FloatArray) -> float:
        """Distance [m] from ``pose`` to the nearest run pose (progress-window search)."""
        p = np.asarray(pose, dtype=np.float64).reshape(3)
        return float(np.hypot(*(self._poses[self._index, :2] - p[:2])))

    def _advance(self, p: FloatArray) -> None:
        # search a window ahead of the current index so a path that comes back near itself
        # (an arc through a loop) cannot make the progress jump
        ahead = np.searchsorted(self._s, self._s[self._index] + 1.0, side="right")
        window = self._poses[self._index:max(ahead, self._index + 2)]
        d = np.hypot(window[:, 0] - p[0], window[:, 1] - p[1])
        self._index += int(np.argmin(d))

    def _speed_profile(self, remaining: float) -> float:
        cfg = self.config
        if self._pushing:
            cruise = cfg.push_speed
        else:
            cruise = cfg.free_speed if self._dir > 0 else cfg.reverse_speed
        floor = max(cfg.creep_speed, self._end_speed)
        profile = math.sqrt(floor ** 2 + 2.0 * cfg.decel * max(remaining, 0.0))
        if self._end_speed == 0.0:
            # never plan to pass the end within one control period: lands on it, not past it
            profile = min(profile, max(cfg.creep_speed, remaining / cfg.control_dt))
        return float(min(cruise, profile))

    def _deadband(self, speed: float, remaining: float) -> float:
        """Round a target below the motor's ``min_speed`` to it, or to 0 near the end."""
        m = self.config.min_speed
        if m <= 0.0 or speed >= m:
            return speed
        return m if remaining >= 0.5 * m * self.config.control_dt else 0.0

    def _steer(self, p: FloatArray, speed: float) -> float:
        cfg = self.config
        limit = cfg.push_max_steer if self._pushing else cfg.free_max_steer
        if cfg.law == "rear_wheel":
            return float(np.clip(self._rear_wheel_steer(p), -limit, limit))
        target = self._lookahead_point(cfg.lookahead_min + cfg.lookahead_time * speed)
        heading = p[2] if self._dir > 0 else p[2] + math.pi
        dx, dy = target[0] - p[0], target[1] - p[1]
        lat = -math.sin(heading) * dx + math.cos(heading) * dy
        dist2 = max(dx * dx + dy * dy, 1e-9)
        curvature = 2.0 * lat / dist2
        steer = self._dir * math.atan(curvature * self.car.wheelbase)
        return float(np.clip(steer, -limit, limit))

    def _rear_wheel_steer(self, p: FloatArray) -> float:
        """Rear-wheel feedback (Samson) on the nearest run pose.

        With e the cross-track error (left of the path heading positive), e_th the heading
        error and kappa the path curvature along the heading, the commanded curvature
        ``kappa cos(e_th) / (1 - kappa e) - k_th sign(v) e_th - k_e sinc(e_th) e`` makes
        ``k_e e^2 / 2 + e_th^2 / 2`` non-increasing in either driving direction.
        """
        cfg, i, d = self.config, self._index, self._dir
        ref = self._poses[i]
        j = min(max(i, 1), len(self._poses) - 1)
        ds = max(self._s[j] - self._s[j - 1], 1e-9)
        kappa = d * float(wrap_to_pi(self._poses[j, 2] - self._poses[j - 1, 2])) / ds
        e_th = float(wrap_to_pi(p[2] - ref[2]))
        dx, dy = p[0] - ref[0], p[1] - ref[1]
        e = -math.sin(ref[2]) * dx + math.cos(ref[2]) * dy
        sinc = math.sin(e_th) / e_th if abs(e_th) > 1e-6 else 1.0
        k = (kappa * math.cos(e_th) / max(1.0 - kappa * e, 0.2)
             - cfg.heading_gain * d * e_th - cfg.lateral_gain * sinc * e)
        return math.atan(k * self.car.wheelbase)

    def _lookahead_point(self, distance: float) -> FloatArray:
        s_target = self._s[self._index] + distance
        if s_target <= self._s[-1]:
            xs = np.interp(s_target, self._s, self._poses[:, 0])
            ys = np.interp(s_target, self._s, self._poses[:, 1])
            return np.array([xs, ys])
        end = self._poses[-1]
        extra = (s_target - self._s[-1]) * self._dir
        return np.array([end[0] + extra * math.cos(end[2]), end[1] + extra * math.sin(end[2])])

    def _limited(self, cmd: DriveCommand) -> DriveCommand:
        cfg = self.config
        dv = cfg.max_accel * cfg.control_dt
        ds = cfg.max_steer_rate * cfg.control_dt
        speed = float(np.clip(cmd.speed, self._last.speed - dv, self._last.speed + dv))
        steer = float(np.clip(cmd.steer, self._last.steer - ds, self._last.steer + ds))
        self._last = DriveCommand(speed, steer)
        return self._last
