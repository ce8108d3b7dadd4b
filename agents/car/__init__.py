"""The car side of the project: the same drive commands for the simulator and a real MuSHR car.

This subpackage owns everything between a policy's :class:`~relopush_gym.sim.state.DriveCommand`
(built by the one conversion :meth:`DriveCommand.from_action`) and a car:

* :mod:`.interface`: the :class:`CarInterface` protocol (read state, send a command, stop),
  the latched :class:`Fault` values, and :func:`send_action` (normalised action -> car).
* :mod:`.safety`: :class:`CommandLimits` and :class:`CommandFilter` (clamp speed, steering,
  acceleration and steering rate to the car's limits; the VESC speed deadband).
* :mod:`.watchdog`: :class:`Watchdog`, the pure fault logic (stale, frozen, jumping or
  non-finite pose, command loss, lost master, geofence), latched until re-armed.
* :mod:`.frames`: the mocap -> workspace transform and ``PoseStamped`` <-> SE(2) poses.
* :mod:`.sim`: :class:`SimCar`, the env as the car (in-process, no ROS).
* :mod:`.source`: :class:`CarStateSource`, the :class:`~relopush_gym.envs.state_source.StateSource`
  of a car that is not the env (the scenario plus the car's current world state).
* :mod:`.mushr_config`: :class:`MushrConfig` (topics, frame, limits; no ROS needed).
* :mod:`.ros_msgs`, :mod:`.mushr`, :mod:`.sim_node`: ROS 1 (imported lazily, optional extra
  ``ros``; rospy comes from Debian's apt packages, see ``docs/hardware.md``): the
  ``AckermannDriveStamped`` class generated at run time, :class:`MushrRos1Car`, and a
  simulated car node that runs the env's physics behind the real topics.
* :mod:`.loopback`, :mod:`.watchdog_trials`: a private rosmaster on 127.0.0.1 and the
  fault-injection trials behind ``relopush hardware-bench`` and the ROS tests.

Importing this package never imports ROS.
"""

from __future__ import annotations

from agents.car.frames import MocapFrame
from agents.car.interface import CarFaultError, CarInterface, Fault, send_action
from agents.car.safety import CommandFilter, CommandLimits
from agents.car.sim import SimCar
from agents.car.source import CarStateSource
from agents.car.watchdog import Watchdog, WatchdogConfig

__all__ = ["CarFaultError", "CarInterface", "CarStateSource", "CommandFilter", "CommandLimits",
           "Fault", "MocapFrame", "SimCar", "Watchdog", "WatchdogConfig", "send_action"]
