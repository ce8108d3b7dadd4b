"""ReloPush-Reach: drive the car to a pushing pose in an empty room (a short learning task).

The target is a rear-axle pose ``(x, y, yaw)`` from which the car would push a box (drawn
by :func:`~relopush_gym.tasks.learning.reach_target`); no box is present. The car counts as
arrived when its rear axle is within ``position_tolerance`` of the target, its heading within
``yaw_tolerance`` (the full angle: a pushing pose has one heading) and it is at rest
(``|speed| < rest_speed``). Observations (``obs_mode``):

* ``"state"``: robot (6) + target ``x, y, cos yaw, sin yaw`` (4).
* ``"goal"``: ``observation`` = robot (6); ``achieved_goal`` = the car's ``x, y, cos, sin,
  at rest``; ``desired_goal`` = the target's ``x, y, cos, sin, 1``.
* ``"ego"``: the ego robot features (6) + the target in the car frame (4, normalised).
* ``"ego_goal"``: ``observation`` = the ego features, goals as in ``"goal"``.
* ``"pixels"``: the room with the target drawn as a car outline.

Rewards mirror the push env: sparse ``reward_goals`` (-1 until arrived); dense goal modes
``reward_distance`` and ``reward_success``; dense other modes ``reward_approach`` (potential
``-approach_weight * (distance + yaw_weight * heading error)``, discounted difference),
``reward_success`` and ``reward_wall``.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from relopush_gym.envs.config import ConfigError, EnvConfig
from relopush_gym.envs.observation import box_space, ego_robot, ego_scale, goal_dict, robot_features
from relopush_gym.envs.relopush_env import ReloPushEnv
from relopush_gym.envs.reward import total_reward
from relopush_gym.sim.state import WorldState
from relopush_gym.tasks.learning import TaskParams, reach_target
from relopush_gym.tasks.scenario import Scenario


def pose_goal(pose: np.ndarray, flag: float) -> np.ndarray:
    """Float32 ``(5,)`` ``x, y, cos yaw, sin yaw, flag`` of a rear-axle pose."""
    return np.array([pose[0], pose[1], math.cos(pose[2]), math.sin(pose[2]), flag],
                    dtype=np.float32)


def reach_errors(achieved: np.ndarray, desired: np.ndarray, cfg: EnvConfig
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position error [m], heading error [rad] and arrival flag of ``(..., 5)`` pose goals."""
    a = np.asarray(achieved, dtype=np.float64)
    d = np.asarray(desired, dtype=np.float64)
    pos = np.hypot(a[..., 0] - d[..., 0], a[..., 1] - d[..., 1])
    yaw = np.abs(np.arctan2(a[..., 3] * d[..., 2] - a[..., 2] * d[..., 3],
                            a[..., 2] * d[..., 2] + a[..., 3] * d[..., 3]))
    done = (pos <= cfg.position_tolerance) & (yaw <= cfg.yaw_tolerance) & (a[..., 4] >= 0.5)
    return pos, yaw, done


def reach_terms(achieved: np.ndarray, desired: np.ndarray, cfg: EnvConfig
                ) -> dict[str, np.ndarray]:
    """Goal-only reward terms of ``(..., 5)`` pose goals (the goal modes' whole reward)."""
    pos, yaw, done = reach_errors(achieved, desired, cfg)
    if cfg.reward_type == "sparse":
        return {"reward_goals": np.where(done, 0.0, -1.0)}
    terms = {"reward_success": np.where(done, cfg.success_bonus, 0.0)}
    if cfg.goal_mode:
        terms = {"reward_distance": -cfg.distance_weight * (pos + cfg.yaw_weight * yaw), **terms}
    return terms


class ReloPushReachEnv(ReloPushEnv):
    """Drive to a pushing pose; see the module docstring. Kwargs as :class:`EnvConfig`."""

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        super().__init__(render_mode=render_mode, **kwargs)
        if self.config.scenario != "reach":
            raise ConfigError(f"ReloPushReachEnv needs scenario='reach', got "
                              f"{self.config.scenario!r}")
        self.observation_space = self._space()
        self._target = np.zeros(3)
        self._target_feat = pose_goal(self._target, 1.0)

    def _space(self) -> gym.spaces.Space:
        cfg = self.config
        if cfg.obs_mode == "pixels":
            return self.observation_space
        w, h, m, v = cfg.workspace_width, cfg.workspace_height, 0.1, 2.0 * cfg.max_speed
        robot = box_space(np.array([-m, -m, -1, -1, -v, -cfg.max_steer]),
                          np.array([w + m, h + m, 1, 1, v, cfg.max_steer]))
        pose_lo, pose_hi = np.array([-m, -m, -1.0, -1.0]), np.array([w + m, h + m, 1.0, 1.0])
        goals = box_space(np.append(pose_lo, 0.0), np.append(pose_hi, 1.0))
        ego = box_space(-np.ones(10), np.ones(10))
        if cfg.obs_mode == "ego":
            return ego
        if cfg.obs_mode == "state":
            return box_space(np.concatenate([robot.low, pose_lo]),
                             np.concatenate([robot.high, pose_hi]))
        obs = ego if cfg.obs_mode == "ego_goal" else robot
        return gym.spaces.Dict({"observation": obs, "achieved_goal": goals,
                                "desired_goal": goals})

    @property
    def target(self) -> np.ndarray:
        """The episode's target rear-axle pose ``(x [m], y [m], yaw [rad])`` (a copy)."""
        return self._target.copy()

    def _check_options(self, options: dict[str, Any] | None) -> Scenario | None:
        if options:
            raise ValueError(f"unknown reset options {sorted(options)}; Reach takes none")
        return None

    def _draw_scenario(self) -> Scenario:
        cfg = self.config
        params = TaskParams(0, cfg.goal_distance_min, cfg.goal_distance_max,
                            max_tries=cfg.max_generation_tries)
        start, self._target = reach_target(self.np_random, params, self.workspace, self.car,
                                           self.box_spec)
        self._target_feat = pose_goal(self._target, 1.0)
        self._phi = (0.0, 0.0)  # the approach potential, restarted with every episode
        robot = (float(start[0]), float(start[1]), float(start[2]))
        return Scenario((), (), (), robot, self.workspace, self.car, self.box_spec)

    def _target_pose(self) -> np.ndarray | None:
        return self._target

    def _evaluate(self, state: WorldState, clipped: bool, first: bool = False
                  ) -> tuple[Any, float, bool, dict[str, Any]]:
        assert self._world is not None
        cfg = self.config
        contacts = self._world.contacts()
        achieved = pose_goal(state.robot, float(abs(state.speed) < cfg.rest_speed))
        terms = {k: float(v) for k, v in reach_terms(achieved, self._target_feat, cfg).items()}
        err, yaw, done = reach_errors(achieved, self._target_feat, cfg)
        success = bool(done)
        if cfg.reward_type == "dense" and not cfg.goal_mode:
            terms["reward_approach"] = self._approach(state, success, first)
            terms["reward_wall"] = -cfg.wall_penalty if contacts.car_wall else 0.0
        info = {"is_success": success, "target_position_error": float(err),
                "target_yaw_error": float(yaw), "car_wall_contact": contacts.car_wall,
                "action_clipped": clipped, "physics_diverged": False, **terms}
        return self._reach_obs(state, achieved), float(total_reward(terms)), success, info

    def _approach(self, state: WorldState, success: bool, first: bool) -> float:
        cfg, t = self.config, self._target
        err = abs(math.remainder(float(state.robot[2] - t[2]), 2.0 * math.pi))
        d = float(np.hypot(*(state.robot[:2] - t[:2]))) + cfg.yaw_weight * err
        phi = 0.0 if success else -cfg.approach_weight * d
        prev, self._phi = self._phi[1], (0.0, phi)
        return 0.0 if first else cfg.discount * phi - prev

    def _ego(self, state: WorldState) -> np.ndarray:
        x, y, yaw = state.robot.tolist()
        t, scale = self._target, ego_scale(self.config)
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = t[0] - x, t[1] - y
        rel = [(c * dx + s * dy) / scale, (-s * dx + c * dy) / scale, math.cos(t[2] - yaw),
               math.sin(t[2] - yaw)]
        return np.concatenate([ego_robot(state, self.config), np.array(rel, np.float32)])

    def _reach_obs(self, state: WorldState, achieved: np.ndarray) -> Any:
        mode = self.config.obs_mode
        if mode == "pixels":
            return self._pixels(state)
        if mode == "state":
            return np.concatenate([robot_features(state, self.config), self._target_feat[:4]])
        if mode == "ego":
            return self._ego(state)
        obs = self._ego(state) if mode == "ego_goal" else robot_features(state, self.config)
        return goal_dict(obs, achieved, self._target_feat)


class ReloPushReachGoalEnv(ReloPushReachEnv):
    """The Reach env in a goal mode: a Dict observation and a vectorised ``compute_reward``."""

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray,
                       info: Any) -> np.ndarray:
        """Vectorised reward of ``(..., 5)`` pose goals (as the env's step reward)."""
        return total_reward(reach_terms(achieved_goal, desired_goal, self.config))
