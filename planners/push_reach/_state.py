"""The reached states of the box-pose search (private; ``planners.push_reach.search``).

``Layer`` is what one kernel call adds, ``Tree`` every reached state with its parent and the
rows still open, ``Grid`` the reached (and closed) cells of ``(x, y, yaw mod 90 deg, face)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from planners.push_reach import _kernel as K

if TYPE_CHECKING:
    from planners.geometry.collision import CollisionWorld

FloatArray = NDArray[np.float64]
NO_FACE, QUARTER = K.NO_FACE, K.QUARTER
#: Where a push opens a face: box ``x`` [m], ``y`` [m], canonical yaw [rad], face 0-3.
Opening = tuple[float, float, float, int]


@dataclass(frozen=True, slots=True)
class Layer:
    """One push deeper: box poses, their parent rows, push indices and the face each holds."""

    boxes: FloatArray
    parent: NDArray[np.int64]
    push: NDArray[np.int64]
    held: NDArray[np.int64]


class Tree:
    """Every reached state (box pose, face held, parent row, push index), and the open rows.

    Arrays grow by doubling; ``open`` holds the rows not expanded yet, ``key`` their order
    (distance to ``toward`` [m], or nothing for breadth first).
    """

    def __init__(self, first: FloatArray, toward: FloatArray | None) -> None:
        self.toward = None if toward is None else np.asarray(toward, dtype=np.float64)[:2]
        self.n = 1
        self.boxes = np.zeros((1024, 3))
        self.boxes[0] = first[0]
        self.held = np.full(1024, NO_FACE, np.int64)
        self.parent = np.full(1024, -1, np.int64)
        self.push = np.zeros(1024, np.int64)
        self.open = np.zeros(1, np.int64)
        self.key = self._key(first)

    def _key(self, boxes: FloatArray) -> FloatArray:
        if self.toward is None:
            return np.zeros(len(boxes))
        return np.hypot(boxes[:, 0] - self.toward[0], boxes[:, 1] - self.toward[1])

    def pick(self, k: int) -> NDArray[np.int64]:
        """Take the ``k`` open rows of lowest key out of ``open`` (all of them if fewer)."""
        if k >= self.open.size:
            rows, self.open, self.key = self.open, self.open[:0], self.key[:0]
            return rows
        part = np.argpartition(self.key, k)
        take, keep = np.sort(part[:k]), part[k:]
        rows = self.open[take]
        self.open, self.key = self.open[keep], self.key[keep]
        return rows

    def add(self, layer: Layer, rows: NDArray[np.int64]) -> NDArray[np.int64]:
        """Append ``layer`` (parents index ``rows``); returns the new rows, now open."""
        m = len(layer.boxes)
        while self.n + m > len(self.boxes):
            for name in ("boxes", "held", "parent", "push"):
                a = getattr(self, name)
                setattr(self, name, np.concatenate([a, np.zeros_like(a)]))
        new = np.arange(self.n, self.n + m, dtype=np.int64)
        self.boxes[new], self.held[new] = layer.boxes, layer.held
        self.parent[new], self.push[new] = rows[layer.parent], layer.push
        self.n += m
        self.open = np.concatenate([self.open, new])
        self.key = np.concatenate([self.key, self._key(layer.boxes)])
        return new


@dataclass(frozen=True, slots=True)
class Grid:
    """The reached cells of ``(x, y, yaw mod 90 deg, face held)``, flat."""

    cell: float  # [m]
    yaw_cell: float  # [rad]
    shape: NDArray[np.int64]
    seen: NDArray[np.bool_]
    closed: NDArray[np.bool_]  # like ``seen``, the face to open in place of the face held

    @classmethod
    def of(cls, world: CollisionWorld, cell: float, yaw_cell: float,
           closed: tuple[Opening, ...] = ()) -> Grid:
        ws = world.workspace
        shape = np.array([int(ws.width / cell) + 1, int(ws.height / cell) + 1,
                          math.ceil(QUARTER / yaw_cell), NO_FACE + 1], dtype=np.int64)
        size = int(np.prod(shape))
        grid = cls(cell, yaw_cell, shape, np.zeros(size, dtype=bool),
                   np.zeros(size if closed else 0, dtype=bool))
        for x, y, yaw, face in closed:
            idx = grid.index(np.array([x, y, yaw]), face)
            if idx >= 0:
                grid.closed[idx] = True
        return grid

    def index(self, box: FloatArray, held: int) -> int:
        """The flat cell of one box state, or -1 outside the grid."""
        return int(K.cell_of(float(box[0]), float(box[1]), float(box[2]), held, self.cell,
                             self.yaw_cell, self.shape))

    def mark(self, box: FloatArray, held: int) -> None:
        """Mark the cell of one box state (the start)."""
        idx = self.index(box, held)
        if idx >= 0:
            self.seen[idx] = True
