"""CarStateSource: what a planning policy reads when the world is a car, not the env.

The scenario (specs, workspace, goals, box names and assignment) comes from the episode's
problem; its start poses are replaced once, at construction, by where the car measures the
car and the boxes, because the real world never starts exactly at the file's poses. The
world state is the car's latest measurement. Together these are the five facts of a
:class:`~relopush_gym.envs.state_source.StateSource`.
"""

from __future__ import annotations

from agents.car.interface import CarInterface
from relopush_gym.envs.state_source import GoalTolerance
from relopush_gym.sim.state import WorldState
from relopush_gym.specs import CarSpec
from relopush_gym.tasks.scenario import Scenario


class CarStateSource:
    """A :class:`~relopush_gym.envs.state_source.StateSource` backed by a :class:`CarInterface`.

    Args:
        car: The car whose measurements are the world state (e.g. ``MushrRos1Car``).
        problem: The episode's scenario (goals and assignment); start poses are replaced
            by the car's current measurement.
        control_dt: The policy period [s] (the env's ``control_dt``).
        goal_tolerance: The env's success test.
    """

    def __init__(self, car: CarInterface, problem: Scenario, control_dt: float,
                 goal_tolerance: GoalTolerance) -> None:
        self._car = car
        now = car.read_state()
        self._scenario = problem.with_state(now.robot, now.boxes)
        self._dt = float(control_dt)
        self._tolerance = goal_tolerance

    @property
    def scenario(self) -> Scenario:
        """The problem from the measured start (fixed for the episode)."""
        return self._scenario

    @property
    def world_state(self) -> WorldState:
        """The car's latest measurement."""
        return self._car.read_state()

    @property
    def car(self) -> CarSpec:
        """The car's spec (the action scale)."""
        return self._car.car

    @property
    def control_dt(self) -> float:
        """The policy period [s]."""
        return self._dt

    @property
    def goal_tolerance(self) -> GoalTolerance:
        """When a box counts as at its goal."""
        return self._tolerance
