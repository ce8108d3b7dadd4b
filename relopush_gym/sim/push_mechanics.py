"""Quasi-static stability of a box on the flat bumper (Lynch & Mason 1996), pure functions.

A box held against a flat pusher by a line contact *sticks* to it when the wrench needed to
move it with the pusher's twist lies in the contact's composite friction cone. Quasi-statically
that wrench is the floor's limit-surface wrench, reversed; with the ellipsoidal limit surface
of :mod:`.friction` it points along ``(vx, vy, c^2 w)`` in the box frame (x into the box,
normal to the contact face; origin at the box centre). A line contact on the face ``x = -s/2``
over ``y in [y1, y2]`` with friction ``mu`` can transmit exactly the wrenches ``(Fx, Fy, T)``
with

* ``Fx > 0`` and ``|Fy| <= mu Fx`` (the friction cone), and
* a centre of pressure ``y_p = -(T + s/2 Fy) / Fx`` inside ``[y1, y2]``.

For the car turning with radius ``R`` about its rear-axle ICR (positive: left) and a box
whose centre sits at ``(d, e)`` in the car frame (``d = front + s/2``, yaw aligned), the box
moves with ``w = v / R`` and centre velocity ``v (1 - e / R, d / R)``, so the required wrench
is proportional to ``(R - e, d, c^2)`` (times ``sign(R)``). :func:`sticks` tests that;
:func:`min_stable_radius` finds the smallest ``|R|`` that sticks. The derivation and its
comparison with the simulation are in docs/physics.md (section "Push stability").

The floor coefficient cancels: it scales the required wrench but not its direction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from relopush_gym.sim.friction import SQUARE_TORQUE_ARM
from relopush_gym.specs import BoxSpec, CarSpec, contact_offset


@dataclass(frozen=True, slots=True)
class BumperPush:
    """A box against the car's bumper.

    Attributes:
        car: The car (bumper half width, bumper position ``front``).
        box: The box (side, bumper friction).
        offset: Lateral position ``e`` of the box centre in the car frame [m] (left > 0).
    """

    car: CarSpec
    box: BoxSpec
    offset: float = 0.0

    @property
    def depth(self) -> float:
        """``d``: rear axle to the box centre along the car's axis [m]."""
        return contact_offset(self.car, self.box)

    @property
    def contact(self) -> tuple[float, float]:
        """Ends ``(y1, y2)`` of the bumper-face contact in the box frame [m] (may be empty)."""
        half, hw, e = self.box.size / 2.0, self.car.half_width, self.offset
        return max(-hw, e - half) - e, min(hw, e + half) - e


def sticks(push: BumperPush, radius: float) -> bool:
    """Whether the box sticks to the bumper while the car turns with ``radius`` [m].

    Args:
        push: The box on the bumper.
        radius: Signed rear-axle turning radius (left > 0); ``math.inf`` drives straight.
    """
    y1, y2 = push.contact
    if y2 <= y1:
        return False
    s, mu = push.box.size, push.box.bumper_friction
    c2 = (SQUARE_TORQUE_ARM * s) ** 2
    if math.isinf(radius):
        fx, fy, torque = 1.0, 0.0, 0.0
    else:
        sign = math.copysign(1.0, radius)
        fx, fy, torque = sign * (radius - push.offset), sign * push.depth, sign * c2
    if fx <= 0.0 or abs(fy) > mu * fx:
        return False
    y_p = -(torque + s / 2.0 * fy) / fx
    return y1 <= y_p <= y2


def min_stable_radius(push: BumperPush, r_max: float = 100.0, tol: float = 1e-6) -> float:
    """Smallest left-turn radius [m] at which the box sticks, by bisection.

    Stability is monotone in ``R`` above the bound for a box with its centre on the bumper.

    Raises:
        ValueError: The box does not stick even at ``r_max``.
    """
    if not sticks(push, r_max):
        raise ValueError(f"box does not stick at radius {r_max} m: {push}")
    lo, hi = max(push.offset, 0.0), r_max
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if sticks(push, mid) else (mid, hi)
    return hi
