"""Domain randomization and sensing/actuation noise for sim-to-real tests (off by default).

:class:`Randomization` is the resolved, frozen setting; the env builds it from its
``EnvConfig`` kwargs (a preset name plus per-field overrides, all JSON-able) and calls three
hooks:

* at reset, :meth:`Randomization.materials` draws per-episode box masses and floor / bumper
  friction from ``env.np_random`` (after the scenario, so layouts do not change);
* at every reset and step, :meth:`Randomization.observe` adds Gaussian pose noise to what the
  observation reports (the world itself, rewards and success stay exact);
* at every step, a :class:`CommandDelay` FIFO delays the drive command by whole control steps.

The VESC deadband acts inside the physics step (``PhysicsParams.speed_deadband``). Nothing is
drawn from the generator for a disabled part, so with everything off the env is
bit-identical to one without this module. Values and sources: docs/env.md ("Noise and domain
randomization").
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np

from relopush_gym.sim.friction import BoxMaterials
from relopush_gym.sim.state import DriveCommand, WorldState
from relopush_gym.specs import BoxSpec

Range = tuple[float, float]

#: The MuSHR VESC driver raises any ``0 < |erpm| < 900`` to 920 erpm; with the uw-nano gain of
#: 3500 erpm per m/s that is ``|v| < 0.257 -> 0.263 m/s``. Below 0.05 m/s the hardware
#: adapter sends 0 (physics_and_reliability.md section 3 and H4). ``(zero, bump, bump_to)``.
VESC_DEADBAND = (0.05, 900.0 / 3500.0, 920.0 / 3500.0)


@dataclass(frozen=True, slots=True)
class Randomization:
    """What is randomized, and how much (SI units; None / 0 / False = off).

    Attributes:
        floor_friction: Uniform range of each box's floor coefficient, drawn per box.
        bumper_friction: Uniform range of the box-bumper coefficient, drawn once per episode.
        box_mass: Uniform range of each box's mass [kg], drawn per box.
        position_noise: Std of the Gaussian noise on every reported x and y [m].
        yaw_noise: Std of the Gaussian noise on every reported yaw [rad].
        action_latency: Control steps between an action and its effect (a FIFO).
        vesc_deadband: Apply :data:`VESC_DEADBAND` to the car's speed.
        noisy_state_source: The state source (``EnvStateSource``: what the expert plans on)
            reads the noisy poses of the observation instead of the true world state.
    """

    floor_friction: Range | None = None
    bumper_friction: Range | None = None
    box_mass: Range | None = None
    position_noise: float = 0.0
    yaw_noise: float = 0.0
    action_latency: int = 0
    vesc_deadband: bool = False
    noisy_state_source: bool = False

    def __post_init__(self) -> None:
        for name in ("floor_friction", "bumper_friction", "box_mass"):
            object.__setattr__(self, name, _as_range(name, getattr(self, name)))
        for name in ("position_noise", "yaw_noise"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not 0 <= v < math.inf:
                raise ValueError(f"{name}={v!r} must be a finite number >= 0")
        lat = self.action_latency
        if isinstance(lat, bool) or not isinstance(lat, int) or not 0 <= lat <= 100:
            raise ValueError(f"action_latency={lat!r} must be an integer in 0..100")
        for name in ("vesc_deadband", "noisy_state_source"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name}={getattr(self, name)!r} must be true or false")

    @classmethod
    def resolve(cls, preset: str | None, overrides: dict[str, Any]) -> Randomization:
        """A preset (or none) with the non-None ``overrides`` applied.

        Raises:
            ValueError: Unknown preset or a bad value (named).
        """
        if preset is not None and preset not in PRESETS:
            raise ValueError(f"randomization={preset!r}; expected None or one of "
                             f"{sorted(PRESETS)}")
        base = PRESETS[preset] if preset is not None else cls()
        return dataclasses.replace(base, **{k: v for k, v in overrides.items() if v is not None})

    @property
    def speed_deadband(self) -> tuple[float, float, float] | None:
        """The physics' motor deadband, or None."""
        return VESC_DEADBAND if self.vesc_deadband else None

    def materials(self, spec: BoxSpec, n_boxes: int,
                  rng: np.random.Generator) -> BoxMaterials | None:
        """Per-episode box materials, or None when no material is randomized.

        Draw order (only for enabled ranges): floor friction ``(N,)``, bumper friction,
        mass ``(N,)``; the others keep ``spec``'s values.
        """
        if self.floor_friction is None and self.bumper_friction is None and self.box_mass is None:
            return None
        mu = (rng.uniform(*self.floor_friction, n_boxes) if self.floor_friction is not None
              else np.full(n_boxes, spec.floor_friction))
        bumper = (float(rng.uniform(*self.bumper_friction)) if self.bumper_friction is not None
                  else spec.bumper_friction)
        mass = (rng.uniform(*self.box_mass, n_boxes) if self.box_mass is not None
                else np.full(n_boxes, spec.mass))
        return BoxMaterials(mass, mu, bumper)

    def observe(self, state: WorldState, rng: np.random.Generator) -> WorldState:
        """``state`` as the sensors report it: ``state`` itself when noise is off.

        Draws one ``(N + 1, 3)`` standard-normal block (car first, then the boxes) per call.
        """
        if self.position_noise == 0.0 and self.yaw_noise == 0.0:
            return state
        poses = np.vstack([state.robot, state.boxes])
        scale = np.array([self.position_noise, self.position_noise, self.yaw_noise])
        poses = poses + rng.standard_normal(poses.shape) * scale
        poses[:, 2] = (poses[:, 2] + math.pi) % (2.0 * math.pi) - math.pi
        return WorldState.trusted(state.t, poses[0], state.speed, state.steer, poses[1:])


class CommandDelay:
    """A FIFO that delays drive commands by ``steps`` control steps (zeros at first)."""

    def __init__(self, steps: int) -> None:
        self._queue: deque[DriveCommand] = deque([DriveCommand(0.0, 0.0)] * steps)

    def push(self, command: DriveCommand) -> DriveCommand:
        """Enqueue ``command`` and return the one due now (``command`` when ``steps`` is 0)."""
        self._queue.append(command)
        return self._queue.popleft()


def _as_range(name: str, value: Any) -> Range | None:
    if value is None:
        return None
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r} must be a [low, high] pair of numbers") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
        raise ValueError(f"{name}={value!r} must satisfy 0 < low <= high (finite)")
    return lo, hi


#: Named settings (``gym.make(..., randomization="real_robot")``); see docs/env.md.
PRESETS: dict[str, Randomization] = {
    "real_robot": Randomization(
        floor_friction=(0.3, 0.5),  # unmeasured floor: nominal 0.4 +- 25 %
        bumper_friction=(0.62, 0.84),  # the paper's "~0.73" (sandpaper) +- 15 %
        box_mass=(0.40, 0.48),  # the paper's 0.44 kg +- 9 %
        position_noise=0.002,  # overhead motion capture (OptiTrack / VRPN at 360 Hz)
        yaw_noise=0.01,
        action_latency=1,  # 50 Hz controller + mux + VESC smoothing: < one 0.1 s step
        vesc_deadband=True,
        noisy_state_source=True,  # the real expert plans on the motion-capture poses
    ),
}
