"""A simulated MuSHR behind the real topics: the env's physics as the car, over ROS 1.

:class:`SimCarNode` subscribes to the mux inputs the adapter publishes (``navigation`` and
``safety``, with the ``ackermann_cmd_mux`` rules: safety pre-empts navigation, an input
silent for 0.2 s is dropped, nothing active means zero), steps the env's pymunk world in
real time at its physics step, and publishes the car's and each box's pose as motion capture
would: ``PoseStamped`` in the mocap frame at 120 Hz, stamped at publish time, with optional
Gaussian noise and latency. It is the hardware path minus the physical car; run it with
``relopush sim-car``.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from agents.car.frames import quaternion_from_yaw
from agents.car.mushr_config import MushrConfig
from agents.car.ros_msgs import ackermann_classes, pose_stamped_class
from relopush_gym.sim.state import DriveCommand
from relopush_gym.tasks.scenario import Scenario

logger = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class SimNodeConfig:
    """Settings of the simulated car node.

    Attributes:
        rate_hz: Pose publishing rate [Hz] (the mocap's).
        position_noise: Standard deviation of the published positions [m].
        yaw_noise: Standard deviation of the published yaws [rad].
        latency: Delay from physics to publication [s].
        mux_timeout: A mux input silent this long is dropped [s] (MuSHR's mux.yaml).
        max_lag_steps: Physics steps one tick may catch up; more are dropped (and logged).
        seed: Seed of the noise generator.
        mushr: Topics and the mocap frame (the adapter's own config).
        randomization: The env's randomization preset (``"real_robot"``: per-episode
            materials, the VESC deadband and a one-step command latency in the physics), or
            None. Pose noise and latency are this node's own (``position_noise`` ...).
    """

    rate_hz: float = 120.0
    position_noise: float = 0.0
    yaw_noise: float = 0.0
    latency: float = 0.0
    mux_timeout: float = 0.2
    max_lag_steps: int = 40
    seed: int = 0
    mushr: MushrConfig = field(default_factory=MushrConfig)
    randomization: str | None = None


class SimCarNode:
    """Runs one scenario in the env's physics and serves it over ROS; see the module doc.

    Args:
        env_id: Registered env id (its physics settings are used; ``control_dt`` is set to
            the physics step so every command takes effect at the next physics step).
        scenario: The world to simulate.
        config: Node settings.
    """

    def __init__(self, env_id: str, scenario: Scenario, config: SimNodeConfig | None = None
                 ) -> None:
        import rospy

        self.config = cfg = config or SimNodeConfig()
        self._rospy = rospy
        kwargs: dict[str, Any] = {}
        if cfg.randomization is not None:
            kwargs["randomization"] = cfg.randomization
        probe: Any = gym.make(env_id, **kwargs).unwrapped
        dt = float(probe.config.physics_dt)
        if cfg.randomization is not None:  # the preset's latency is in control steps
            steps = round(float(probe.config.control_dt) / dt)
            kwargs["action_latency"] = probe.config.randomization_settings.action_latency * steps
        probe.close()
        self.env: Any = gym.make(env_id, control_dt=dt, **kwargs).unwrapped
        self.env.reset(seed=cfg.seed if cfg.randomization is not None else None,
                       options={"scenario": scenario})
        self._dt, self._rng = dt, np.random.default_rng(cfg.seed)
        self._lock = threading.Lock()
        self._inputs: dict[str, tuple[float, DriveCommand]] = {}
        self._queue: deque[tuple[float, np.ndarray]] = deque()
        if not rospy.core.is_initialized():
            rospy.init_node("relopush_sim_car", anonymous=True, disable_signals=True)
        stamped, _ = ackermann_classes()
        self._pose_cls = pose_stamped_class()
        m = cfg.mushr
        topics = [m.car_pose_topic, *m.box_topics(scenario)]
        self._pubs = [rospy.Publisher(t, self._pose_cls, queue_size=1) for t in topics]
        self._subs = [rospy.Subscriber(m.command_topic, stamped, self._on_cmd, "navigation"),
                      rospy.Subscriber(m.safety_topic, stamped, self._on_cmd, "safety")]
        self.n_dropped = 0

    def _on_cmd(self, msg: Any, source: str) -> None:
        speed, steer = float(msg.drive.speed), float(msg.drive.steering_angle)
        if not (math.isfinite(speed) and math.isfinite(steer)):
            logger.warning("ignoring a non-finite command on %s", source)
            return
        with self._lock:
            self._inputs[source] = (time.monotonic(), DriveCommand(speed, steer))

    def active_command(self, now: float) -> DriveCommand:
        """What the mux would forward at ``now``: safety, else navigation, else zero."""
        with self._lock:
            for source in ("safety", "navigation"):
                got = self._inputs.get(source)
                if got is not None and now - got[0] <= self.config.mux_timeout:
                    return got[1]
        return DriveCommand(0.0, 0.0)

    def _poses(self) -> np.ndarray:
        state = self.env.world_state
        poses = np.vstack([state.robot[None], state.boxes])
        cfg = self.config
        if cfg.position_noise > 0 or cfg.yaw_noise > 0:
            scale = np.array([cfg.position_noise, cfg.position_noise, cfg.yaw_noise])
            poses = poses + self._rng.normal(size=poses.shape) * scale
        return cfg.mushr.frame.to_mocap(poses)

    def _publish(self, poses: np.ndarray) -> None:
        stamp = self._rospy.Time.now()
        for pub, (x, y, yaw) in zip(self._pubs, poses.tolist(), strict=True):
            msg = self._pose_cls()
            msg.header.stamp, msg.header.frame_id = stamp, "map_mocap"
            msg.pose.position.x, msg.pose.position.y = x, y
            q = quaternion_from_yaw(yaw)
            o = msg.pose.orientation
            o.x, o.y, o.z, o.w = q
            pub.publish(msg)

    def _advance(self, t0: float, done: int, now: float) -> int:
        due = int((now - t0) / self._dt)
        if due - done > self.config.max_lag_steps:
            self.n_dropped += due - done - self.config.max_lag_steps
            logger.warning("physics %d steps behind real time; dropping them", due - done)
            done = due - self.config.max_lag_steps
        for _ in range(due - done):
            self.env.step(self.active_command(now).to_action(self.env.car))
        return due

    def spin(self, duration: float | None = None, stop: threading.Event | None = None) -> None:
        """Simulate in real time until ``duration`` [s], ``stop`` is set or ROS shuts down."""
        period, t0 = 1.0 / self.config.rate_hz, time.monotonic()
        done, tick = 0, t0
        while not self._rospy.is_shutdown() and not (stop is not None and stop.is_set()):
            now = time.monotonic()
            if duration is not None and now - t0 >= duration:
                break
            done = self._advance(t0, done, now)
            self._queue.append((now + self.config.latency, self._poses()))
            while self._queue and self._queue[0][0] <= now:
                self._publish(self._queue.popleft()[1])
            tick += period
            time.sleep(max(0.0, tick - time.monotonic()))

    def close(self) -> None:
        """Unregister the topics."""
        for handle in (*self._pubs, *self._subs):
            handle.unregister()
        self.env.close()
