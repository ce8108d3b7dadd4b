"""The env's per-step bookkeeping of the boxes against their goals (state between steps).

:class:`BoxScorer` keeps what the pure functions of :mod:`.reward` need from the previous
step: the boxes' last poses (for their speeds, part of "at rest"), the goal status cached
while the boxes do not move (most steps: resting pymunk bodies sleep), and the potentials
of the shaping terms.
"""

from __future__ import annotations

import numpy as np

from relopush_gym.envs.config import EnvConfig
from relopush_gym.envs.observation import box_features, goal_features
from relopush_gym.envs.reward import (
    GoalStatus,
    approach_potential,
    box_potential,
    goal_status,
    pushing_poses,
)
from relopush_gym.sim.state import WorldState
from relopush_gym.specs import contact_offset


class BoxScorer:
    """Goals, goal status, box rates and shaping potentials of one env's episode.

    Args:
        config: The env's config (tolerances, weights, ``discount``, ``control_dt``).
    """

    def __init__(self, config: EnvConfig) -> None:
        self.config = config
        n = config.box_count
        self.goal_poses = np.zeros((n, 3))
        self.goal_feat = np.zeros((n, 4), dtype=np.float32)
        self.desired = np.zeros(5 * n, dtype=np.float32)
        self._offset = contact_offset(config.car, config.box_spec)
        self._status: GoalStatus | None = None
        self._status_key = b""
        self._cached: tuple[float, np.ndarray] = (0.0, np.zeros((0, 3)))
        self._prev_boxes = np.zeros((n, 3))
        self._phi = (0.0, 0.0)

    def start(self, goal_poses: np.ndarray) -> None:
        """A new episode with ``(N, 3)`` goal poses."""
        self.goal_poses = goal_poses
        self.goal_feat = box_features(goal_poses)
        self.desired = goal_features(self.goal_feat, np.ones(len(goal_poses), dtype=bool))
        self._status, self._phi = None, (0.0, 0.0)

    @property
    def potentials(self) -> tuple[float, float]:
        """``(Phi_box, Phi_app)`` of the last step (both 0 at success)."""
        return self._phi

    def box_rates(self, state: WorldState, first: bool) -> tuple[np.ndarray, np.ndarray]:
        """Mean centre speed [m/s] and yaw rate [rad/s] of each box over the last step."""
        prev = state.boxes if first else self._prev_boxes
        self._prev_boxes = state.boxes
        if first or np.array_equal(prev, state.boxes):  # resting (asleep) boxes: most steps
            zero = np.zeros(len(state.boxes))
            return zero, zero.copy()
        d = state.boxes - prev
        dt = self.config.control_dt
        turn = np.abs((d[:, 2] + np.pi) % (2.0 * np.pi) - np.pi)
        return np.hypot(d[:, 0], d[:, 1]) / dt, turn / dt

    def status(self, state: WorldState, settled: np.ndarray) -> GoalStatus:
        """Goal status, box potential and pushing poses; cached while the boxes rest."""
        key = state.boxes.tobytes() + settled.tobytes()
        if self._status is None or key != self._status_key:
            cfg = self.config
            g = goal_status(box_features(state.boxes), self.goal_feat, settled, cfg)
            todo = ~g.in_tolerance
            push = pushing_poses(state.boxes[todo], self.goal_poses[todo], self._offset)
            self._status, self._status_key = g, key
            self._cached = (box_potential(g, cfg), push)
        return self._status

    def shaping(self, state: WorldState, g: GoalStatus, first: bool) -> dict[str, float]:
        """Potential-based terms ``discount * Phi(s') - Phi(s)``, ``Phi(terminal) = 0``."""
        phi_box, push = self._cached
        phi = (0.0, 0.0) if g.success else (
            phi_box, approach_potential(state.robot, push, self.config))
        gamma, prev = self.config.discount, self._phi
        self._phi = phi
        if first:
            return {"reward_progress": 0.0, "reward_approach": 0.0}
        return {"reward_progress": gamma * phi[0] - prev[0],
                "reward_approach": gamma * phi[1] - prev[1]}
