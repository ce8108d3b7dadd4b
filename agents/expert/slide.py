"""Delivery that anticipates the slide: stop a push where the box will come to rest.

When the car stops, the box goes on: with the car while it brakes (at most the car's
2.5 m/s^2, less than the floor's ``mu g`` of 3-5 m/s^2, so the box stays on the bumper), and
on its own against floor friction (``v^2 / (2 mu g)``) if the floor decelerates it less. With the
MuSHR VESC deadband the car cannot creep up to its stop below 0.263 m/s, so a box delivered
to the planned pose comes to rest 1-3 cm beyond it. :class:`SlideEstimate` starts from the
floor model's prediction and learns the slide online, from every push of the episode that
ended in a stop (the box's travel along the push heading between the tracker's stop and its
coming to rest); :func:`trim_run` shortens a delivering push by the current estimate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from agents.expert.execution import Run

FloatArray = NDArray[np.float64]
GRAVITY = 9.81


def floor_model_slide(speed: float, floor_friction: float) -> float:
    """Distance [m] a box released at ``speed`` [m/s] slides against ``floor_friction``."""
    return speed * speed / (2.0 * floor_friction * GRAVITY)


@dataclass(slots=True)
class SlideEstimate:
    """Running estimate of the slide [m] after a push ends: prior plus observed slides.

    Attributes:
        prior: The floor model's prediction [m], counted as ``prior_weight`` observations.
        prior_weight: How many observations the prior is worth.
        limit: The estimate is clipped to ``[0, limit]`` [m].
        observed: The slides measured so far this episode [m].
    """

    prior: float
    prior_weight: float = 1.0
    limit: float = 0.05
    observed: list[float] = field(default_factory=list)

    @property
    def value(self) -> float:
        """The current estimate [m]."""
        total = self.prior * self.prior_weight + sum(self.observed)
        est = total / (self.prior_weight + len(self.observed))
        return float(min(max(est, 0.0), self.limit))

    def observe(self, slide: float) -> None:
        """Add one measured slide [m] (a box's travel after the stop along the push)."""
        if math.isfinite(slide):
            self.observed.append(float(min(max(slide, -self.limit), 2.0 * self.limit)))


@dataclass(frozen=True, slots=True)
class PendingSlide:
    """A push that just stopped: its box, the box's planned end pose, how much was cut.

    Attributes:
        box: Index of the pushed box.
        planned: The box's planned end pose ``(3,)`` (the segment's, before any trim).
        heading: The push heading at the end [rad].
        t: When the tracker stopped [s].
        trimmed: How much shorter than planned the push was driven [m].
        delivers: Whether the push was meant to leave the box at its goal.
    """

    box: int
    planned: FloatArray
    heading: float
    t: float
    trimmed: float = 0.0
    delivers: bool = False

    def slide(self, box_now: FloatArray) -> float:
        """The slide [m] this push needed: the cut plus the box's overshoot of its plan.

        The overshoot is measured along the push heading from the planned end pose to the
        box at rest, so latency and the stop's own travel count as slide too.
        """
        d = np.asarray(box_now[:2]) - self.planned[:2]
        over = float(d[0] * math.cos(self.heading) + d[1] * math.sin(self.heading))
        return self.trimmed + over


def trim_run(run: Run, distance: float, keep: float = 0.002) -> Run:
    """``run`` ending ``distance`` [m] earlier along its path (at least ``keep`` [m] left).

    The end pose is interpolated on the last chord; the box path is cut the same way.
    """
    poses = run.poses
    if distance <= 0.0 or len(poses) < 2:
        return run
    step = np.hypot(*np.diff(poses[:, :2], axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(step)])
    end = max(float(arc[-1]) - distance, min(keep, float(arc[-1])))
    k = int(np.searchsorted(arc, end, side="right"))
    k = min(max(k, 1), len(poses) - 1)
    frac = 0.0 if step[k - 1] <= 0.0 else (end - arc[k - 1]) / step[k - 1]
    cut = _cut(poses, k, frac)
    box = None if run.box_path is None else _cut(run.box_path, k, frac)
    return Run(cut, run.direction, run.segment, box, run.last_of_segment)


def _cut(path: FloatArray, k: int, frac: float) -> FloatArray:
    """``path[:k]`` plus the pose ``frac`` of the way from ``path[k - 1]`` to ``path[k]``."""
    a, b = path[k - 1], path[k]
    yaw = a[2] + frac * math.remainder(float(b[2] - a[2]), 2.0 * math.pi)
    last = np.array([a[0] + frac * (b[0] - a[0]), a[1] + frac * (b[1] - a[1]), yaw])
    return np.vstack([path[:k], last[None, :]])
