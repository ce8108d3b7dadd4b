"""Box-floor friction: the ellipsoidal limit surface of a uniformly loaded square (pure).

A box sliding on the floor with twist ``(vx, vy, w)`` (velocity of its centre [m/s] and yaw
rate [rad/s]) feels the Coulomb friction integrated over its footprint. The set of all such
wrenches is the *limit surface*; for a uniformly loaded square of side ``s`` it is bounded by

* ``f_max = mu m g`` in pure translation, and
* ``tau_max = mu m g c`` in pure spin, with ``c = s (sqrt 2 + ln(1 + sqrt 2)) / 6 = 0.3826 s``
  (the mean distance of the footprint from its centre).

The ellipsoidal approximation (Goyal, Ruina & Papadopoulos 1991; Lee & Cutkosky 1991; used
by Lynch & Mason 1996) is ``(f / f_max)^2 + (tau / tau_max)^2 = 1`` with the twist normal to
it, which gives, for ``n = sqrt(|v|^2 + c^2 w^2)``,

    f = -f_max v / n,        tau = -f_max c^2 w / n.

So a box that slides while turning slowly (an arc push) resists turning with only
``f_max c (c |w| / n)``, a small fraction of ``tau_max``. Derivation, the choice against a
grid of support points and measurements: docs/physics.md.

:func:`limit_split` is the scalar kernel that the physics substep loop calls per awake box;
:func:`friction_wrench` is the same model vectorised over ``(N, 3)`` twists (analysis,
tests). Both share :data:`REST_SPEED`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from relopush_gym.geometry import FloatArray

#: ``c / s`` of a uniformly loaded square: its mean distance from the centre per side length.
SQUARE_TORQUE_ARM = (math.sqrt(2.0) + math.log(1.0 + math.sqrt(2.0))) / 6.0

#: Below this ``n = sqrt(|v|^2 + c^2 w^2)`` [m/s] a box counts as resting (sticking): any
#: wrench with ``|f| <= f_max`` and ``|tau| <= tau_max`` holds it (the ellipsoid's bounding
#: box, so breakaway is up to sqrt(2) too strong in combined loading; sliding is exact).
#: The physics passes its sleep idle speed, which is this value by default.
REST_SPEED = 0.005


@dataclass(frozen=True, slots=True)
class BoxMaterials:
    """Per-episode friction-relevant properties of the boxes (SI units).

    Attributes:
        mass: ``(N,)`` box masses [kg].
        floor_friction: ``(N,)`` box-floor Coulomb coefficients.
        bumper_friction: Box-bumper Coulomb coefficient (one bumper surface).
    """

    mass: FloatArray
    floor_friction: FloatArray
    bumper_friction: float

    def __post_init__(self) -> None:
        m = np.asarray(self.mass, dtype=np.float64)
        mu = np.asarray(self.floor_friction, dtype=np.float64)
        if m.ndim != 1 or m.shape != mu.shape:
            raise ValueError(f"BoxMaterials: mass {m.shape} and floor_friction {mu.shape} "
                             "must be equal 1-D shapes")
        if not (np.isfinite(m).all() and (m > 0).all() and np.isfinite(mu).all()
                and (mu > 0).all()):
            raise ValueError(f"BoxMaterials: masses {m.tolist()} and floor frictions "
                             f"{mu.tolist()} must be finite and > 0")
        b = self.bumper_friction
        if not (math.isfinite(b) and b > 0):
            raise ValueError(f"BoxMaterials.bumper_friction must be finite and > 0, got {b}")
        object.__setattr__(self, "mass", m)
        object.__setattr__(self, "floor_friction", mu)

    @classmethod
    def uniform(cls, n: int, mass: float, floor_friction: float,
                bumper_friction: float) -> BoxMaterials:
        """``n`` identical boxes."""
        return cls(np.full(n, float(mass)), np.full(n, float(floor_friction)),
                   float(bumper_friction))


def limit_split(speed: float, spin: float, rest_speed: float = REST_SPEED
                ) -> tuple[float, float]:
    """Fractions of ``f_max`` for the force limit and of ``f_max c`` for the torque limit.

    Args:
        speed: ``|v|`` of the box centre [m/s].
        spin: ``c |w|`` [m/s], the yaw rate times the torque arm.
        rest_speed: Resting threshold on ``n`` [m/s].

    Returns:
        ``(|v| / n, c |w| / n)`` on the ellipsoid, or ``(1, 1)`` when resting (``n <
        rest_speed``) or non-finite (Chipmunk aborts on a NaN limit; the world's
        state check raises ``PhysicsDivergence`` instead).
    """
    n = math.sqrt(speed * speed + spin * spin)
    if not rest_speed <= n < math.inf:
        return 1.0, 1.0
    return speed / n, spin / n


def friction_wrench(twists: ArrayLike, max_force: ArrayLike, arm: ArrayLike) -> FloatArray:
    """Floor friction wrenches ``(fx, fy, tau)`` [N, N, N m] of sliding boxes (vectorised).

    Args:
        twists: ``(N, 3)`` twists ``(vx, vy, w)`` of the box centres [m/s, m/s, rad/s].
        max_force: ``f_max = mu m g`` [N], scalar or ``(N,)``.
        arm: Torque arm ``c`` [m] (0.3826 x side), scalar or ``(N,)``.

    Returns:
        ``(N, 3)`` wrenches opposing the twists on the ellipsoidal limit surface; rows of
        resting boxes (``n <`` :data:`REST_SPEED`) are 0 (static friction is then whatever
        holds the box, up to the limits).
    """
    t = np.atleast_2d(np.asarray(twists, dtype=np.float64))
    f = np.broadcast_to(np.asarray(max_force, dtype=np.float64), t.shape[:1])
    c = np.broadcast_to(np.asarray(arm, dtype=np.float64), t.shape[:1])
    n = np.sqrt(t[:, 0] ** 2 + t[:, 1] ** 2 + (c * t[:, 2]) ** 2)
    scale = np.where(n < REST_SPEED, 0.0, f / np.where(n < REST_SPEED, 1.0, n))
    return -np.stack([scale * t[:, 0], scale * t[:, 1], scale * c * c * t[:, 2]], axis=1)


def uniform_square_wrench(twists: ArrayLike, max_force: float, size: float,
                          grid: int = 200) -> FloatArray:
    """The exact limit surface of a uniformly loaded square, by a ``grid x grid`` quadrature.

    The reference the ellipsoid is measured against (tests, docs/physics.md): each cell
    carries ``max_force / grid^2`` of Coulomb friction opposing its own velocity.

    Args:
        twists: ``(N, 3)`` twists of the box centres.
        max_force: ``mu m g`` [N].
        size: Side length [m].
        grid: Cells per side.

    Returns:
        ``(N, 3)`` wrenches ``(fx, fy, tau)``.
    """
    t = np.atleast_2d(np.asarray(twists, dtype=np.float64))
    u = ((np.arange(grid) + 0.5) / grid - 0.5) * size
    px, py = (a.ravel() for a in np.meshgrid(u, u))
    vx = t[:, 0:1] - t[:, 2:3] * py[None, :]
    vy = t[:, 1:2] + t[:, 2:3] * px[None, :]
    sp = np.hypot(vx, vy)
    sp = np.where(sp == 0.0, 1.0, sp)
    ux, uy = vx / sp, vy / sp
    k = max_force / px.size
    return -k * np.stack([ux.sum(1), uy.sum(1), (px * uy - py * ux).sum(1)], axis=1)
