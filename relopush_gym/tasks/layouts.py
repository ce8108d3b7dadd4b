"""Start layouts: the paper's nominal scenarios (with its +-5 cm jitter) and random layouts.

The nominal positions are the ones the paper's instance files were generated from
(``fluentrobotics/ReloPush: script/testdata_gen_from_nominal.py``, tabulated in
``relopush_reference.md`` section 13). Each reset perturbs x and y of every box, goal and the
robot by an independent uniform draw from the env's ``np_random``, as the paper did; yaws are
not perturbed. Goals where no pushing pose fits the room are moved as little as needed
(``scenario.fit_goals``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from relopush_gym.geometry import to_local
from relopush_gym.specs import BoxSpec, CarSpec, Workspace
from relopush_gym.tasks.scenario import Placement, Scenario, ScenarioError, fit_goals

_Row = tuple[str, float, float, float]


@dataclass(frozen=True, slots=True)
class NominalLayout:
    """A paper scenario before jitter: ``(name, x [m], y [m], th [rad])`` rows."""

    boxes: tuple[_Row, ...]
    goals: tuple[_Row, ...]
    assignment: tuple[tuple[str, str], ...]
    robot: tuple[float, float, float]


def _rows(prefix: str, xys: list[tuple[float, ...]]) -> tuple[_Row, ...]:
    return tuple((f"{prefix}{i + 1}", r[0], r[1], r[2] if len(r) > 2 else 0.0)
                 for i, r in enumerate(xys))


def _identity(n: int) -> tuple[tuple[str, str], ...]:
    return tuple((f"b{i}", f"d{i}") for i in range(1, n + 1))


#: The paper's nominal layouts by scenario name (m2 is data_2o1r, the blocker scene).
NOMINAL: dict[str, NominalLayout] = {
    "m2": NominalLayout(_rows("b", [(2.05, 3.65), (1.0, 3.65)]),
                        _rows("d", [(0.0, 0.0), (3.0, 3.65)]),
                        _identity(2), (2.0, 2.5, 1.5708)),
    "m3": NominalLayout(_rows("b", [(1.0, 1.5), (1.4, 2.3), (1.2, 3.1)]),
                        _rows("d", [(3.6, 1.5), (3.8, 2.3), (3.4, 3.1)]),
                        (("b1", "d2"), ("b3", "d1"), ("b2", "d3")), (2.0, 2.5, 1.5708)),
    "m4": NominalLayout(_rows("b", [(2.9, 2.13), (0.58, 4.04), (2.9, 3.37), (2.09, 0.8)]),
                        _rows("d", [(1.47, 4.39), (0.33, 2.91), (1.12, 1.88), (0.63, 0.76)]),
                        (("b1", "d2"), ("b3", "d1"), ("b2", "d3"), ("b4", "d4")),
                        (2.35, 2.43, 1.5708)),
    "m5": NominalLayout(
        _rows("b", [(2.8, 3.4), (1.4, 2.3), (1.35, 4.0), (3.0, 2.3), (1.58, 4.7)]),
        _rows("d", [(3.6, 1.5), (3.8, 2.3), (3.4, 3.1), (2.9, 4.0, 3.0), (3.8, 5.0)]),
        _identity(5), (2.35, 2.43, 1.5708)),
    "m6": NominalLayout(
        _rows("b", [(3.735403340155436, 2.4734257276055715),
                    (0.92667146712201987, 0.7097366685520656), (0.97, 2.56),
                    (2.549343365221235, 3.891071067604316),
                    (1.227864392727091, 3.4392290840385407),
                    (2.2124319235785139, 0.6168052994577845)]),
        _rows("d", [(0.75007250020825, 0.714723733004034),
                    (3.7172613891475708, 2.541671923375169), (2.05, 2.56),
                    (3.02991373378123, 3.2185004448812062), (0.9, 4.6),
                    (3.5734931508421695, 0.3606829184492558)]),
        _identity(6), (3.5, 3.5, 3.14)),
    "m8": NominalLayout(
        _rows("b", [(2.7, 1.35), (2.0, 3.65), (1.859768060937678, 1.5527463843161248),
                    (2.0955643754298705, 2.3648729443013004),
                    (3.0339532378313083, 3.230031618298209),
                    (2.057889498500512, 4.5150535749109396),
                    (1.0212564274001336, 2.9369488424964865),
                    (2.744867319746987, 0.7558198592370361)]),
        _rows("d", [(3.6, 0.45), (3.6, 1.55), (3.6, 2.65), (3.6, 3.75), (0.4, 0.45),
                    (0.4, 1.6), (0.4, 2.8), (0.4, 4.0)]),
        _identity(8), (1.0, 1.0, 1.5708)),
}


class ScenarioGenerationError(ValueError):
    """Rejection sampling found no valid random layout within the allowed attempts."""

    def __init__(self, n_boxes: int, attempts: int) -> None:
        self.n_boxes, self.attempts = n_boxes, attempts
        super().__init__(f"no valid layout with {n_boxes} boxes after {attempts} attempts; "
                         "use fewer boxes, a larger workspace or a smaller separation")


def nominal_scenario(
    name: str,
    rng: np.random.Generator,
    jitter: float = 0.05,
    workspace: Workspace | None = None,
    car: CarSpec | None = None,
    box_spec: BoxSpec | None = None,
) -> Scenario:
    """The paper's scenario ``name`` with uniform ``+-jitter`` [m] on every x and y.

    Draws, in order, the boxes' (x, y), the goals' (x, y) and the robot's (x, y).

    Raises:
        KeyError: Unknown ``name``.
        ScenarioError: The jittered layout is invalid (e.g. in a too small workspace).
    """
    lay = NOMINAL[name]

    def place(rows: tuple[_Row, ...]) -> tuple[Placement, ...]:
        d = rng.uniform(-jitter, jitter, size=(len(rows), 2))
        return tuple(Placement(n, x + dx, y + dy, th)
                     for (n, x, y, th), (dx, dy) in zip(rows, d, strict=True))

    boxes, goals = place(lay.boxes), place(lay.goals)
    dx, dy = rng.uniform(-jitter, jitter, size=2)
    robot = (lay.robot[0] + float(dx), lay.robot[1] + float(dy), lay.robot[2])
    ws, spec = workspace or Workspace(), box_spec or BoxSpec()
    # Goals within a cube's reach of a wall are fitted (as scenario.fit_goals does) before
    # validation: the jitter can put the centre of m2's corner goal d1 just outside the room.
    # Goals further out (a too small workspace) are left for validation to reject.
    lo = spec.size / 2.0 + 0.01
    goals = tuple(Placement(g.name, _fit(g.x, lo, ws.width), _fit(g.y, lo, ws.height), g.th)
                  for g in goals)
    return fit_goals(Scenario(boxes, goals, lay.assignment, robot, ws, car or CarSpec(), spec))


def _fit(v: float, lo: float, size: float) -> float:
    """``v`` clipped to ``[lo, size - lo]`` if it is at most ``lo`` outside ``[0, size]``."""
    return float(np.clip(v, lo, size - lo)) if -lo <= v <= size + lo else v


@dataclass(frozen=True, slots=True)
class RandomLayoutParams:
    """Rejection-sampling rules for random layouts (axis-aligned cubes, as in the paper).

    Attributes:
        n_boxes: Number of boxes (and goals).
        wall_margin: Minimum distance of box and goal centres from the walls [m].
        min_separation: Minimum distance between box centres, and between goal centres [m].
        robot_clearance: Minimum gap between the car's footprint and any box [m].
        min_goal_distance: Minimum distance of each box from its own goal [m].
        max_tries: Whole-layout attempts before :class:`ScenarioGenerationError`, and
            draws per item within one attempt.
    """

    n_boxes: int = 3
    wall_margin: float = 0.35
    min_separation: float = 0.5
    robot_clearance: float = 0.15
    min_goal_distance: float = 0.5
    max_tries: int = 100


def _robot_clear(robot: np.ndarray, xy: np.ndarray, car: CarSpec, reach: float) -> bool:
    local = to_local(robot, xy)[0]
    inside = ((local[:, 0] > -car.back - reach) & (local[:, 0] < car.front + reach)
              & (np.abs(local[:, 1]) < car.half_width + reach))
    return not bool(inside.any())


def _place_points(rng: np.random.Generator, p: RandomLayoutParams, ws: Workspace,
                  accept: Callable[[np.ndarray, np.ndarray], bool]) -> np.ndarray | None:
    """Place ``n_boxes`` points one by one, each within ``max_tries`` draws, or give up."""
    lo, placed = p.wall_margin, np.zeros((0, 2))
    for _ in range(p.n_boxes):
        for _ in range(p.max_tries):
            xy = rng.uniform((lo, lo), (ws.width - lo, ws.height - lo))
            far = bool((np.linalg.norm(placed - xy, axis=1) >= p.min_separation).all())
            if far and accept(xy, placed):
                placed = np.vstack([placed, xy])
                break
        else:
            return None
    return placed


def _candidate(rng: np.random.Generator, p: RandomLayoutParams, ws: Workspace, car: CarSpec,
               spec: BoxSpec) -> Scenario | None:
    robot = np.array([*rng.uniform((0.5, 0.5), (ws.width - 0.5, ws.height - 0.5)),
                      rng.uniform(-np.pi, np.pi)])
    reach = spec.size * np.sqrt(0.5) + p.robot_clearance
    boxes = _place_points(rng, p, ws, lambda xy, _: _robot_clear(robot, xy, car, reach))
    if boxes is None:
        return None
    own = boxes
    goals = _place_points(
        rng, p, ws, lambda xy, placed: bool(np.linalg.norm(own[len(placed)] - xy)
                                            >= p.min_goal_distance))
    if goals is None:
        return None
    try:
        return Scenario(
            tuple(Placement(f"b{i + 1}", float(x), float(y)) for i, (x, y) in enumerate(boxes)),
            tuple(Placement(f"d{i + 1}", float(x), float(y)) for i, (x, y) in enumerate(goals)),
            _identity(p.n_boxes), (float(robot[0]), float(robot[1]), float(robot[2])),
            ws, car, spec)
    except ScenarioError:
        return None


def random_scenario(
    rng: np.random.Generator,
    params: RandomLayoutParams | None = None,
    workspace: Workspace | None = None,
    car: CarSpec | None = None,
    box_spec: BoxSpec | None = None,
) -> Scenario:
    """A random layout by rejection sampling; box i is assigned goal i.

    Raises:
        ScenarioGenerationError: No valid layout within ``params.max_tries`` attempts.
    """
    p = params or RandomLayoutParams()
    ws, c, spec = workspace or Workspace(), car or CarSpec(), box_spec or BoxSpec()
    for _ in range(p.max_tries):
        s = _candidate(rng, p, ws, c, spec)
        if s is not None:
            return s
    raise ScenarioGenerationError(p.n_boxes, p.max_tries)
