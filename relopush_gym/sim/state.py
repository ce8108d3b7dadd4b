"""The shared vocabulary of simulator, planner and hardware: drive commands and world states.

A :class:`DriveCommand` is what a policy or tracker asks of the car in SI units; the env's
normalised action ``[-1, 1]^2`` maps linearly onto ``(+-max_speed, +-max_steer)`` and only
:meth:`DriveCommand.from_action` / :meth:`DriveCommand.to_action` know that mapping.
A :class:`WorldState` is a snapshot of the world that the simulator (and, later, a hardware
adapter) reports.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from relopush_gym.specs import CarSpec


class InvalidActionError(ValueError):
    """An action is not a finite numeric array of shape ``(2,)``; nothing was simulated."""


def validate_action(action: ArrayLike) -> tuple[float, float, bool]:
    """Check an env action and clip it to the Box ``[-1, 1]^2``.

    NaN, inf, a wrong shape or a non-numeric dtype raise (Gymnasium's passive checker and
    ``np.clip`` both let NaN through, and pymunk would silently propagate it).

    Args:
        action: Anything array-like holding two real numbers.

    Returns:
        The two clipped components and whether clipping changed either.

    Raises:
        InvalidActionError: Non-numeric dtype, shape other than ``(2,)``, or non-finite values.
    """
    if type(action) is np.ndarray and action.dtype.kind == "f" and action.shape == (2,):
        a0, a1 = action.tolist()  # fast path for what policies send
    else:
        a0, a1 = _coerce(action)
    if not (math.isfinite(a0) and math.isfinite(a1)):
        raise InvalidActionError(f"action must be finite, got {[a0, a1]}")
    c0, c1 = min(max(a0, -1.0), 1.0), min(max(a1, -1.0), 1.0)
    return c0, c1, (c0 != a0 or c1 != a1)


def _coerce(action: ArrayLike) -> tuple[float, float]:
    try:
        a = np.asarray(action)
    except (TypeError, ValueError) as e:
        raise InvalidActionError(f"action is not array-like: {e}") from None
    if a.dtype.kind not in "fiu":
        raise InvalidActionError(f"action must be a real numeric array, got dtype {a.dtype}")
    if a.shape != (2,):
        raise InvalidActionError(f"action must have shape (2,), got {a.shape}")
    a0, a1 = a.astype(np.float64).tolist()
    return a0, a1


@dataclass(frozen=True, slots=True)
class DriveCommand:
    """A target for the car's speed and steering angle.

    The car's controller reaches the target through the rate limits of :class:`CarSpec`
    (``max_accel``, ``max_steer_rate``), as the real car's VESC and servo do.

    Attributes:
        speed: Target longitudinal speed of the rear axle [m/s]; negative drives backwards.
        steer: Target front-wheel steering angle [rad]; positive turns left.
    """

    speed: float
    steer: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.speed) and math.isfinite(self.steer)):
            raise InvalidActionError(f"DriveCommand must be finite, got {self!r}")

    @classmethod
    def from_action(cls, action: ArrayLike, car: CarSpec) -> DriveCommand:
        """Map a normalised action (clipped to ``[-1, 1]^2``) to speed and steering.

        Raises:
            InvalidActionError: See :func:`validate_action`.
        """
        a0, a1, _ = validate_action(action)
        return cls(a0 * car.max_speed, a1 * car.max_steer)

    def to_action(self, car: CarSpec) -> np.ndarray:
        """The normalised float32 action ``(2,)``, clipped to the car's limits."""
        a = np.array([self.speed / car.max_speed, self.steer / car.max_steer])
        return np.clip(a, -1.0, 1.0).astype(np.float32)

    def clipped(self, car: CarSpec) -> DriveCommand:
        """The command limited to ``+-max_speed`` and ``+-max_steer``."""
        return DriveCommand(
            float(np.clip(self.speed, -car.max_speed, car.max_speed)),
            float(np.clip(self.steer, -car.max_steer, car.max_steer)),
        )


@dataclass(frozen=True, slots=True)
class WorldState:
    """A snapshot of the world.

    Attributes:
        t: Simulated time since reset [s].
        robot: Rear-axle pose ``(x [m], y [m], yaw [rad])``, shape ``(3,)``, yaw in [-pi, pi).
        speed: Measured longitudinal speed of the rear axle [m/s].
        steer: Current steering angle [rad] (after the rate limit).
        boxes: ``(N, 3)`` box centre poses in ``Scenario.boxes`` order; yaw in [-pi, pi).
    """

    t: float
    robot: np.ndarray
    speed: float
    steer: float
    boxes: np.ndarray

    def __post_init__(self) -> None:
        for name in ("robot", "boxes"):
            arr = np.array(getattr(self, name), dtype=np.float64)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @classmethod
    def trusted(cls, t: float, robot: np.ndarray, speed: float, steer: float,
                boxes: np.ndarray) -> WorldState:
        """Build from fresh float64 arrays that nobody else holds, without copying them.

        The simulator's fast path: the arrays are made read-only in place.
        """
        out = object.__new__(cls)
        robot.setflags(write=False)
        boxes.setflags(write=False)
        for name, value in (("t", t), ("robot", robot), ("speed", speed), ("steer", steer),
                            ("boxes", boxes)):
            object.__setattr__(out, name, value)
        return out

    @property
    def n_boxes(self) -> int:
        """Number of boxes."""
        return int(self.boxes.shape[0])

    def is_finite(self) -> bool:
        """Whether every number in the snapshot is finite."""
        return bool(
            math.isfinite(self.t) and math.isfinite(self.speed) and math.isfinite(self.steer)
            and np.isfinite(self.robot).all() and np.isfinite(self.boxes).all()
        )

    def as_vector(self) -> np.ndarray:
        """All numbers as one float64 vector ``(t, robot, speed, steer, boxes...)`` (hashing)."""
        head = np.array([self.t, *self.robot, self.speed, self.steer])
        return np.concatenate([head, self.boxes.ravel()])
