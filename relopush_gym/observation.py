"""Observation spaces and encoders for the three observation modes (pure functions).

* ``"state"``: one float32 vector ``robot (6) + per box [box (4), goal (4)]``.
* ``"goal"``: a Dict for goal-conditioned RL (SB3 HER): ``observation`` = robot + boxes,
  ``achieved_goal`` = boxes, ``desired_goal`` = goals.
* ``"pixels"``: a top-down ``(H, W, 3)`` uint8 image (drawn by :mod:`relopush_gym.render`).

Robot features: ``x, y [m], cos yaw, sin yaw, speed [m/s], steer [rad]``. A cube looks the
same every quarter turn, so a box or goal is ``x, y [m], cos 4th, sin 4th``: continuous, and
equal for yaws 90 degrees apart. All bounds are finite: positions lie within the workspace
+-0.1 m (bodies cannot leave the walls), the measured speed is clipped to +-2 max_speed.
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from relopush_gym.config import EnvConfig
from relopush_gym.state import WorldState

#: Features per robot and per box or goal.
ROBOT_DIM, BOX_DIM = 6, 4


def box_features(poses: np.ndarray) -> np.ndarray:
    """``(N, 3)`` cube poses to float32 ``(N, 4)`` features ``x, y, cos 4th, sin 4th``."""
    p = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    out = np.empty((len(p), 4), dtype=np.float32)
    out[:, :2] = p[:, :2]
    four = 4.0 * p[:, 2]
    out[:, 2] = np.cos(four)
    out[:, 3] = np.sin(four)
    return out


def robot_features(state: WorldState, cfg: EnvConfig) -> np.ndarray:
    """Float32 ``(6,)`` robot features; the speed is clipped to the observation bound."""
    x, y, yaw = state.robot.tolist()
    v = min(max(state.speed, -2.0 * cfg.max_speed), 2.0 * cfg.max_speed)
    return np.array([x, y, math.cos(yaw), math.sin(yaw), v, state.steer], dtype=np.float32)


def _bounds(cfg: EnvConfig, n_boxes: int, margin: float = 0.1
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Low/high of the robot features and of every box's features.

    ``margin`` [m] beyond the walls only absorbs contact overlaps; centres cannot get there.
    """
    w, h, m = cfg.workspace_width, cfg.workspace_height, margin
    r_lo = [-m, -m, -1.0, -1.0, -2.0 * cfg.max_speed, -cfg.max_steer]
    r_hi = [w + m, h + m, 1.0, 1.0, 2.0 * cfg.max_speed, cfg.max_steer]
    b_lo, b_hi = np.array([-m, -m, -1.0, -1.0]), np.array([w + m, h + m, 1.0, 1.0])
    return np.array([r_lo, r_hi]), np.tile(b_lo, n_boxes), np.tile(b_hi, n_boxes)


def _box(lo: np.ndarray, hi: np.ndarray) -> spaces.Box:
    return spaces.Box(lo.astype(np.float32), hi.astype(np.float32), dtype=np.float32)


def pixel_shape(cfg: EnvConfig) -> tuple[int, int, int]:
    """``(H, W, 3)`` of pixel observations."""
    return (round(cfg.workspace_height * cfg.pixel_scale),
            round(cfg.workspace_width * cfg.pixel_scale), 3)


def observation_space(cfg: EnvConfig, n_boxes: int) -> spaces.Space:
    """The observation space of ``cfg.obs_mode`` for ``n_boxes`` boxes."""
    robot, b_lo, b_hi = _bounds(cfg, n_boxes)
    if cfg.obs_mode == "pixels":
        return spaces.Box(0, 255, pixel_shape(cfg), dtype=np.uint8)
    if cfg.obs_mode == "goal":
        return spaces.Dict({
            "observation": _box(np.concatenate([robot[0], b_lo]), np.concatenate([robot[1], b_hi])),
            "achieved_goal": _box(b_lo, b_hi),
            "desired_goal": _box(b_lo, b_hi),
        })
    pair_lo = np.concatenate([b_lo.reshape(n_boxes, 4)] * 2, axis=1).ravel()
    pair_hi = np.concatenate([b_hi.reshape(n_boxes, 4)] * 2, axis=1).ravel()
    return _box(np.concatenate([robot[0], pair_lo]), np.concatenate([robot[1], pair_hi]))


def state_vector(robot: np.ndarray, boxes: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """The ``"state"`` observation from robot ``(6,)``, box and goal features ``(N, 4)``."""
    return np.concatenate([robot, np.concatenate([boxes, goals], axis=1).ravel()])


def goal_dict(robot: np.ndarray, boxes: np.ndarray, goals: np.ndarray) -> dict[str, np.ndarray]:
    """The ``"goal"`` observation from robot ``(6,)``, box and goal features ``(N, 4)``."""
    achieved = boxes.ravel()
    return {
        "observation": np.concatenate([robot, achieved]),
        "achieved_goal": achieved.copy(),
        "desired_goal": goals.ravel().copy(),
    }
