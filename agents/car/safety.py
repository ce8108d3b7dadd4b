"""Command safety: clamp targets to the car's limits and handle the VESC speed deadband.

Defaults are the MuSHR ``racecar-uw-nano`` limits (``ecosystem_interfaces.md`` section 2.4):

* speed: ``speed_to_erpm_gain -3500`` and ``speed_max 3250`` erpm give |v| <= 0.93 m/s;
  0.9 m/s keeps a margin;
* steering: servo 0.15-0.85 with gain 0.8 and offset 0.5 give +-0.4375 rad;
* acceleration 2.5 m/s^2 and steering rate 3.2 rad/s: the VESC throttle interpolator's
  ``max_acceleration`` and ``max_servo_speed``;
* deadband: the VESC driver raises any 0 < |erpm| < 900 to +-920 erpm (about 0.26 m/s), so
  a near-zero speed would make the car lurch. Speeds below ``deadband`` are sent as exactly
  zero; speeds between ``deadband`` and ``min_speed`` are raised to ``min_speed`` so the
  command says what the car will do. Measure both at bring-up (``docs/hardware.md``).

:class:`CommandFilter` is the stateful part (rate limits need the previous command).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from relopush_gym.sim.state import DriveCommand
from relopush_gym.specs import CarSpec
from relopush_gym.validation import require_finite


@dataclass(frozen=True, slots=True)
class CommandLimits:
    """The envelope a car command is clamped to (SI units).

    Attributes:
        max_speed: Largest |speed| sent [m/s].
        max_steer: Largest |steering angle| sent [rad].
        max_accel: Largest change of the sent speed per second [m/s^2].
        max_steer_rate: Largest change of the sent steering per second [rad/s].
        deadband: Speeds with smaller magnitude are sent as 0 [m/s]. The default 0.02 lies
            below the expert's 0.03 m/s creep speed; the design note's 0.05 would stall it.
        min_speed: Nonzero speeds are raised to at least this magnitude [m/s] (0: off;
            0.26 reproduces the uw-nano VESC's minimum erpm).
    """

    max_speed: float = 0.9
    max_steer: float = 0.4375
    max_accel: float = 2.5
    max_steer_rate: float = 3.2
    deadband: float = 0.02
    min_speed: float = 0.0

    def __post_init__(self) -> None:
        require_finite(self, ("max_speed", "max_steer", "max_accel", "max_steer_rate"))
        require_finite(self, ("deadband", "min_speed"), strict=False)
        if self.min_speed > self.max_speed:
            raise ValueError(f"CommandLimits.min_speed={self.min_speed} must be <= "
                             f"max_speed={self.max_speed}")

    def for_car(self, car: CarSpec) -> CommandLimits:
        """These limits tightened to a car spec's own limits (the stricter of both)."""
        return CommandLimits(min(self.max_speed, car.max_speed),
                             min(self.max_steer, car.max_steer),
                             min(self.max_accel, car.max_accel),
                             min(self.max_steer_rate, car.max_steer_rate),
                             self.deadband, min(self.min_speed, car.max_speed))

    def clamp(self, command: DriveCommand) -> DriveCommand:
        """The command inside the speed and steering envelope, deadband applied (stateless)."""
        speed = min(max(command.speed, -self.max_speed), self.max_speed)
        if abs(speed) < self.deadband:
            speed = 0.0
        elif abs(speed) < self.min_speed:
            speed = math.copysign(self.min_speed, speed)
        steer = min(max(command.steer, -self.max_steer), self.max_steer)
        return DriveCommand(speed, steer)


def _toward(current: float, target: float, max_step: float) -> float:
    return current + min(max(target - current, -max_step), max_step)


class CommandFilter:
    """Clamp commands and limit their rates; one per car, stepped at its publish rate.

    Args:
        limits: The envelope.
    """

    def __init__(self, limits: CommandLimits) -> None:
        self.limits = limits
        self._last = DriveCommand(0.0, 0.0)

    @property
    def last(self) -> DriveCommand:
        """The last command that :meth:`__call__` returned."""
        return self._last

    def __call__(self, target: DriveCommand, dt: float) -> DriveCommand:
        """The next command towards ``target`` after ``dt`` seconds since the last one.

        The rate limits apply to the clamped target; a speed that the rate limit leaves
        inside the deadband is sent as 0, and a stop (target speed 0) is never delayed by
        ``min_speed``.
        """
        lim, last = self.limits, self._last
        goal = lim.clamp(target)
        dt = max(0.0, dt)
        speed = _toward(last.speed, goal.speed, lim.max_accel * dt)
        if goal.speed == 0.0 and abs(speed) < max(lim.deadband, lim.min_speed):
            speed = 0.0
        elif abs(speed) < lim.deadband:
            speed = 0.0
        steer = _toward(last.steer, goal.steer, lim.max_steer_rate * dt)
        self._last = DriveCommand(speed, steer)
        return self._last

    def reset(self) -> None:
        """Forget the previous command (after a stop: the car is at rest)."""
        self._last = DriveCommand(0.0, 0.0)
