"""SimCar: the env as the car, behind the same :class:`CarInterface` as the real MuSHR.

Each :meth:`SimCar.send` runs one env step (``control_dt`` of simulated time) with the
command after the same :class:`~agents.car.safety.CommandFilter` and
:class:`~agents.car.watchdog.Watchdog` as the real car, so a dry run rehearses the
hardware path (clamps, deadband, geofence, latched faults) with no ROS and no waiting.
"""

from __future__ import annotations

from typing import Any, cast

import gymnasium as gym

from agents.car.interface import CarFaultError, Fault
from agents.car.safety import CommandFilter, CommandLimits
from agents.car.watchdog import Watchdog, WatchdogConfig
from relopush_gym.sim.state import DriveCommand, WorldState
from relopush_gym.specs import CarSpec


class SimCar:
    """The env as a car (simulated time; :attr:`realtime` is False).

    Args:
        env: A reset ReloPush env (possibly wrapped); it is stepped by :meth:`send`.
        limits: Command envelope (default: the MuSHR's, tightened to the env's car).
        watchdog: Watchdog thresholds (pose age is measured in simulated time).
    """

    def __init__(self, env: gym.Env, limits: CommandLimits | None = None,
                 watchdog: WatchdogConfig | None = None) -> None:
        self._env = env
        self._base = cast(Any, env.unwrapped)
        self._dt = float(self._base.config.control_dt)
        self._filter = CommandFilter((limits or CommandLimits()).for_car(self._base.car))
        self._dog = Watchdog(self._base.car, self._base.workspace, self._base.n_boxes, watchdog)
        self.last_info: dict[str, Any] = {}
        self.last_command = DriveCommand(0.0, 0.0)
        self._observe()
        self._dog.rearm(self._now())

    @property
    def car(self) -> CarSpec:
        """The env's car."""
        return self._base.car

    @property
    def realtime(self) -> bool:
        """False: simulated time advances only in :meth:`send`."""
        return False

    @property
    def fault(self) -> tuple[Fault, str] | None:
        """The latched fault, or None."""
        return self._dog.fault

    def _now(self) -> float:
        return float(self._base.world_state.t)

    def _observe(self) -> None:
        world, now = self._base.world_state, self._now()
        self._dog.on_pose(now, world.robot)
        for i, pose in enumerate(world.boxes):
            self._dog.on_box(now, i, pose)

    def read_state(self) -> WorldState:
        """The env's world after the last step."""
        return self._base.world_state

    def send(self, command: DriveCommand) -> DriveCommand:
        """Filter ``command``, step the env for ``control_dt``; returns what was applied.

        Raises:
            CarFaultError: A fault is latched (nothing is stepped).
        """
        fault = self._dog.check(self._now())
        if fault is not None:
            raise CarFaultError(*fault)
        sent = self._filter(command, self._dt)
        self._dog.on_command(self._now(), sent.speed, sent.steer)
        _, _, _, _, self.last_info = self._env.step(sent.to_action(self.car))
        self.last_command = sent
        self._observe()
        return sent

    def trip(self, fault: Fault, detail: str = "") -> None:
        """Latch a fault."""
        self._dog.trip(fault, detail)
        self.stop()

    def rearm(self) -> None:
        """Clear the latch; raises :class:`CarFaultError` if its cause persists."""
        self._dog.rearm(self._now())
        self._observe()
        fault = self._dog.check(self._now())
        if fault is not None:
            raise CarFaultError(*fault)

    def stop(self) -> None:
        """Zero the command (the next step starts braking from the current speed)."""
        self.last_command = DriveCommand(0.0, 0.0)

    def close(self) -> None:
        """Stop (the env belongs to the caller)."""
        self.stop()
