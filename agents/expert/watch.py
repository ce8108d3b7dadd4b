"""What the expert's closed loop watches: the pushed box on the bumper and every other box.

:class:`BoxWatch` holds where each box is expected to be (its pose when the current plan was
made, or where a push left it) and tells a bystander moved from a box still coasting after
its push; :func:`push_departure` tells a pushed box that left the bumper or drifted from its
planned path. :class:`~agents.expert.controller.ExpertController` turns their findings into
re-plans.
"""

from __future__ import annotations

import logging

import numpy as np
from numpy.typing import NDArray

from agents.expert.config import ExpertConfig
from agents.expert.execution import Run, box_in_car_frame, drift_from_path
from relopush_gym.geometry import yaw_error_mod
from relopush_gym.sim.state import WorldState

logger = logging.getLogger(__name__)
FloatArray = NDArray[np.float64]


class BoxWatch:
    """The boxes' expected poses ``(N, 3)`` and the last seen ones, for re-plan decisions.

    Args:
        config: The tolerances (``bystander_tolerance``, ``yaw_tolerance``, ``settle_step``,
            ``settle_time_s``).
    """

    def __init__(self, config: ExpertConfig) -> None:
        self.config = config
        self.expected = np.zeros((0, 3))
        self._prev = np.zeros((0, 3))
        self._coasting, self._coast_since = -1, 0.0

    def reset(self, boxes: FloatArray) -> None:
        """A new episode: every box is expected where it is now."""
        self.rebase(boxes)
        self._prev = self.expected.copy()

    def rebase(self, boxes: FloatArray) -> None:
        """A new plan from ``boxes``: expect every box there, none coasting."""
        self.expected = np.array(boxes, dtype=np.float64)
        self._coasting = -1

    def released(self, box: int, pose: FloatArray, t: float) -> None:
        """Box ``box`` left the bumper at its push's end at time ``t`` [s], at ``pose``."""
        self.expected[box] = pose
        self._coasting, self._coast_since = box, t

    def remember(self, boxes: FloatArray) -> None:
        """The boxes seen this step (for :meth:`moving` and coasting next step)."""
        self._prev = np.array(boxes, dtype=np.float64)

    def moving(self, boxes: FloatArray) -> bool:
        """Whether any box moved more than ``settle_step`` since the last step."""
        if self._prev.shape != boxes.shape:
            return False
        return bool(np.abs(boxes - self._prev).max(initial=0.0) > self.config.settle_step)

    def bystander(self, world: WorldState, active: int) -> bool:
        """Whether a box other than ``active`` (-1: none) moved or turned from where expected.

        Args:
            world: The current world.
            active: Index of the box being pushed (its motion is the push's), or -1.
        """
        self._follow_coasting(world)
        moved = np.hypot(*(world.boxes[:, :2] - self.expected[:, :2]).T)
        turned = yaw_error_mod(world.boxes[:, 2], self.expected[:, 2])
        if active >= 0:
            moved[active] = turned[active] = 0.0
        cfg = self.config
        hit = bool((moved > cfg.bystander_tolerance).any() or (turned > cfg.yaw_tolerance).any())
        if hit:
            logger.debug("bystander: box %d moved %.3f m, robot %s", int(moved.argmax()),
                         moved.max(), world.robot)
        return hit

    def _follow_coasting(self, world: WorldState) -> None:
        """A box just released from a push is expected where it comes to rest.

        A released box slides on for a few centimetres (its momentum against floor
        friction, more with a late command), so until it first stops (or ``settle_time_s``
        passes) its motion is its own push's follow-through, not a bystander moved; where it
        stops is checked against its goal as usual.
        """
        i = self._coasting
        if i < 0 or self._prev.shape != world.boxes.shape:
            return
        step = float(np.abs(world.boxes[i] - self._prev[i]).max())
        if step > self.config.settle_step and \
                world.t - self._coast_since < self.config.settle_time_s:
            self.expected[i] = world.boxes[i]
        else:
            self._coasting = -1


def push_departure(world: WorldState, run: Run, index: int, box: int, contact: float,
                   config: ExpertConfig) -> tuple[str | None, float]:
    """Whether the pushed box left the plan at the tracker's ``index`` into ``run``.

    Args:
        world: The current world.
        run: The push run being driven (``box_path`` set).
        index: The tracker's pose index in ``run``.
        box: Index of the pushed box.
        contact: Distance from the rear axle to a box centre on the bumper [m].
        config: ``contact_gap``, ``contact_lateral``, ``yaw_tolerance``, ``drift_tolerance``.

    Returns:
        ``("contact" | "drift" | None, box drift from its planned pose [m])``.
    """
    assert run.box_path is not None
    i = min(index, len(run.box_path) - 1)
    err = drift_from_path(world.boxes[box], run.box_path, i)
    planned = box_in_car_frame(run.poses[i], run.box_path[i])
    if abs(planned[0] - contact) < 0.02:  # the plan has the box on the bumper here
        local = box_in_car_frame(world.robot, world.boxes[box])
        turned = yaw_error_mod(world.boxes[box, 2] - world.robot[2],
                               run.box_path[i, 2] - run.poses[i, 2])
        if (local[0] - contact > config.contact_gap or abs(local[1]) > config.contact_lateral
                or turned > config.yaw_tolerance):
            return "contact", err
    return ("drift" if err > config.drift_tolerance else None), err
