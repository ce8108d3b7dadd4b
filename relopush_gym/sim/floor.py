"""The boxes' floor-friction joints in pymunk and their per-step limits (docs/physics.md).

Each box has a ``PivotJoint`` at its centre and a ``GearJoint`` to the static body, both with
``max_bias = 0`` (they resist velocity only: friction, not a spring). :meth:`FloorJoints.update`
sets their force and torque limits from each awake box's twist with the ellipsoidal limit
surface (:func:`relopush_gym.sim.friction.limit_split`). Called through pymunk's cffi binding
(``pymunk._chipmunk.lib``, pinned with pymunk 7.4), like the rest of the substep loop.
"""

from __future__ import annotations

import math

import pymunk
from pymunk._chipmunk import lib as _cp

from relopush_gym.sim.friction import limit_split


class FloorJoints:
    """The friction joints of every box of one world, in box order.

    Args:
        space: The world's Space (joints are added to it).
        rest_speed: Twist size ``n`` [m/s] below which a box sticks; the Space's sleep idle
            speed, so that a box about to fall asleep holds the resting limits.
    """

    def __init__(self, space: pymunk.Space, rest_speed: float) -> None:
        self._space = space
        self._rest = rest_speed
        self._joints: list[tuple[pymunk.Body, pymunk.Constraint, pymunk.Constraint, float,
                                 float]] = []
        self.split: list[tuple[float, float]] = []  # the fractions last written, per box
        self._ptrs: list[tuple[object, object, object, float, float]] = []

    def add(self, body: pymunk.Body, max_force: float, arm: float) -> None:
        """Join ``body`` to the floor with force limit ``max_force`` [N], torque arm ``arm`` [m]."""
        static = self._space.static_body
        slide = pymunk.PivotJoint(static, body, (0.0, 0.0), (0.0, 0.0))
        spin = pymunk.GearJoint(static, body, 0.0, 1.0)
        slide.max_bias, slide.max_force = 0.0, max_force
        spin.max_bias, spin.max_force = 0.0, max_force * arm
        self._space.add(slide, spin)
        self._joints.append((body, slide, spin, max_force, arm))
        self.split.append((1.0, 1.0))
        self._bind()

    def _bind(self) -> None:
        self._ptrs = [(b._body, s._constraint, g._constraint, f, a)
                      for b, s, g, f, a in self._joints]

    def __getstate__(self) -> dict[str, object]:
        state = dict(self.__dict__)
        del state["_ptrs"]  # cffi pointers; rebuilt from the unpickled objects
        return state

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        self._bind()

    def awake(self) -> list[int]:
        """Indices of the boxes Chipmunk is simulating (not asleep)."""
        sleeping = _cp.cpBodyIsSleeping
        return [i for i, p in enumerate(self._ptrs) if not sleeping(p[0])]

    def update(self, awake: list[int]) -> None:
        """Set the limits of boxes ``awake`` from their current twists.

        A limit is only written when it changes: Chipmunk wakes a joint's bodies on every
        write, which would keep resting boxes from ever falling asleep.
        """
        last, ptrs, rest = self.split, self._ptrs, self._rest
        for i in awake:
            body, slide, spin, f_max, arm = ptrs[i]
            vel = _cp.cpBodyGetVelocity(body)
            split = limit_split(math.hypot(vel.x, vel.y),
                                arm * abs(_cp.cpBodyGetAngularVelocity(body)), rest)
            if split != last[i]:
                last[i] = split
                _cp.cpConstraintSetMaxForce(slide, f_max * split[0])
                _cp.cpConstraintSetMaxForce(spin, f_max * arm * split[1])
