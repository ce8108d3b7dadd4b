"""The env's typed configuration, built from JSON-able ``gym.make`` keyword arguments.

Every knob of the env (scenario, observation mode, rates, tolerances, reward weights, render
sizes, physical constants) is a field of the frozen :class:`EnvConfig` with a documented
default; :meth:`EnvConfig.from_kwargs` rejects unknown names and bad values with
:class:`ConfigError`, so a typo never silently falls back to a default.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from relopush_gym.randomization import Randomization
from relopush_gym.specs import BoxSpec, CarSpec, Workspace
from relopush_gym.validation import require_finite

#: Scenario names accepted by :attr:`EnvConfig.scenario`.
SCENARIOS = ("m2", "m3", "m4", "m5", "m6", "m8", "random")
OBS_MODES = ("state", "goal", "pixels")
REWARD_TYPES = ("dense", "sparse")


class ConfigError(ValueError):
    """An env keyword argument is unknown or has an invalid value."""


@dataclass(frozen=True, slots=True)
class EnvConfig:
    """Configuration of :class:`~relopush_gym.env.ReloPushEnv` (SI units).

    Attributes:
        scenario: ``"m2"`` ... ``"m8"`` (the paper's nominal layouts) or ``"random"``.
        n_boxes: Box count for ``"random"`` (1-9); ignored by the paper layouts.
        obs_mode: ``"state"`` (flat float32 vector), ``"goal"`` (Dict for HER) or ``"pixels"``.
        reward_type: ``"dense"`` (shaped) or ``"sparse"`` (fraction of boxes not yet at goal).
        control_dt: Duration of one env step [s] (10 Hz by default).
        physics_dt: Fixed pymunk step [s]; ``control_dt`` must be a multiple of it.
        position_tolerance: A box is at its goal within this centre distance [m].
        yaw_tolerance: ... and within this yaw error modulo 90 degrees [rad].
        jitter: Half-width of the uniform perturbation of the nominal layouts [m] (paper: 0.05).
        workspace_width: Workspace size along x [m].
        workspace_height: Workspace size along y [m].
        max_speed: Speed that the action's +-1 maps to [m/s].
        max_steer: Steering angle that the action's +-1 maps to [rad].
        floor_friction: Box-floor Coulomb coefficient (see docs/env.md for the tuning).
        bumper_friction: Box-bumper Coulomb coefficient (the paper's measured 0.73).
        distance_weight: Dense reward per metre of mean box-goal error, per step.
        yaw_weight: Metres of error that one radian of yaw error counts as.
        approach_weight: Dense reward per metre from the bumper to the nearest unsolved box.
        wall_penalty: Dense reward subtracted while the car touches a wall.
        success_bonus: Reward on the step that solves the scenario.
        render_scale: Pixels per metre of ``render()`` frames.
        pixel_scale: Pixels per metre of ``"pixels"`` observations.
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
    n_boxes: int = 3
    obs_mode: str = "state"
    reward_type: str = "dense"
    control_dt: float = 0.1
    physics_dt: float = 0.005
    position_tolerance: float = 0.10
    yaw_tolerance: float = math.radians(15.0)
    jitter: float = 0.05
    workspace_width: float = 4.0
    workspace_height: float = 5.2
    max_speed: float = 1.0
    max_steer: float = 0.45
    floor_friction: float = 0.4
    bumper_friction: float = 0.73
    distance_weight: float = 0.1
    yaw_weight: float = 0.2
    approach_weight: float = 0.02
    wall_penalty: float = 0.1
    success_bonus: float = 10.0
    render_scale: float = 100.0
    pixel_scale: float = 24.0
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
        for name in ("n_boxes", "max_generation_tries"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"{name}={value!r} must be a positive integer")
        if self.n_boxes > 9:
            raise ConfigError(f"n_boxes={self.n_boxes} must be at most 9")

    def _check_numbers(self) -> None:
        positive = ("control_dt", "physics_dt", "position_tolerance", "yaw_tolerance",
                    "workspace_width", "workspace_height", "max_speed", "max_steer",
                    "floor_friction", "bumper_friction", "render_scale", "pixel_scale")
        non_negative = ("jitter", "distance_weight", "yaw_weight", "approach_weight",
                        "wall_penalty", "success_bonus")
        require_finite(self, positive, error=ConfigError)
        require_finite(self, non_negative, strict=False, error=ConfigError)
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
