"""numba kernels of the Hybrid A* grid heuristic (private): blocked cells and grid Dijkstra.

The holonomic heuristic is an 8-connected Dijkstra from the goal cell over the cells that can
hold the rear axle (``blocked_cells``); ``path_cells_open`` proves from a path's own cells that
it reaches a given cell, without the Dijkstra. Obstacle squares use the layout of
:mod:`planners.geometry.collision_kernels`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _wall_blocked(cx: float, cy: float, bounds: np.ndarray, slack: float) -> bool:
    """The wall part of :func:`blocked_cells` for the cell centred at ``(cx, cy)``."""
    return (cx < bounds[0] + slack or cx > bounds[1] - slack
            or cy < bounds[2] + slack or cy > bounds[3] - slack)


@njit(cache=True)
def _near_square(cx: float, cy: float, ob: np.ndarray, slack: float) -> bool:
    """Whether the cell centre ``(cx, cy)`` lies within ``slack`` of obstacle square ``ob``."""
    dx, dy = cx - ob[0], cy - ob[1]
    lx = abs(ob[2] * dx + ob[3] * dy) - ob[4]
    ly = abs(-ob[3] * dx + ob[2] * dy) - ob[4]
    return math.hypot(max(lx, 0.0), max(ly, 0.0)) < slack


@njit(cache=True)
def blocked_cells(
    nx: int, ny: int, res: float, obs: np.ndarray, bounds: np.ndarray, r_free: float
) -> np.ndarray:
    """Cells ``(nx, ny)`` where no point can hold the rear axle (True = blocked).

    A cell is blocked only when even its most favourable point lies within ``r_free`` (the
    radius of the largest disk about the rear axle inside the footprint) of an obstacle
    square or outside ``bounds`` shrunk by ``r_free``, so blocking never removes a feasible
    rear-axle position: the grid distance stays a (near-)admissible heuristic. Each obstacle
    only visits the cells of its own bounding window.
    """
    out = np.zeros((nx, ny), dtype=np.bool_)
    slack = r_free - 0.5 * math.sqrt(2.0) * res
    for i in range(nx):
        cx = (i + 0.5) * res
        for j in range(ny):
            out[i, j] = _wall_blocked(cx, (j + 0.5) * res, bounds, slack)
    if slack <= 0.0:
        return out
    for m in range(obs.shape[0]):
        reach = obs[m, 4] * math.sqrt(2.0) + slack
        i0, i1 = max(0, int((obs[m, 0] - reach) / res)), min(nx - 1, int((obs[m, 0] + reach) / res))
        j0, j1 = max(0, int((obs[m, 1] - reach) / res)), min(ny - 1, int((obs[m, 1] + reach) / res))
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                if _near_square((i + 0.5) * res, (j + 0.5) * res, obs[m], slack):
                    out[i, j] = True
    return out


@njit(cache=True)
def path_cells_open(poses: np.ndarray, res: float, nx: int, ny: int, gi: int, gj: int,
                    obs: np.ndarray, bounds: np.ndarray, r_free: float) -> bool:
    """Whether ``poses`` (rear axle, ending in goal cell ``(gi, gj)``) run through open cells.

    True when every pose's cell (clamped as :func:`cheap_heuristic` indexes) is unblocked in
    :func:`blocked_cells` (the goal cell always counts as open) and consecutive cells are
    8-neighbours: then the grid Dijkstra from the goal reaches the first pose's cell, so its
    heuristic is finite. The same tests as :func:`blocked_cells`, one cell at a time (an
    obstacle's window holds every cell within ``slack`` of it).
    """
    slack = r_free - 0.5 * math.sqrt(2.0) * res
    pi, pj = -1, -1
    for k in range(poses.shape[0]):
        i = min(max(int(poses[k, 0] / res), 0), nx - 1)
        j = min(max(int(poses[k, 1] / res), 0), ny - 1)
        if pi >= 0 and (abs(i - pi) > 1 or abs(j - pj) > 1):
            return False
        pi, pj = i, j
        if i == gi and j == gj:
            continue
        cx, cy = (i + 0.5) * res, (j + 0.5) * res
        if _wall_blocked(cx, cy, bounds, slack):
            return False
        if slack <= 0.0:
            continue
        for m in range(obs.shape[0]):
            if _near_square(cx, cy, obs[m], slack):
                return False
    return pi == gi and pj == gj


@njit(cache=True)
def _push(hd: np.ndarray, hi: np.ndarray, n: int, d: float, idx: int) -> int:
    k = n
    hd[k], hi[k] = d, idx
    while k > 0:
        p = (k - 1) // 2
        if hd[p] < hd[k] or (hd[p] == hd[k] and hi[p] <= hi[k]):
            break
        hd[p], hd[k], hi[p], hi[k] = hd[k], hd[p], hi[k], hi[p]
        k = p
    return n + 1


@njit(cache=True)
def _pop(hd: np.ndarray, hi: np.ndarray, n: int) -> int:
    n -= 1
    hd[0], hi[0] = hd[n], hi[n]
    k = 0
    while True:
        a, b, m = 2 * k + 1, 2 * k + 2, k
        if a < n and (hd[a] < hd[m] or (hd[a] == hd[m] and hi[a] < hi[m])):
            m = a
        if b < n and (hd[b] < hd[m] or (hd[b] == hd[m] and hi[b] < hi[m])):
            m = b
        if m == k:
            return n
        hd[m], hd[k], hi[m], hi[k] = hd[k], hd[m], hi[k], hi[m]
        k = m


@njit(cache=True)
def grid_dijkstra(blocked: np.ndarray, gi: int, gj: int, res: float) -> np.ndarray:
    """8-connected Dijkstra distances [m] from cell ``(gi, gj)``; unreachable cells are inf."""
    nx, ny = blocked.shape
    dist = np.full((nx, ny), np.inf)
    dist[gi, gj] = 0.0
    cap = 8 * nx * ny + 1
    hd, hi = np.empty(cap), np.empty(cap, dtype=np.int64)
    n = _push(hd, hi, 0, 0.0, gi * ny + gj)
    diag = res * math.sqrt(2.0)
    while n > 0:
        d, idx = hd[0], hi[0]
        n = _pop(hd, hi, n)
        i, j = idx // ny, idx % ny
        if d > dist[i, j]:
            continue
        for di in range(-1, 2):
            for dj in range(-1, 2):
                a, b = i + di, j + dj
                if (di == 0 and dj == 0) or a < 0 or b < 0 or a >= nx or b >= ny \
                        or blocked[a, b]:
                    continue
                nd = d + (diag if di != 0 and dj != 0 else res)
                if nd < dist[a, b]:
                    dist[a, b] = nd
                    n = _push(hd, hi, n, nd, a * ny + b)
    return dist
