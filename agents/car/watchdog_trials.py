"""Fault-injection trials of :class:`~agents.car.mushr.MushrRos1Car` over a real master.

One :class:`TrialRig` lives in one ROS node (``rospy.init_node`` is once per process): a
fake motion-capture publisher (120 Hz, 0.1 mm noise so the pose is never frozen), a
command feeder standing in for the runner (10 Hz), the car under test, and an observer on
the mux's ``input/safety`` topic. Each trial arms the car, drives it, injects one fault and
returns the seconds from the fault to the first zero command observed on ``input/safety``
(over TCPROS, as the mux would receive it). ``relopush hardware-bench`` runs them.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from agents.car.interface import CarFaultError, send_action
from agents.car.loopback import LocalMaster
from agents.car.mushr import MushrRos1Car
from agents.car.mushr_config import MushrConfig
from agents.car.ros_msgs import ackermann_classes, pose_stamped_class
from relopush_gym.sim.state import DriveCommand
from relopush_gym.tasks.scenario import Scenario

#: Trial name -> the RigTrial method that runs it.
TRIALS = ("command_loss", "pose_loss", "frozen_pose", "pose_jump", "master_kill", "nan_command",
          "geofence")


class _Loop(threading.Thread):
    """Calls ``body`` every ``period`` seconds while enabled."""

    def __init__(self, period: float, body: Callable[[], None]) -> None:
        super().__init__(daemon=True)
        self.period, self.body = period, body
        self.enabled, self.alive = threading.Event(), True
        self.last = 0.0

    def run(self) -> None:
        tick = time.monotonic()
        while self.alive:
            if self.enabled.is_set():
                self.body()
                self.last = time.monotonic()
            tick += self.period
            time.sleep(max(0.0, tick - time.monotonic()))

    def pause(self) -> float:
        """Disable and return the time of the last call (the fault's start)."""
        self.enabled.clear()
        time.sleep(self.period)  # let a call in progress finish
        return self.last


class TrialRig:
    """Mocap, runner stand-in, car and observer in this process's ROS node.

    Args:
        scenario: The world (the car pose published is its start pose).
        master: The master (needed for ``master_kill``).
        config: The car's topics and thresholds.
    """

    def __init__(self, scenario: Scenario, master: LocalMaster | None = None,
                 config: MushrConfig | None = None) -> None:
        import rospy

        self.config = cfg = config or MushrConfig()
        self.master, self._rospy = master, rospy
        self.car = MushrRos1Car(scenario, cfg)
        pose_cls, (stamped, _) = pose_stamped_class(), ackermann_classes()
        self._pose_cls = pose_cls
        topics = [cfg.car_pose_topic, *cfg.box_topics(scenario)]
        self._pubs = [rospy.Publisher(t, pose_cls, queue_size=1) for t in topics]
        self._mocap = cfg.frame.to_mocap(np.vstack([scenario.robot, scenario.box_poses()]))
        self.mode, self.mode_t = "", 0.0  # "", "outside", "frozen" or "jump"
        self._zeros: list[float] = []
        self._zero_lock = threading.Lock()
        self._sub = rospy.Subscriber(cfg.safety_topic, stamped, self._on_safety)
        self._rng = np.random.default_rng(0)
        self.mocap = _Loop(1.0 / 120.0, self._publish_poses)
        self.feeder = _Loop(0.1, lambda: self._send(DriveCommand(0.3, 0.1)))
        for loop in (self.mocap, self.feeder):
            loop.start()
        self.mocap.enabled.set()

    def _send(self, cmd: DriveCommand) -> None:
        try:
            self.car.send(cmd)
        except CarFaultError:
            pass

    def _on_safety(self, msg: Any) -> None:
        with self._zero_lock:
            self._zeros.append(time.monotonic())

    def _publish_poses(self) -> None:
        poses = self._mocap + self._rng.normal(scale=1e-4, size=self._mocap.shape)
        if self.mode == "outside":
            poses[0, :2] = self.config.frame.to_mocap([[-1.0, -1.0, 0.0]])[0, :2]
        elif self.mode == "frozen":
            poses = self._mocap.copy()  # bit-identical frames, as from a hung tracker
        elif self.mode == "jump":
            poses[0, 0] += 0.5
        if self.mode and not self.mode_t:
            self.mode_t = time.monotonic()
        for pub, (x, y, yaw) in zip(self._pubs, poses.tolist(), strict=True):
            msg = self._pose_cls()
            msg.header.stamp = self._rospy.Time.now()
            msg.pose.position.x, msg.pose.position.y = x, y
            msg.pose.orientation.z, msg.pose.orientation.w = np.sin(yaw / 2), np.cos(yaw / 2)
            pub.publish(msg)

    def first_zero_after(self, t: float, timeout: float = 3.0) -> float:
        """Seconds from ``t`` to the first zero on ``input/safety`` (inf after ``timeout``)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self._zero_lock:
                after = [z for z in self._zeros if z >= t]
            if after:
                return after[0] - t
            time.sleep(0.002)
        return float("inf")

    def arm(self) -> None:
        """Poses on, fault cleared, commands flowing for 0.3 s."""
        self.mode, self.mode_t = "", 0.0
        self.mocap.enabled.set()
        time.sleep(0.05)  # the pose is back where it belongs before re-arming
        self.car.wait_ready(timeout=10.0)
        self.feeder.enabled.set()
        time.sleep(0.3)

    def run(self, name: str) -> tuple[float, str]:
        """Run trial ``name``: seconds from the fault to the first zero, and the fault named."""
        latency = getattr(self, name)()
        fault = self.car.fault
        return latency, "none" if fault is None else fault[0].name

    # ---- trials: each returns fault -> first zero [s] -------------------------------------
    def command_loss(self) -> float:
        """The runner stops sending; timed from its last command."""
        self.arm()
        return self.first_zero_after(self.feeder.pause())

    def pose_loss(self) -> float:
        """Motion capture stops; timed from the last pose published."""
        self.arm()
        t = self.mocap.pause()
        latency = self.first_zero_after(t)
        self.feeder.pause()
        return latency

    def master_kill(self) -> float:
        """SIGKILL the master while driving; timed from the kill. Restarts it afterwards."""
        if self.master is None:
            raise RuntimeError("master_kill needs the LocalMaster")
        self.arm()
        t = time.monotonic()
        self.master.kill()
        latency = self.first_zero_after(t)
        self.feeder.pause()
        self.master.start()
        return latency

    def nan_command(self) -> float:
        """The policy returns NaN; timed from the call."""
        self.arm()
        self.feeder.pause()
        t = time.monotonic()
        try:
            send_action(self.car, np.array([np.nan, 0.0]))
        except CarFaultError:
            pass
        return self.first_zero_after(t)

    def _corrupt(self, mode: str) -> float:
        """Publish poses in ``mode``; timed from the first such frame."""
        self.arm()
        self.mode = mode
        while not self.mode_t:
            time.sleep(0.001)
        latency = self.first_zero_after(self.mode_t)
        self.feeder.pause()
        return latency

    def geofence(self) -> float:
        """The car's pose jumps outside the workspace; timed from that pose's publication."""
        return self._corrupt("outside")

    def frozen_pose(self) -> float:
        """Mocap repeats one pose bit for bit while the car is commanded to move."""
        return self._corrupt("frozen")

    def pose_jump(self) -> float:
        """The car's pose jumps 0.5 m inside the workspace."""
        return self._corrupt("jump")

    def close(self) -> None:
        """Stop the loops and the car."""
        for loop in (self.mocap, self.feeder):
            loop.alive = False
        self.car.close()
        self._sub.unregister()
        for pub in self._pubs:
            pub.unregister()
