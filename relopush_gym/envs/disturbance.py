"""Nudges: a Gymnasium wrapper that moves a random box now and then (the robustness axis).

A real floor has people, cables and a car that brushes boxes. :class:`NudgeWrapper` moves a
random box by a random distance and turn at random simulated times, the same way for every
policy, so robustness is measured on one footing for the expert and the learners:

* the times: the first nudge after ``interval`` seconds drawn uniformly, then every
  ``interval`` again (a fresh draw each time);
* the nudge: a box drawn uniformly, moved ``distance`` metres in a uniform direction and
  turned ``angle`` radians (both ranges drawn uniformly, the turn's sign too), left at rest;
  a nudge that would put the box outside the walls, into another box or into the car is
  drawn again (up to ``tries`` times; then skipped and counted as such).

It is seeded: ``reset(seed=s)`` reseeds its own generator from ``s`` (the env's generator is
left alone, so the episode's layout and materials do not change). Each step's ``info`` gets
``"nudges"`` (how many so far this episode) and, on the step a nudge happened,
``"nudge"``: ``{"t", "box", "dx", "dy", "dyaw"}`` (seconds, index, metres, radians).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from relopush_gym.geometry import outside_depth, polygons_overlap_depth, square_corners
from relopush_gym.tasks.scenario import robot_corners

Range = tuple[float, float]


@dataclass(frozen=True, slots=True)
class NudgeConfig:
    """What a nudge is and how often it comes (SI units).

    Attributes:
        distance: Uniform range of the move [m].
        angle: Uniform range of the turn's magnitude [rad] (its sign is drawn too).
        interval: Uniform range of the simulated time between nudges [s].
        tries: Draws per nudge before it is skipped (every draw blocked).
        clearance: A nudged box must stay this far clear of the car and other boxes [m].
    """

    distance: Range = (0.03, 0.05)
    angle: Range = (0.0, 0.0)
    interval: Range = (20.0, 40.0)
    tries: int = 20
    clearance: float = 0.005

    def __post_init__(self) -> None:
        for name in ("distance", "angle", "interval"):
            lo, hi = (float(v) for v in getattr(self, name))
            if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo <= hi):
                raise ValueError(f"NudgeConfig.{name}={getattr(self, name)!r} must be "
                                 "0 <= low <= high (finite)")
            object.__setattr__(self, name, (lo, hi))
        if self.interval[0] <= 0.0:
            raise ValueError("NudgeConfig.interval must be > 0")
        if self.tries < 1:
            raise ValueError(f"NudgeConfig.tries must be >= 1, got {self.tries}")

    def to_json(self) -> dict[str, Any]:
        """The settings as a JSON-able dict."""
        return asdict(self)


class NudgeWrapper(gym.Wrapper):
    """Moves a random box at random simulated times (see the module docstring).

    Args:
        env: A ReloPush env (its unwrapped env has ``world_state``, ``scenario`` and
            ``displace_box``).
        config: The nudges.
        seed: Seed of the wrapper's generator until a ``reset(seed=...)`` reseeds it.
    """

    def __init__(self, env: gym.Env, config: NudgeConfig | None = None,
                 seed: int | None = None) -> None:
        super().__init__(env)
        self.config = config or NudgeConfig()
        self._rng = np.random.default_rng(seed)
        self._next_t = math.inf
        self.nudges: list[dict[str, float]] = []
        self.skipped = 0

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        """Reset the env and the nudge schedule (``seed`` reseeds the wrapper's generator)."""
        obs, info = self.env.reset(seed=seed, options=options)
        if seed is not None:
            self._rng = np.random.default_rng([int(seed), 0x4E554447])
        self.nudges, self.skipped = [], 0
        self._next_t = self._t() + self._interval()
        info["nudges"] = 0
        return obs, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Step the env; nudge a box first when its time has come."""
        event = self._nudge() if self._t() >= self._next_t else None
        obs, reward, terminated, truncated, info = self.env.step(action)
        info["nudges"] = len(self.nudges)
        if event is not None:
            info["nudge"] = event
        return obs, float(reward), terminated, truncated, info

    def _t(self) -> float:
        return float(self.env.unwrapped.world_state.t)  # type: ignore[attr-defined]

    def _interval(self) -> float:
        return float(self._rng.uniform(*self.config.interval))

    def _nudge(self) -> dict[str, float] | None:
        """Move one box (drawn again while blocked); the event, or None when skipped."""
        base: Any = self.env.unwrapped
        self._next_t = self._t() + self._interval()
        world, cfg = base.world_state, self.config
        for _ in range(cfg.tries):
            box = int(self._rng.integers(len(world.boxes)))
            dist = float(self._rng.uniform(*cfg.distance))
            way = float(self._rng.uniform(-math.pi, math.pi))
            turn = float(self._rng.uniform(*cfg.angle)) * float(self._rng.choice([-1.0, 1.0]))
            pose = world.boxes[box] + [dist * math.cos(way), dist * math.sin(way), turn]
            if self._fits(base, world, box, pose):
                base.displace_box(box, pose)
                event = {"t": float(world.t), "box": float(box), "dx": float(pose[0] -
                         world.boxes[box, 0]), "dy": float(pose[1] - world.boxes[box, 1]),
                         "dyaw": turn}
                self.nudges.append(event)
                return event
        self.skipped += 1
        return None

    def _fits(self, base: Any, world: Any, box: int, pose: np.ndarray) -> bool:
        """Whether ``pose`` keeps box ``box`` inside the walls and clear of everything."""
        sc = base.scenario
        square = square_corners(pose, sc.box_spec.size)[0]
        ws = sc.workspace
        if float(outside_depth(square[None], ws.width, ws.height)[0]) > 0.0:
            return False
        grown = square_corners(pose, sc.box_spec.size + 2.0 * self.config.clearance)[0]
        others = [square_corners(world.boxes[k], sc.box_spec.size)[0]
                  for k in range(len(world.boxes)) if k != box]
        car = robot_corners(world.robot[None], sc.car)[0]
        return all(polygons_overlap_depth(grown, o) <= 0.0 for o in [*others, car])
