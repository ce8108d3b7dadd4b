"""The car side without ROS: command safety, frames, the watchdog's logic and SimCar."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import relopush_gym  # noqa: F401
from agents.car import (
    CarFaultError,
    CarInterface,
    CommandFilter,
    CommandLimits,
    Fault,
    MocapFrame,
    SimCar,
    Watchdog,
    WatchdogConfig,
    send_action,
)
from agents.car.frames import quaternion_from_yaw, yaw_from_quaternion
from relopush_gym.sim.state import DriveCommand
from relopush_gym.specs import CarSpec, Workspace

# ---- command safety ------------------------------------------------------------------------


def test_clamp_to_the_uw_nano_envelope_and_deadband() -> None:
    lim = CommandLimits()
    assert lim.clamp(DriveCommand(5.0, 1.0)) == DriveCommand(0.9, 0.4375)
    assert lim.clamp(DriveCommand(-5.0, -1.0)) == DriveCommand(-0.9, -0.4375)
    assert lim.clamp(DriveCommand(0.01, 0.1)).speed == 0.0
    assert lim.clamp(DriveCommand(0.03, 0.1)).speed == 0.03  # the expert's creep passes
    bump = CommandLimits(min_speed=0.26)
    assert bump.clamp(DriveCommand(0.1, 0.0)).speed == 0.26
    assert bump.clamp(DriveCommand(-0.1, 0.0)).speed == -0.26
    assert bump.clamp(DriveCommand(0.01, 0.0)).speed == 0.0


def test_limits_tighten_to_the_car_and_reject_bad_values() -> None:
    lim = CommandLimits().for_car(CarSpec(max_speed=0.5, max_steer=0.3))
    assert (lim.max_speed, lim.max_steer) == (0.5, 0.3)
    with pytest.raises(ValueError, match="CommandLimits.max_speed"):
        CommandLimits(max_speed=math.nan)
    with pytest.raises(ValueError, match="min_speed"):
        CommandLimits(max_speed=0.2, min_speed=0.26)


def test_filter_limits_acceleration_and_steering_rate() -> None:
    f, dt = CommandFilter(CommandLimits()), 0.02
    out = [f(DriveCommand(0.9, 0.4), dt) for _ in range(30)]
    speeds = np.array([c.speed for c in out])
    steers = np.array([c.steer for c in out])
    assert np.diff(np.r_[0.0, speeds]).max() <= 2.5 * dt + 1e-12
    assert np.diff(np.r_[0.0, steers]).max() <= 3.2 * dt + 1e-12
    assert speeds[-1] == pytest.approx(0.9) and steers[-1] == pytest.approx(0.4)
    stops = [f(DriveCommand(0.0, 0.0), dt).speed for _ in range(30)]
    assert stops[-1] == 0.0 and all(s == 0.0 or s >= 0.02 for s in stops)


# ---- frames --------------------------------------------------------------------------------


def test_mocap_frame_is_the_originals_and_inverts(rng: np.random.Generator) -> None:
    frame = MocapFrame()
    np.testing.assert_allclose(frame.to_workspace([0.0, 0.0, 0.0]), [[2.1, 2.65, -math.pi]])
    np.testing.assert_allclose(frame.to_workspace([1.0, 0.5, 0.0])[0, :2], [1.1, 2.15])
    poses = rng.uniform([-2, -2, -math.pi], [2, 2, math.pi], (50, 3))
    back = frame.to_mocap(frame.to_workspace(poses))
    np.testing.assert_allclose(back[:, :2], poses[:, :2], atol=1e-12)
    np.testing.assert_allclose(np.cos(back[:, 2] - poses[:, 2]), 1.0, atol=1e-12)
    for yaw in rng.uniform(-math.pi, math.pi, 20):
        assert math.cos(yaw_from_quaternion(*quaternion_from_yaw(yaw)) - yaw) == pytest.approx(1)
    with pytest.raises(ValueError, match="MocapFrame.yaw"):
        MocapFrame(yaw=math.inf)


# ---- watchdog ------------------------------------------------------------------------------

POSE = np.array([1.0, 1.0, 0.0])


def _armed(n_boxes: int = 1) -> Watchdog:
    dog = Watchdog(CarSpec(), Workspace(), n_boxes)
    assert dog.check(0.0) is not None and dog.fault[0] is Fault.DISARMED
    dog.on_pose(0.0, POSE)
    for i in range(n_boxes):
        dog.on_box(0.0, i, np.array([2.0, 2.0, 0.0]))
    dog.rearm(0.0)
    assert dog.check(0.05) is None
    return dog


def test_stale_pose_latches_until_rearmed() -> None:
    dog = _armed()
    assert dog.check(0.09) is None
    assert dog.check(0.11)[0] is Fault.STALE_POSE
    dog.on_pose(0.12, POSE)
    assert dog.check(0.12)[0] is Fault.STALE_POSE  # latched
    dog.on_box(0.12, 0, np.array([2.0, 2.0, 0.0]))
    dog.rearm(0.12)
    assert dog.check(0.13) is None


def test_box_pose_has_its_own_timeout() -> None:
    dog = _armed()
    for k in range(1, 60):
        dog.on_pose(0.01 * k, POSE + [0.0001 * k, 0, 0])
    assert dog.check(0.5) is None
    dog.on_pose(0.51, POSE)
    assert dog.check(0.51)[0] is Fault.STALE_POSE and "box 0" in dog.fault[1]


def test_frozen_pose_only_counts_while_moving() -> None:
    dog = _armed()
    for k in range(1, 20):  # at rest: identical poses are fine
        dog.on_pose(0.008 * k, POSE)
    assert dog.check(0.16) is None
    dog.on_command(0.16, 0.3, 0.0)
    for k in range(10):
        dog.on_pose(0.17 + 0.008 * k, POSE)
        assert dog.check(0.17 + 0.008 * k) is None or k >= 9
    assert dog.fault[0] is Fault.FROZEN_POSE


def test_pose_jump_uses_the_longer_interval() -> None:
    dog = _armed()
    dog.on_pose(0.005, POSE, stamp=0.0)
    dog.on_pose(0.006, POSE + [0.05, 0.0, 0.0], stamp=0.10)  # bunched, stamped 0.1 s apart
    assert dog.fault is None
    dog.on_pose(0.02, POSE + [0.5, 0.0, 0.0], stamp=0.11)
    assert dog.fault[0] is Fault.POSE_JUMP


def test_non_finite_inputs_trip_at_once() -> None:
    dog = _armed()
    dog.on_command(0.01, math.nan, 0.0)
    assert dog.fault[0] is Fault.NAN_COMMAND
    dog = _armed()
    dog.on_pose(0.01, np.array([math.nan, 1.0, 0.0]))
    assert dog.fault[0] is Fault.BAD_POSE


def test_command_timeout_and_master_loss() -> None:
    dog = _armed()
    dog.on_command(0.01, 0.3, 0.0)
    for k in range(1, 30):
        dog.on_pose(0.01 * k, POSE + [0.001 * k, 0, 0])
        dog.on_box(0.01 * k, 0, np.array([2.0, 2.0, 0.0]))
    assert dog.check(0.2) is None
    assert dog.check(0.22)[0] is Fault.COMMAND_TIMEOUT
    dog = _armed()
    dog.on_master(False, "refused")
    assert dog.fault == (Fault.MASTER_LOST, "refused")


def test_geofence_trips_and_blocks_rearming_outside() -> None:
    dog = _armed()
    dog.on_pose(0.01, np.array([0.05, 1.0, math.pi]))  # the tail sticks 0.17 m out
    assert dog.fault[0] is Fault.GEOFENCE
    dog.rearm(0.02)
    assert dog.fault[0] is Fault.GEOFENCE
    assert WatchdogConfig().rate_hz == 50.0


# ---- SimCar --------------------------------------------------------------------------------


@pytest.fixture
def sim_env() -> gym.Env:
    env = gym.make("ReloPush-m3-v0")
    env.reset(seed=0)
    yield env
    env.close()


def test_sim_car_is_a_car_and_applies_the_limits(sim_env: gym.Env) -> None:
    car = SimCar(sim_env)
    assert isinstance(car, CarInterface) and not car.realtime and car.fault is None
    sent = car.send(DriveCommand(0.9, 0.45))
    assert (sent.speed, sent.steer) == pytest.approx((0.25, 0.32))  # 2.5 m/s^2, 3.2 rad/s
    assert car.read_state().t == pytest.approx(0.1)


def test_sim_car_nan_action_latches_and_changes_nothing(sim_env: gym.Env) -> None:
    car = SimCar(sim_env)
    before = car.read_state()
    with pytest.raises(CarFaultError, match="non-finite"):
        send_action(car, np.array([np.nan, 0.0], dtype=np.float32))
    assert car.fault[0] is Fault.NAN_COMMAND
    with pytest.raises(CarFaultError):
        car.send(DriveCommand(0.1, 0.0))
    np.testing.assert_array_equal(car.read_state().as_vector(), before.as_vector())
    car.rearm()
    assert send_action(car, np.array([0.1, 0.0])).speed == pytest.approx(0.1)
