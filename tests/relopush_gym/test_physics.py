"""Behaviour of the pymunk world: driving, pushing along arcs, walls, divergence, hooks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from relopush_gym.sim.monitor import penetration
from relopush_gym.sim.physics import PhysicsDivergence, PushWorld
from relopush_gym.sim.state import DriveCommand
from relopush_gym.specs import CarSpec
from relopush_gym.tasks.scenario import Placement, Scenario

SUBSTEPS = 20  # 0.1 s control step at the default 5 ms physics step


def _scenario(robot: tuple[float, float, float], box_xy: tuple[float, float],
              car: CarSpec | None = None) -> Scenario:
    return Scenario(boxes=(Placement("b1", *box_xy),), goals=(Placement("d1", 0.5, 0.5),),
                    assignment=(("b1", "d1"),), robot=robot, car=car or CarSpec())


def _box_in_car_frame(world: PushWorld) -> tuple[float, float, float]:
    s = world.state()
    x, y, yaw = s.robot
    dx, dy = s.boxes[0, 0] - x, s.boxes[0, 1] - y
    rel_yaw = (s.boxes[0, 2] - yaw + math.pi / 4) % (math.pi / 2) - math.pi / 4
    return (math.cos(yaw) * dx + math.sin(yaw) * dy,
            -math.sin(yaw) * dx + math.cos(yaw) * dy, rel_yaw)


def _push_arc(steer: float, speed: float, seconds: float = 8.0) -> dict[str, float]:
    """Push a box that starts on the bumper along a left arc; track it in the car frame."""
    car = CarSpec()
    robot = (3.55, 2.6, math.pi / 2)
    world = PushWorld(_scenario(robot, (3.55, 2.6 + car.front + 0.075 + 0.001)))
    worst_lat, worst_yaw = 0.0, 0.0
    for _ in range(round(seconds * 10)):
        world.step(DriveCommand(speed, steer), SUBSTEPS)
        lon, lat, rel = _box_in_car_frame(world)
        worst_lat, worst_yaw = max(worst_lat, abs(lat)), max(worst_yaw, abs(rel))
    return {"lon": lon, "lat": worst_lat, "yaw": worst_yaw,
            "contact": bool(world.contacts().bumper[0])}


@pytest.mark.parametrize("speed", [0.3, 0.5])
def test_box_stays_on_bumper_along_push_stable_radius(speed: float) -> None:
    steer = math.atan(0.29 / 1.55)  # the paper's push-stable turning radius, 0.185 rad
    r = _push_arc(steer, speed)
    assert r["lat"] < 0.01, r  # the box does not slide along the bumper
    assert r["yaw"] < math.radians(2.0), r  # ... nor turn against it
    assert r["lon"] == pytest.approx(0.30 + 0.075, abs=0.005), r
    assert r["contact"], r


# Where the box is lost (a radius below the quasi-static limit, the corner contact) is
# tested against theory in test_push_stability.py.


def test_straight_drive_covers_speed_times_time() -> None:
    world = PushWorld(_scenario((1.0, 0.5, math.pi / 2), (3.0, 4.5)))
    for _ in range(30):
        world.step(DriveCommand(0.4, 0.0), SUBSTEPS)
    s = world.state()
    ramp_loss = 0.4**2 / (2 * CarSpec().max_accel)  # distance lost while accelerating
    assert s.robot[1] - 0.5 == pytest.approx(0.4 * 3.0 - ramp_loss, abs=0.005)
    assert s.robot[0] == pytest.approx(1.0, abs=1e-6)
    assert s.speed == pytest.approx(0.4, abs=1e-6)


def test_turning_follows_the_bicycle_model() -> None:
    world = PushWorld(_scenario((2.0, 1.0, 0.0), (3.8, 5.0)))
    for _ in range(10):  # reach steady state
        world.step(DriveCommand(0.4, 0.3), SUBSTEPS)
    yaw0 = world.state().robot[2]
    for _ in range(10):
        world.step(DriveCommand(0.4, 0.3), SUBSTEPS)
    rate = (world.state().robot[2] - yaw0) / 1.0
    assert rate == pytest.approx(0.4 * math.tan(0.3) / 0.29, rel=0.01)
    assert world.state().steer == pytest.approx(0.3)


def test_rate_limits_shape_the_response() -> None:
    world = PushWorld(_scenario((2.0, 1.0, math.pi / 2), (3.8, 5.0)))
    world.step(DriveCommand(1.0, 0.45), 4)  # 20 ms
    s = world.state()
    assert s.speed == pytest.approx(2.5 * 0.02, abs=1e-3)
    assert s.steer == pytest.approx(3.2 * 0.02)


_WALLS = {  # wall -> (robot pose far from it, driving towards it), lateral axis
    "bottom": ((2.0, 1.6, -math.pi / 2), (1.0, 0.0)),
    "top": ((2.0, 3.6, math.pi / 2), (1.0, 0.0)),
    "left": ((1.6, 2.6, math.pi), (0.0, 1.0)),
    "right": ((2.4, 2.6, 0.0), (0.0, 1.0)),
}


@pytest.mark.parametrize("max_speed", [1.0, 2.0])
@pytest.mark.parametrize("wall", sorted(_WALLS))
def test_full_throttle_wall_crush_keeps_everything_inside(wall: str, max_speed: float) -> None:
    (x, y, yaw), (lx, ly) = _WALLS[wall]
    car = CarSpec(max_speed=max_speed)
    for offset in (-0.1, -0.05, 0.0, 0.05, 0.1):
        ahead = car.front + 0.076
        box = (x + ahead * math.cos(yaw) + offset * lx, y + ahead * math.sin(yaw) + offset * ly)
        sc = _scenario((x, y, yaw), box, car)
        world = PushWorld(sc)
        prev = world.state().boxes[0, :2]
        depths = []
        for _ in range(30 * SUBSTEPS // 2):  # 3 s, checked every 10 ms
            world.step(DriveCommand(max_speed, 0.0), 2)
            s = world.state()
            pen = penetration(s, sc)
            depths.append(pen.worst)
            assert pen.worst <= 0.01, (wall, offset, s.t, pen)
            assert (0 < s.boxes[:, 0]).all() and (s.boxes[:, 0] < 4.0).all()
            assert (0 < s.boxes[:, 1]).all() and (s.boxes[:, 1] < 5.2).all()
            box_speed = float(np.linalg.norm(s.boxes[0, :2] - prev)) / 0.01
            assert box_speed <= 1.2 * max_speed + 1e-6, (wall, offset, s.t, box_speed)
            prev = s.boxes[0, :2]
        assert abs(world.state().speed) < 0.05  # stalled against the wall, not through it
        assert float(np.median(depths[-50:])) <= 0.0025  # sustained overlap, last 0.5 s


def test_car_wall_and_bumper_contacts_are_reported() -> None:
    car = CarSpec()
    sc = _scenario((2.0, 1.0, math.pi / 2), (2.0, 1.0 + car.front + 0.076))
    world = PushWorld(sc)
    world.step(DriveCommand(0.3, 0.0), SUBSTEPS)
    c = world.contacts()
    assert c.bumper.tolist() == [True] and not c.car_wall
    bare = PushWorld(_scenario((2.0, 0.5, -math.pi / 2), (3.0, 4.0)))
    for _ in range(20):
        bare.step(DriveCommand(0.5, 0.0), SUBSTEPS)
    c = bare.contacts()
    assert c.car_wall and c.bumper.tolist() == [False]


def test_non_finite_state_raises_physics_divergence() -> None:
    world = PushWorld(_scenario((2.0, 1.0, 0.0), (3.0, 4.0)))
    world._boxes[0].velocity = (math.nan, 0.0)  # what a solver blow-up would look like
    world.step(DriveCommand(0.0, 0.0), 1)
    with pytest.raises(PhysicsDivergence, match="non-finite"):
        world.state()


def test_displace_box_moves_it_at_rest_and_validates() -> None:
    world = PushWorld(_scenario((2.0, 1.0, 0.0), (3.0, 4.0)))
    world.step(DriveCommand(0.2, 0.0), SUBSTEPS)
    world.displace_box(0, np.array([1.0, 4.5, 0.3]))
    assert world.state().boxes[0].tolist() == pytest.approx([1.0, 4.5, 0.3])
    world.step(DriveCommand(0.0, 0.0), SUBSTEPS)
    assert world.state().boxes[0].tolist() == pytest.approx([1.0, 4.5, 0.3], abs=1e-9)
    for bad in ([np.nan, 1.0, 0.0], [0.05, 1.0, 0.0], [1.0, 5.19, 0.0], [1.0, 1.0]):
        with pytest.raises(ValueError):
            world.displace_box(0, np.array(bad))
    with pytest.raises(ValueError, match="index"):
        world.displace_box(1, np.array([1.0, 1.0, 0.0]))
    assert world.state().boxes[0].tolist() == pytest.approx([1.0, 4.5, 0.3], abs=1e-9)


def test_a_sleeping_box_wakes_when_pushed() -> None:
    world = PushWorld(_scenario((2.0, 1.0, math.pi / 2), (2.0, 2.0)))
    world.step(DriveCommand(0.0, 0.0), 200)  # 1 s at rest: the box falls asleep
    assert world._boxes[0].is_sleeping
    for _ in range(60):  # 6 s at 0.3 m/s: 0.625 m to the box, then 1.1 m of pushing
        world.step(DriveCommand(0.3, 0.0), SUBSTEPS)
        pen = penetration(world.state(), world.scenario)
        assert pen.body <= 0.002, pen
    s = world.state()
    assert not world._boxes[0].is_sleeping and world.contacts().bumper[0]
    assert s.boxes[0, 1] - s.robot[1] == pytest.approx(0.30 + 0.075, abs=0.003)
