"""DriveCommand / WorldState values and the pure bicycle model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from relopush_gym.envs.config import ConfigError, EnvConfig
from relopush_gym.sim.state import DriveCommand, InvalidActionError, WorldState
from relopush_gym.sim.vehicle import approach, bicycle_step, yaw_rate
from relopush_gym.specs import CarSpec


def test_drive_command_round_trip_and_clipping() -> None:
    car = CarSpec()
    for speed, steer in [(0.0, 0.0), (1.0, 0.45), (-0.36, 0.185), (0.2, -0.3)]:
        back = DriveCommand.from_action(DriveCommand(speed, steer).to_action(car), car)
        assert back.speed == pytest.approx(speed, abs=1e-6)
        assert back.steer == pytest.approx(steer, abs=1e-6)
    assert DriveCommand(3.0, -1.0).to_action(car).tolist() == [1.0, -1.0]
    assert DriveCommand(3.0, -1.0).clipped(car) == DriveCommand(1.0, -0.45)
    with pytest.raises(InvalidActionError):
        DriveCommand(math.nan, 0.0)
    with pytest.raises(InvalidActionError):
        DriveCommand.from_action([0.0, math.inf], car)


def test_world_state_is_read_only_and_hashable_to_a_vector() -> None:
    s = WorldState(1.5, [1.0, 2.0, 0.5], 0.3, 0.1, [[1.0, 1.0, 0.0]])
    with pytest.raises(ValueError):
        s.boxes[0, 0] = 3.0
    assert s.as_vector().tolist() == [1.5, 1.0, 2.0, 0.5, 0.3, 0.1, 1.0, 1.0, 0.0]
    assert s.n_boxes == 1 and s.is_finite()
    assert not WorldState(0.0, [np.nan, 0, 0], 0.0, 0.0, np.zeros((0, 3))).is_finite()


def test_approach_is_a_rate_limit() -> None:
    assert approach(0.0, 1.0, 0.1) == 0.1
    assert approach(0.0, -1.0, 0.1) == -0.1
    assert approach(0.95, 1.0, 0.1) == 1.0


def test_bicycle_step_is_exact_on_arcs_and_lines() -> None:
    start = np.array([[1.0, 2.0, 0.3], [0.0, 0.0, 0.0]])
    line = bicycle_step(start, 0.5, 0.0, 0.29, 2.0)
    assert line[0, :2] == pytest.approx([1.0 + math.cos(0.3), 2.0 + math.sin(0.3)])
    steer = math.atan(0.29 / 1.55)  # radius 1.55 m
    quarter = bicycle_step(start[1], 1.0, steer, 0.29, 1.55 * math.pi / 2)
    assert quarter[0].tolist() == pytest.approx([1.55, 1.55, math.pi / 2])
    many = start[1]
    for _ in range(1000):
        many = bicycle_step(many, 1.0, steer, 0.29, 1.55 * math.pi / 2000)
    assert many[0] == pytest.approx(quarter[0])
    assert yaw_rate(1.0, steer, 0.29) == pytest.approx(1 / 1.55)


def test_env_config_defaults_and_validation() -> None:
    cfg = EnvConfig()
    assert cfg.substeps == 20 and cfg.position_tolerance == 0.05
    assert cfg.yaw_tolerance == pytest.approx(math.radians(10))
    assert (cfg.rest_speed, cfg.rest_yaw_rate) == (0.01, 0.05)
    assert cfg.car.max_speed == 1.0 and cfg.box_spec.bumper_friction == 0.73
    assert EnvConfig.from_kwargs({"control_dt": 0.02, "physics_dt": 0.002}).substeps == 10
    for bad in ({"n_boxes": 10, "scenario": "random"}, {"n_boxes": True, "scenario": "random"},
                {"n_boxes": 2}, {"scenario": "m7"}, {"discount": 1.5}, {"pixel_proprio": 1},
                {"goal_distance_min": 2.0, "goal_distance_max": 1.0},
                {"yaw_tolerance": 0.0}, {"reward_type": "shaped"}, {"pixel_scale": "big"}):
        with pytest.raises(ConfigError):
            EnvConfig.from_kwargs(bad)
