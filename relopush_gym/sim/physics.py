"""PushWorld: the pymunk simulation of the car, the boxes and the walls (the only pymunk user).

Design (``physics_and_reliability.md`` section 2.4):

* Metres and seconds; ``collision_slop`` 1 mm (pymunk's default 0.1 assumes pixels); a fixed
  physics step; a **fresh Space for every scenario** (hidden contact caches make a reused or
  copied Space non-reproducible).
* The car is a dynamic body dragged by a kinematic *control body* through a force-limited
  ``PivotJoint`` (at the rear axle) and ``GearJoint``, pymunk's tank idiom. The control body
  carries the bicycle-model velocity; contacts still act on the car, so it stalls against
  a wall instead of driving through it (a kinematic pusher tunnels).
* Top-down floor friction of each box: a ``PivotJoint`` (at the centre) and a ``GearJoint``
  to the static body with ``max_bias = 0``. Every physics step, the force and torque limits
  of an awake box are set from its current twist on the ellipsoidal limit surface of a
  uniformly loaded square (:mod:`.friction`), so sliding and turning share one Coulomb
  budget; the solver then applies the saturated impulses against the centre velocity and
  the yaw rate, exactly the ellipsoid's wrench direction (docs/physics.md).
* Walls are thick static boxes outside the workspace.

Speed: the substep loop and :meth:`PushWorld.state` call Chipmunk through pymunk's cffi
binding (``pymunk._chipmunk.lib``, pinned with pymunk 7.4) instead of the Python properties
and ``Space.step``; that wrapper only adds bookkeeping for callbacks and deferred
additions, which this world never uses, and costs as much as the solver itself here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymunk
from pymunk._chipmunk import lib as _cp

from relopush_gym.geometry import outside_depth, square_corners, wrap_to_pi
from relopush_gym.sim.floor import FloorJoints
from relopush_gym.sim.friction import REST_SPEED, SQUARE_TORQUE_ARM, BoxMaterials
from relopush_gym.sim.state import DriveCommand, WorldState
from relopush_gym.tasks.scenario import Scenario

_WALL, _CAR, _BUMPER, _BOX = 1, 2, 3, 4


class PhysicsDivergence(RuntimeError):
    """The simulation produced a non-finite number; the episode cannot continue."""


@dataclass(frozen=True, slots=True)
class PhysicsParams:
    """Solver and contact settings of :class:`PushWorld`.

    Attributes:
        dt: Fixed physics step [s]; <= 5 ms keeps impact penetration below 0.5 cm at 2 m/s.
        iterations: Solver iterations per step.
        collision_slop: Allowed overlap [m] before contacts push back.
        wall_thickness: Thickness of the static walls [m] (thick walls cannot be tunnelled).
        bumper_depth: Depth of the thin bumper shape at the car's front face [m].
        box_friction: Friction coefficient of a box's surface. pymunk multiplies the two
            shapes' coefficients, so the bumper gets ``bumper_friction / box_friction`` and
            box-box contacts get ``box_friction**2``.
        car_friction: Friction coefficient of the car's sides and back.
        wall_friction: Friction coefficient of the walls.
        gravity: Used only for the Coulomb floor-friction limits [m/s^2].
        sleep_time: Boxes idle for this long [s] fall asleep: Chipmunk skips their joints and
            contacts until an awake body touches them (the car never sleeps, being joined to
            the kinematic control body). About 3x faster physics with 8 resting boxes;
            replay stays deterministic. ``inf`` disables sleeping.
        idle_speed: Speed [m/s] below which a body counts as idle; also the floor friction's
            resting speed (so a box about to sleep holds the resting limits).
        wake_check: Physics steps between two checks for boxes that woke up (every step
            for boxes already awake): a woken box keeps its resting friction limits for at
            most this many steps (4: 20 ms). Checking every step costs 1.3x env speed.
        torque_arm: Pure-spin floor-friction torque per unit of ``mu m g * size`` [m/m]:
            0.3826, the mean radius of a uniformly loaded square; the limit surface couples
            it with the force (:mod:`.friction`).
        speed_deadband: ``(zero_below, bump_below, bump_to)`` [m/s] of the motor, or None:
            the rate-limited speed ``v`` drives the car as 0 if ``|v| < zero_below``, as
            ``bump_to * sign(v)`` if ``|v| < bump_below``, else unchanged (the MuSHR VESC
            driver raises any ``0 < |erpm| < 900`` to 920; docs/env.md).
    """

    dt: float = 0.005
    iterations: int = 10
    collision_slop: float = 0.001
    wall_thickness: float = 0.5
    bumper_depth: float = 0.02
    box_friction: float = 0.8
    car_friction: float = 0.5
    wall_friction: float = 0.5
    gravity: float = 9.81
    sleep_time: float = 0.5
    idle_speed: float = REST_SPEED
    torque_arm: float = SQUARE_TORQUE_ARM
    speed_deadband: tuple[float, float, float] | None = None
    wake_check: int = 4


@dataclass(frozen=True, slots=True)
class Contacts:
    """Contacts at the end of the last physics step.

    Attributes:
        car_wall: Whether the car touches a wall.
        bumper: ``(N,)`` bool, whether box i touches the front bumper.
        car: ``(N,)`` bool, whether box i touches any part of the car (bumper or hull).
    """

    car_wall: bool
    bumper: np.ndarray
    car: np.ndarray


def _rect(body: pymunk.Body, x0: float, x1: float, y0: float, y1: float) -> pymunk.Poly:
    return pymunk.Poly(body, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)])


class PushWorld:
    """A pymunk world built from one :class:`Scenario`; build a new one for every reset.

    Args:
        scenario: Start poses of the car and the boxes, the workspace, car and box specs.
        params: Solver settings.
    """

    def __init__(self, scenario: Scenario, params: PhysicsParams | None = None,
                 materials: BoxMaterials | None = None) -> None:
        self.scenario = scenario
        self.params = params or PhysicsParams()
        spec = scenario.box_spec
        self.materials = materials or BoxMaterials.uniform(
            scenario.n_boxes, spec.mass, spec.floor_friction, spec.bumper_friction)
        if self.materials.mass.shape != (scenario.n_boxes,):
            raise ValueError(f"materials for {self.materials.mass.shape[0]} boxes, scenario "
                             f"has {scenario.n_boxes}")
        self._space = pymunk.Space()
        self._space.iterations = self.params.iterations
        self._space.collision_slop = self.params.collision_slop
        self._space.sleep_time_threshold = self.params.sleep_time
        self._space.idle_speed_threshold = self.params.idle_speed
        self._n_steps = 0
        self._speed = 0.0
        self._steer = 0.0
        self._add_walls()
        self._car, self._control = self._add_car()
        self._boxes: list[pymunk.Body] = []
        self.floor = FloorJoints(self._space, self.params.idle_speed)
        for i, pose in enumerate(scenario.box_poses()):
            self._add_box(i, pose)
        self._box_index = {next(iter(b.shapes)): i for i, b in enumerate(self._boxes)}
        self._body_ptrs = [b._body for b in (self._car, *self._boxes)]
        self._flushed = False

    def __getstate__(self) -> dict[str, object]:
        state = dict(self.__dict__)
        del state["_body_ptrs"]  # cffi pointers; rebuilt from the unpickled bodies
        return state

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        self._body_ptrs = [b._body for b in (self._car, *self._boxes)]

    @property
    def t(self) -> float:
        """Simulated time since construction [s]."""
        return self._n_steps * self.params.dt

    def _add_walls(self) -> None:
        ws, t = self.scenario.workspace, self.params.wall_thickness
        w, h, static = ws.width, ws.height, self._space.static_body
        walls = [_rect(static, -t, 0.0, -t, h + t), _rect(static, w, w + t, -t, h + t),
                 _rect(static, -t, w + t, -t, 0.0), _rect(static, -t, w + t, h, h + t)]
        for wall in walls:
            wall.friction = self.params.wall_friction
            wall.collision_type = _WALL
        self._space.add(*walls)

    def _add_car(self) -> tuple[pymunk.Body, pymunk.Body]:
        car, p = self.scenario.car, self.params
        length, hw = car.front + car.back, car.half_width
        moment = car.mass * (length**2 + car.width**2) / 12.0
        body = pymunk.Body(car.mass, moment)
        body.center_of_gravity = ((car.front - car.back) / 2.0, 0.0)
        x, y, yaw = self.scenario.robot
        # The angle first: pymunk rotates about the centre of gravity, which is not the origin.
        body.angle, body.position = float(wrap_to_pi(yaw)), (x, y)
        hull = _rect(body, -car.back, car.front - p.bumper_depth, -hw, hw)
        hull.friction, hull.collision_type = p.car_friction, _CAR
        bumper = _rect(body, car.front - p.bumper_depth, car.front, -hw, hw)
        bumper.friction = self.materials.bumper_friction / p.box_friction
        bumper.collision_type = _BUMPER
        control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        control.position, control.angle = body.position, body.angle
        pivot = pymunk.PivotJoint(control, body, (0.0, 0.0), (0.0, 0.0))
        gear = pymunk.GearJoint(control, body, 0.0, 1.0)
        for joint, limit in ((pivot, car.max_force), (gear, car.max_torque)):
            joint.max_bias, joint.max_force = 0.0, limit
        self._space.add(body, hull, bumper, control, pivot, gear)
        return body, control

    def _add_box(self, index: int, pose: np.ndarray) -> None:
        size, p, m = self.scenario.box_spec.size, self.params, self.materials
        mass = float(m.mass[index])
        body = pymunk.Body(mass, pymunk.moment_for_box(mass, (size, size)))
        body.angle, body.position = float(pose[2]), (float(pose[0]), float(pose[1]))
        shape = pymunk.Poly.create_box(body, (size, size))
        shape.friction, shape.collision_type = p.box_friction, _BOX
        self._space.add(body, shape)
        self.floor.add(body, float(m.floor_friction[index]) * mass * p.gravity,
                       p.torque_arm * size)
        self._boxes.append(body)

    def step(self, command: DriveCommand, n_steps: int) -> None:
        """Advance ``n_steps`` physics steps while the actuators chase ``command``.

        Speed and steering move towards the (clipped) targets at the car's rate limits;
        each step the control body gets the bicycle-model velocity along the car's actual
        heading, and the joints drag the car after it within their force limits.
        """
        if not self._flushed:
            self._space.step(0.0)  # lets pymunk run its one-off mass checks
            self._flushed = True
        car, dt = self.scenario.car, self.params.dt
        v_t = min(max(command.speed, -car.max_speed), car.max_speed)
        d_t = min(max(command.steer, -car.max_steer), car.max_steer)
        dv, dd = car.max_accel * dt, car.max_steer_rate * dt
        v, d, inv_l = self._speed, self._steer, 1.0 / car.wheelbase
        space, body, control = self._space._space, self._car._body, self._control._body
        get_angle, set_vel, set_omega, space_step = (
            _cp.cpBodyGetAngle, _cp.cpBodySetVelocity, _cp.cpBodySetAngularVelocity,
            _cp.cpSpaceStep)
        cos, sin, tan = math.cos, math.sin, math.tan
        zero, bump, bump_to = self.params.speed_deadband or (0.0, 0.0, 0.0)
        floor = self.floor
        awake, recheck = floor.awake(), self.params.wake_check
        for k in range(n_steps):
            if k % recheck == 0 and k:
                awake = floor.awake()
            v = v + dv if v_t > v + dv else (v - dv if v_t < v - dv else v_t)
            d = d + dd if d_t > d + dd else (d - dd if d_t < d - dd else d_t)
            u = v if abs(v) >= bump else (0.0 if abs(v) < zero else math.copysign(bump_to, v))
            yaw = get_angle(body)
            set_vel(control, (u * cos(yaw), u * sin(yaw)))
            set_omega(control, u * tan(d) * inv_l)
            if awake:
                floor.update(awake)
            space_step(space, dt)
        self._speed, self._steer = v, d
        self._n_steps += n_steps

    def state(self) -> WorldState:
        """The current snapshot; raises :class:`PhysicsDivergence` on any non-finite value."""
        get_pos, get_angle = _cp.cpBodyGetPosition, _cp.cpBodyGetAngle
        flat: list[float] = []
        for ptr in self._body_ptrs:
            p = get_pos(ptr)
            flat += (p.x, p.y, get_angle(ptr))
        car_vel = _cp.cpBodyGetVelocityAtLocalPoint(self._body_ptrs[0], (0.0, 0.0))
        yaw = flat[2]
        speed = car_vel.x * math.cos(yaw) + car_vel.y * math.sin(yaw)
        if not math.isfinite(sum(flat) + speed):
            raise PhysicsDivergence(f"non-finite state at t={self.t:.3f} s: {flat}, {speed}")
        poses = np.array(flat).reshape(-1, 3)
        poses[:, 2] = (poses[:, 2] + math.pi) % (2.0 * math.pi) - math.pi  # wrap_to_pi
        return WorldState.trusted(self.t, poses[0], speed, self._steer, poses[1:])

    def contacts(self) -> Contacts:
        """Which boxes touch the bumper and whether the car touches a wall."""
        bumper = np.zeros(len(self._boxes), dtype=bool)
        car = np.zeros(len(self._boxes), dtype=bool)
        wall = [False]

        def visit(arbiter: pymunk.Arbiter) -> None:
            a, b = arbiter.shapes
            types = {a.collision_type, b.collision_type}
            if _WALL in types:
                wall[0] = True
            elif _BOX in types:
                i = self._box_index[b if b.collision_type == _BOX else a]
                car[i] = True
                bumper[i] |= _BUMPER in types

        self._car.each_arbiter(visit)
        return Contacts(wall[0], bumper, car)

    def displace_box(self, index: int, pose: np.ndarray) -> None:
        """Move box ``index`` to ``pose`` at rest (a disturbance / test hook).

        Raises:
            ValueError: Bad index, non-finite pose, or a footprint outside the walls.
        """
        p = np.asarray(pose, dtype=np.float64)
        if not 0 <= index < len(self._boxes):
            raise ValueError(f"box index {index} out of range 0..{len(self._boxes) - 1}")
        if p.shape != (3,) or not np.isfinite(p).all():
            raise ValueError(f"pose must be 3 finite numbers (x, y, yaw), got {p.tolist()}")
        ws = self.scenario.workspace
        depth = float(outside_depth(square_corners(p, self.scenario.box_spec.size),
                                    ws.width, ws.height)[0])
        if depth > self.scenario.overlap_tolerance:
            raise ValueError(f"box pose {p.tolist()} sticks {depth:.4f} m out of the walls")
        body = self._boxes[index]
        body.angle, body.position = float(p[2]), (float(p[0]), float(p[1]))
        body.velocity, body.angular_velocity = (0.0, 0.0), 0.0
        self._space.reindex_shapes_for_body(body)
