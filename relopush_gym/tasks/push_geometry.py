"""Pushing geometry the env needs: where the car stands to push, and which pushes fit the room.

A cube of yaw ``th`` is pushed face-on from one of four headings ``th + k pi/2``; the box
centre then sits ``contact_offset = car.front + size / 2`` (0.375 m) ahead of the rear axle.
The *push footprint* at a rear-axle pose is the car body plus the box ahead of it. Two users:

* :func:`arrival_shift` (``scenario.fit_goals``): the smallest move of a goal that lets at
  least one pushing pose deliver the box there with the whole footprint inside the walls.
* :func:`push_is_feasible` (the Push task generator): whether a box can be pushed to its goal
  with a path of turning radius ``r_push`` (1.55 m, the planner's push-stable limit), whose
  footprints all stay inside the walls. The certificate is one of two path shapes, which
  are sufficient but not necessary: a straight push with an S-bend (end heading = start
  heading) or a straight-quarter-turn-straight push (end heading +-90 degrees).

Pure numpy; SI units. This module does not import ``planners`` (dependencies point one way).
"""

from __future__ import annotations

import math

import numpy as np

from relopush_gym.geometry import rect_corners, square_corners
from relopush_gym.specs import BoxSpec, CarSpec, Workspace, contact_offset

#: The planner's push turning radius of the rear axle [m] (0.29 / tan 0.185).
R_PUSH = 0.29 / math.tan(0.185)


def push_footprints(axle: np.ndarray, car: CarSpec, box: BoxSpec) -> np.ndarray:
    """``(N, 8, 2)`` corners of the car body and of the box on its bumper at ``(N, 3)`` poses."""
    a = np.asarray(axle, dtype=np.float64).reshape(-1, 3)
    centre = a.copy()
    off = contact_offset(car, box)
    centre[:, 0] += off * np.cos(a[:, 2])
    centre[:, 1] += off * np.sin(a[:, 2])
    body = rect_corners(a, car.front, car.back, car.half_width)
    return np.concatenate([body, square_corners(centre, box.size)], axis=1)


def wall_shift(corners: np.ndarray, ws: Workspace, margin: float) -> np.ndarray:
    """``(N, 2)`` smallest world-axis moves that bring each polygon ``margin`` inside the walls.

    A polygon wider than the shrunken room gets a NaN row (no move can fit it).
    """
    c = np.asarray(corners, dtype=np.float64)
    lo, hi = c.min(axis=1), c.max(axis=1)
    room = np.array([ws.width, ws.height]) - margin
    shift = np.maximum(margin - lo, 0.0) - np.maximum(hi - room, 0.0)
    too_wide = (hi - lo) > room - margin
    shift[too_wide] = np.nan
    return shift


def arrival_shift(goal: np.ndarray, car: CarSpec, box: BoxSpec, ws: Workspace,
                  margin: float) -> tuple[np.ndarray, float]:
    """The smallest move of a goal ``(x, y, th)`` so that one pushing pose delivers the box there.

    Returns:
        The move ``(dx, dy)`` [m] (zeros when a pushing pose already fits) and the push
        heading [rad] it serves. NaNs when no heading fits the room at all.
    """
    g = np.asarray(goal, dtype=np.float64)
    heads = g[2] + np.arange(4) * (np.pi / 2.0)
    off = contact_offset(car, box)
    axle = np.column_stack([g[0] - off * np.cos(heads), g[1] - off * np.sin(heads), heads])
    shifts = wall_shift(push_footprints(axle, car, box), ws, margin)
    norms = np.hypot(shifts[:, 0], shifts[:, 1])
    if np.isnan(norms).all():
        return np.full(2, np.nan), math.nan
    k = int(np.nanargmin(norms))
    return shifts[k], float(heads[k])


def _integrate(start: np.ndarray, segments: list[tuple[float, float]], step: float
               ) -> np.ndarray:
    """Poses every ``step`` [m] along ``(length [m], curvature [1/m])`` segments from ``start``."""
    x, y, th = (float(v) for v in start)
    out = [(x, y, th)]
    for length, kappa in segments:
        n = max(1, math.ceil(length / step))
        ds = length / n
        for _ in range(n):
            if kappa == 0.0:
                x, y = x + ds * math.cos(th), y + ds * math.sin(th)
            else:
                t2 = th + kappa * ds
                x += (math.sin(t2) - math.sin(th)) / kappa
                y += (math.cos(th) - math.cos(t2)) / kappa
                th = t2
            out.append((x, y, th))
    return np.array(out)


def push_paths(box: np.ndarray, goal_xy: np.ndarray, car: CarSpec, spec: BoxSpec,
               r_push: float = R_PUSH, step: float = 0.05) -> list[np.ndarray]:
    """Rear-axle poses ``(M, 3)`` of every certificate path pushing ``box`` to ``goal_xy``.

    For each of the box's four push headings: an S-bend (or straight) push when the goal lies
    ahead with a lateral offset below ``2 r_push``, and a quarter turn when it lies at least
    ``r_push`` ahead and ``r_push`` to a side (the rear axle's offsets).
    """
    b, g = np.asarray(box, dtype=np.float64), np.asarray(goal_xy, dtype=np.float64)
    off, r, paths = contact_offset(car, spec), r_push, []
    for k in range(4):
        th = float(b[2]) + k * math.pi / 2.0
        u = np.array([math.cos(th), math.sin(th)])
        start = np.array([b[0] - off * u[0], b[1] - off * u[1], th])
        d = g - b[:2]
        f, lat = float(d @ u), float(-d[0] * u[1] + d[1] * u[0])
        side = 1.0 if lat >= 0.0 else -1.0
        if abs(lat) <= 2.0 * r:
            phi = math.acos(1.0 - abs(lat) / (2.0 * r))
            s = f - 2.0 * r * math.sin(phi)
            if s >= 0.0:
                segs = [(s, 0.0), (r * phi, side / r), (r * phi, -side / r)]
                paths.append(_integrate(start, [q for q in segs if q[0] > 0.0], step))
        # quarter turn: the rear axle ends off * (u1 - u0) closer than the box centre
        f1, lat1 = f + off, abs(lat) - off
        if f1 >= r and lat1 >= r:
            segs = [(f1 - r, 0.0), (r * math.pi / 2.0, side / r), (lat1 - r, 0.0)]
            paths.append(_integrate(start, [q for q in segs if q[0] > 0.0], step))
    return paths


def push_is_feasible(box: np.ndarray, goal_xy: np.ndarray, car: CarSpec, spec: BoxSpec,
                     ws: Workspace, margin: float, standoff: float = 0.25,
                     obstacles: np.ndarray | None = None) -> bool:
    """Whether some certificate path pushes ``box`` to ``goal_xy`` inside the walls.

    Every sampled footprint (car + box) must stay ``margin`` [m] inside the walls, and so must
    the car on its straight ``standoff`` [m] approach to the contact pose. ``obstacles``
    ``(K, 3)`` are other cubes the footprints must stay ``margin`` away from (their bounding
    circles, a conservative test).
    """
    for path in push_paths(box, goal_xy, car, spec):
        approach = path[:1].repeat(6, axis=0)
        back = np.linspace(standoff, 0.0, 6)
        approach[:, 0] -= back * np.cos(approach[:, 2])
        approach[:, 1] -= back * np.sin(approach[:, 2])
        car_only = rect_corners(approach, car.front, car.back, car.half_width)
        feet = push_footprints(path, car, spec)
        if not (_inside(car_only, ws, margin) and _inside(feet, ws, margin)):
            continue
        if obstacles is not None and len(obstacles) and _hits(feet, obstacles, spec, margin):
            continue
        return True
    return False


def _inside(corners: np.ndarray, ws: Workspace, margin: float) -> bool:
    lo, hi = corners.min(axis=(0, 1)), corners.max(axis=(0, 1))
    return bool((lo >= margin).all() and hi[0] <= ws.width - margin
                and hi[1] <= ws.height - margin)


def _hits(feet: np.ndarray, obstacles: np.ndarray, spec: BoxSpec, margin: float) -> bool:
    """Whether any footprint polygon comes within ``margin`` of an obstacle cube's circle."""
    centres = np.asarray(obstacles, dtype=np.float64)[:, :2]
    radius = spec.size * math.sqrt(0.5) + margin
    lo, hi = feet.min(axis=1), feet.max(axis=1)  # (M, 2) bounding boxes of the footprints
    near = np.clip(centres[None], lo[:, None], hi[:, None])
    return bool((np.linalg.norm(near - centres[None], axis=-1) < radius).any())
