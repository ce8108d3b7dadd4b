"""MushrRos1Car: a real MuSHR car over ROS 1 (rospy imported lazily, on construction).

Commands go to ``/car/mux/ackermann_cmd_mux/input/navigation`` (mux priority 1) at 50 Hz
from a dedicated thread that re-publishes the latest target through the
:class:`~agents.car.safety.CommandFilter`. Poses come from motion capture as
``geometry_msgs/PoseStamped`` (the original's ``/natnet_ros/mushr2/pose``; boxes on
``/natnet_ros/<box name>/pose``), mapped to the workspace by a :class:`MocapFrame`.
A :class:`~agents.car.watchdog.Watchdog` runs in the same 50 Hz loop; on a fault it
latches, publishes zeros on ``input/safety`` (priority 10, pre-empting teleop and
navigation) and on ``input/navigation``, and :meth:`MushrRos1Car.send` raises until
:meth:`MushrRos1Car.rearm`. A second thread probes the master with a socket timeout.
"""

from __future__ import annotations

import atexit
import logging
import threading
import time
import xmlrpc.client
from collections import deque
from typing import Any

import numpy as np

from agents.car.frames import offset_pose, yaw_from_quaternion
from agents.car.interface import CarFaultError, Fault
from agents.car.mushr_config import MushrConfig
from agents.car.ros_msgs import ackermann_classes, pose_stamped_class
from agents.car.safety import CommandFilter
from agents.car.watchdog import Watchdog
from relopush_gym.sim.state import DriveCommand, WorldState
from relopush_gym.specs import CarSpec
from relopush_gym.tasks.scenario import Scenario

logger = logging.getLogger(__name__)

class _TimeoutTransport(xmlrpc.client.Transport):
    def __init__(self, timeout: float) -> None:
        super().__init__()
        self._timeout = timeout

    def make_connection(self, host: Any) -> Any:
        conn = super().make_connection(host)
        conn.timeout = self._timeout
        return conn


def probe_master(uri: str, timeout: float) -> tuple[bool, str]:
    """Ask the master for its pid within ``timeout`` seconds; ``(ok, detail)``."""
    try:
        proxy = xmlrpc.client.ServerProxy(uri, transport=_TimeoutTransport(timeout))
        reply: Any = proxy.getPid("/relopush_probe")
        return reply[0] == 1, "" if reply[0] == 1 else str(reply[1])
    except (OSError, xmlrpc.client.Error) as e:
        return False, f"{uri}: {type(e).__name__}: {e}"


def pose_of(msg: Any) -> np.ndarray:
    """``(x, y, yaw)`` of a ``PoseStamped`` in its own frame."""
    p, q = msg.pose.position, msg.pose.orientation
    return np.array([p.x, p.y, yaw_from_quaternion(q.x, q.y, q.z, q.w)])


class MushrRos1Car:
    """The MuSHR car over ROS 1; see the module docstring. Starts disarmed.

    Args:
        scenario: The episode's problem (box names select the box topics; specs, workspace).
        config: Topics, frames, limits.
        ready_timeout: How long :meth:`wait_ready` waits for every pose by default [s].

    Raises:
        CarFaultError: The master (``ROS_MASTER_URI``) does not answer.
    """

    def __init__(self, scenario: Scenario, config: MushrConfig | None = None,
                 ready_timeout: float = 5.0) -> None:
        import rospy

        self.config = cfg = config or MushrConfig()
        self._rospy = rospy
        self._spec, self._n = scenario.car, scenario.n_boxes
        self._filter = CommandFilter(cfg.limits.for_car(scenario.car))
        self._dog = Watchdog(scenario.car, scenario.workspace, self._n, cfg.watchdog)
        self._lock = threading.Lock()
        self._target = DriveCommand(0.0, 0.0)
        self._robot: deque[tuple[float, np.ndarray]] = deque(maxlen=32)
        self._boxes = np.full((self._n, 3), np.nan)
        self._t0 = time.monotonic()
        self._ready_timeout = ready_timeout
        self._running = threading.Event()
        ok, detail = probe_master(self._master_uri(), cfg.watchdog.master_timeout)
        if not ok:  # rospy.init_node would wait for it forever
            raise CarFaultError(Fault.MASTER_LOST, detail)
        if not rospy.core.is_initialized():
            rospy.init_node(cfg.node_name, anonymous=True, disable_signals=True)
        stamped, _ = ackermann_classes()
        self._msg = stamped
        self._nav = rospy.Publisher(cfg.command_topic, stamped, queue_size=1)
        self._safety = rospy.Publisher(cfg.safety_topic, stamped, queue_size=1)
        pose_cls = pose_stamped_class()
        self._subs = [rospy.Subscriber(cfg.car_pose_topic, pose_cls, self._on_car, queue_size=1)]
        self._subs += [rospy.Subscriber(t, pose_cls, self._on_box, callback_args=i, queue_size=1)
                       for i, t in enumerate(cfg.box_topics(scenario))]
        self._running.set()
        self._threads = [threading.Thread(target=f, name=f"mushr-{f.__name__}", daemon=True)
                         for f in (self._publish_loop, self._probe_loop)]
        for t in self._threads:
            t.start()
        atexit.register(self.close)

    # ---- CarInterface --------------------------------------------------------------------
    @property
    def car(self) -> CarSpec:
        """The car's spec."""
        return self._spec

    @property
    def realtime(self) -> bool:
        """True: the car moves by itself."""
        return True

    @property
    def fault(self) -> tuple[Fault, str] | None:
        """The latched fault, or None."""
        with self._lock:
            return self._dog.fault

    def read_state(self) -> WorldState:
        """The latest mocap poses in the workspace frame; speed from the last 50 ms.

        Raises:
            CarFaultError: A pose has never arrived.
        """
        with self._lock:
            if not self._robot or not np.isfinite(self._boxes).all():
                raise CarFaultError(Fault.STALE_POSE, "poses have not all arrived yet")
            (t1, p1), speed = self._robot[-1], 0.0
            for t0, p0 in reversed(self._robot):
                if t1 - t0 >= 0.05:
                    d = p1[:2] - p0[:2]
                    speed = float(d @ np.array([np.cos(p1[2]), np.sin(p1[2])])) / (t1 - t0)
                    break
            return WorldState(t1 - self._t0, p1, speed, self._filter.last.steer,
                              self._boxes.copy())

    def send(self, command: DriveCommand) -> DriveCommand:
        """Set the target that the 50 Hz loop publishes; returns it after the envelope.

        Raises:
            CarFaultError: A fault is latched.
        """
        with self._lock:
            fault = self._dog.check(time.monotonic())
            if fault is not None:
                raise CarFaultError(*fault)
            self._target = command
            self._dog.on_command(time.monotonic(), command.speed, command.steer)
            return self._filter.limits.clamp(command)

    def trip(self, fault: Fault, detail: str = "") -> None:
        """Latch a fault and publish zeros at once."""
        with self._lock:
            self._dog.trip(fault, detail)
        self._publish_zero()

    def rearm(self) -> None:
        """Clear the latch; raises :class:`CarFaultError` if the cause persists."""
        with self._lock:
            self._dog.rearm(time.monotonic())
            self._target = DriveCommand(0.0, 0.0)
            self._filter.reset()
            fault = self._dog.check(time.monotonic())
        if fault is not None:
            raise CarFaultError(*fault)
        logger.info("armed")

    def stop(self) -> None:
        """Target zero now (rate-limited by the filter, published by the loop)."""
        with self._lock:
            self._target = DriveCommand(0.0, 0.0)

    def close(self) -> None:
        """Latch SHUTDOWN, stream zeros for 0.1 s, then stop the threads (idempotent)."""
        if not self._running.is_set():
            return
        self.trip(Fault.SHUTDOWN, "closed")
        time.sleep(0.1)
        self._running.clear()
        for t in self._threads:
            t.join(timeout=1.0)
        self._publish_zero()
        for s in self._subs:
            s.unregister()
        atexit.unregister(self.close)

    def wait_ready(self, timeout: float | None = None) -> None:
        """Wait until the car and every box have fresh poses, then arm.

        Raises:
            CarFaultError: Still faulted at the timeout (a silent topic is named).
        """
        deadline = time.monotonic() + (self._ready_timeout if timeout is None else timeout)
        while True:
            with self._lock:
                ok = bool(self._robot) and bool(np.isfinite(self._boxes).all())
            try:
                if ok:
                    self.rearm()
                    return
            except CarFaultError:
                if time.monotonic() >= deadline:
                    raise
            if time.monotonic() >= deadline:
                raise CarFaultError(Fault.STALE_POSE, f"no pose on {self._silent()}")
            time.sleep(0.02)

    # ---- internals -----------------------------------------------------------------------
    def _silent(self) -> list[str]:
        topics = [self.config.car_pose_topic] if not self._robot else []
        names = [s.resolved_name for s in self._subs[1:]]
        return topics + [n for n, b in zip(names, self._boxes, strict=True)
                         if not np.isfinite(b).all()]

    def _on_car(self, msg: Any) -> None:
        now = time.monotonic()
        pose = self.config.frame.to_workspace(pose_of(msg))[0]
        pose = offset_pose(pose, -self.config.marker_offset)
        with self._lock:
            was = self._dog.fault
            self._dog.on_pose(now, pose, msg.header.stamp.to_sec())
            if np.isfinite(pose).all():
                self._robot.append((now, pose))
            tripped = was is None and self._dog.fault is not None
        if tripped:
            self._publish_zero()  # geofence, jump, bad pose: zero now, not at the next tick

    def _on_box(self, msg: Any, index: int) -> None:
        now = time.monotonic()
        pose = self.config.frame.to_workspace(pose_of(msg))[0]
        with self._lock:
            was = self._dog.fault
            self._dog.on_box(now, index, pose)
            if np.isfinite(pose).all():
                self._boxes[index] = pose
            tripped = was is None and self._dog.fault is not None
        if tripped:
            self._publish_zero()

    def _message(self, command: DriveCommand) -> Any:
        msg = self._msg()
        msg.header.stamp = self._rospy.Time.now()
        msg.drive.speed, msg.drive.steering_angle = command.speed, command.steer
        msg.drive.acceleration = self._filter.limits.max_accel
        msg.drive.steering_angle_velocity = self._filter.limits.max_steer_rate
        return msg

    def _publish_zero(self) -> None:
        zero = self._message(DriveCommand(0.0, 0.0))
        self._safety.publish(zero)
        self._nav.publish(zero)

    def _publish_loop(self) -> None:
        period = 1.0 / self.config.rate_hz
        tick, logged = time.monotonic(), None
        while self._running.is_set():
            with self._lock:
                fault = self._dog.check(time.monotonic())
                cmd = None if fault is not None else self._filter(self._target, period)
                if fault is not None:
                    self._filter.reset()
            if cmd is None:
                self._publish_zero()
                if fault != logged and fault is not None and fault[0] is not Fault.DISARMED:
                    logger.warning("watchdog: %s (%s); publishing zeros", fault[0].value,
                                   fault[1])
            else:
                self._nav.publish(self._message(cmd))
            logged = fault
            tick += period
            time.sleep(max(0.0, tick - time.monotonic()))

    def _probe_loop(self) -> None:
        uri = self._master_uri()
        cfg = self.config.watchdog
        while self._running.is_set():
            ok, detail = probe_master(uri, cfg.master_timeout)
            if not ok:
                with self._lock:
                    self._dog.on_master(False, detail)
            time.sleep(cfg.master_period)

    @staticmethod
    def _master_uri() -> str:
        import rosgraph

        return str(rosgraph.get_master_uri())
