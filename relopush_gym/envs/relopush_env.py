"""ReloPushEnv: the Gymnasium contract around the push world (orchestration only).

Description:
    A 1/10-scale MuSHR car pushes 0.15 m cubes to assigned goals in a walled 4 x 5.2 m
    workspace (Ahn & Mavrogiannis, ICRA 2025). Physics is pymunk (:mod:`.physics`).

Action space:
    ``Box(-1, 1, (2,), float32)``: ``[speed, steer]`` mapped linearly to
    ``+-max_speed`` [m/s] and ``+-max_steer`` [rad] (defaults 1.0 and 0.45), reached through
    the car's rate limits (2.5 m/s^2, 3.2 rad/s). Finite out-of-range actions are clipped and
    flagged (``info["action_clipped"]``); NaN, inf, wrong shape or dtype raise
    :class:`~relopush_gym.sim.state.InvalidActionError` and change nothing.

Observation space:
    See :mod:`.observation` (``obs_mode`` = ``"state"``, ``"goal"``, ``"ego"``,
    ``"ego_goal"`` or ``"pixels"``).

Rewards, success and termination:
    See :mod:`.reward`. Terminated when every box counts: within ``position_tolerance``
    (0.05 m) and ``yaw_tolerance`` (10 degrees, mod 90) of its goal, at rest and clear of the
    car (``EnvConfig.goal_tolerance``); truncated by the registered ``TimeLimit`` or by a
    physics divergence (``info["physics_diverged"]``).

Arguments:
    Every field of :class:`~relopush_gym.envs.config.EnvConfig`, plus ``render_mode``::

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

from relopush_gym.envs.config import ENV_METADATA, ConfigError, EnvConfig
from relopush_gym.envs.episodes import draw_scenario, scenario_option
from relopush_gym.envs.observation import (
    BoxView,
    box_features,
    goal_features,
    observation_space,
    vector_observation,
)
from relopush_gym.envs.reward import (
    GoalStatus,
    goal_reward,
    total_reward,
)
from relopush_gym.envs.scoring import BoxScorer
from relopush_gym.rendering.render import Colour
from relopush_gym.rendering.scene_view import SceneView
from relopush_gym.sim.physics import PhysicsDivergence, PhysicsParams, PushWorld
from relopush_gym.sim.randomization import CommandDelay
from relopush_gym.sim.state import DriveCommand, WorldState, validate_action
from relopush_gym.tasks.scenario import Scenario

_log = logging.getLogger(__name__)


class ReloPushEnv(gym.Env[Any, np.ndarray]):
    """Multi-box push rearrangement with a car; see the module docstring."""

    metadata: dict[str, Any] = ENV_METADATA

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        self.config = EnvConfig.from_kwargs(kwargs)
        if self.config.goal_mode and not hasattr(self, "compute_reward"):
            raise ConfigError(f"obs_mode={self.config.obs_mode!r} needs the goal-dict env "
                              f"({type(self).__name__} has no compute_reward): use "
                              "gym.make(id, obs_mode=...), which picks it, or ReloPushGoalEnv")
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
        self._scorer = BoxScorer(cfg)
        self._tolerance = cfg.goal_tolerance
        self._last: tuple[Any, dict[str, Any]] | None = None
        self._view = SceneView(cfg)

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
        return scenario_option(options, self.config)

    def _draw_scenario(self) -> Scenario:
        return draw_scenario(self.config, self.np_random)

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
        self._scorer.start(scenario.goal_poses())
        self._view.overlays = []
        self._state = self._world.state()
        obs, _, _, info = self._evaluate(self._state, clipped=False, first=True)
        self._last = (obs, info)
        self._render_human()
        return obs, info

    def step(self, action: np.ndarray) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Apply ``action`` for ``control_dt`` seconds (``substeps`` physics steps).

        A :class:`~relopush_gym.sim.physics.PhysicsDivergence` ends the episode as truncated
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
        scorer = self._scorer
        speed, rate = scorer.box_rates(state, first)
        settled = (speed < tol.rest_speed) & (rate < tol.rest_yaw_rate) & ~contacts.car
        g = scorer.status(state, settled)
        terms = dict(g.terms)
        if cfg.reward_type == "dense" and not cfg.goal_mode:
            terms.update(scorer.shaping(state, g, first))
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

    def _observe(self, state: WorldState, seen: WorldState, g: GoalStatus,
                 contact: np.ndarray) -> Any:
        """The observation of ``seen`` (``state`` with pose noise under randomization).

        Pixels are not noised. HER's ``achieved_goal`` stays exact, so the step reward
        equals ``compute_reward`` (docs/env.md).
        """
        if self.config.obs_mode == "pixels":
            return self._pixels(state)
        feats = g.features if seen is state else box_features(seen.boxes)
        obs = vector_observation(seen, BoxView(feats, g.settled, contact), self._scorer.goal_poses,
                                 self._scorer.goal_feat, self.config, self._scorer.desired)
        if seen is not state and self.config.goal_mode:
            obs["achieved_goal"] = goal_features(g.features, g.settled)
        return obs

    # ----------------------------------------------------------------- rendering
    def _target_pose(self) -> np.ndarray | None:
        """A car pose to draw as the target outline (the Reach task); None here."""
        return None

    def _pixels(self, state: WorldState) -> Any:
        return self._view.pixels(state, self._scorer.goal_poses, self._target_pose())

    def _render_human(self) -> None:
        if self.render_mode == "human":
            self._view.show(self.world_state, self._scorer.goal_poses, self._target_pose(),
                            self.metadata["render_fps"])

    def render(self) -> np.ndarray | None:
        """``rgb_array``: an ``(H, W, 3)`` uint8 frame; ``human``: draw to a window."""
        if self.render_mode is None:
            gym.logger.warn("You are calling render method without specifying any render mode. "
                            "You can specify the render_mode at initialization, e.g. "
                            "gym.make(\"ReloPush-m3-v0\", render_mode=\"rgb_array\")")
            return None
        if self.render_mode == "rgb_array":
            return self._view.frame("render", self.world_state, self._scorer.goal_poses,
                                    self._target_pose())
        self._render_human()
        return None

    def set_overlays(self, paths: Sequence[np.ndarray | tuple[np.ndarray, Colour]]) -> None:
        """Set the paths that :meth:`render` draws on top of the world.

        Each path is an ``(N, 2)`` or ``(N, 3)`` array, optionally paired with an RGB colour;
        ``set_overlays([])`` clears them. Overlays are cleared on reset.

        Raises:
            ValueError: A malformed path or colour (nothing changes).
        """
        self._view.set_overlays(paths)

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
        self._view.close()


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
