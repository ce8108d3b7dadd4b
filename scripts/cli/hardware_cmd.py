"""``relopush hardware``: drive a policy on a MuSHR car over ROS 1, or on the simulator.

Examples::

    relopush hardware --env ReloPush-m3-v0 --instances m3 --index 1 --out out/hw.json
    relopush hardware --env ReloPush-m3-v0 --instances m3 --index 1 --dry-run

The policy gives the same normalised action through the same conversion as in the env; it
is sent at the env's control rate and re-published at 50 Hz to
``/car/mux/ackermann_cmd_mux/input/navigation``, with the watchdog's zeros on
``input/safety`` on any fault. ``--dry-run`` drives :class:`~agents.car.SimCar` (the
env as the car: same runner, limits and watchdog, no ROS). The per-episode record is the
JSON of ``relopush eval`` plus ``fault`` and ``hold_ticks``. Bring-up: docs/hardware.md.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
from tqdm import tqdm

from relopush_gym.files import write_json
from scripts.cli.eval_cmd import add_expert_arguments, resolve_instances


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``relopush hardware``."""
    parser.add_argument("--env", default="ReloPush-m3-v0", help="registered env id")
    add_scenario_arguments(parser)
    parser.add_argument("--policy", default="expert",
                        help="expert, or a policy spec: sac:PATH.zip, ppo:..., bc:..., random")
    add_expert_arguments(parser)
    parser.add_argument("--dry-run", action="store_true",
                        help="drive the simulator (SimCar) instead of the ROS car")
    parser.add_argument("--out", type=Path, default=None, help="write the JSON record here")
    parser.add_argument("--ready-timeout", type=float, default=10.0,
                        help="seconds to wait for every mocap pose")
    parser.add_argument("--max-time", type=float, default=None,
                        help="episode time limit [s] (default: the env's)")
    add_car_arguments(parser)


def add_scenario_arguments(parser: argparse.ArgumentParser) -> None:
    """--instances/--index/--seed: the same problem for ``hardware`` and ``sim-car``."""
    parser.add_argument("--instances", default=None,
                        help="instance file or m2..m8 for the bundled paper files")
    parser.add_argument("--index", type=int, default=0, help="instance line (0-based)")
    parser.add_argument("--seed", type=int, default=0,
                        help="reset seed of the env's own layout (without --instances)")


def add_car_arguments(parser: argparse.ArgumentParser) -> None:
    """Topics, frame and limits of the MuSHR (defaults: the original's setup)."""
    parser.add_argument("--car-topic", default="/natnet_ros/mushr2/pose")
    parser.add_argument("--box-topic", default="/natnet_ros/{name}/pose",
                        help="box pose topic template; {name} is the box name")
    parser.add_argument("--frame", type=float, nargs=3, default=[2.1, 2.65, -math.pi],
                        metavar=("X", "Y", "YAW"), help="mocap frame in the workspace")
    parser.add_argument("--marker-offset", type=float, default=0.0,
                        help="rear axle -> mocap pivot, forward [m]")
    parser.add_argument("--max-speed", type=float, default=0.9, help="clamp [m/s]")
    parser.add_argument("--max-steer", type=float, default=0.4375, help="clamp [rad]")
    parser.add_argument("--deadband", type=float, default=0.02, help="speeds below -> 0")
    parser.add_argument("--min-speed", type=float, default=0.0,
                        help="nonzero speeds raised to this (VESC minimum) [m/s]")
    parser.add_argument("--randomization", default=None,
                        help="an env randomization preset (real_robot): sim-car simulates "
                             "its materials, VESC deadband and command latency (pose noise "
                             "is --noise); hardware tells the expert its latency, deadband "
                             "and pose noise, as bring-up measures them")
    parser.add_argument("--pose-timeout", type=float, default=0.1,
                        help="watchdog: largest car pose age [s] (raise only for rehearsals "
                             "on a loaded machine)")


def mushr_config(args: argparse.Namespace) -> Any:
    """The :class:`~agents.car.mushr_config.MushrConfig` of the arguments."""
    from agents.car import CommandLimits, MocapFrame, WatchdogConfig
    from agents.car.mushr_config import MushrConfig

    limits = CommandLimits(max_speed=args.max_speed, max_steer=args.max_steer,
                           deadband=args.deadband, min_speed=args.min_speed)
    return MushrConfig(car_pose_topic=args.car_topic, box_topic=args.box_topic,
                       frame=MocapFrame(*args.frame), marker_offset=args.marker_offset,
                       limits=limits, watchdog=WatchdogConfig(pose_timeout=args.pose_timeout))


def scenario_of(args: argparse.Namespace) -> Any:
    """The episode's scenario: instance line ``--index``, or the env's layout at ``--seed``."""
    path = resolve_instances(args.instances)
    env = gym.make(args.env)
    try:
        if path is None:
            env.reset(seed=args.seed)
            return env.unwrapped.scenario  # type: ignore[attr-defined]
        from relopush_gym.tasks.instances import load_instances

        scenarios = load_instances(path)
        if not 0 <= args.index < len(scenarios):
            raise ValueError(f"--index {args.index} outside 0..{len(scenarios) - 1} of {path}")
        env.reset(seed=args.seed, options={"scenario": scenarios[args.index]})
        return env.unwrapped.scenario  # type: ignore[attr-defined]
    finally:
        env.close()


class _Status:
    """The live status line (a tqdm bar over the episode's steps)."""

    def __init__(self, total: int) -> None:
        self._bar = tqdm(total=total, unit="step", desc="hardware", leave=True)

    def __call__(self, tick: Any) -> None:
        w = tick.world
        self._bar.set_postfix_str(
            f"t={w.t:6.1f}s x={w.robot[0]:.2f} y={w.robot[1]:.2f} v={tick.sent.speed:+.2f} "
            f"steer={tick.sent.steer:+.2f} at_goal={tick.status.n_counted}/"
            f"{len(tick.status.pos_err)} holds={tick.holds}", refresh=False)
        self._bar.update(1)

    def close(self) -> None:
        self._bar.close()


def _episode(args: argparse.Namespace, scenario: Any) -> Any:
    from agents.car.runner import Observer, car_policy, run_on_car
    from agents.expert import execution_planner, expert_config
    from agents.expert.config import expert_for_env
    from agents.policies import parse_policy

    kwargs = {} if args.policy == "expert" else dict(parse_policy(args.policy).env_kwargs)
    if args.randomization is not None:
        kwargs["randomization"] = args.randomization
    env: Any = gym.make(args.env, **kwargs)  # the policy's observation mode, for the Observer
    base = env.unwrapped
    car, source = _car_and_source(args, env, scenario)
    try:
        cfg = expert_for_env(expert_config(time_budget_s=args.time_budget,
                                           planner_margin=args.margin,
                                           cruise_speed=args.cruise_speed), env)
        policy = car_policy(args.policy, source, cfg, execution_planner(args.planner, cfg),
                            env)
        steps = env.spec.max_episode_steps if env.spec else 9000
        max_time = args.max_time or steps * float(base.config.control_dt)
        status = _Status(round(max_time / float(base.config.control_dt)))
        try:
            return run_on_car(car, source, policy,
                              Observer(base.config, source.scenario.goal_poses()), max_time,
                              on_tick=status)
        finally:
            status.close()
    finally:
        car.close()
        env.close()


def _car_and_source(args: argparse.Namespace, env: Any, scenario: Any) -> tuple[Any, Any]:
    base = env.unwrapped
    if args.dry_run:
        from agents.car import SimCar
        from relopush_gym.envs.state_source import EnvStateSource

        env.reset(seed=args.seed, options={"scenario": scenario})
        return SimCar(env, mushr_config(args).limits), EnvStateSource(env)
    from agents.car import CarStateSource
    from agents.car.mushr import MushrRos1Car
    from relopush_gym.envs.state_source import GoalTolerance

    car = MushrRos1Car(scenario, mushr_config(args))
    try:
        car.wait_ready(args.ready_timeout)
        tolerance = GoalTolerance(base.config.position_tolerance, base.config.yaw_tolerance)
        return car, CarStateSource(car, scenario, base.config.control_dt, tolerance)
    except BaseException:
        car.close()
        raise


def _write(path: Path, record: dict[str, Any]) -> None:
    write_json(path, record)


def _on_sigterm(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def main(args: argparse.Namespace) -> int:
    """Run one episode; 0 on success, 1 on failure, 2 on a typed error, 130 on SIGINT."""
    from agents.car import CarFaultError
    from agents.car.ros_msgs import RosUnavailableError, require_ros
    from agents.policies import PolicySpecError
    from relopush_gym.envs.config import ConfigError
    from relopush_gym.tasks.scenario import ScenarioError

    signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        if not args.dry_run:
            require_ros()
        result = _episode(args, scenario_of(args))
    except (RosUnavailableError, CarFaultError, PolicySpecError, ScenarioError,
            ConfigError, ValueError, OSError) as e:
        print(f"relopush hardware: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("relopush hardware: interrupted; the car was sent zeros", file=sys.stderr)
        return 130
    finally:
        _shutdown_ros()
    record = result.to_json()
    if args.out is not None:
        _write(args.out, record)
    print(json.dumps(record))
    return 0 if result.metrics.success else 1


def _shutdown_ros() -> None:
    if "rospy" in sys.modules:
        import rospy

        if rospy.core.is_initialized():
            rospy.signal_shutdown("relopush hardware done")
