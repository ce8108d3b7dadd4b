"""The expert told the car's actuation: a motor deadband and a command latency.

Unit: the tracker never asks for a speed inside the deadband and stops within half a step at
the deadband speed; the controller's predicted pose is the measured pose driven through the
commands in flight. Behaviour: under the env's ``real_robot`` randomization (latency 1 step,
VESC deadband, pose noise) the told expert delivers a paper m3 instance.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import relopush_gym  # noqa: F401
from agents import ExpertConfig, ReloPushExpert
from agents.evaluation import run_episode
from agents.expert.config import expert_for_env, for_actuation
from agents.expert.execution import predict_pose
from agents.expert.tracker import PathTracker, TrackerConfig
from relopush_gym.sim.randomization import VESC_DEADBAND
from relopush_gym.sim.vehicle import bicycle_step
from relopush_gym.specs import CarSpec
from relopush_gym.tasks.instances import load_instances, paper_instance_path

MIN_SPEED = VESC_DEADBAND[2]


def test_tracker_rounds_speeds_out_of_the_deadband_and_stops_near_the_end() -> None:
    car, cfg = CarSpec(), TrackerConfig(min_speed=MIN_SPEED)
    line = np.column_stack([np.linspace(0.0, 1.0, 101), np.zeros(101), np.zeros(101)])
    tracker = PathTracker(car, cfg)
    tracker.reset(line, 1, True)
    pose, speeds = np.zeros(3), []
    for _ in range(200):
        cmd = tracker.command(pose)
        speeds.append(cmd.speed)
        if tracker.done:
            break
        pose = bicycle_step(pose, cmd.speed, cmd.steer, car.wheelbase, cfg.control_dt)[0]
    targets = np.array(speeds[1:-1])  # the first is the start's acceleration ramp (rate limit)
    assert tracker.done
    assert np.all((targets >= MIN_SPEED - 1e-9) | (targets == 0.0))
    assert abs(1.0 - pose[0]) <= 0.5 * MIN_SPEED * cfg.control_dt + 1e-9


def test_for_actuation_sets_both_knobs_and_rejects_negative_latency() -> None:
    cfg = for_actuation(ExpertConfig(), 2, MIN_SPEED)
    assert cfg.latency_steps == 2 and cfg.tracker.min_speed == MIN_SPEED
    with pytest.raises(ValueError, match="latency_steps"):
        ExpertConfig(latency_steps=-1)


def test_expert_for_env_reads_the_real_robot_preset_and_leaves_defaults_alone() -> None:
    plain, real = gym.make("ReloPush-m3-v0"), gym.make("ReloPush-m3-v0",
                                                       randomization="real_robot")
    assert expert_for_env(ExpertConfig(), plain) == ExpertConfig()
    told = expert_for_env(ExpertConfig(), real)
    assert told.latency_steps == 1 and math.isclose(told.tracker.min_speed, MIN_SPEED)


def test_predicted_pose_drives_the_commands_in_flight() -> None:
    env = gym.make("ReloPush-m3-v0", action_latency=2)
    env.reset(seed=0)
    expert = ReloPushExpert(env, config=expert_for_env(ExpertConfig(), env))
    controller = expert.controllers[0]
    for _ in range(5):
        env.step(expert.act())
    world, car = env.unwrapped.world_state, env.unwrapped.car  # type: ignore[attr-defined]
    in_flight = list(controller._in_flight)
    assert len(in_flight) == 2 and any(c.speed != 0.0 for c in in_flight)
    pose = world.robot
    for cmd in in_flight:
        pose = bicycle_step(pose, cmd.speed, cmd.steer, car.wheelbase, 0.1)[0]
    np.testing.assert_allclose(predict_pose(world.robot, in_flight, car, 0.1), pose)
    assert not np.allclose(pose, world.robot)
    np.testing.assert_array_equal(predict_pose(world.robot, [], car, 0.1), world.robot)


def test_told_expert_delivers_a_paper_instance_under_real_robot() -> None:
    env = gym.make("ReloPush-m3-v0", randomization="real_robot")
    expert = ReloPushExpert(env, config=expert_for_env(ExpertConfig(), env))
    scenario = load_instances(paper_instance_path("m3"))[0]
    metrics = run_episode(env, expert, seed=0, options={"scenario": scenario}).metrics
    assert metrics.success and metrics.n_contact_losses == 0
    assert max(metrics.final_position_errors_m) <= 0.05
