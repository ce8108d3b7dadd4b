"""ReloPushEnv: the Gymnasium contract around the push world (orchestration only).

Description:
    A 1/10-scale MuSHR car pushes 0.15 m cubes to assigned goals in a walled 4 x 5.2 m
    workspace (Ahn & Mavrogiannis, ICRA 2025). Physics is pymunk (:mod:`.physics`).

Action space:
    ``Box(-1, 1, (2,), float32)``: ``[speed, steer]`` mapped linearly to
    ``+-max_speed`` [m/s] and ``+-max_steer`` [rad] (defaults 1.0 and 0.45), reached through
    the car's rate limits (2.5 m/s^2, 3.2 rad/s). Finite out-of-range actions are clipped and
    flagged (``info["action_clipped"]``); NaN, inf, wrong shape or dtype raise
    :class:`~relopush_gym.state.InvalidActionError` and change nothing.

Observation space:
    See :mod:`.observation` (``obs_mode`` = ``"state"``, ``"goal"`` or ``"pixels"``).

Rewards, success and termination:
    See :mod:`.reward`. Terminated when every box is within ``position_tolerance`` (0.10 m)
    and ``yaw_tolerance`` (15 degrees, mod 90) of its goal; truncated by the registered
    ``TimeLimit``.

Arguments:
    Every field of :class:`~relopush_gym.config.EnvConfig`, plus ``render_mode``::

        >>> import gymnasium as gym, relopush_gym
        >>> env = gym.make("ReloPush-m3-v0", obs_mode="goal", reward_type="sparse")
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from relopush_gym.config import ConfigError, EnvConfig
from relopush_gym.layouts import NOMINAL, RandomLayoutParams, nominal_scenario, random_scenario
from relopush_gym.observation import (
    box_features,
    goal_dict,
    observation_space,
    robot_features,
    state_vector,
)
from relopush_gym.physics import PhysicsParams, PushWorld
from relopush_gym.randomization import CommandDelay
from relopush_gym.render import Colour, Overlay, Palette, Renderer, normalize_overlays
from relopush_gym.reward import GoalStatus, goal_reward, goal_status, robot_reward_terms
from relopush_gym.scenario import Scenario, fit_goals
from relopush_gym.state import DriveCommand, WorldState, validate_action


class ReloPushEnv(gym.Env[Any, np.ndarray]):
    """Multi-box push rearrangement with a car; see the module docstring."""

    metadata: dict[str, Any] = {"render_modes": ["rgb_array", "human"], "render_fps": 10}

    def __new__(cls, *args: Any, **kwargs: Any) -> ReloPushEnv:
        """``obs_mode="goal"`` builds a :class:`ReloPushGoalEnv` (it has ``compute_reward``).

        SB3 treats any env with a ``compute_reward`` attribute as a goal env, so only the
        goal mode may have one.
        """
        if cls is ReloPushEnv and kwargs.get("obs_mode") == "goal":
            cls = ReloPushGoalEnv
        return super().__new__(cls)

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        self.config = EnvConfig.from_kwargs(kwargs)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"render_mode={render_mode!r}; expected one of "
                              f"{self.metadata['render_modes']} or None")
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.config.control_dt)}
        cfg = self.config
        self.car, self.box_spec, self.workspace = cfg.car, cfg.box_spec, cfg.workspace
        self.n_boxes = (cfg.n_boxes if cfg.scenario == "random"
                        else len(NOMINAL[cfg.scenario].boxes))
        self.action_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
        self.observation_space = observation_space(cfg, self.n_boxes)
        self._random = cfg.randomization_settings
        self._physics = PhysicsParams(dt=cfg.physics_dt, speed_deadband=self._random.speed_deadband)
        self._delay = CommandDelay(0)
        self._observed: WorldState | None = None
        self._world: PushWorld | None = None
        self._scenario: Scenario | None = None
        self._state: WorldState | None = None
        self._goal_poses = np.zeros((self.n_boxes, 3))
        self._goal_feat = np.zeros((self.n_boxes, 4), dtype=np.float32)
        self._goal_flat = self._goal_feat.ravel()
        self._status: GoalStatus | None = None
        self._status_key = b""
        self._overlays: list[Overlay] = []
        self._renderers: dict[str, Renderer] = {}

    # ----------------------------------------------------------------- properties
    @property
    def scenario(self) -> Scenario:
        """The current episode's scenario (after jitter and goal fitting)."""
        if self._scenario is None:
            raise gym.error.ResetNeeded("call reset() first")
        return self._scenario

    @property
    def observed_state(self) -> WorldState:
        """The world as the last observation reported it (pose noise included, if any)."""
        if self._observed is None:
            raise gym.error.ResetNeeded("call reset() first")
        return self._observed

    @property
    def world_state(self) -> WorldState:
        """The world after the last reset or step."""
        if self._state is None:
            raise gym.error.ResetNeeded("call reset() first")
        return self._state

    # ----------------------------------------------------------------- episode
    def _check_options(self, options: dict[str, Any] | None) -> Scenario | None:
        opts = dict(options or {})
        unknown = sorted(set(opts) - {"scenario"})
        if unknown:
            raise ValueError(f"unknown reset options {unknown}; known: ['scenario']")
        s = opts.get("scenario")
        if s is None:
            return None
        if not isinstance(s, Scenario):
            raise ValueError(f"options['scenario'] must be a Scenario, got {type(s).__name__}")
        if s.n_boxes != self.n_boxes:
            raise ValueError(f"scenario has {s.n_boxes} boxes; this env observes {self.n_boxes}")
        if s.workspace != self.workspace:
            raise ValueError(f"scenario workspace {s.workspace} != env workspace {self.workspace}")
        if s.car != self.car or s.box_spec != self.box_spec:
            s = Scenario(s.boxes, s.goals, s.assignment, s.robot, s.workspace, self.car,
                         self.box_spec, s.overlap_tolerance)
        return fit_goals(s)

    def _draw_scenario(self) -> Scenario:
        cfg, rng = self.config, self.np_random
        if cfg.scenario == "random":
            params = RandomLayoutParams(n_boxes=cfg.n_boxes, max_tries=cfg.max_generation_tries)
            return random_scenario(rng, params, self.workspace, self.car, self.box_spec)
        return nominal_scenario(cfg.scenario, rng, cfg.jitter, self.workspace, self.car,
                                self.box_spec)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[Any, dict[str, Any]]:
        """Start an episode: a jittered paper layout, a random one, or ``options["scenario"]``.

        Raises:
            ValueError: Unknown option, or a scenario that does not fit this env.
        """
        explicit = self._check_options(options)
        super().reset(seed=seed)
        scenario = explicit if explicit is not None else self._draw_scenario()
        materials = self._random.materials(scenario.box_spec, scenario.n_boxes, self.np_random)
        self._world = PushWorld(scenario, self._physics, materials)
        self._delay = CommandDelay(self._random.action_latency)
        self._scenario = scenario
        self._goal_poses = scenario.goal_poses()
        self._goal_feat = box_features(self._goal_poses)
        self._goal_flat = self._goal_feat.ravel()
        self._status = None
        self._overlays = []
        self._state = self._world.state()
        obs, _, _, info = self._evaluate(self._state, clipped=False)
        self._render_human()
        return obs, info

    def step(self, action: np.ndarray) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Apply ``action`` for ``control_dt`` seconds (``substeps`` physics steps)."""
        a0, a1, clipped = validate_action(action)
        if self._world is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        command = DriveCommand(a0 * self.car.max_speed, a1 * self.car.max_steer)
        command = self._delay.push(command)
        self._world.step(command, self.config.substeps)
        self._state = self._world.state()
        obs, reward, success, info = self._evaluate(self._state, clipped)
        self._render_human()
        return obs, reward, success, False, info

    def _goal_status(self, state: WorldState) -> GoalStatus:
        key = state.boxes.tobytes()
        if self._status is None or key != self._status_key:
            self._status = goal_status(state.boxes, self._goal_flat, self.config)
            self._status_key = key
        return self._status

    def _evaluate(self, state: WorldState, clipped: bool
                  ) -> tuple[Any, float, bool, dict[str, Any]]:
        assert self._world is not None
        g = self._goal_status(state)
        contacts = self._world.contacts()
        x, y, heading = state.robot.tolist()
        front = self.car.front
        bumper = (x + front * math.cos(heading), y + front * math.sin(heading))
        robot_terms = robot_reward_terms(bumper, g.todo_xy, contacts.car_wall, self.config)
        reward = g.reward + robot_terms["reward_approach"] + robot_terms["reward_wall"]
        success = g.n_at_goal == self.n_boxes
        info = {"is_success": success, "n_boxes_at_goal": g.n_at_goal,
                "boxes_at_goal": g.at_goal.copy(), "box_position_errors": g.pos_err.copy(),
                "box_yaw_errors": g.yaw_err.copy(), "car_wall_contact": contacts.car_wall,
                "bumper_contacts": contacts.bumper, "action_clipped": clipped, **g.terms,
                **robot_terms}
        seen = self._observed = self._random.observe(state, self.np_random)
        if seen is state:
            return self._observe(state, g.features), reward, success, info
        obs = self._observe(seen, box_features(seen.boxes))
        if self.config.obs_mode == "goal":  # HER: the reward must equal compute_reward
            obs["achieved_goal"] = g.features.ravel().copy()
        return obs, reward, success, info

    def _observe(self, state: WorldState, boxes: np.ndarray) -> Any:
        robot = robot_features(state, self.config)
        if self.config.obs_mode == "goal":
            return goal_dict(robot, boxes, self._goal_feat)
        if self.config.obs_mode == "pixels":
            return self._frame("pixels", self.config.pixel_scale, overlays=False)
        return state_vector(robot, boxes, self._goal_feat)

    # ----------------------------------------------------------------- rendering
    def _renderer(self, key: str, scale: float) -> Renderer:
        if key not in self._renderers:
            self._renderers[key] = Renderer(self.workspace, self.car, self.box_spec.size, scale)
        return self._renderers[key]

    def _frame(self, key: str, scale: float, overlays: bool) -> np.ndarray:
        r = self._renderer(key, scale)
        r.draw(self.world_state, self._goal_poses, self._overlays if overlays else ())
        return r.rgb()

    def _render_human(self) -> None:
        if self.render_mode == "human":
            self._frame("render", self.config.render_scale, overlays=True)
            self._renderers["render"].show(self.metadata["render_fps"])

    def render(self) -> np.ndarray | None:
        """``rgb_array``: an ``(H, W, 3)`` uint8 frame; ``human``: draw to a window."""
        if self.render_mode == "rgb_array":
            return self._frame("render", self.config.render_scale, overlays=True)
        self._render_human()
        return None

    def set_overlays(self, paths: Sequence[np.ndarray | tuple[np.ndarray, Colour]]) -> None:
        """Set the paths that :meth:`render` draws on top of the world.

        Each path is an ``(N, 2)`` or ``(N, 3)`` array, optionally paired with an RGB colour;
        ``set_overlays([])`` clears them. Overlays are cleared on reset.

        Raises:
            ValueError: A malformed path or colour (nothing changes).
        """
        self._overlays = normalize_overlays(paths, Palette().overlay)

    def displace_box(self, index: int, pose: np.ndarray) -> None:
        """Move box ``index`` to ``pose`` at rest mid-episode (a disturbance / test hook).

        Raises:
            ValueError: Bad index, non-finite pose, or a pose outside the walls.
        """
        if self._world is None:
            raise gym.error.ResetNeeded("call reset() first")
        self._world.displace_box(index, np.asarray(pose, dtype=np.float64))
        self._state = self._world.state()

    def close(self) -> None:
        """Release the renderers (safe to call twice)."""
        for r in self._renderers.values():
            r.close()
        self._renderers = {}


class ReloPushGoalEnv(ReloPushEnv):
    """The ``obs_mode="goal"`` env: a Dict observation and a vectorised ``compute_reward``."""

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        super().__init__(render_mode=render_mode, **kwargs)
        if self.config.obs_mode != "goal":
            raise ConfigError(f"ReloPushGoalEnv needs obs_mode='goal', got "
                              f"{self.config.obs_mode!r}")

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray,
                       info: Any) -> np.ndarray:
        """Vectorised reward of ``(..., 4N)`` goal features (as the env's step reward)."""
        return goal_reward(achieved_goal, desired_goal, self.config)
