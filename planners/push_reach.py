"""Where one box can be pushed: an exhaustive search over box poses with any face changes.

The search runs over box poses, not car poses. From a box pose the car may push on any of the
4 faces (so any number of face changes) along a forward arc of ``step`` metres whose
curvature is a fraction (``curvatures``) of ``1 / r_push``, the box held at the bumper. A
push is kept when the car + box footprint is free at its start, its end and the
``samples - 1`` poses between (spaced ``step / samples``) and, where a ``standoff`` is given,
the car alone is free that far behind the face (where the planner's approach ends). Reached
poses are kept once per cell of ``(x, y, yaw mod 90 deg)``; the search runs layer by layer
until a pose is accepted or no new cell is reached, so it is exhaustive on that lattice.

Two users:

- the failure certificate (``planners.certificate``) runs it in the empty room with no
  standoff and a goal test ``goal_slack`` looser than the env's tolerance. It checks less
  than the planner does (no drive between faces, no standoff, no checks between its samples),
  so it over-approximates where the planner can take the box; a goal it never comes near is
  out of the planner's reach on that lattice. Two poses in one cell count as one (the usual
  Hybrid A* pruning), so the proof holds for the search lattice;
- the planner's last resort (``planners.relopush.last_resort``) runs it in the live world
  with the standoff, and accepts a pose from which a free Dubins push reaches an arrival.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from planners.geometry.collision import CollisionWorld, Footprint

FloatArray = NDArray[np.float64]
QUARTER = math.pi / 2.0
#: Which of ``(N, 3)`` box poses are accepted as arrived.
Accept = Callable[[FloatArray], NDArray[np.bool_]]


@dataclass(frozen=True, slots=True)
class PushReachConfig:
    """The search lattice.

    Args:
        cell: Cell side [m] of the reached-pose pruning.
        yaw_cell: Cell width [rad] of the box yaw (mod 90 deg).
        step: Arc length [m] of one push.
        curvatures: Push curvatures as fractions of ``1 / r_push`` (so within its limit).
        samples: Footprint checks per push beyond its start (its end included).
        goal_slack: What the certificate adds to the goal tolerance [m] (and ``yaw_cell`` to
            the yaw tolerance), so a pose pruned near the goal's cell still counts.
        max_cells: Cap on reached cells; stopping there means "not exhausted".
    """

    cell: float = 0.04
    yaw_cell: float = math.radians(3.0)
    step: float = 0.1
    curvatures: tuple[float, ...] = (-1.0, -0.5, 0.0, 0.5, 1.0)
    samples: int = 2
    goal_slack: float = 0.04
    max_cells: int = 3_000_000

    def __post_init__(self) -> None:
        if min(self.cell, self.yaw_cell, self.step) <= 0 or self.samples < 1:
            raise ValueError(f"PushReachConfig needs positive cells, step and samples: {self}")
        if not self.curvatures or any(abs(c) > 1.0 for c in self.curvatures):
            raise ValueError(f"PushReachConfig.curvatures must lie in [-1, 1]: {self.curvatures}")


@dataclass(frozen=True, slots=True)
class PushReach:
    """The outcome.

    ``pushes`` are the rear-axle samples ``(samples + 1, 3)`` of each push from the start to
    the accepted pose ``box`` (empty when the start itself is accepted or nothing is).
    """

    reached: bool
    exhausted: bool
    cells: int
    layers: int
    pushes: tuple[FloatArray, ...] = ()
    box: FloatArray | None = None


def canonical(poses: FloatArray) -> FloatArray:
    """Box poses with yaw folded into ``[-pi/4, pi/4)`` (a square box looks the same)."""
    out = poses.copy()
    out[:, 2] = (out[:, 2] + QUARTER / 2.0) % QUARTER - QUARTER / 2.0
    return out


@dataclass(frozen=True, slots=True)
class _Layer:
    boxes: FloatArray
    parent: NDArray[np.int64]
    push: NDArray[np.int64]


class PushReachSearch:
    """The search for one car and box (see the module doc).

    Args:
        off: Rear axle -> box centre distance [m] with the box at the bumper.
        r_push: Smallest pushing turning radius [m].
        push_fp: The car + box footprint in the rear-axle frame.
        config: The lattice.
        standoff: If given, a push needs the car (``car_fp``) free this far [m] behind it.
        car_fp: The car's footprint (with ``standoff``).
    """

    def __init__(self, off: float, r_push: float, push_fp: Footprint,
                 config: PushReachConfig | None = None, standoff: float | None = None,
                 car_fp: Footprint | None = None) -> None:
        if standoff is not None and car_fp is None:
            raise ValueError("PushReachSearch: a standoff needs the car footprint")
        self.off, self.r_push, self.push_fp = off, r_push, push_fp
        self.config = config or PushReachConfig()
        self.standoff, self.car_fp = standoff, car_fp

    def pushes(self, boxes: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Car samples ``(B, 4 C, S + 1, 3)`` and end box poses ``(B * 4 C, 3)`` of each push."""
        cfg, off = self.config, self.off
        heads = boxes[:, None, 2] + QUARTER * np.arange(4.0)[None, :]
        h0 = heads[:, :, None, None]
        x0 = (boxes[:, None, 0] - off * np.cos(heads))[:, :, None, None]
        y0 = (boxes[:, None, 1] - off * np.sin(heads))[:, :, None, None]
        kappa = (np.asarray(cfg.curvatures) / self.r_push)[None, None, :, None]
        s = cfg.step * np.arange(cfg.samples + 1) / cfg.samples
        dh = kappa * s
        line = kappa == 0.0
        k = np.where(line, 1.0, kappa)
        dx = np.where(line, s * np.cos(h0), (np.sin(h0 + dh) - np.sin(h0)) / k)
        dy = np.where(line, s * np.sin(h0), (np.cos(h0) - np.cos(h0 + dh)) / k)
        car = np.stack(np.broadcast_arrays(x0 + dx, y0 + dy, h0 + dh), axis=-1)
        car = car.reshape(len(boxes), -1, cfg.samples + 1, 3)
        end = car[:, :, -1].reshape(-1, 3)
        box = np.column_stack([end[:, 0] + off * np.cos(end[:, 2]),
                               end[:, 1] + off * np.sin(end[:, 2]), end[:, 2]])
        return car, canonical(box)

    def run(self, start: FloatArray, world: CollisionWorld, accept: Accept,
            ignore: list[int] | None = None, check: Callable[[], None] | None = None
            ) -> PushReach:
        """Search from box pose ``start`` (3,) until ``accept`` takes a reached pose.

        Args:
            start: The box pose ``(x [m], y [m], yaw [rad])``.
            world: Walls and obstacles.
            accept: Which reached box poses end the search.
            ignore: Obstacle indices to treat as absent (the pushed box itself).
            check: Called once per layer (the planner's deadline check).
        """
        cfg = self.config
        grid = _Grid(world, cfg)
        layers = [_Layer(canonical(np.asarray(start, dtype=np.float64).reshape(1, 3)),
                         np.zeros(1, np.int64), np.zeros(1, np.int64))]
        grid.mark(layers[0].boxes)
        cells = 1
        while len(layers[-1].boxes):
            hit = np.flatnonzero(accept(layers[-1].boxes))
            if len(hit):
                return self._found(layers, int(hit[0]), cells)
            if cells > cfg.max_cells:
                return PushReach(False, False, cells, len(layers) - 1)
            if check is not None:
                check()
            layers.append(self._expand(layers[-1].boxes, grid, world, ignore))
            cells += len(layers[-1].boxes)
        return PushReach(False, True, cells, len(layers) - 1)

    def _expand(self, boxes: FloatArray, grid: _Grid, world: CollisionWorld,
                ignore: list[int] | None) -> _Layer:
        """The new cells one push away from ``boxes`` (marked in ``grid``)."""
        car, ends = self.pushes(boxes)
        n = car.shape[1]
        ok = world.trusted_poses_free(np.ascontiguousarray(car.reshape(-1, 3)), self.push_fp,
                                      ignore).reshape(-1, car.shape[2]).all(axis=1)
        if self.standoff is not None:
            assert self.car_fp is not None
            back = car[:, :, 0].reshape(-1, 3).copy()
            back[:, 0] -= self.standoff * np.cos(back[:, 2])
            back[:, 1] -= self.standoff * np.sin(back[:, 2])
            ok &= world.trusted_poses_free(back, self.car_fp, ignore)
        rows = np.flatnonzero(ok)
        keep = grid.claim(ends[rows])
        rows = rows[keep]
        return _Layer(ends[rows], rows // n, rows % n)

    def _found(self, layers: list[_Layer], row: int, cells: int) -> PushReach:
        """The pushes from the start to ``layers[-1].boxes[row]``."""
        box, out = layers[-1].boxes[row].copy(), []
        for depth in range(len(layers) - 1, 0, -1):
            layer = layers[depth]
            parent = layers[depth - 1].boxes[layer.parent[row]]
            out.append(self.pushes(parent[None])[0][0, layer.push[row]])
            row = int(layer.parent[row])
        return PushReach(True, False, cells, len(layers) - 1, tuple(out[::-1]), box)


class _Grid:
    """The reached cells of ``(x, y, yaw mod 90 deg)``."""

    def __init__(self, world: CollisionWorld, cfg: PushReachConfig) -> None:
        ws = world.workspace
        self.cfg = cfg
        self.shape = (int(ws.width / cfg.cell) + 1, int(ws.height / cfg.cell) + 1,
                      int(math.ceil(QUARTER / cfg.yaw_cell)))
        self.seen = np.zeros(int(np.prod(self.shape)), dtype=bool)

    def _index(self, boxes: FloatArray) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
        cfg = self.cfg
        ix = np.floor(boxes[:, 0] / cfg.cell).astype(np.int64)
        iy = np.floor(boxes[:, 1] / cfg.cell).astype(np.int64)
        it = np.clip(np.floor((boxes[:, 2] + QUARTER / 2.0) / cfg.yaw_cell).astype(np.int64),
                     0, self.shape[2] - 1)
        inside = (ix >= 0) & (ix < self.shape[0]) & (iy >= 0) & (iy < self.shape[1])
        flat = (np.where(inside, ix, 0) * self.shape[1] + np.where(inside, iy, 0)) \
            * self.shape[2] + it
        return flat, inside

    def mark(self, boxes: FloatArray) -> None:
        flat, inside = self._index(boxes)
        self.seen[flat[inside]] = True

    def claim(self, boxes: FloatArray) -> NDArray[np.int64]:
        """Rows of ``boxes`` that reach a new cell, the first per cell (now marked)."""
        flat, inside = self._index(boxes)
        rows = np.flatnonzero(inside)
        cell, first = np.unique(flat[rows], return_index=True)
        new = ~self.seen[cell]
        self.seen[cell[new]] = True
        out: NDArray[np.int64] = np.sort(rows[first[new]])
        return out


__all__ = ["Accept", "PushReach", "PushReachConfig", "PushReachSearch", "canonical"]
