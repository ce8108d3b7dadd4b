"""The env's typed configuration, built from JSON-able ``gym.make`` keyword arguments.

Every knob of the env (scenario, observation mode, rates, tolerances, reward weights, render
sizes, physical constants) is a field of the frozen :class:`EnvConfig` with a documented
default; :meth:`EnvConfig.from_kwargs` rejects unknown names and bad values with
:class:`ConfigError`, so a typo never silently falls back to a default.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from relopush_gym.envs.state_source import DEFAULT_TOLERANCE, GoalTolerance
from relopush_gym.sim.randomization import Randomization
from relopush_gym.specs import BoxSpec, CarSpec, Workspace
from relopush_gym.tasks.layouts import NOMINAL
from relopush_gym.validation import require_finite

#: Scenario names accepted by :attr:`EnvConfig.scenario`: the paper's layouts, random
#: layouts, and the learning tasks (``push``: feasible short pushes; ``reach``: a pushing pose).
PAPER_SCENARIOS = ("m2", "m3", "m4", "m5", "m6", "m8")
SCENARIOS = (*PAPER_SCENARIOS, "random", "push", "reach")
OBS_MODES = ("state", "goal", "ego", "ego_goal", "pixels")
#: Observation modes with a Dict ``observation / achieved_goal / desired_goal`` (for HER).
GOAL_MODES = ("goal", "ego_goal")
REWARD_TYPES = ("dense", "sparse")
#: Gymnasium metadata of every env class and entry point (``render_fps`` is per instance).
ENV_METADATA: dict[str, Any] = {"render_modes": ["rgb_array", "human"], "render_fps": 10}
#: Box counts when ``n_boxes`` is not given (paper layouts have their own, fixed count).
DEFAULT_BOXES = {"random": 3, "push": 1, "reach": 0}
MAX_BOXES = {"random": 9, "push": 4, "reach": 0}


class ConfigError(ValueError):
    """An env keyword argument is unknown or has an invalid value."""


@dataclass(frozen=True, slots=True)
class EnvConfig:
    """Configuration of :class:`~relopush_gym.envs.relopush_env.ReloPushEnv` (SI units).

    Attributes:
        scenario: ``"m2"`` ... ``"m8"`` (the paper's nominal layouts), ``"random"``,
            ``"push"`` (short feasible pushes, the Push1/Push2 ids) or ``"reach"`` (drive to a
            pushing pose, no box; the Reach id).
        n_boxes: Box count for ``"random"`` (1-9, default 3) and ``"push"`` (1-4, default 1);
            ``None`` takes the default. A paper layout has its own count: giving ``n_boxes``
            there raises :class:`ConfigError` rather than being ignored.
        obs_mode: ``"state"`` (flat float32 vector), ``"goal"`` (Dict for HER), ``"ego"``
            (car-relative normalised vector), ``"ego_goal"`` (its Dict for HER) or
            ``"pixels"``.
        reward_type: ``"dense"`` (shaped) or ``"sparse"`` (fraction of boxes not yet at goal).
        control_dt: Duration of one env step [s] (10 Hz by default).
        physics_dt: Fixed pymunk step [s]; ``control_dt`` must be a multiple of it.
        position_tolerance: A box is at its goal within this centre distance [m].
        yaw_tolerance: ... and within this yaw error modulo 90 degrees [rad].
        rest_speed: ... and counts only at rest: centre speed below this [m/s] ...
        rest_yaw_rate: ... and yaw rate below this [rad/s], and not touching the car.
        jitter: Half-width of the uniform perturbation of the nominal layouts [m] (paper: 0.05).
        workspace_width: Workspace size along x [m].
        workspace_height: Workspace size along y [m].
        goal_distance_min: ``push``: smallest box-goal distance; ``reach``: smallest start-
            target distance of the rear axle [m].
        goal_distance_max: ... and the largest [m].
        max_speed: Speed that the action's +-1 maps to [m/s].
        max_steer: Steering angle that the action's +-1 maps to [rad].
        floor_friction: Box-floor Coulomb coefficient (see docs/env.md for the tuning).
        bumper_friction: Box-bumper Coulomb coefficient (the paper's measured 0.73).
        distance_weight: Goal modes, dense: reward per metre of mean box-goal error, per step.
        progress_weight: Other modes, dense: potential per metre of mean box-goal error.
        yaw_weight: Metres of error that one radian of yaw error counts as.
        approach_weight: Other modes, dense: potential per metre from the car to the pushing
            pose of the nearest box not at its goal.
        wall_penalty: Dense reward subtracted while the car touches a wall (not in goal modes).
        success_bonus: Dense reward on the step that solves the scenario.
        discount: The discount factor the shaping assumes (``gamma`` of the learner).
        render_scale: Pixels per metre of ``render()`` frames.
        pixel_scale: Pixels per metre of ``"pixels"`` observations (the resolution).
        pixel_crop: Side [m] of a square window centred on the car; 0 shows the whole room.
        pixel_proprio: ``"pixels"`` gives a Dict ``{"pixels", "proprio"}`` with the car's
            normalised speed and steering and its pose in the room.
        max_generation_tries: Rejection-sampling attempts for random layouts.
        randomization: None (off) or a preset of :data:`~.randomization.PRESETS`
            (``"real_robot"``); the fields below, when not None, override it.
        floor_friction_range: ``[low, high]`` of each box's floor coefficient per episode.
        bumper_friction_range: ``[low, high]`` of the box-bumper coefficient per episode.
        box_mass_range: ``[low, high]`` of each box's mass [kg] per episode.
        position_noise: Std of the noise on observed x, y [m].
        yaw_noise: Std of the noise on observed yaws [rad].
        action_latency: Control steps by which every action is delayed.
        vesc_deadband: Apply the MuSHR VESC's speed deadband.
        noisy_state_source: The expert's state source reads the noisy observed poses.
    """

    scenario: str = "m3"
    n_boxes: int | None = None
    obs_mode: str = "state"
    reward_type: str = "dense"
    control_dt: float = 0.1
    physics_dt: float = 0.005
    position_tolerance: float = DEFAULT_TOLERANCE.position
    yaw_tolerance: float = DEFAULT_TOLERANCE.yaw
    rest_speed: float = DEFAULT_TOLERANCE.rest_speed
    rest_yaw_rate: float = DEFAULT_TOLERANCE.rest_yaw_rate
    jitter: float = 0.05
    workspace_width: float = 4.0
    workspace_height: float = 5.2
    goal_distance_min: float = 0.5
    goal_distance_max: float = 1.5
    max_speed: float = 1.0
    max_steer: float = 0.45
    floor_friction: float = 0.4
    bumper_friction: float = 0.73
    distance_weight: float = 0.1
    progress_weight: float = 1.0
    yaw_weight: float = 0.2
    approach_weight: float = 0.5
    wall_penalty: float = 0.1
    success_bonus: float = 50.0
    discount: float = 0.99
    render_scale: float = 100.0
    pixel_scale: float = 24.0
    pixel_crop: float = 0.0
    pixel_proprio: bool = False
    max_generation_tries: int = 100
    randomization: str | None = None
    floor_friction_range: tuple[float, float] | None = None
    bumper_friction_range: tuple[float, float] | None = None
    box_mass_range: tuple[float, float] | None = None
    position_noise: float | None = None
    yaw_noise: float | None = None
    action_latency: int | None = None
    vesc_deadband: bool | None = None
    noisy_state_source: bool | None = None

    def __post_init__(self) -> None:
        self._check_choices()
        self._check_numbers()
        self._check_randomization()
        if abs(self.substeps * self.physics_dt - self.control_dt) > 1e-9:
            raise ConfigError(
                f"control_dt={self.control_dt} must be a multiple of physics_dt={self.physics_dt}"
            )

    def _check_choices(self) -> None:
        for name, choices in (("scenario", SCENARIOS), ("obs_mode", OBS_MODES),
                              ("reward_type", REWARD_TYPES)):
            if getattr(self, name) not in choices:
                raise ConfigError(f"{name}={getattr(self, name)!r}; expected one of {choices}")
        value = self.max_generation_tries
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ConfigError(f"max_generation_tries={value!r} must be a positive integer")
        if not isinstance(self.pixel_proprio, bool):
            raise ConfigError(f"pixel_proprio={self.pixel_proprio!r} must be a bool")
        self._check_box_count()

    def _check_box_count(self) -> None:
        n = self.n_boxes
        if n is None:
            return
        if self.scenario in PAPER_SCENARIOS or self.scenario == "reach":
            raise ConfigError(f"n_boxes={n!r} given, but scenario {self.scenario!r} has a fixed "
                              "box count; use ReloPush-Random-v0 or a Push id for other counts")
        top = MAX_BOXES[self.scenario]
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= top:
            raise ConfigError(f"n_boxes={n!r} must be an integer in 1..{top} for scenario "
                              f"{self.scenario!r}")

    def _check_numbers(self) -> None:
        positive = ("control_dt", "physics_dt", "position_tolerance", "yaw_tolerance",
                    "rest_speed", "rest_yaw_rate", "workspace_width", "workspace_height",
                    "goal_distance_min", "goal_distance_max", "max_speed", "max_steer",
                    "floor_friction", "bumper_friction", "render_scale", "pixel_scale",
                    "discount")
        non_negative = ("jitter", "distance_weight", "progress_weight", "yaw_weight",
                        "approach_weight", "wall_penalty", "success_bonus", "pixel_crop")
        require_finite(self, positive, error=ConfigError)
        require_finite(self, non_negative, strict=False, error=ConfigError)
        if self.discount > 1.0:
            raise ConfigError(f"discount={self.discount} must be in (0, 1]")
        if self.goal_distance_min > self.goal_distance_max:
            raise ConfigError(f"goal_distance_min={self.goal_distance_min} > "
                              f"goal_distance_max={self.goal_distance_max}")
        if self.physics_dt > 0.005:
            raise ConfigError(f"physics_dt={self.physics_dt} must be <= 0.005 s (penetration)")

    def _check_randomization(self) -> None:
        for name in _RANGE_FIELDS:
            value = getattr(self, name)
            if isinstance(value, list):  # JSON gives lists; keep the config hashable
                object.__setattr__(self, name, tuple(value))
        try:
            self.randomization_settings  # noqa: B018 - validates
        except ValueError as e:
            raise ConfigError(str(e)) from None

    @property
    def randomization_settings(self) -> Randomization:
        """The resolved noise and domain randomization (all off by default)."""
        overrides = {field: getattr(self, name) for name, field in _RANDOMIZATION.items()}
        return Randomization.resolve(self.randomization, overrides)

    @classmethod
    def from_kwargs(cls, kwargs: dict[str, Any]) -> EnvConfig:
        """Build a config from ``gym.make`` keyword arguments; unknown names raise."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(kwargs) - known)
        if unknown:
            raise ConfigError(f"unknown env kwargs {unknown}; known: {sorted(known)}")
        try:
            return cls(**kwargs)
        except (TypeError, ValueError) as e:
            if isinstance(e, ConfigError):
                raise
            raise ConfigError(str(e)) from None

    @property
    def substeps(self) -> int:
        """Physics steps per control step."""
        return max(1, round(self.control_dt / self.physics_dt))

    @property
    def box_count(self) -> int:
        """Boxes in every episode: the paper layout's, ``n_boxes`` or the scenario default."""
        if self.scenario in PAPER_SCENARIOS:
            return len(NOMINAL[self.scenario].boxes)
        return self.n_boxes if self.n_boxes is not None else DEFAULT_BOXES[self.scenario]

    @property
    def goal_tolerance(self) -> GoalTolerance:
        """The success test (the one definition that planners and policies read)."""
        return GoalTolerance(float(self.position_tolerance), float(self.yaw_tolerance),
                             float(self.rest_speed), float(self.rest_yaw_rate))

    @property
    def goal_mode(self) -> bool:
        """Whether observations are HER goal dicts (``"goal"`` or ``"ego_goal"``)."""
        return self.obs_mode in GOAL_MODES

    @property
    def workspace(self) -> Workspace:
        """The walled rectangle."""
        return Workspace(self.workspace_width, self.workspace_height)

    @property
    def car(self) -> CarSpec:
        """The MuSHR car with this config's action limits."""
        return CarSpec(max_speed=self.max_speed, max_steer=self.max_steer)

    @property
    def box_spec(self) -> BoxSpec:
        """The cubes with this config's friction coefficients."""
        return BoxSpec(floor_friction=self.floor_friction, bumper_friction=self.bumper_friction)


#: EnvConfig field -> Randomization field.
_RANDOMIZATION = {"floor_friction_range": "floor_friction",
                  "bumper_friction_range": "bumper_friction", "box_mass_range": "box_mass",
                  "position_noise": "position_noise", "yaw_noise": "yaw_noise",
                  "action_latency": "action_latency", "vesc_deadband": "vesc_deadband",
                  "noisy_state_source": "noisy_state_source"}
_RANGE_FIELDS = ("floor_friction_range", "bumper_friction_range", "box_mass_range")
