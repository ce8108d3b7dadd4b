"""Observation spaces and encoders of the box-pushing env (pure functions).

* ``"state"``: one float32 vector ``robot (6) + per box [box (4), goal (4)]`` in world metres.
* ``"goal"``: a Dict for goal-conditioned RL (SB3 HER): ``observation`` = robot + boxes,
  ``achieved_goal`` = per box ``[box (4), settled]``, ``desired_goal`` = per box
  ``[goal (4), 1]``.
* ``"ego"``: a float32 vector of car-relative, normalised features (:func:`ego_vector`).
* ``"ego_goal"``: ``observation`` = the ego features, goals as in ``"goal"``.
* ``"pixels"``: a top-down ``(H, W, 3)`` uint8 image, or a Dict with proprioception.

Robot features: ``x, y [m], cos yaw, sin yaw, speed [m/s], steer [rad]``. A cube looks the
same every quarter turn, so a box or goal is ``x, y [m], cos 4th, sin 4th``: continuous, and
equal for yaws 90 degrees apart. ``settled`` is 1.0 when the box is at rest and clear of the
car (``GoalTolerance``), so HER relabelling sees the whole success test. All bounds are
finite: positions lie within the workspace +-0.1 m (bodies cannot leave the walls), the
measured speed is clipped to +-2 max_speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from relopush_gym.envs.config import EnvConfig
from relopush_gym.sim.state import WorldState

#: Features per robot, per box or goal pose, per HER goal (pose + settled), per ego box.
ROBOT_DIM, BOX_DIM, GOAL_DIM, EGO_BOX_DIM = 6, 4, 5, 13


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


def ego_scale(cfg: EnvConfig) -> float:
    """Length [m] that car-frame offsets are divided by: the room's diagonal plus margins."""
    return math.hypot(cfg.workspace_width, cfg.workspace_height) + 0.4


def ego_robot(state: WorldState, cfg: EnvConfig) -> np.ndarray:
    """Float32 ``(6,)``: room position in [-1, 1], cos/sin yaw, speed and steer in [-1, 1]."""
    x, y, yaw = state.robot.tolist()
    w, h = cfg.workspace_width, cfg.workspace_height
    v = min(max(state.speed / (2.0 * cfg.max_speed), -1.0), 1.0)
    s = min(max(state.steer / cfg.max_steer, -1.0), 1.0)
    return np.array([2.0 * x / w - 1.0, 2.0 * y / h - 1.0, math.cos(yaw), math.sin(yaw), v, s],
                    dtype=np.float32)


def _car_frame(robot: np.ndarray, poses: np.ndarray, scale: float) -> np.ndarray:
    """``(N, 4)``: poses in the car frame, ``x / scale, y / scale, cos 4 dth, sin 4 dth``."""
    x, y, yaw = robot
    c, s = math.cos(yaw), math.sin(yaw)
    d = (poses[:, :2] - (x, y)) / scale
    four = 4.0 * (poses[:, 2] - yaw)
    out = np.empty((len(poses), 4))
    out[:, 0] = c * d[:, 0] + s * d[:, 1]
    out[:, 1] = -s * d[:, 0] + c * d[:, 1]
    out[:, 2], out[:, 3] = np.cos(four), np.sin(four)
    return out


def ego_boxes(state: WorldState, goals: np.ndarray, contact: np.ndarray, cfg: EnvConfig
              ) -> np.ndarray:
    """Float32 ``(N, 13)`` car-relative features of every box.

    Per box: box (4) and goal (4) in the car frame, the goal relative to the box in the car
    frame (dx, dy, cos 4 dth, sin 4 dth), and a car-contact flag.
    """
    n = len(goals)
    both = _car_frame(state.robot, np.concatenate([state.boxes, goals]), ego_scale(cfg))
    box, goal = both[:n], both[n:]
    rel_yaw = 4.0 * (goals[:, 2] - state.boxes[:, 2])
    out = np.empty((n, EGO_BOX_DIM), dtype=np.float32)
    out[:, 0:4], out[:, 4:8] = box, goal
    out[:, 8:10] = goal[:, :2] - box[:, :2]
    out[:, 10], out[:, 11], out[:, 12] = np.cos(rel_yaw), np.sin(rel_yaw), contact
    return out


def goal_features(boxes: np.ndarray, flags: np.ndarray) -> np.ndarray:
    """Flat float32 ``(5N,)`` HER goal features from ``(N, 4)`` features and ``(N,)`` flags."""
    return np.concatenate([boxes, flags.astype(np.float32)[:, None]], axis=1).ravel()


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


def box_space(lo: np.ndarray, hi: np.ndarray) -> spaces.Box:
    """A float32 Box with these bounds."""
    return spaces.Box(np.asarray(lo, np.float32), np.asarray(hi, np.float32), dtype=np.float32)


def pixel_shape(cfg: EnvConfig) -> tuple[int, int, int]:
    """``(H, W, 3)`` of pixel observations (the crop window when ``pixel_crop`` > 0)."""
    if cfg.pixel_crop > 0.0:
        side = max(1, round(cfg.pixel_crop * cfg.pixel_scale))
        return (side, side, 3)
    return (round(cfg.workspace_height * cfg.pixel_scale),
            round(cfg.workspace_width * cfg.pixel_scale), 3)


def proprio(state: WorldState, cfg: EnvConfig) -> np.ndarray:
    """Float32 ``(6,)`` proprioception of the pixel Dict: the ego robot features."""
    return ego_robot(state, cfg)


def pixel_space(cfg: EnvConfig) -> spaces.Space:
    """The ``"pixels"`` space: an image, or ``Dict(pixels, proprio)`` with ``pixel_proprio``."""
    image = spaces.Box(0, 255, pixel_shape(cfg), dtype=np.uint8)
    if not cfg.pixel_proprio:
        return image
    return spaces.Dict({"pixels": image, "proprio": box_space(-np.ones(6), np.ones(6))})


def _her_goals(b_lo: np.ndarray, b_hi: np.ndarray, n: int) -> spaces.Box:
    lo = np.concatenate([b_lo.reshape(n, 4), np.zeros((n, 1))], axis=1).ravel()
    hi = np.concatenate([b_hi.reshape(n, 4), np.ones((n, 1))], axis=1).ravel()
    return box_space(lo, hi)


def observation_space(cfg: EnvConfig, n_boxes: int) -> spaces.Space:
    """The observation space of ``cfg.obs_mode`` for ``n_boxes`` boxes."""
    robot, b_lo, b_hi = _bounds(cfg, n_boxes)
    if cfg.obs_mode == "pixels":
        return pixel_space(cfg)
    ego = box_space(-np.ones(6 + EGO_BOX_DIM * n_boxes), np.ones(6 + EGO_BOX_DIM * n_boxes))
    if cfg.obs_mode == "ego":
        return ego
    if cfg.obs_mode in ("goal", "ego_goal"):
        obs = (ego if cfg.obs_mode == "ego_goal" else
               box_space(np.concatenate([robot[0], b_lo]), np.concatenate([robot[1], b_hi])))
        goals = _her_goals(b_lo, b_hi, n_boxes)
        return spaces.Dict({"observation": obs, "achieved_goal": goals, "desired_goal": goals})
    pair_lo = np.concatenate([b_lo.reshape(n_boxes, 4)] * 2, axis=1).ravel()
    pair_hi = np.concatenate([b_hi.reshape(n_boxes, 4)] * 2, axis=1).ravel()
    return box_space(np.concatenate([robot[0], pair_lo]), np.concatenate([robot[1], pair_hi]))


def state_vector(robot: np.ndarray, boxes: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """The ``"state"`` observation from robot ``(6,)``, box and goal features ``(N, 4)``."""
    return np.concatenate([robot, np.concatenate([boxes, goals], axis=1).ravel()])


def goal_dict(observation: np.ndarray, achieved: np.ndarray, desired: np.ndarray
              ) -> dict[str, np.ndarray]:
    """A HER Dict from the observation vector and the flat goal features."""
    return {"observation": observation, "achieved_goal": achieved.copy(),
            "desired_goal": desired.copy()}


@dataclass(frozen=True, slots=True)
class BoxView:
    """What the observations need to know about the boxes at one step.

    Attributes:
        features: ``(N, 4)`` float32 box features (:func:`box_features`).
        settled: ``(N,)`` bool, at rest and clear of the car.
        contact: ``(N,)`` bool, touching the car.
    """

    features: np.ndarray
    settled: np.ndarray
    contact: np.ndarray


def vector_observation(state: WorldState, boxes: BoxView, goal_poses: np.ndarray,
                       goal_feats: np.ndarray, cfg: EnvConfig,
                       desired: np.ndarray | None = None) -> Any:
    """The ``"state"``, ``"goal"``, ``"ego"`` or ``"ego_goal"`` observation of one step.

    Args:
        state: The world.
        boxes: Box features and flags.
        goal_poses: ``(N, 3)`` goal poses.
        goal_feats: ``(N, 4)`` float32 goal features.
        cfg: ``obs_mode`` and the scales.
        desired: The flat HER goal features of ``goal_feats`` if already computed.
    """
    mode = cfg.obs_mode
    if mode == "state":
        return state_vector(robot_features(state, cfg), boxes.features, goal_feats)
    if desired is None:
        desired = goal_features(goal_feats, np.ones(len(goal_feats), dtype=bool))
    achieved = goal_features(boxes.features, boxes.settled)
    if mode in ("ego", "ego_goal"):
        vec = np.concatenate([ego_robot(state, cfg),
                              ego_boxes(state, goal_poses, boxes.contact, cfg).ravel()])
        return vec if mode == "ego" else goal_dict(vec, achieved, desired)
    observation = np.concatenate([robot_features(state, cfg), boxes.features.ravel()])
    return goal_dict(observation, achieved, desired)
