"""The watchdog's fault logic, pure and clock-agnostic (times are monotonic seconds).

Inputs are events: a pose arrived (:meth:`Watchdog.on_pose`), a command was sent
(:meth:`Watchdog.on_command`), the master answered or not (:meth:`Watchdog.on_master`).
:meth:`Watchdog.check` turns their ages into a :class:`~agents.car.interface.Fault`.
The first fault latches until :meth:`Watchdog.rearm`; the car then publishes zeros on the
mux's ``input/safety`` (priority 10) instead of commands. Thresholds follow
``physics_and_reliability.md`` section 3: pose older than 0.1 s, identical for 10 frames
while moving, or jumping more than ``max_speed * dt + 2 cm``; no command for 0.2 s (the
mux's own timeout); a failed master probe; the car's footprint leaving the workspace.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from agents.car.interface import Fault
from relopush_gym.geometry import outside_depth
from relopush_gym.specs import CarSpec, Workspace
from relopush_gym.tasks.scenario import robot_corners
from relopush_gym.validation import require_finite


@dataclass(frozen=True, slots=True)
class WatchdogConfig:
    """Watchdog thresholds (SI units).

    Attributes:
        pose_timeout: Largest age of the car's pose [s].
        box_timeout: Largest age of a box's pose [s] (the car may occlude a marker briefly).
        command_timeout: Largest time without a command once commanding started [s].
        frozen_frames: Identical consecutive car poses that count as frozen while the
            commanded speed is nonzero.
        jump_speed: Speed bound used by the jump test [m/s]; a pose step longer than
            ``jump_speed * dt + jump_slack`` is a jump.
        jump_slack: Allowance for mocap noise in the jump test [m].
        geofence_margin: The car's footprint may stick out of the workspace by this [m].
        rate_hz: Rate of the watchdog loop and of its zero stream [Hz].
        master_period: Time between master probes [s].
        master_timeout: Socket timeout of one master probe [s].
    """

    pose_timeout: float = 0.1
    box_timeout: float = 0.5
    command_timeout: float = 0.2
    frozen_frames: int = 10
    jump_speed: float = 1.0
    jump_slack: float = 0.02
    geofence_margin: float = 0.05
    rate_hz: float = 50.0
    master_period: float = 0.25
    master_timeout: float = 0.3

    def __post_init__(self) -> None:
        require_finite(self, ("pose_timeout", "box_timeout", "command_timeout", "jump_speed",
                              "rate_hz", "master_period", "master_timeout"))
        require_finite(self, ("jump_slack", "geofence_margin"), strict=False)
        if isinstance(self.frozen_frames, bool) or self.frozen_frames < 1:
            raise ValueError(f"WatchdogConfig.frozen_frames must be >= 1, got "
                             f"{self.frozen_frames!r}")


class Watchdog:
    """Latched fault detection for one car; it starts latched (:attr:`Fault.DISARMED`).

    Args:
        car: The car (footprint for the geofence).
        workspace: The geofence.
        n_boxes: Box poses expected.
        config: Thresholds.
    """

    def __init__(self, car: CarSpec, workspace: Workspace, n_boxes: int,
                 config: WatchdogConfig | None = None) -> None:
        self.config = config or WatchdogConfig()
        self._car, self._workspace = car, workspace
        self._pose_t: float | None = None
        self._pose: np.ndarray | None = None
        self._stamp: float | None = None
        self._same = 0
        self._box_t = np.full(n_boxes, -math.inf)
        self._cmd_t: float | None = None
        self._moving = False
        self._fault: tuple[Fault, str] | None = (Fault.DISARMED, "call rearm() once poses arrive")

    @property
    def fault(self) -> tuple[Fault, str] | None:
        """The latched fault and its detail, or None."""
        return self._fault

    def trip(self, fault: Fault, detail: str = "") -> tuple[Fault, str]:
        """Latch ``fault`` unless one is latched already; returns the latched one."""
        if self._fault is None:
            self._fault = (fault, detail)
        return self._fault

    def rearm(self, now: float) -> None:
        """Clear the latch and restart the command clock.

        The last pose must be inside the geofence; the next :meth:`check` tests every age.
        """
        self._fault = None
        self._cmd_t = None
        self._same = 0
        self._moving = False
        if self._pose is not None:
            self._geofence(self._pose)

    def on_command(self, now: float, speed: float, steer: float) -> None:
        """A command was sent at ``now``; a non-finite one trips at once."""
        if not (math.isfinite(speed) and math.isfinite(steer)):
            self.trip(Fault.NAN_COMMAND, f"speed={speed}, steer={steer}")
            return
        self._cmd_t, self._moving = now, speed != 0.0

    def on_pose(self, now: float, pose: np.ndarray, stamp: float | None = None) -> None:
        """The car's workspace pose ``(3,)`` arrived at ``now``.

        ``stamp`` is the message's own time [s] (mocap stamps its frames): the jump test
        allows the longer of the stamp and arrival intervals, since frames delayed in
        transit arrive bunched.
        """
        if not np.isfinite(pose).all():
            self.trip(Fault.BAD_POSE, f"pose {pose.tolist()}")
            return
        self._geofence(pose)
        prev, prev_t = self._pose, self._pose_t
        if prev is not None and prev_t is not None:
            step = float(math.hypot(pose[0] - prev[0], pose[1] - prev[1]))
            dt = max(now - prev_t, 0.0)
            if stamp is not None and self._stamp is not None:
                dt = max(dt, stamp - self._stamp)
            if step > self.config.jump_speed * dt + self.config.jump_slack:
                self.trip(Fault.POSE_JUMP, f"{step:.3f} m in {dt:.3f} s")
            same = self._moving and np.array_equal(pose, prev)
            self._same = self._same + 1 if same else 0  # counted only while commanded to move
        self._pose, self._pose_t, self._stamp = pose.copy(), now, stamp

    def on_box(self, now: float, index: int, pose: np.ndarray) -> None:
        """Box ``index``'s pose arrived at ``now``."""
        if not np.isfinite(pose).all():
            self.trip(Fault.BAD_POSE, f"box {index} pose {pose.tolist()}")
            return
        self._box_t[index] = now

    def on_master(self, ok: bool, detail: str = "") -> None:
        """Result of one master probe."""
        if not ok:
            self.trip(Fault.MASTER_LOST, detail)

    def _geofence(self, pose: np.ndarray) -> None:
        ws = self._workspace
        depth = float(outside_depth(robot_corners(pose[None], self._car), ws.width,
                                    ws.height)[0])
        if depth > self.config.geofence_margin:
            self.trip(Fault.GEOFENCE, f"footprint {depth:.3f} m outside the workspace")

    def check(self, now: float) -> tuple[Fault, str] | None:
        """The latched fault after checking every age at ``now`` (None: all is well)."""
        if self._fault is not None:
            return self._fault
        cfg = self.config
        if self._pose_t is None:
            return self.trip(Fault.STALE_POSE, "no car pose received")
        age = now - self._pose_t
        if age > cfg.pose_timeout:
            return self.trip(Fault.STALE_POSE, f"car pose {age:.3f} s old")
        box_age = now - float(self._box_t.min(initial=now))
        if box_age > cfg.box_timeout:
            return self.trip(Fault.STALE_POSE, f"box {int(self._box_t.argmin())} pose "
                             f"{box_age:.3f} s old")
        if self._moving and self._same >= cfg.frozen_frames:
            return self.trip(Fault.FROZEN_POSE, f"{self._same + 1} identical poses while moving")
        if self._cmd_t is not None and now - self._cmd_t > cfg.command_timeout:
            return self.trip(Fault.COMMAND_TIMEOUT, f"no command for {now - self._cmd_t:.3f} s")
        return None
