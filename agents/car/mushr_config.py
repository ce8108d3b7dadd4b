"""Topics, frames and limits of a MuSHR car: :class:`MushrConfig` (no ROS needed to build it)."""

from __future__ import annotations

from dataclasses import dataclass, field

from agents.car.frames import MocapFrame
from agents.car.safety import CommandLimits
from agents.car.watchdog import WatchdogConfig
from relopush_gym.tasks.scenario import Scenario

MUX = "/car/mux/ackermann_cmd_mux/input"


@dataclass(frozen=True, slots=True)
class MushrConfig:
    """Topics, frames and limits of a MuSHR car (defaults: the original's real setup).

    Attributes:
        command_topic: Mux input for the policy's commands (priority 1).
        safety_topic: Mux input for the watchdog's zeros (priority 10).
        car_pose_topic: The car's mocap pose (``PoseStamped``).
        box_topic: Template of each box's pose topic; ``{name}`` is the scenario's box name.
        frame: Pose of the mocap frame in the workspace frame.
        marker_offset: Distance from the rear axle forward to the car's mocap pivot [m].
        rate_hz: Publishing rate of commands and of the watchdog [Hz].
        limits: Command envelope.
        watchdog: Watchdog thresholds.
        node_name: ROS node name (made anonymous).
    """

    command_topic: str = f"{MUX}/navigation"
    safety_topic: str = f"{MUX}/safety"
    car_pose_topic: str = "/natnet_ros/mushr2/pose"
    box_topic: str = "/natnet_ros/{name}/pose"
    frame: MocapFrame = field(default_factory=MocapFrame)
    marker_offset: float = 0.0
    rate_hz: float = 50.0
    limits: CommandLimits = field(default_factory=CommandLimits)
    watchdog: WatchdogConfig = field(default_factory=WatchdogConfig)
    node_name: str = "relopush_hardware"

    def box_topics(self, scenario: Scenario) -> list[str]:
        """The pose topic of each box, in ``scenario.boxes`` order."""
        return [self.box_topic.format(name=b.name) for b in scenario.boxes]
