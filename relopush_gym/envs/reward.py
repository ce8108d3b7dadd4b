"""Goal errors, success and reward terms (pure, vectorised over any leading batch shape).

A box *counts* when it is within ``position_tolerance`` and ``yaw_tolerance`` (mod 90 deg)
of its goal **and** settled: at rest and clear of the car (``GoalTolerance``). Goal errors
come from the float32 features of :mod:`relopush_gym.envs.observation`, so in the goal modes the
env's reward is bit-identical to ``compute_reward(achieved_goal, desired_goal, info)``.

Reward types (every term is reported in ``info`` under its name):

* ``sparse``: ``reward_goals = -(fraction of boxes that do not count)``, 0 when solved.
* ``dense``, goal modes (``"goal"``, ``"ego_goal"``): a function of the goals alone, as HER
  needs: ``reward_distance = -distance_weight * mean_i(pos_i + yaw_weight * yaw_i)`` and
  ``reward_success = success_bonus`` when every box counts.
* ``dense``, other modes: potential-based shaping (Ng, Harada and Russell 1999),
  ``F = discount * Phi(s') - Phi(s)`` with ``Phi(terminal) = 0``, which leaves the optimal
  policy of the sparse task unchanged:

  - ``reward_progress`` from ``Phi_box = -progress_weight * mean_i(pos_i + yaw_weight yaw_i)``;
  - ``reward_approach`` from ``Phi_app = -approach_weight * min_i d_i`` over the boxes not in
    tolerance, ``d_i`` the distance of the rear axle from box i's pushing pose (behind the
    box, facing its goal) plus ``yaw_weight`` times the heading error;
  - ``reward_success = success_bonus`` on success and ``reward_wall = -wall_penalty`` while
    the car touches a wall.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from relopush_gym.envs.config import EnvConfig
from relopush_gym.envs.observation import GOAL_DIM


def pose_errors(a: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position error [m] and yaw error mod 90 degrees [rad] of ``(..., N, >=4)`` features."""
    pos = np.hypot(a[..., 0] - d[..., 0], a[..., 1] - d[..., 1])
    # angle between the 4*yaw unit vectors, divided by 4: the yaw error modulo 90 degrees
    cross = a[..., 3] * d[..., 2] - a[..., 2] * d[..., 3]
    dot = a[..., 2] * d[..., 2] + a[..., 3] * d[..., 3]
    return pos, np.abs(np.arctan2(cross, dot)) / 4.0


def goal_errors(achieved: np.ndarray, desired: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-box position error [m], yaw error [rad] and settled flag of HER goal features.

    Args:
        achieved: ``(..., 5N)`` box features ``x, y, cos 4th, sin 4th, settled``.
        desired: ``(..., 5N)`` goal features (their last entry is 1).

    Returns:
        Three ``(..., N)`` arrays (float64, float64, bool).
    """
    a = np.asarray(achieved, dtype=np.float64)
    d = np.asarray(desired, dtype=np.float64)
    a = a.reshape(*a.shape[:-1], -1, GOAL_DIM)
    d = d.reshape(*d.shape[:-1], -1, GOAL_DIM)
    pos, yaw = pose_errors(a, d)
    return pos, yaw, a[..., 4] >= 0.5


def in_tolerance(pos_err: np.ndarray, yaw_err: np.ndarray, cfg: EnvConfig) -> np.ndarray:
    """``(..., N)`` bool: within ``position_tolerance`` and ``yaw_tolerance``."""
    return (pos_err <= cfg.position_tolerance) & (yaw_err <= cfg.yaw_tolerance)


def mean_error(pos_err: np.ndarray, yaw_err: np.ndarray, cfg: EnvConfig) -> np.ndarray:
    """``(...)`` mean over boxes of ``pos + yaw_weight * yaw`` [m] (0 without boxes)."""
    n = max(pos_err.shape[-1], 1)  # sum / n rather than .mean(): same value, less overhead
    out: np.ndarray = (pos_err + cfg.yaw_weight * yaw_err).sum(axis=-1) / n
    return out


def goal_reward_terms(pos_err: np.ndarray, yaw_err: np.ndarray, counts: np.ndarray,
                      cfg: EnvConfig) -> dict[str, np.ndarray]:
    """The goal-only reward terms (the whole reward of the goal modes), each ``(...)``.

    Args:
        pos_err: ``(..., N)`` position errors [m].
        yaw_err: ``(..., N)`` yaw errors [rad].
        counts: ``(..., N)`` bool, in tolerance and settled.
        cfg: Reward type and weights.
    """
    n = max(counts.shape[-1], 1)
    if cfg.reward_type == "sparse":
        return {"reward_goals": -(1.0 - np.count_nonzero(counts, axis=-1) / n)}
    success = np.where(counts.all(axis=-1), cfg.success_bonus, 0.0)
    if not cfg.goal_mode:
        return {"reward_success": success}
    return {"reward_distance": -cfg.distance_weight * mean_error(pos_err, yaw_err, cfg),
            "reward_success": success}


def total_reward(terms: Mapping[str, np.ndarray | float]) -> np.ndarray:
    """Sum of reward terms, always in the same order (so batched and single sums agree)."""
    total: np.ndarray = np.float64(0.0)  # type: ignore[assignment]
    for value in terms.values():
        total = total + value
    return total


def goal_reward(achieved: np.ndarray, desired: np.ndarray, cfg: EnvConfig) -> np.ndarray:
    """The reward of HER goal features ``(..., 5N)`` (this is ``compute_reward``), ``(...)``."""
    pos, yaw, settled = goal_errors(achieved, desired)
    counts = in_tolerance(pos, yaw, cfg) & settled
    return total_reward(goal_reward_terms(pos, yaw, counts, cfg))


def pushing_poses(boxes: np.ndarray, goals: np.ndarray, offset: float) -> np.ndarray:
    """``(M, 3)`` rear-axle pushing poses: ``offset`` [m] behind each box, facing its goal."""
    d = goals[:, :2] - boxes[:, :2]
    heading = np.arctan2(d[:, 1], d[:, 0])
    return np.column_stack([boxes[:, 0] - offset * np.cos(heading),
                            boxes[:, 1] - offset * np.sin(heading), heading])


def approach_potential(robot: np.ndarray, push_poses: np.ndarray, cfg: EnvConfig) -> float:
    """``Phi_app = -approach_weight * min_i d_i`` (0 without poses).

    ``d_i`` [m] is the rear axle's distance from pushing pose i plus ``yaw_weight`` times the
    heading error [rad].
    """
    if not len(push_poses):
        return 0.0
    # a scalar loop: at most nine poses, called every step, and numpy's per-call overhead
    # on such tiny arrays cost the env ~15 % of its steps/s
    x, y, yaw = robot.tolist()
    w, two_pi, best = cfg.yaw_weight, 2.0 * math.pi, math.inf
    for px, py, heading in push_poses.tolist():
        err = abs((yaw - heading + math.pi) % two_pi - math.pi)
        best = min(best, math.hypot(px - x, py - y) + w * err)
    return -cfg.approach_weight * best


@dataclass(frozen=True, slots=True)
class GoalStatus:
    """Everything goal-related about one world state.

    Attributes:
        features: ``(N, 4)`` float32 box features (:func:`~.observation.box_features`).
        pos_err: ``(N,)`` position errors [m].
        yaw_err: ``(N,)`` yaw errors mod 90 degrees [rad].
        in_tolerance: ``(N,)`` bool, pose within the tolerances.
        settled: ``(N,)`` bool, at rest and clear of the car.
        counts: ``(N,)`` bool, both (the box is delivered).
        n_counted: Number of boxes that count.
        terms: The goal reward terms as floats.
    """

    features: np.ndarray
    pos_err: np.ndarray
    yaw_err: np.ndarray
    in_tolerance: np.ndarray
    settled: np.ndarray
    counts: np.ndarray
    n_counted: int
    terms: dict[str, float]

    @property
    def success(self) -> bool:
        """Whether every box counts."""
        return self.n_counted == len(self.counts)


def goal_status(features: np.ndarray, goal_features: np.ndarray, settled: np.ndarray,
                cfg: EnvConfig) -> GoalStatus:
    """Evaluate ``(N, 4)`` float32 box features against ``(N, 4)`` goal features."""
    pos, yaw = pose_errors(features.astype(np.float64), goal_features.astype(np.float64))
    # the same float64 values as goal_errors on the float32 HER features
    inside = in_tolerance(pos, yaw, cfg)
    counts = inside & settled
    terms = goal_reward_terms(pos, yaw, counts, cfg)
    return GoalStatus(features, pos, yaw, inside, settled, counts,
                      int(np.count_nonzero(counts)), {k: float(v) for k, v in terms.items()})


def box_potential(status: GoalStatus, cfg: EnvConfig) -> float:
    """``Phi_box = -progress_weight * mean_i(pos_i + yaw_weight * yaw_i)``."""
    return -cfg.progress_weight * float(mean_error(status.pos_err, status.yaw_err, cfg))
