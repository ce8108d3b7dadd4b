"""Exact-geometry penetration monitor for world states (independent of pymunk's contacts).

pymunk 7.4's ``shapes_collide`` asserts on shapes that do not touch and reports a positive
distance for some overlapping pairs (``physics_and_reliability.md`` section 0, item 6), so
the soak tests and any safety check measure overlaps with the separating-axis theorem of
:mod:`relopush_gym.geometry` instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from relopush_gym.geometry import outside_depth, polygons_overlap_depth, square_corners
from relopush_gym.sim.state import WorldState
from relopush_gym.tasks.scenario import Scenario, robot_corners


@dataclass(frozen=True, slots=True)
class Penetration:
    """Worst overlaps of one state [m].

    Attributes:
        body: Deepest overlap between two bodies (car-box or box-box).
        wall: Deepest protrusion of any body's footprint beyond a wall face.
        pair: ``(i, j)`` of the deepest body pair (0 = car, k = box k-1), or None.
    """

    body: float
    wall: float
    pair: tuple[int, int] | None

    @property
    def worst(self) -> float:
        """The larger of the two depths [m]."""
        return max(self.body, self.wall)


def footprints(state: WorldState, scenario: Scenario) -> np.ndarray:
    """``(1 + N, 4, 2)`` corners: the car's body, then every box."""
    car = robot_corners(state.robot, scenario.car)
    boxes = square_corners(state.boxes, scenario.box_spec.size).reshape(-1, 4, 2)
    return np.concatenate([car, boxes], axis=0)


def penetration(state: WorldState, scenario: Scenario) -> Penetration:
    """Measure overlaps of ``state``; pairs are prefiltered by their bounding circles."""
    polys = footprints(state, scenario)
    ws = scenario.workspace
    wall = float(outside_depth(polys, ws.width, ws.height).max())
    centres = polys.mean(axis=1)
    radii = np.linalg.norm(polys - centres[:, None, :], axis=-1).max(axis=1)
    gap = np.linalg.norm(centres[:, None] - centres[None], axis=-1) - radii[:, None] - radii
    i_idx, j_idx = np.nonzero(np.triu(gap < 0.0, 1))
    best, pair = 0.0, None
    for i, j in zip(i_idx.tolist(), j_idx.tolist(), strict=True):
        depth = polygons_overlap_depth(polys[i], polys[j])
        if depth > best:
            best, pair = depth, (i, j)
    return Penetration(best, wall, pair)
