"""numba kernel of one layer of the box-pose search (private; ``planners.push_reach.search``).

One pass per reached pose: each push's end box pose (the arcs of ``PushReachSearch.pushes``)
with its yaw folded into ``[-pi/4, pi/4)``, and, only for a push that reaches a new cell, the
face's standoff test (unless the car holds that face) and the push's footprint samples. A
free push claims its cell, the first in row order. Testing the cell first gives the same
result as testing collisions first (a reached cell is never claimed again) at a fraction of
the collision tests.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planners.geometry.collision_kernels import pose_free

QUARTER = math.pi / 2.0
NO_FACE = 4


@njit(cache=True)
def cell_of(bx: float, by: float, byaw: float, held: int, cell: float, yaw_cell: float,
          shape: np.ndarray) -> int:
    """Flat cell index of a box state, or -1 outside the grid."""
    ix, iy = int(math.floor(bx / cell)), int(math.floor(by / cell))
    if ix < 0 or ix >= shape[0] or iy < 0 or iy >= shape[1]:
        return -1
    it = min(max(int(math.floor((byaw + QUARTER / 2.0) / yaw_cell)), 0), shape[2] - 1)
    return ((ix * shape[1] + iy) * shape[2] + it) * shape[3] + held


@njit(cache=True)
def arc_end(x0: float, y0: float, h0: float, k: float, s: float) -> tuple[float, float, float]:
    """The rear axle ``s`` [m] along a forward arc of curvature ``k`` [1/m] from a pose."""
    if k == 0.0:
        return x0 + s * math.cos(h0), y0 + s * math.sin(h0), h0
    h = h0 + k * s
    return x0 + (math.sin(h) - math.sin(h0)) / k, y0 + (math.cos(h0) - math.cos(h)) / k, h


@njit(cache=True)
def _push_free(x0: float, y0: float, h0: float, k: float, step: float, samples: int,
               rects: np.ndarray, radii: np.ndarray, obs: np.ndarray, skip: np.ndarray,
               bounds: np.ndarray) -> bool:
    """Whether the footprint is free at each of the push's samples after its start."""
    for j in range(1, samples + 1):
        x, y, h = arc_end(x0, y0, h0, k, step * j / samples)
        if not pose_free(x, y, h, rects, radii, obs, skip, bounds):
            return False
    return True


@njit(cache=True)
def _face_open(x0: float, y0: float, h0: float, held: bool, standoff: float,
               push_rects: np.ndarray, push_radii: np.ndarray, car_rects: np.ndarray,
               car_radii: np.ndarray, obs: np.ndarray, skip: np.ndarray,
               bounds: np.ndarray) -> bool:
    """Whether pushes may start at contact pose ``(x0, y0, h0)``.

    The car and box must be free there, and the car ``standoff`` [m] behind it unless the car
    already holds this face.
    """
    if not held and not pose_free(x0 - standoff * math.cos(h0), y0 - standoff * math.sin(h0),
                                  h0, car_rects, car_radii, obs, skip, bounds):
        return False
    return pose_free(x0, y0, h0, push_rects, push_radii, obs, skip, bounds)


@njit(cache=True)
def _is_closed(closed: np.ndarray, box: np.ndarray, face: int, cell: float, yaw_cell: float,
               shape: np.ndarray) -> bool:
    """Whether opening ``face`` from box pose ``box`` is closed."""
    idx = cell_of(box[0], box[1], box[2], face, cell, yaw_cell, shape)
    return idx >= 0 and closed[idx]


@njit(cache=True)
def expand_kernel(boxes: np.ndarray, held: np.ndarray, seen: np.ndarray, closed: np.ndarray,
                  shape: np.ndarray, lattice: np.ndarray, kappas: np.ndarray, samples: int,
                  push_rects: np.ndarray, push_radii: np.ndarray, car_rects: np.ndarray,
                  car_radii: np.ndarray, obs: np.ndarray, skip: np.ndarray,
                  bounds: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One layer: ``(boxes, parent rows, push indices, held faces)`` of the new cells.

    ``lattice`` is ``(off, step, standoff, cell, yaw_cell)`` [m, m, m, m, rad]. ``closed``
    is indexed like ``seen`` with the face to open in place of the face held: a face the car
    does not hold may not be opened from a box pose whose cell is closed for it (empty: none
    closed).
    """
    off, step, standoff, cell, yaw_cell = lattice[0], lattice[1], lattice[2], lattice[3], \
        lattice[4]
    n_c = kappas.shape[0]
    cap = boxes.shape[0] * 4 * n_c
    out = np.empty((cap, 3))
    parent = np.empty(cap, dtype=np.int64)
    push = np.empty(cap, dtype=np.int64)
    hold = np.empty(cap, dtype=np.int64)
    n = 0
    for i in range(boxes.shape[0]):
        for f in range(4):
            h0 = boxes[i, 2] + QUARTER * f
            x0, y0 = boxes[i, 0] - off * math.cos(h0), boxes[i, 1] - off * math.sin(h0)
            opened = -1  # the face test runs once, and only if a push reaches a new cell
            if closed.size and f != held[i] and _is_closed(closed, boxes[i], f, cell,
                                                           yaw_cell, shape):
                continue
            for c in range(n_c):
                x, y, h = arc_end(x0, y0, h0, kappas[c], step)
                bx, by = x + off * math.cos(h), y + off * math.sin(h)
                byaw = (h + QUARTER / 2.0) % QUARTER - QUARTER / 2.0
                face = int(round((h - byaw) / QUARTER)) % 4
                idx = cell_of(bx, by, byaw, face, cell, yaw_cell, shape)
                if idx < 0 or seen[idx]:
                    continue  # a reached cell: the collision tests could not change that
                if opened < 0:
                    opened = int(_face_open(x0, y0, h0, f == held[i], standoff, push_rects,
                                            push_radii, car_rects, car_radii, obs, skip,
                                            bounds))
                if opened == 0:
                    break
                if not _push_free(x0, y0, h0, kappas[c], step, samples, push_rects,
                                  push_radii, obs, skip, bounds):
                    continue
                seen[idx] = True
                out[n, 0], out[n, 1], out[n, 2] = bx, by, byaw
                parent[n], push[n], hold[n] = i, f * n_c + c, face
                n += 1
    return out[:n].copy(), parent[:n].copy(), push[:n].copy(), hold[:n].copy()
