"""The ellipsoidal floor-friction model: against the exact uniform square, and in pymunk."""

from __future__ import annotations

import math

import numpy as np
import pytest

from relopush_gym.sim.friction import (
    REST_SPEED,
    SQUARE_TORQUE_ARM,
    BoxMaterials,
    friction_wrench,
    limit_split,
    uniform_square_wrench,
)
from relopush_gym.sim.physics import PushWorld
from relopush_gym.sim.state import DriveCommand
from relopush_gym.specs import BoxSpec
from relopush_gym.tasks.scenario import Placement, Scenario

F_MAX, SIZE = 1.0, 0.15
ARM = SQUARE_TORQUE_ARM * SIZE


def test_torque_arm_is_the_mean_radius_of_a_square() -> None:
    exact = uniform_square_wrench([[0.0, 0.0, 1.0]], F_MAX, SIZE, grid=400)[0]
    assert SQUARE_TORQUE_ARM == pytest.approx(0.38260, abs=1e-5)
    assert -exact[2] == pytest.approx(F_MAX * ARM, rel=1e-4)


def test_ellipsoid_is_exact_in_pure_translation_and_spin() -> None:
    twists = [[0.3, 0.0, 0.0], [0.0, -0.2, 0.0], [0.0, 0.0, 2.0]]
    ell = friction_wrench(twists, F_MAX, ARM)
    exact = uniform_square_wrench(twists, F_MAX, SIZE)
    np.testing.assert_allclose(ell, exact, atol=1e-3)


def test_ellipsoid_stays_close_to_the_uniform_square() -> None:
    """Errors in units of f_max and tau_max over random twist directions (docs/physics.md)."""
    rng = np.random.default_rng(0)
    twists = rng.normal(size=(1000, 3)) * np.array([1.0, 1.0, 1.0 / ARM])
    ell = friction_wrench(twists, F_MAX, ARM)
    exact = uniform_square_wrench(twists, F_MAX, SIZE, grid=60)
    err = np.abs(ell - exact) / np.array([F_MAX, F_MAX, F_MAX * ARM])
    assert err.max(axis=1).mean() < 0.10
    assert err.max() < 0.18


def test_an_arc_push_leaves_little_torque() -> None:
    """Rotating about a point 1.55 m away: the box resists turning with < 5 % of tau_max."""
    r = 1.55
    w = friction_wrench([[r, 0.0, 1.0]], F_MAX, ARM)[0]
    exact = uniform_square_wrench([[r, 0.0, 1.0]], F_MAX, SIZE)[0]
    assert abs(w[2]) < 0.05 * F_MAX * ARM
    assert abs(exact[2]) < abs(w[2])  # the ellipsoid errs on the resisting side here
    assert np.hypot(w[0], w[1]) == pytest.approx(F_MAX, abs=1e-3)


def test_scalar_kernel_matches_the_vectorised_model() -> None:
    rng = np.random.default_rng(1)
    for vx, vy, w in rng.normal(size=(200, 3)) * 0.3:
        lin, rot = limit_split(math.hypot(vx, vy), ARM * abs(w))
        f = friction_wrench([[vx, vy, w]], F_MAX, ARM)[0]
        assert math.hypot(f[0], f[1]) == pytest.approx(F_MAX * lin, abs=1e-12)
        assert abs(f[2]) == pytest.approx(F_MAX * ARM * rot, abs=1e-12)
    assert limit_split(0.5 * REST_SPEED, 0.0) == (1.0, 1.0)
    assert friction_wrench([[0.0, 0.0, 0.0]], F_MAX, ARM).tolist() == [[0.0, 0.0, 0.0]]


def test_box_materials_validate() -> None:
    with pytest.raises(ValueError, match="shapes"):
        BoxMaterials(np.ones(2), np.ones(3), 0.7)
    with pytest.raises(ValueError, match="> 0"):
        BoxMaterials(np.array([0.4, -1.0]), np.ones(2), 0.7)
    with pytest.raises(ValueError, match="bumper"):
        BoxMaterials.uniform(2, 0.4, 0.4, math.nan)


def _free_box(twist: tuple[float, float, float]) -> PushWorld:
    sc = Scenario(boxes=(Placement("b1", 2.0, 2.6),), goals=(Placement("d1", 0.5, 0.5),),
                  assignment=(("b1", "d1"),), robot=(0.5, 4.5, 0.0))
    world = PushWorld(sc)
    body = world._boxes[0]
    body.velocity, body.angular_velocity = twist[:2], twist[2]
    return world


@pytest.mark.parametrize("twist", [(0.5, 0.0, 0.0), (0.0, 0.0, 6.0), (0.4, 0.1, 3.0),
                                   (0.2, -0.3, -8.0)])
def test_a_sliding_box_decelerates_as_the_ellipsoid_says(twist: tuple[float, ...]) -> None:
    """One 5 ms step of a free box: its velocity change is the ellipsoid's wrench."""
    spec = BoxSpec()
    world = _free_box(twist)
    world.step(DriveCommand(0.0, 0.0), 1)
    body = world._boxes[0]
    dt, g = world.params.dt, world.params.gravity
    f = friction_wrench([twist], spec.floor_friction * spec.mass * g, ARM)[0]
    dv = np.array([*body.velocity, body.angular_velocity]) - np.array(twist)
    expected = f * dt / np.array([spec.mass, spec.mass, body.moment])
    np.testing.assert_allclose(dv, expected, rtol=1e-6, atol=1e-9)


def test_a_resting_box_falls_asleep() -> None:
    """Writing joint limits wakes bodies: the model writes only on change, so boxes sleep."""
    world = _free_box((0.3, 0.0, 2.0))
    world.step(DriveCommand(0.0, 0.0), 400)  # 2 s: stops within 0.1 s, sleeps 0.5 s later
    assert world._boxes[0].is_sleeping


def test_a_woken_box_gets_coupled_limits_while_pushed_along_an_arc() -> None:
    """A sleeping box hit by the car leaves its resting limits within ``wake_check`` steps."""
    sc = Scenario(boxes=(Placement("b1", 2.0, 1.0 + 0.30 + 0.075 + 0.2),),
                  goals=(Placement("d1", 0.5, 0.5),), assignment=(("b1", "d1"),),
                  robot=(2.0, 1.0, math.pi / 2))
    world = PushWorld(sc)
    world.step(DriveCommand(0.0, 0.0), 200)  # 1 s: the box falls asleep
    assert world._boxes[0].is_sleeping and world.floor.split[0] == (1.0, 1.0)
    for _ in range(30):  # 0.2 m to the box, then an arc at the planner's 1.55 m radius
        world.step(DriveCommand(0.3, math.atan(0.29 / 1.55)), 20)
    force, torque = world.floor.split[0]
    assert world.contacts().bumper[0]
    assert force > 0.99 and torque < 0.1  # sliding: nearly no resistance to turning
