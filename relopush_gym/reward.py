"""Goal errors, success and reward terms (pure, vectorised over any leading batch shape).

Everything goal-related is computed from the float32 box/goal features of
:mod:`relopush_gym.observation` (``x, y, cos 4th, sin 4th`` per box), so the env's reward is
bit-identical to ``compute_reward(achieved_goal, desired_goal, info)`` as SB3's HER requires.

Reward types:

* ``sparse``: ``reward_goals = -(fraction of boxes not at their goal)``, 0 when solved.
* ``dense``: ``reward_distance = -distance_weight * mean_i(pos_err_i + yaw_weight *
  yaw_err_i)`` plus ``reward_success = success_bonus`` when solved; in the ``"state"`` and
  ``"pixels"`` modes also ``reward_approach = -approach_weight * (bumper-centre distance to the
  nearest box not at its goal)`` and ``reward_wall = -wall_penalty`` while the car touches a
  wall. In ``"goal"`` mode these two robot terms are 0, because HER relabels rewards from
  goals alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from relopush_gym.config import EnvConfig
from relopush_gym.observation import box_features


def goal_errors(achieved: np.ndarray, desired: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-box position error [m] and yaw error mod 90 degrees [rad].

    Args:
        achieved: ``(..., 4N)`` box features.
        desired: ``(..., 4N)`` goal features.

    Returns:
        Two ``(..., N)`` float64 arrays.
    """
    a = np.asarray(achieved, dtype=np.float64)
    d = np.asarray(desired, dtype=np.float64)
    a = a.reshape(*a.shape[:-1], -1, 4)
    d = d.reshape(*d.shape[:-1], -1, 4)
    pos = np.hypot(a[..., 0] - d[..., 0], a[..., 1] - d[..., 1])
    # angle between the 4*yaw unit vectors, divided by 4: the yaw error modulo 90 degrees
    cross = a[..., 3] * d[..., 2] - a[..., 2] * d[..., 3]
    dot = a[..., 2] * d[..., 2] + a[..., 3] * d[..., 3]
    yaw = np.abs(np.arctan2(cross, dot)) / 4.0
    return pos, yaw


def boxes_at_goal(pos_err: np.ndarray, yaw_err: np.ndarray, cfg: EnvConfig) -> np.ndarray:
    """``(..., N)`` bool: within ``position_tolerance`` and ``yaw_tolerance``."""
    return (pos_err <= cfg.position_tolerance) & (yaw_err <= cfg.yaw_tolerance)


def goal_reward_terms(
    pos_err: np.ndarray, yaw_err: np.ndarray, at_goal: np.ndarray, cfg: EnvConfig
) -> dict[str, np.ndarray]:
    """The reward terms that depend on the goals only, each of shape ``(...)``.

    Args:
        pos_err: ``(..., N)`` position errors [m] from :func:`goal_errors`.
        yaw_err: ``(..., N)`` yaw errors [rad].
        at_goal: ``(..., N)`` bool from :func:`boxes_at_goal`.
        cfg: Reward type and weights.
    """
    n = pos_err.shape[-1]  # sums divided by n rather than .mean(): same value, less overhead
    if cfg.reward_type == "sparse":
        return {"reward_goals": -(1.0 - np.count_nonzero(at_goal, axis=-1) / n)}
    return {
        "reward_distance": -cfg.distance_weight * (pos_err + cfg.yaw_weight * yaw_err).sum(
            axis=-1) / n,
        "reward_success": np.where(at_goal.all(axis=-1), cfg.success_bonus, 0.0),
    }


def total_reward(terms: dict[str, np.ndarray]) -> np.ndarray:
    """Sum of reward terms, always in the same order (so batched and single sums agree)."""
    total: np.ndarray = np.float64(0.0)  # type: ignore[assignment]
    for value in terms.values():
        total = total + value
    return total


def goal_reward(achieved: np.ndarray, desired: np.ndarray, cfg: EnvConfig) -> np.ndarray:
    """The reward of goal features ``(..., 4N)`` (this is ``compute_reward``), shape ``(...)``."""
    pos, yaw = goal_errors(achieved, desired)
    return total_reward(goal_reward_terms(pos, yaw, boxes_at_goal(pos, yaw, cfg), cfg))


@dataclass(frozen=True, slots=True)
class GoalStatus:
    """Everything goal-related about one set of box poses.

    The env caches it while the boxes rest (most steps: Coulomb floor friction stops them
    exactly), since it is a pure function of the poses and the goals.

    Attributes:
        features: ``(N, 4)`` float32 box features (:func:`~.observation.box_features`).
        pos_err: ``(N,)`` position errors [m].
        yaw_err: ``(N,)`` yaw errors mod 90 degrees [rad].
        at_goal: ``(N,)`` bool.
        n_at_goal: Number of boxes at their goal.
        terms: The goal reward terms as floats.
        reward: Their sum (equal to ``compute_reward`` of the features).
        todo_xy: ``(M, 2)`` centres [m] of the boxes not at their goal.
    """

    features: np.ndarray
    pos_err: np.ndarray
    yaw_err: np.ndarray
    at_goal: np.ndarray
    n_at_goal: int
    terms: dict[str, float]
    reward: float
    todo_xy: np.ndarray


def goal_status(box_poses: np.ndarray, goal_features: np.ndarray, cfg: EnvConfig
                ) -> GoalStatus:
    """Evaluate ``(N, 3)`` box poses against ``(4N,)`` float32 goal features."""
    feats = box_features(box_poses)
    pos, yaw = goal_errors(feats.ravel(), goal_features)
    at = boxes_at_goal(pos, yaw, cfg)
    terms = goal_reward_terms(pos, yaw, at, cfg)
    return GoalStatus(feats, pos, yaw, at, int(np.count_nonzero(at)),
                      {k: float(v) for k, v in terms.items()}, float(total_reward(terms)),
                      box_poses[~at, :2])


def robot_reward_terms(
    bumper_xy: tuple[float, float], todo_xy: np.ndarray, car_wall: bool, cfg: EnvConfig,
) -> dict[str, float]:
    """The dense terms that depend on the robot (0 in sparse and in ``"goal"`` mode).

    Args:
        bumper_xy: Centre of the bumper face [m].
        todo_xy: ``(M, 2)`` centres of the boxes not at their goal [m].
        car_wall: Whether the car touches a wall.
        cfg: Weights.
    """
    if cfg.reward_type == "sparse" or cfg.obs_mode == "goal":
        return {"reward_approach": 0.0, "reward_wall": 0.0}
    near = float(np.hypot(todo_xy[:, 0] - bumper_xy[0], todo_xy[:, 1] - bumper_xy[1]).min()
                 ) if len(todo_xy) else 0.0
    return {
        "reward_approach": -cfg.approach_weight * near,
        "reward_wall": -cfg.wall_penalty if car_wall else 0.0,
    }
