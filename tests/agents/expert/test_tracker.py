"""The path tracker on a pure kinematic bicycle (the env's control-body model).

x' = v cos th, y' = v sin th, th' = v tan(steer) / L, with the car's speed and steering rate
limits. Every test drives a run to its stopping criterion and checks where the car ended up.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents.expert.tracker import PathTracker, TrackerConfig, split_runs
from relopush_gym.sim.state import DriveCommand
from relopush_gym.specs import CarSpec

CAR = CarSpec()
DT = 0.1
SUB = 20


def bicycle_step(pose: np.ndarray, state: list[float], cmd: DriveCommand) -> np.ndarray:
    """Integrate one control period; ``state`` = [speed, steer] ramps at the car's rate limits."""
    h = DT / SUB
    x, y, th = pose
    for _ in range(SUB):
        state[0] += float(np.clip(cmd.speed - state[0], -CAR.max_accel * h, CAR.max_accel * h))
        state[1] += float(np.clip(cmd.steer - state[1], -CAR.max_steer_rate * h,
                                  CAR.max_steer_rate * h))
        v, d = state
        x += v * math.cos(th) * h
        y += v * math.sin(th) * h
        th += v * math.tan(d) / CAR.wheelbase * h
    return np.array([x, y, th])


def drive(run: np.ndarray, direction: int, start: np.ndarray, pushing: bool,
          max_steps: int = 2000) -> tuple[np.ndarray, float, int]:
    tracker = PathTracker(CAR, TrackerConfig(control_dt=DT))
    tracker.reset(run, direction, pushing)
    pose, state, worst = start.astype(float), [0.0, 0.0], 0.0
    for k in range(max_steps):
        cmd = tracker.command(pose)
        limit = tracker.config.push_max_steer if pushing else tracker.config.free_max_steer
        assert abs(cmd.steer) <= limit + 1e-12
        assert direction * cmd.speed >= -1e-12  # never drives the wrong way
        if tracker.done:
            return pose, worst, k
        pose = bicycle_step(pose, state, cmd)
        if k > 30:  # after the initial transient
            worst = max(worst, distance_to_path(pose, run))
    raise AssertionError("tracker did not finish")


def distance_to_path(pose: np.ndarray, run: np.ndarray) -> float:
    """Distance [m] from the pose to the run, densified to 2 mm so sampling does not count."""
    t = np.linspace(0.0, 1.0, 11)[:, None, None]
    dense = (run[:-1, None, :2] * (1 - t.transpose(1, 0, 2)) + run[1:, None, :2]
             * t.transpose(1, 0, 2)).reshape(-1, 2)
    return float(np.hypot(*(dense - pose[:2]).T).min())


def straight(length: float, heading: float = 0.0, step: float = 0.02) -> np.ndarray:
    s = np.arange(0.0, length + 1e-9, step)
    return np.stack([s * math.cos(heading), s * math.sin(heading), np.full_like(s, heading)], 1)


def arc(radius: float, angle: float, step: float = 0.02, left: bool = True) -> np.ndarray:
    s = np.linspace(0.0, radius * angle, int(radius * angle / step) + 1)
    sign = 1.0 if left else -1.0
    th = sign * s / radius
    return np.stack([radius * np.sin(s / radius), sign * radius * (1 - np.cos(s / radius)), th], 1)


def assert_arrived(pose: np.ndarray, goal: np.ndarray, pos_tol: float, yaw_tol: float) -> None:
    assert np.hypot(*(pose[:2] - goal[:2])) < pos_tol
    assert abs(math.remainder(pose[2] - goal[2], 2 * math.pi)) < yaw_tol


def test_straight_forward_converges_from_offset_start() -> None:
    run = straight(2.0)
    pose, worst, _ = drive(run, +1, np.array([0.0, 0.08, 0.1]), pushing=False)
    assert_arrived(pose, run[-1], 0.02, math.radians(2))
    assert worst < 0.08


def test_straight_reverse_converges_from_offset_start() -> None:
    run = straight(2.0)[::-1].copy()  # drive backwards from x = 2 to x = 0, heading 0
    pose, worst, _ = drive(run, -1, np.array([2.0, -0.06, -0.08]), pushing=False)
    assert_arrived(pose, run[-1], 0.02, math.radians(2))
    assert worst < 0.08


@pytest.mark.parametrize("left", [True, False])
def test_push_arc_at_push_radius_is_tracked_tightly(left: bool) -> None:
    radius = CAR.wheelbase / math.tan(0.185)  # the push-stable radius, 1.55 m
    run = np.concatenate([straight(0.5), arc(radius, 1.2, left=left)[1:] + [0.5, 0, 0]])
    pose, worst, _ = drive(run, +1, run[0].copy(), pushing=True)
    assert_arrived(pose, run[-1], 0.03, math.radians(3))
    assert worst < 0.03


def test_reverse_arc_at_free_radius() -> None:
    radius = CAR.wheelbase / math.tan(0.28)
    fwd = arc(radius * 1.05, 1.0)
    run = fwd[::-1].copy()
    pose, worst, _ = drive(run, -1, run[0] + [0.03, 0.0, 0.0], pushing=False)
    assert_arrived(pose, run[-1], 0.03, math.radians(3))
    assert worst < 0.05


def test_stop_is_precise_and_speed_profile_slows_down() -> None:
    run = straight(1.0)
    tracker = PathTracker(CAR, TrackerConfig(control_dt=DT))
    tracker.reset(run, +1, pushing=False)
    pose, state, speeds = run[0].copy(), [0.0, 0.0], []
    while not tracker.done:
        cmd = tracker.command(pose)
        speeds.append(cmd.speed)
        pose = bicycle_step(pose, state, cmd)
    assert abs(pose[0] - 1.0) < 0.005
    assert max(speeds) <= tracker.config.free_speed + 1e-12
    assert speeds[-1] == 0.0 and speeds[-2] < 0.1  # slow just before the stop
    diffs = np.diff([0.0, *speeds])
    assert np.all(np.abs(diffs) <= CAR.max_accel * DT + 1e-9)


def test_split_runs_at_cusps() -> None:
    path = np.concatenate([straight(0.5), straight(0.5)[::-1][1:]])
    direction = np.array([1] * 25 + [-1] * 26, dtype=np.int8)
    runs = split_runs(path, direction)
    assert [d for _, d in runs] == [1, -1]
    assert np.allclose(runs[0][0][-1], runs[1][0][0])
    assert len(runs[0][0]) + len(runs[1][0]) == len(path) + 1


def test_bad_input_is_rejected() -> None:
    tracker = PathTracker(CAR)
    with pytest.raises(ValueError):
        tracker.reset(np.zeros((1, 3)), 1, False)
    with pytest.raises(ValueError):
        tracker.reset(straight(1.0), 0, False)
    with pytest.raises(ValueError):
        TrackerConfig(push_speed=-1.0)


@pytest.mark.parametrize("left", [True, False])
def test_push_arc_in_physics_keeps_the_box_on_the_bumper(left: bool) -> None:
    """Tracking a 1.55 m push arc in the pymunk world: the box stays centred on the bumper."""
    from relopush_gym.geometry import to_local
    from relopush_gym.sim.physics import PushWorld
    from relopush_gym.tasks.scenario import Placement, Scenario

    contact = CAR.front + 0.075
    start = np.array([1.0, 2.5, 0.0])
    sc = Scenario(boxes=(Placement("b1", 1.0 + contact + 0.002, 2.5),),
                  goals=(Placement("g1", 3.0, 4.0),), assignment=(("b1", "g1"),),
                  robot=(1.0, 2.5, 0.0))
    world = PushWorld(sc)
    radius = CAR.wheelbase / math.tan(0.185)
    run = np.concatenate([straight(0.3), arc(radius, 1.3, left=left)[1:] + [0.3, 0, 0]]) + start
    tracker = PathTracker(CAR, TrackerConfig(control_dt=DT))
    tracker.reset(run, +1, pushing=True)
    n_sub = round(DT / world.params.dt)
    worst_lateral = worst_gap = 0.0
    for _ in range(400):
        cmd = tracker.command(world.state().robot)
        if tracker.done:
            break
        world.step(cmd, n_sub)
        s = world.state()
        local = to_local(s.robot, s.boxes[:, :2])[0, 0]
        worst_lateral = max(worst_lateral, abs(local[1]))
        worst_gap = max(worst_gap, local[0] - contact)
    assert tracker.done
    s = world.state()
    assert worst_lateral < 0.01 and worst_gap < 0.01
    assert np.hypot(*(s.robot[:2] - run[-1, :2])) < 0.03


@pytest.mark.parametrize("direction", [1, -1])
def test_rear_wheel_law_also_converges_on_a_straight(direction: int) -> None:
    run = straight(2.0) if direction > 0 else straight(2.0)[::-1].copy()
    tracker = PathTracker(CAR, TrackerConfig(control_dt=DT, law="rear_wheel"))
    tracker.reset(run, direction, pushing=False)
    pose, state = run[0] + [0.0, 0.06, 0.05], [0.0, 0.0]
    for _ in range(2000):
        cmd = tracker.command(pose)
        if tracker.done:
            break
        pose = bicycle_step(pose, state, cmd)
    assert tracker.done
    assert_arrived(pose, run[-1], 0.02, math.radians(2))
    with pytest.raises(ValueError):
        TrackerConfig(law="mpc")
