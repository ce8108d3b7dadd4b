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
    See :mod:`.observation` (``obs_mode`` = ``"state"``, ``"goal"``, ``"ego"``,
    ``"ego_goal"`` or ``"pixels"``).

Rewards, success and termination:
    See :mod:`.reward`. Terminated when every box counts: within ``position_tolerance``
    (0.05 m) and ``yaw_tolerance`` (10 degrees, mod 90) of its goal, at rest and clear of the
    car (``EnvConfig.goal_tolerance``); truncated by the registered ``TimeLimit`` or by a
    physics divergence (``info["physics_diverged"]``).

Arguments:
    Every field of :class:`~relopush_gym.config.EnvConfig`, plus ``render_mode``::

        >>> import gymnasium as gym, relopush_gym
        >>> env = gym.make("ReloPush-m3-v0", obs_mode="goal", reward_type="sparse")
"""

from __future__ import annotations

import copy
import logging
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from relopush_gym.config import ConfigError, EnvConfig
from relopush_gym.layouts import RandomLayoutParams, nominal_scenario, random_scenario
from relopush_gym.observation import (
    BoxView,
    box_features,
    goal_features,
    observation_space,
    proprio,
    vector_observation,
)
from relopush_gym.physics import PhysicsDivergence, PhysicsParams, PushWorld
from relopush_gym.push_geometry import contact_offset
from relopush_gym.randomization import CommandDelay
from relopush_gym.render import Colour, Overlay, Palette, Renderer, crop_around, normalize_overlays
from relopush_gym.reward import (
    GoalStatus,
    approach_potential,
    box_potential,
    goal_reward,
    goal_status,
    pushing_poses,
    total_reward,
)
from relopush_gym.scenario import Scenario, fit_goals
from relopush_gym.state import DriveCommand, WorldState, validate_action
from relopush_gym.tasks import TaskParams, push_scenario

_log = logging.getLogger(__name__)


class ReloPushEnv(gym.Env[Any, np.ndarray]):
    """Multi-box push rearrangement with a car; see the module docstring."""

    metadata: dict[str, Any] = {"render_modes": ["rgb_array", "human"], "render_fps": 10}

    def __new__(cls, *args: Any, **kwargs: Any) -> ReloPushEnv:
        """``obs_mode="goal"`` builds a :class:`ReloPushGoalEnv` (it has ``compute_reward``).

        SB3 treats any env with a ``compute_reward`` attribute as a goal env, so only the
        goal mode may have one.
        """
        if cls is ReloPushEnv and kwargs.get("obs_mode") in ("goal", "ego_goal"):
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
        self.n_boxes = cfg.box_count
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
        self._desired = np.zeros(5 * self.n_boxes, dtype=np.float32)
        self._status: GoalStatus | None = None
        self._status_key = b""
        self._cached: tuple[float, np.ndarray] = (0.0, np.zeros((0, 3)))
        self._prev_boxes = np.zeros((self.n_boxes, 3))
        self._phi = (0.0, 0.0)
        self._offset = contact_offset(self.car, self.box_spec)
        self._tolerance = cfg.goal_tolerance
        self._last: tuple[Any, dict[str, Any]] | None = None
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
            params = RandomLayoutParams(n_boxes=self.n_boxes, max_tries=cfg.max_generation_tries)
            return random_scenario(rng, params, self.workspace, self.car, self.box_spec)
        if cfg.scenario == "push":
            task = TaskParams(self.n_boxes, cfg.goal_distance_min, cfg.goal_distance_max,
                              max_tries=cfg.max_generation_tries)
            return push_scenario(rng, task, self.workspace, self.car, self.box_spec)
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
        self._desired = goal_features(self._goal_feat, np.ones(self.n_boxes, dtype=bool))
        self._status = None
        self._overlays = []
        self._state = self._world.state()
        self._phi = (0.0, 0.0)
        obs, _, _, info = self._evaluate(self._state, clipped=False, first=True)
        self._last = (obs, info)
        self._render_human()
        return obs, info

    def step(self, action: np.ndarray) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Apply ``action`` for ``control_dt`` seconds (``substeps`` physics steps).

        A :class:`~relopush_gym.physics.PhysicsDivergence` ends the episode as truncated
        with ``info["physics_diverged"] = True`` (the last valid observation, reward 0);
        the next call must be ``reset()``, which builds a fresh world.
        """
        a0, a1, clipped = validate_action(action)
        if self._world is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        command = DriveCommand(a0 * self.car.max_speed, a1 * self.car.max_steer)
        command = self._delay.push(command)
        try:
            self._world.step(command, self.config.substeps)
            self._state = self._world.state()
        except PhysicsDivergence as e:
            return self._diverged(e)
        obs, reward, success, info = self._evaluate(self._state, clipped)
        self._last = (obs, info)
        self._render_human()
        return obs, reward, success, False, info

    def _diverged(self, error: PhysicsDivergence) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        _log.warning("physics diverged, episode truncated: %s", error)
        assert self._last is not None
        self._world = None
        obs, info = copy.deepcopy(self._last)  # fresh objects, as Gymnasium expects
        return obs, 0.0, False, True, {**info, "physics_diverged": True}

    def _evaluate(self, state: WorldState, clipped: bool, first: bool = False
                  ) -> tuple[Any, float, bool, dict[str, Any]]:
        assert self._world is not None
        cfg, tol = self.config, self._tolerance
        contacts = self._world.contacts()
        speed, rate = self._box_rates(state, first)
        settled = (speed < tol.rest_speed) & (rate < tol.rest_yaw_rate) & ~contacts.car
        g = self._goal_status(state, settled)
        terms = dict(g.terms)
        if cfg.reward_type == "dense" and not cfg.goal_mode:
            terms.update(self._shaping(state, g, first))
            terms["reward_wall"] = -cfg.wall_penalty if contacts.car_wall else 0.0
        reward = float(total_reward(terms))  # the order and sum of compute_reward
        info = {"is_success": g.success, "n_boxes_at_goal": g.n_counted,
                "boxes_at_goal": g.counts.copy(), "boxes_in_tolerance": g.in_tolerance.copy(),
                "boxes_settled": g.settled.copy(), "box_position_errors": g.pos_err.copy(),
                "box_yaw_errors": g.yaw_err.copy(), "box_speeds": speed,
                "box_yaw_rates": rate, "car_wall_contact": contacts.car_wall,
                "bumper_contacts": contacts.bumper, "car_box_contacts": contacts.car,
                "action_clipped": clipped, "physics_diverged": False, **terms}
        seen = self._observed = self._random.observe(state, self.np_random)
        return self._observe(state, seen, g, contacts.car), reward, g.success, info

    def _box_rates(self, state: WorldState, first: bool) -> tuple[np.ndarray, np.ndarray]:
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

    def _goal_status(self, state: WorldState, settled: np.ndarray) -> GoalStatus:
        """Goal status, box potential and pushing poses; cached while the boxes rest."""
        key = state.boxes.tobytes() + settled.tobytes()
        if self._status is None or key != self._status_key:
            cfg = self.config
            g = goal_status(box_features(state.boxes), self._goal_feat, settled, cfg)
            todo = ~g.in_tolerance
            push = pushing_poses(state.boxes[todo], self._goal_poses[todo], self._offset)
            self._status, self._status_key = g, key
            self._cached = (box_potential(g, cfg), push)
        return self._status

    def _shaping(self, state: WorldState, g: GoalStatus, first: bool) -> dict[str, float]:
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

    def _observe(self, state: WorldState, seen: WorldState, g: GoalStatus,
                 contact: np.ndarray) -> Any:
        """The observation of ``seen`` (``state`` with pose noise under randomization).

        Pixels are not noised. HER's ``achieved_goal`` stays exact, so the step reward
        equals ``compute_reward`` (docs/env.md).
        """
        if self.config.obs_mode == "pixels":
            return self._pixels(state)
        feats = g.features if seen is state else box_features(seen.boxes)
        obs = vector_observation(seen, BoxView(feats, g.settled, contact), self._goal_poses,
                                 self._goal_feat, self.config, self._desired)
        if seen is not state and self.config.goal_mode:
            obs["achieved_goal"] = goal_features(g.features, g.settled)
        return obs

    # ----------------------------------------------------------------- rendering
    def _renderer(self, key: str, scale: float) -> Renderer:
        if key not in self._renderers:
            self._renderers[key] = Renderer(self.workspace, self.car, self.box_spec.size, scale)
        return self._renderers[key]

    def _frame(self, key: str, scale: float, overlays: bool) -> np.ndarray:
        r = self._renderer(key, scale)
        r.draw(self.world_state, self._goal_poses, self._overlays if overlays else (),
               target=self._target_pose())
        return r.rgb()

    def _target_pose(self) -> np.ndarray | None:
        """A car pose to draw as the target outline (the Reach task); None here."""
        return None

    def _pixels(self, state: WorldState) -> Any:
        cfg = self.config
        frame = self._frame("pixels", cfg.pixel_scale, overlays=False)
        if cfg.pixel_crop > 0.0:
            frame = crop_around(frame, state.robot[:2], cfg.pixel_crop, cfg.pixel_scale,
                                cfg.workspace_height, Palette().wall)
        if cfg.pixel_proprio:
            return {"pixels": frame, "proprio": proprio(state, cfg)}
        return frame

    def _render_human(self) -> None:
        if self.render_mode == "human":
            self._frame("render", self.config.render_scale, overlays=True)
            self._renderers["render"].show(self.metadata["render_fps"])

    def render(self) -> np.ndarray | None:
        """``rgb_array``: an ``(H, W, 3)`` uint8 frame; ``human``: draw to a window."""
        if self.render_mode is None:
            gym.logger.warn("You are calling render method without specifying any render mode. "
                            "You can specify the render_mode at initialization, e.g. "
                            "gym.make(\"ReloPush-m3-v0\", render_mode=\"rgb_array\")")
            return None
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
        if not self.config.goal_mode:
            raise ConfigError(f"ReloPushGoalEnv needs obs_mode 'goal' or 'ego_goal', got "
                              f"{self.config.obs_mode!r}")

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray,
                       info: Any) -> np.ndarray:
        """Vectorised reward of ``(..., 5N)`` goal features (as the env's step reward)."""
        return goal_reward(achieved_goal, desired_goal, self.config)
