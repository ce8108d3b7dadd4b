"""Push stability in the simulation against the quasi-static line-contact analysis.

The pymunk world is driven directly (no planner): a box starts on (or just ahead of) the
flat bumper and the car drives a steady arc of 2 m at 0.3 m/s. Theory:
:mod:`relopush_gym.sim.push_mechanics` (Lynch & Mason 1996 with the ellipsoidal limit surface).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pytest

from relopush_gym.sim.physics import PushWorld
from relopush_gym.sim.push_mechanics import BumperPush, min_stable_radius, sticks
from relopush_gym.sim.state import DriveCommand
from relopush_gym.specs import BoxSpec, CarSpec
from relopush_gym.tasks.scenario import Placement, Scenario

CAR = CarSpec(max_steer=1.2)  # tight test arcs need more than the MPC's 0.45 rad
SPEED, DISTANCE = 0.3, 2.0
PLANNER_RADIUS = 1.55  # the paper's push-stable radius (steer 0.185 rad)


@dataclass(frozen=True)
class PushOutcome:
    """Where the box ended, in the car frame."""

    slide: float  # largest lateral displacement from its start along the bumper [m]
    turn: float  # largest |yaw| relative to the car, mod 90 deg [rad]
    contact: bool  # touching the bumper at the end
    on: bool  # ... with its centre in front of the bumper


def push(radius: float, offset: float = 0.0, yaw: float = 0.0,
         distance: float = DISTANCE, box_spec: BoxSpec | None = None) -> PushOutcome:
    """Push a box (centre ``offset`` left of the car's axis, turned by ``yaw``) along an arc.

    ``radius`` > 0 turns left, ``math.inf`` drives straight. The car heads +y from
    (2, 1), so the car frame's left is world -x.
    """
    half_extent = 0.075 * (abs(math.cos(yaw)) + abs(math.sin(yaw)))
    box = Placement("b1", 2.0 - offset, 1.0 + CAR.front + half_extent + 0.001, math.pi / 2 + yaw)
    sc = Scenario(boxes=(box,), goals=(Placement("d1", 0.5, 0.5),), assignment=(("b1", "d1"),),
                  robot=(2.0, 1.0, math.pi / 2), car=CAR, box_spec=box_spec or BoxSpec())
    world = PushWorld(sc)
    steer = 0.0 if math.isinf(radius) else math.copysign(math.atan(CAR.wheelbase / abs(radius)),
                                                         radius)
    slide = turn = 0.0
    lat = offset
    for _ in range(round(distance / SPEED * 10)):
        world.step(DriveCommand(SPEED, steer), 20)
        s = world.state()
        x, y, heading = s.robot
        lat = -math.sin(heading) * (s.boxes[0, 0] - x) + math.cos(heading) * (s.boxes[0, 1] - y)
        rel = (s.boxes[0, 2] - heading + math.pi / 4) % (math.pi / 2) - math.pi / 4
        slide, turn = max(slide, abs(lat - offset)), max(turn, abs(rel))
    contact = bool(world.contacts().bumper[0])
    return PushOutcome(slide, turn, contact, contact and abs(lat) < CAR.half_width)


def _sim_min_radius(holds: Callable[[float], bool], lo: float = 0.3, hi: float = 1.0,
                    tol: float = 0.005) -> float:
    assert holds(hi) and not holds(lo)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if holds(mid) else (mid, hi)
    return hi


def test_smallest_push_radius_matches_the_quasi_static_analysis() -> None:
    theory = min_stable_radius(BumperPush(CAR, BoxSpec()))
    assert theory == pytest.approx(0.375 / 0.73, rel=1e-4)  # the friction cone binds: d / mu
    stays_on = _sim_min_radius(lambda r: push(r).on)
    sticking = _sim_min_radius(lambda r: push(r).slide < 0.01)
    assert stays_on == pytest.approx(theory, rel=0.2), (stays_on, theory)
    assert sticking == pytest.approx(theory, rel=0.2), (sticking, theory)


def test_lower_bumper_friction_needs_a_wider_arc() -> None:
    """The analysis predicts R_min = d / mu: with mu 0.4 the sim's threshold moves with it."""
    box = BoxSpec(bumper_friction=0.4)
    theory = min_stable_radius(BumperPush(CAR, box))
    assert theory == pytest.approx(0.375 / 0.4, rel=1e-4)
    assert push(1.2 * theory, box_spec=box).slide < 0.01
    assert not push(0.8 * theory, box_spec=box).on


def test_planner_radius_keeps_the_box_on_in_100_of_100_random_pushes() -> None:
    rng = np.random.default_rng(2024)
    offsets = rng.uniform(-0.03, 0.03, 100)
    yaws = rng.uniform(-math.radians(5.0), math.radians(5.0), 100)
    sides = rng.choice([-1.0, 1.0], 100)
    outcomes = [push(side * PLANNER_RADIUS, e, yaw)
                for e, yaw, side in zip(offsets, yaws, sides, strict=True)]
    assert sum(o.on for o in outcomes) == 100
    assert max(o.slide for o in outcomes) < 0.015
    assert sticks(BumperPush(CAR, BoxSpec(), 0.03), PLANNER_RADIUS)


def test_corner_contact_turns_the_box_off_the_bumper() -> None:
    """Only 5.5 cm of the box's face on the bumper's corner: it turns and slides off."""
    corner = CAR.half_width + 0.075 - 0.055
    outcome = push(math.inf, corner, distance=0.9)
    assert not sticks(BumperPush(CAR, BoxSpec(), corner), math.inf)
    assert not outcome.contact and outcome.turn > math.radians(20.0), outcome


@pytest.mark.parametrize("offset", [0.10, 0.13, 0.14, 0.145, 0.16])
def test_straight_push_holds_exactly_while_the_centre_is_in_front_of_the_bumper(
        offset: float) -> None:
    """Theory: a straight push sticks iff the contact covers the box centre (|e| <= 0.1425)."""
    theory = sticks(BumperPush(CAR, BoxSpec(), offset), math.inf)
    assert theory == (offset <= CAR.half_width)
    outcome = push(math.inf, offset, distance=0.9)
    assert (outcome.slide < 0.001 and outcome.turn < math.radians(0.5)) == theory, outcome
    assert (outcome.turn > math.radians(20.0) and not outcome.contact) == (not theory), outcome
