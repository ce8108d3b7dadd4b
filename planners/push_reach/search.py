"""Where one box can be pushed: an exhaustive search over box poses with any face changes.

The search runs over box poses, not car poses. From a box pose the car may push on any of the
4 faces (so any number of face changes) along a forward arc of ``step`` metres whose
curvature is a fraction (``curvatures``) of ``1 / r_push``, the box held at the bumper. A
push is kept when the car + box footprint is free at its start, its end and the
``samples - 1`` poses between (spaced ``step / samples``). A push on a face the car does not
already hold also needs the car alone free ``standoff`` behind the face: that is where the
planner's approach ends, before its straight push-in. Reached states are kept once per cell
of ``(x, y, yaw mod 90 deg, face held)``; the search expands reached states until a pose is
accepted or no new cell is reached, so it is exhaustive on that lattice. It expands them
layer by layer (breadth first), or, given a point to head for, ``batch`` at a time nearest
that point first.

Two users:

- the failure certificate (``planners.certificate``) runs it in the empty room with a goal
  test ``goal_slack`` looser than the env's tolerance. It checks less than the planner does
  (not the car's drive to the standoff pose, nor the footprint between its samples), so it
  over-approximates where the planner can take the box; a goal it never comes near is out of
  the planner's reach on that lattice. Two states in one cell count as one (the usual Hybrid
  A* pruning), so the proof holds for the search lattice;
- the planner's last resort (``planners.relopush.last_resort``) runs it in the live world,
  nearest the goal first, and accepts a pose from which a free Dubins push reaches an
  arrival.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from planners.geometry.collision import CollisionWorld, Footprint
from planners.push_reach import _kernel as K
from planners.push_reach._state import Grid, Layer, Opening, Tree

FloatArray = NDArray[np.float64]
QUARTER = K.QUARTER
#: The car at no face of the box (it has to approach first).
NO_FACE = K.NO_FACE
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
        batch: States expanded per kernel call when the search runs nearest first
            (``PushReachSearch.run``'s ``toward``).
    """

    cell: float = 0.04
    yaw_cell: float = math.radians(3.0)
    step: float = 0.1
    curvatures: tuple[float, ...] = (-1.0, -0.5, 0.0, 0.5, 1.0)
    samples: int = 2
    goal_slack: float = 0.04
    max_cells: int = 3_000_000
    batch: int = 512

    def __post_init__(self) -> None:
        if min(self.cell, self.yaw_cell, self.step) <= 0 or min(self.samples, self.batch) < 1:
            raise ValueError(f"PushReachConfig needs positive cells, step, samples and batch: "
                             f"{self}")
        if not self.curvatures or any(abs(c) > 1.0 for c in self.curvatures):
            raise ValueError(f"PushReachConfig.curvatures must lie in [-1, 1]: {self.curvatures}")


@dataclass(frozen=True, slots=True)
class PushReach:
    """The outcome.

    ``pushes`` are the rear-axle samples ``(samples + 1, 3)`` of each push from the start to
    the accepted pose ``box`` (empty when the start itself is accepted or nothing is).
    ``layers`` counts the kernel calls: the depth in pushes when the search ran breadth first.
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


def opening(car: FloatArray, off: float) -> Opening:
    """Where a push whose first rear-axle pose is ``car`` (3,) opens its face.

    ``off`` [m] is the rear axle -> box centre distance with the box at the bumper.
    """
    box, face = _opened(np.asarray(car, dtype=np.float64).reshape(1, 3), off)
    return (float(box[0, 0]), float(box[0, 1]), float(box[0, 2]), int(face[0]))


def _opened(cars: FloatArray, off: float) -> tuple[FloatArray, NDArray[np.int64]]:
    """The box poses (canonical yaw) ahead of rear-axle poses ``cars`` (M, 3), and the faces."""
    h = cars[:, 2]
    box = canonical(np.column_stack([cars[:, 0] + off * np.cos(h), cars[:, 1] + off * np.sin(h),
                                     h]))
    return box, np.round((h - box[:, 2]) / QUARTER).astype(np.int64) % 4


def closed_mask(cars: FloatArray, off: float, closed: tuple[Opening, ...],
                config: PushReachConfig) -> NDArray[np.bool_]:
    """Which pushes starting at rear-axle poses ``cars`` (M, 3) open a closed face.

    The same test as the search's: the box pose in the cell of a closed opening, same face.
    """
    out = np.zeros(len(cars), dtype=bool)
    if not closed:
        return out
    mine = _cells(*_opened(cars, off), config)
    shut = _cells(np.array([c[:3] for c in closed]), np.array([c[3] for c in closed]), config)
    return (mine[:, None, :] == shut[None, :, :]).all(axis=2).any(axis=1)


def _cells(boxes: FloatArray, faces: NDArray[np.int64], cfg: PushReachConfig
           ) -> NDArray[np.int64]:
    """``(N, 4)`` integer cell coordinates (x, y, yaw bin, face) as ``K.cell_of`` bins them."""
    yaw = np.floor((boxes[:, 2] + QUARTER / 2.0) / cfg.yaw_cell)
    bins = math.ceil(QUARTER / cfg.yaw_cell)
    return np.column_stack([np.floor(boxes[:, 0] / cfg.cell), np.floor(boxes[:, 1] / cfg.cell),
                            np.clip(yaw, 0, bins - 1), faces]).astype(np.int64)


class PushReachSearch:
    """The search for one car and box (see the module doc).

    Args:
        off: Rear axle -> box centre distance [m] with the box at the bumper.
        r_push: Smallest pushing turning radius [m].
        push_fp: The car + box footprint in the rear-axle frame.
        car_fp: The car's footprint.
        standoff: A push on a face other than the one the car holds needs the car free this
            far [m] behind the face (where the planner's approach ends).
        config: The lattice.
    """

    def __init__(self, off: float, r_push: float, push_fp: Footprint, car_fp: Footprint,
                 standoff: float, config: PushReachConfig | None = None) -> None:
        self.off, self.r_push, self.push_fp = off, r_push, push_fp
        self.car_fp, self.standoff = car_fp, standoff
        self.config = config or PushReachConfig()

    def pushes(self, boxes: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Car samples ``(B, 4 C, S + 1, 3)`` and end box poses ``(B * 4 C, 3)`` of each push.

        Push ``f * C + c`` is on face ``f`` (heading ``yaw + f pi/2``) with curvature ``c``.
        """
        cfg, off = self.config, self.off
        heads = boxes[:, None, 2] + QUARTER * np.arange(4.0)[None, :]
        h0 = np.repeat(heads, len(cfg.curvatures), axis=1)[:, :, None]
        x0 = boxes[:, None, None, 0] - off * np.cos(h0)
        y0 = boxes[:, None, None, 1] - off * np.sin(h0)
        kappa = np.tile(np.asarray(cfg.curvatures) / self.r_push, 4)[None, :, None]
        s = cfg.step * np.arange(cfg.samples + 1) / cfg.samples
        dh = kappa * s
        line = kappa == 0.0
        k = np.where(line, 1.0, kappa)
        dx = np.where(line, s * np.cos(h0), (np.sin(h0 + dh) - np.sin(h0)) / k)
        dy = np.where(line, s * np.sin(h0), (np.cos(h0) - np.cos(h0 + dh)) / k)
        car = np.stack(np.broadcast_arrays(x0 + dx, y0 + dy, h0 + dh), axis=-1)
        end = car[:, :, -1].reshape(-1, 3)
        box = np.column_stack([end[:, 0] + off * np.cos(end[:, 2]),
                               end[:, 1] + off * np.sin(end[:, 2]), end[:, 2]])
        return car, canonical(box)

    def run(self, start: FloatArray, world: CollisionWorld, accept: Accept,
            ignore: list[int] | None = None, check: Callable[[], None] | None = None,
            toward: FloatArray | None = None, closed: tuple[Opening, ...] = ()) -> PushReach:
        """Search from box pose ``start`` (3,), the car at no face, until ``accept`` takes one.

        Args:
            start: The box pose ``(x [m], y [m], yaw [rad])``.
            world: Walls and obstacles.
            accept: Which reached box poses end the search.
            ignore: Obstacle indices to treat as absent (the pushed box itself).
            check: Called once per expansion (the planner's deadline check).
            toward: A point ``(x, y)`` [m]: expand the ``batch`` reached poses nearest it
                first instead of layer by layer (breadth first). Either order is
                exhaustive on the lattice (which of a cell's states is kept, so the exact
                cell count, depends on the order); nearest first reaches an accepted pose
                near the point after far fewer cells.
            closed: Openings (:func:`opening`) not to use: a face the car does not hold is
                not opened from a box pose in the same cell (where the planner found it
                could not drive to it, say).
        """
        cfg = self.config
        grid = Grid.of(world, cfg.cell, cfg.yaw_cell, closed)
        first = canonical(np.asarray(start, dtype=np.float64).reshape(1, 3))
        grid.mark(first[0], NO_FACE)
        tree = Tree(first, toward)
        if accept(first)[0]:
            return PushReach(True, False, 1, 0, (), first[0].copy())
        steps = 0
        while tree.open.size:
            if tree.n > cfg.max_cells:
                return PushReach(False, False, tree.n, steps)
            if check is not None:
                check()
            rows = tree.pick(cfg.batch if toward is not None else tree.open.size)
            layer = self._expand(tree.boxes[rows], tree.held[rows], grid, world, ignore)
            new = tree.add(layer, rows)
            steps += 1
            hit = np.flatnonzero(accept(layer.boxes))
            if len(hit):
                return self._found(tree, int(new[hit[0]]), steps)
        return PushReach(False, True, tree.n, steps)

    def _expand(self, boxes: FloatArray, held: NDArray[np.int64], grid: Grid,
                world: CollisionWorld, ignore: list[int] | None) -> Layer:
        """The new cells one push away from ``boxes`` (marked in ``grid``), in one kernel."""
        cfg = self.config
        push_rects, push_radii, obs, bounds = world.kernel_args(self.push_fp)
        car_rects, car_radii, _, _ = world.kernel_args(self.car_fp)
        lattice = np.array([self.off, cfg.step, self.standoff, cfg.cell, cfg.yaw_cell])
        out = K.expand_kernel(boxes, held, grid.seen, grid.closed, grid.shape, lattice,
                              np.asarray(cfg.curvatures) / self.r_push, cfg.samples,
                              push_rects, push_radii, car_rects, car_radii, obs,
                              world.skip_mask(ignore), bounds)
        return Layer(*out)

    def _found(self, tree: Tree, row: int, steps: int) -> PushReach:
        """The pushes from the start to reached state ``row``."""
        box, out = tree.boxes[row].copy(), []
        while tree.parent[row] >= 0:
            parent = tree.boxes[tree.parent[row]]
            out.append(self.pushes(parent[None])[0][0, tree.push[row]])
            row = int(tree.parent[row])
        return PushReach(True, False, tree.n, steps, tuple(out[::-1]), box)


__all__ = ["Accept", "Opening", "PushReach", "PushReachConfig", "PushReachSearch", "canonical",
           "closed_mask", "opening"]
