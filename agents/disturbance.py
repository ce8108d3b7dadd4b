"""A disturbance for robustness runs: knock the pushed box off the bumper once per episode."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from agents.expert import ReloPushExpert
from relopush_gym.geometry import to_world


@dataclass(frozen=True, slots=True)
class Disturbance:
    """Knock the pushed box off the bumper once per episode: a probe of the closed loop.

    When the expert is ``at_fraction`` of the way through its ``push``-th push (counted from
    0 over the episode), the box is moved to ``(ahead, +-lateral)`` in the car's rear-axle
    frame, off the bumper; the side alternates with the episode number and falls back to the
    other side when the first is outside the walls.

    Attributes:
        push: Which push to disturb.
        at_fraction: Progress through that push's run when it happens.
        ahead: Where the box goes, ahead of the rear axle [m] (contact is at 0.375).
        lateral: Sideways offset [m] (the bumper's half width is 0.1425).
    """

    push: int = 0
    at_fraction: float = 0.5
    ahead: float = 0.48
    lateral: float = 0.16


@dataclass(slots=True)
class Knocker:
    """Applies a :class:`Disturbance` from the step loop; remembers whether it happened."""

    spec: Disturbance
    side: float
    seen: list[Any] = field(default_factory=list)
    done: bool = False

    def __call__(self, env: gym.Env, policy: ReloPushExpert) -> None:
        """Call before every env step; moves the box once, at the chosen push and progress."""
        progress = policy.push_progress
        if self.done or progress is None:
            return
        segment, fraction = progress
        if not any(s is segment for s in self.seen):
            self.seen.append(segment)
        if len(self.seen) - 1 != self.spec.push or fraction < self.spec.at_fraction:
            return
        base: Any = env.unwrapped
        world = base.world_state
        index = [b.name for b in base.scenario.boxes].index(str(segment.box))
        for side in (self.side, -self.side):
            xy = to_world(world.robot, [[self.spec.ahead, side * self.spec.lateral]])[0, 0]
            try:
                base.displace_box(index, np.array([xy[0], xy[1], world.boxes[index, 2]]))
            except ValueError:
                continue
            self.done = True
            return
