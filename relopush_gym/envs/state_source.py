"""Where a policy reads the world from: the :class:`StateSource` protocol and the env's own.

A policy that plans (the ReloPush expert) needs more than an observation: the episode's
scenario, the current world state, the car it drives, the control period and the goal
tolerance. A :class:`StateSource` is those five facts and nothing else. The simulator is one
source (:class:`EnvStateSource`); the real car's motion capture is another (the hardware
adapter); an SB3 VecEnv gives one per env index (``agents.expert.sources``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

from relopush_gym.sim.state import WorldState
from relopush_gym.specs import CarSpec
from relopush_gym.tasks.scenario import Scenario


@dataclass(frozen=True, slots=True)
class GoalTolerance:
    """When a box counts as delivered: the env's success test (one definition for all users).

    A box counts when its centre is within ``position`` of its goal, its yaw within ``yaw``
    (modulo 90 degrees), it is at rest (speed below ``rest_speed`` and yaw rate below
    ``rest_yaw_rate``) and it does not touch the car. The episode succeeds when every box
    counts, so a box still sliding, or still on the bumper, is not delivered yet.

    Attributes:
        position: Largest centre distance to the goal [m].
        yaw: Largest yaw error modulo 90 degrees [rad] (a square box looks the same turned
            by a quarter turn).
        rest_speed: A box is at rest below this centre speed [m/s] (the env measures the
            mean over the last control step).
        rest_yaw_rate: ... and below this yaw rate [rad/s].
    """

    position: float
    yaw: float
    rest_speed: float = 0.01
    rest_yaw_rate: float = 0.05


#: The default success test: 5 cm and 10 degrees (mod 90), at rest below 1 cm/s and 0.05 rad/s.
#: ``EnvConfig`` and ``PlannerConfig`` take their defaults from here (one source of truth).
DEFAULT_TOLERANCE = GoalTolerance(0.05, math.radians(10.0))


@runtime_checkable
class StateSource(Protocol):
    """The world as a planning policy sees it (read-only, SI units)."""

    @property
    def scenario(self) -> Scenario:
        """The current episode's scenario: specs, workspace, start poses and goals."""
        ...

    @property
    def world_state(self) -> WorldState:
        """The latest snapshot of car and boxes."""
        ...

    @property
    def car(self) -> CarSpec:
        """The car driven (limits that map normalised actions to speed and steering)."""
        ...

    @property
    def control_dt(self) -> float:
        """The period between two actions [s]."""
        ...

    @property
    def goal_tolerance(self) -> GoalTolerance:
        """The env's success test, the one source of truth for planners and policies."""
        ...


class EnvStateSource:
    """A :class:`StateSource` reading a (possibly wrapped) ReloPush env in this process.

    Args:
        env: A Gymnasium env whose ``unwrapped`` is a ``ReloPushEnv``.
    """

    def __init__(self, env: Any) -> None:
        self._base = env.unwrapped
        self._noisy = bool(self._base.config.randomization_settings.noisy_state_source)

    @property
    def scenario(self) -> Scenario:
        """The env's current scenario (raises ``ResetNeeded`` before the first reset)."""
        return self._base.scenario

    @property
    def world_state(self) -> WorldState:
        """The env's world after the last reset or step.

        With the env kwarg ``noisy_state_source`` (on in the ``"real_robot"`` preset) it is
        the observation's noisy poses (``observed_state``), as a real robot's motion
        capture would report them; otherwise the exact simulated state.
        """
        return self._base.observed_state if self._noisy else self._base.world_state

    @property
    def car(self) -> CarSpec:
        """The env's car spec."""
        return self._base.car

    @property
    def control_dt(self) -> float:
        """The env's step period [s]."""
        return float(self._base.config.control_dt)

    @property
    def goal_tolerance(self) -> GoalTolerance:
        """The env's success test (``EnvConfig.goal_tolerance``)."""
        tol: GoalTolerance = self._base.config.goal_tolerance
        return tol
