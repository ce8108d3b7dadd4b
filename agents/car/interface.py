"""What a policy runner needs from a car: the :class:`CarInterface` protocol and its faults.

A car is anything that reports a :class:`~relopush_gym.sim.state.WorldState`, accepts
:class:`~relopush_gym.sim.state.DriveCommand` targets and can be stopped. Implementations:
:class:`~agents.car.sim.SimCar` (the env) and
:class:`~agents.car.mushr.MushrRos1Car` (ROS 1). Safety faults latch: once a car has a
fault it sends only zeros until :meth:`CarInterface.rearm` succeeds.
"""

from __future__ import annotations

import enum
from typing import Protocol, runtime_checkable

from numpy.typing import ArrayLike

from relopush_gym.sim.state import DriveCommand, InvalidActionError, WorldState
from relopush_gym.specs import CarSpec


class Fault(enum.Enum):
    """Why a car stopped itself (the watchdog's reasons)."""

    STALE_POSE = "stale pose"
    FROZEN_POSE = "frozen pose"
    POSE_JUMP = "pose jump"
    BAD_POSE = "non-finite pose"
    NAN_COMMAND = "non-finite or malformed command"
    COMMAND_TIMEOUT = "command stream lost"
    MASTER_LOST = "ROS master unreachable"
    GEOFENCE = "car outside the geofence"
    DISARMED = "not armed yet"
    SHUTDOWN = "shutdown"
    EXCEPTION = "exception in the controller"


class CarFaultError(RuntimeError):
    """The car has a latched fault and refuses commands; it is sending zeros.

    Attributes:
        fault: The reason.
        detail: What was measured (e.g. the pose age).
    """

    def __init__(self, fault: Fault, detail: str = "") -> None:
        self.fault, self.detail = fault, detail
        super().__init__(f"car stopped: {fault.value}{': ' + detail if detail else ''}")


@runtime_checkable
class CarInterface(Protocol):
    """A car that a policy drives through :class:`DriveCommand` targets (SI units)."""

    @property
    def car(self) -> CarSpec:
        """The car's geometry and the action scale (``max_speed``, ``max_steer``)."""
        ...

    @property
    def realtime(self) -> bool:
        """Whether time passes by itself (a real car) or only when commanded (the simulator)."""
        ...

    @property
    def fault(self) -> tuple[Fault, str] | None:
        """The latched fault and its detail, or None while the car is armed."""
        ...

    def read_state(self) -> WorldState:
        """The latest world state (car and boxes) in the workspace frame."""
        ...

    def send(self, command: DriveCommand) -> DriveCommand:
        """Command a target; returns what was sent after the safety limits.

        Raises:
            CarFaultError: The car has a latched fault (it keeps sending zeros).
        """
        ...

    def trip(self, fault: Fault, detail: str = "") -> None:
        """Latch a fault now: zeros from here on."""
        ...

    def rearm(self) -> None:
        """Clear a latched fault (raises :class:`CarFaultError` if its cause persists)."""
        ...

    def stop(self) -> None:
        """Command zero speed and steering now (the car stays armed)."""
        ...

    def close(self) -> None:
        """Stop and release the car (safe to call twice)."""
        ...


def send_action(car: CarInterface, action: ArrayLike) -> DriveCommand:
    """Send a policy's normalised action through the one conversion to the car.

    A non-finite action trips :attr:`Fault.NAN_COMMAND` before anything is sent.

    Returns:
        The command sent (after the car's safety limits).

    Raises:
        CarFaultError: The action is not finite, or the car has a latched fault.
    """
    try:
        command = DriveCommand.from_action(action, car.car)
    except InvalidActionError as e:
        car.trip(Fault.NAN_COMMAND, str(e))
        raise CarFaultError(Fault.NAN_COMMAND, str(e)) from None
    return car.send(command)
