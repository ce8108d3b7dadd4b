"""The policy-side stop: a speed command inside a deadband is sent as an exact stop.

The Reach and Push success tests need the car at rest (``|speed| < rest_speed``, 0.01 m/s),
and the env's measured speed is the commanded one once the speed ramp has reached it, so "at
rest" means ``|a0| < 0.01``: a Gaussian policy (std 0.6) samples that on about 1 % of its
steps, and a deterministic one must output its mean inside that sliver. A policy trained
with ``stop_below = b`` sends every ``|a0| < b`` as ``a0 = 0`` (the car's real VESC treats
small commands the same way, see ``agents.car.safety``). The mapping is part of the
*policy*: :class:`StopBelow` applies it during training, and ``agents.policies`` applies it
when the saved model acts (its ``.json`` records ``stop_below``), so evaluation runs the
env unchanged, with its own success test.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

__all__ = ["Chain", "StopBelow", "StopWrapper", "stop_action", "stop_wrapper"]


def stop_action(action: np.ndarray, below: float) -> np.ndarray:
    """``action`` with its speed entries (``[..., 0]``) inside ``(-below, below)`` set to 0."""
    out = np.array(action, copy=True)
    if below > 0.0:
        speed = out[..., 0]
        speed[np.abs(speed) < below] = 0.0
    return out


class StopBelow(gym.ActionWrapper):
    """Send the speed command ``a0`` as exactly 0 when ``|a0| < below`` (action units)."""

    def __init__(self, env: gym.Env, below: float) -> None:
        super().__init__(env)
        if not 0.0 <= below < 1.0:
            raise ValueError(f"stop_below must be in [0, 1), got {below}")
        self.below = float(below)

    def action(self, action: np.ndarray) -> np.ndarray:
        """The mapped action."""
        return stop_action(action, self.below)


@dataclass(frozen=True)
class StopWrapper:
    """Picklable :class:`StopBelow` factory (SubprocVecEnv-safe)."""

    below: float

    def __call__(self, env: gym.Env) -> gym.Env:
        """``env`` in a :class:`StopBelow`."""
        return StopBelow(env, self.below)


@dataclass(frozen=True)
class Chain:
    """Picklable composition of env wrappers, applied first to last (None entries skipped)."""

    wrappers: tuple[Callable[[gym.Env], gym.Env] | None, ...]

    def __call__(self, env: gym.Env) -> gym.Env:
        """``env`` in every wrapper."""
        for wrap in self.wrappers:
            if wrap is not None:
                env = wrap(env)
        return env


def stop_wrapper(below: float) -> StopWrapper | None:
    """The factory for ``below`` > 0, else None (no wrapper)."""
    return StopWrapper(below) if below > 0.0 else None
