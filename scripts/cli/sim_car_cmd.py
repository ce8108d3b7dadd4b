"""``relopush sim-car``: a simulated MuSHR car served over ROS 1 (the env's physics).

Example (in one terminal; then ``relopush hardware`` with the same scenario in another)::

    relopush sim-car --env ReloPush-m3-v0 --instances m3 --index 1 --noise 0.002 0.005

It subscribes to the mux inputs ``navigation`` and ``safety`` and publishes the car's and
each box's ``PoseStamped`` in the mocap frame at 120 Hz, as motion capture would. Uses the
ROS master of ``ROS_MASTER_URI``; stops on SIGINT / SIGTERM or after ``--duration``.
"""

from __future__ import annotations

import argparse
import signal
import sys
from typing import Any

from scripts.cli.hardware_cmd import (
    add_car_arguments,
    add_scenario_arguments,
    mushr_config,
    scenario_of,
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``relopush sim-car``."""
    parser.add_argument("--env", default="ReloPush-m3-v0", help="registered env id")
    add_scenario_arguments(parser)
    parser.add_argument("--rate", type=float, default=120.0, help="pose rate [Hz]")
    parser.add_argument("--noise", type=float, nargs=2, default=[0.0, 0.0],
                        metavar=("POS", "YAW"), help="pose noise std [m] [rad]")
    parser.add_argument("--latency", type=float, default=0.0, help="pose latency [s]")
    parser.add_argument("--duration", type=float, default=None, help="stop after [s]")
    add_car_arguments(parser)


def _stop(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def main(args: argparse.Namespace) -> int:
    """Serve the simulated car until interrupted; 2 on a typed error."""
    from agents.car.ros_msgs import RosUnavailableError, require_ros
    from relopush_gym.tasks.scenario import ScenarioError

    signal.signal(signal.SIGTERM, _stop)
    try:
        require_ros()
        import rosgraph
        import rospy

        from agents.car.sim_node import SimCarNode, SimNodeConfig

        cfg = SimNodeConfig(rate_hz=args.rate, position_noise=args.noise[0],
                            yaw_noise=args.noise[1], latency=args.latency, seed=args.seed,
                            mushr=mushr_config(args), randomization=args.randomization)
        node = SimCarNode(args.env, scenario_of(args), cfg)
    except (RosUnavailableError, ScenarioError, ValueError, OSError) as e:
        print(f"relopush sim-car: error: {e}", file=sys.stderr)
        return 2
    print(f"relopush sim-car: serving {args.env} on {rosgraph.get_master_uri()}", flush=True)
    try:
        node.spin(args.duration)
    except KeyboardInterrupt:
        pass
    finally:
        node.close()
        rospy.signal_shutdown("sim-car done")
    return 0
