"""Physical specifications shared by the simulator, the planner and the hardware adapter.

All lengths are metres, angles radians, masses kilograms, times seconds. Values default to the
1/10-scale MuSHR car and the paper's 0.15 m cubes (``relopush_reference.md`` sections 2-3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from relopush_gym.validation import require_finite


@dataclass(frozen=True, slots=True)
class CarSpec:
    """The car's geometry, limits and servo.

    The reference point is the rear axle; x points forward, y left. The flat bumper is the
    front face of the body at ``front`` metres ahead of the rear axle.

    Attributes:
        wheelbase: Rear axle to front axle [m].
        width: Body width [m].
        front: Rear axle to the bumper face [m].
        back: Rear axle to the rear end [m].
        max_speed: Speed limit in either direction [m/s]; the action's +-1 maps here.
        max_steer: Steering limit [rad]; the action's +-1 maps here.
        max_accel: Rate limit of the speed [m/s^2], as on the real car's controller.
        max_steer_rate: Rate limit of the steering angle [rad/s].
        mass: Car mass [kg].
        max_force: Force limit of the servo that drags the car [N].
        max_torque: Torque limit of the servo [N m].
    """

    wheelbase: float = 0.29
    width: float = 0.285
    front: float = 0.30
    back: float = 0.12
    max_speed: float = 1.0
    max_steer: float = 0.45
    max_accel: float = 2.5
    max_steer_rate: float = 3.2
    mass: float = 3.5
    max_force: float = 40.0
    max_torque: float = 20.0

    def __post_init__(self) -> None:
        require_finite(self, ("wheelbase", "width", "front", "back", "max_speed", "max_steer",
                              "max_accel", "max_steer_rate", "mass", "max_force", "max_torque"))
        if self.max_steer >= math.pi / 2:
            raise ValueError(f"CarSpec.max_steer must be < pi/2, got {self.max_steer}")

    def turning_radius(self, steer: float) -> float:
        """Turning radius [m] of the rear axle at steering angle ``steer`` [rad]."""
        return self.wheelbase / math.tan(abs(steer))

    @property
    def half_width(self) -> float:
        """Half the body width [m]."""
        return self.width / 2.0


@dataclass(frozen=True, slots=True)
class BoxSpec:
    """A pushable cube.

    Attributes:
        size: Side length [m].
        mass: Mass [kg].
        floor_friction: Coulomb coefficient against the floor (top-down friction joints).
        bumper_friction: Coulomb coefficient against the car's bumper (the paper's 0.73).
    """

    size: float = 0.15
    mass: float = 0.44
    floor_friction: float = 0.4
    bumper_friction: float = 0.73

    def __post_init__(self) -> None:
        require_finite(self, ("size", "mass", "floor_friction", "bumper_friction"))


@dataclass(frozen=True, slots=True)
class Workspace:
    """The walled rectangle ``[0, width] x [0, height]`` [m]; the paper's is 4 x 5.2 m."""

    width: float = 4.0
    height: float = 5.2

    def __post_init__(self) -> None:
        require_finite(self, ("width", "height"))

    def contains_point(self, x: float, y: float) -> bool:
        """Whether the point ``(x, y)`` lies inside the closed rectangle."""
        return 0.0 <= x <= self.width and 0.0 <= y <= self.height


def contact_offset(car: CarSpec, box: BoxSpec) -> float:
    """Rear axle -> box centre distance [m] while the box touches the flat front bumper.

    ``car.front + box.size / 2`` (0.375 m for the MuSHR and the 0.15 m box): the one home of
    this fact for the physics, the env's scoring, the planners and the validator.
    """
    return car.front + box.size / 2.0
