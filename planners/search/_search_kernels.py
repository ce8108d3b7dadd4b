"""numba kernels of the Hybrid A* search (private): primitive checks and the grid heuristic."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planners.geometry._collision_kernels import (
    all_free_kernel,
    arc_pose,
    pair_arc,
    pose_free,
    pose_gap,
    swept_path_free,
)
from planners.geometry._dubins_kernels import wrap_pi


@njit(cache=True)
def expand_kernel(
    px: float, py: float, th: float, prims: np.ndarray, rects: np.ndarray, radii: np.ndarray,
    obs: np.ndarray, skip: np.ndarray, bounds: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Check every motion primitive from one pose.

    Args:
        px: Start x [m].
        py: Start y [m].
        th: Start yaw [rad].
        prims: ``(P, S, 3)`` body-frame samples of each primitive (the start excluded, the
            end last), spaced at most the collision-check resolution apart.
        rects: Footprint rectangles (layout of :mod:`planners._kernels`).
        radii: Per-rect centre and reject radius.
        obs: Packed obstacle squares.
        skip: ``(M,)`` obstacles to ignore.
        bounds: Wall bounds less the margin.

    Returns:
        ``(free (P,) bool, ends (P, 3) world end poses)``.
    """
    n_p, n_s = prims.shape[0], prims.shape[1]
    free = np.empty(n_p, dtype=np.bool_)
    ends = np.empty((n_p, 3))
    c, s = math.cos(th), math.sin(th)
    swept = bounds[4] > 0.0
    g0 = pose_gap(px, py, th, rects, radii, obs, skip, bounds, 0.3) if swept else 0.0
    origin = np.zeros(3)
    for p in range(n_p):
        if swept:
            free[p] = _prim_swept(px, py, th, g0, pair_arc(origin, prims[p, n_s - 1]), rects,
                                  radii, obs, skip, bounds)
        else:
            free[p] = _prim_samples(px, py, th, c, s, prims[p], rects, radii, obs, skip, bounds)
        lx, ly = prims[p, n_s - 1, 0], prims[p, n_s - 1, 1]
        ends[p, 0] = px + c * lx - s * ly
        ends[p, 1] = py + s * lx + c * ly
        ends[p, 2] = wrap_pi(th + prims[p, n_s - 1, 2])
    return free, ends


@njit(cache=True)
def prim_start_gap(px: float, py: float, th: float, rects: np.ndarray, radii: np.ndarray,
                   obs: np.ndarray, skip: np.ndarray, bounds: np.ndarray) -> float:
    """The start clearance :func:`prim_free` needs (swept checks), else 0."""
    if bounds[4] > 0.0:
        return pose_gap(px, py, th, rects, radii, obs, skip, bounds, 0.3)
    return 0.0


@njit(cache=True)
def prim_free(px: float, py: float, th: float, c: float, s: float, g0: float,
              origin: np.ndarray, prim: np.ndarray, rects: np.ndarray, radii: np.ndarray,
              obs: np.ndarray, skip: np.ndarray, bounds: np.ndarray) -> bool:
    """One primitive's check as in :func:`expand_kernel`.

    ``g0``: :func:`prim_start_gap`; ``origin``: ``zeros(3)`` (the primitive's body frame).
    """
    if bounds[4] > 0.0:
        return _prim_swept(px, py, th, g0, pair_arc(origin, prim[prim.shape[0] - 1]),
                           rects, radii, obs, skip, bounds)
    return _prim_samples(px, py, th, c, s, prim, rects, radii, obs, skip, bounds)


@njit(cache=True)
def _prim_samples(px: float, py: float, th: float, c: float, s: float, prim: np.ndarray,
                  rects: np.ndarray, radii: np.ndarray, obs: np.ndarray, skip: np.ndarray,
                  bounds: np.ndarray) -> bool:
    """Whether every sample of one primitive is free (the sample-only check)."""
    for k in range(prim.shape[0]):
        wx, wy = px + c * prim[k, 0] - s * prim[k, 1], py + s * prim[k, 0] + c * prim[k, 1]
        if not pose_free(wx, wy, th + prim[k, 2], rects, radii, obs, skip, bounds):
            return False
    return True


@njit(cache=True)
def _prim_swept(px: float, py: float, th: float, g: float, arc: tuple, rects: np.ndarray,
                radii: np.ndarray, obs: np.ndarray, skip: np.ndarray,
                bounds: np.ndarray) -> bool:
    """Conservative advancement along one primitive arc; ``g`` is the start's clearance."""
    kappa, sigma = arc[0], arc[1]
    rate, eps = abs(sigma) * (1.0 + radii[0, 3] * abs(kappa)), bounds[4]
    t = 0.0
    while g >= 0.0 and t < 1.0:
        t = min(1.0, t + (g + 2.0 * eps) / rate)
        x, y, yaw = arc_pose(px, py, th, kappa, sigma * t)
        g = pose_gap(x, y, yaw, rects, radii, obs, skip, bounds, 0.3)
    return g >= 0.0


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


_OCTILE = math.sqrt(4.0 - 2.0 * math.sqrt(2.0))  # worst octile / Euclidean distance ratio


@njit(cache=True)
def lattice_key(x: float, y: float, yaw: float, inv_res: float, ny: int, bins: int) -> int:
    """Closed-set cell of a pose as one integer (x and y cells shifted by one)."""
    ix = int(math.floor(x * inv_res)) + 1
    iy = int(math.floor(y * inv_res)) + 1
    two_pi = 2.0 * math.pi
    iyaw = int(math.floor((yaw % two_pi) / two_pi * bins)) % bins
    return (ix * ny + iy) * bins + iyaw


@njit(cache=True)
def cheap_heuristic(
    x: float, y: float, yaw: float, grid: np.ndarray, hres: float, slack: float,
    goal: np.ndarray, rho: float,
) -> float:
    """max(Euclidean, heading-change arc, deflated grid distance) [m]; inf if unreachable.

    The heading term ``rho |wrap(goal yaw - yaw)|`` is admissible because no motion turns
    faster than ``1 / rho`` per metre, forward or reverse.
    """
    nx, ny = grid.shape
    i = min(max(int(x / hres), 0), nx - 1)
    j = min(max(int(y / hres), 0), ny - 1)
    d = grid[i, j]
    if math.isinf(d):
        return math.inf
    turn = rho * abs(wrap_pi(goal[2] - yaw))
    return max(math.hypot(x - goal[0], y - goal[1]), d / _OCTILE - slack, turn)


@njit(cache=True)
def approach_runs(
    g: np.ndarray, u: np.ndarray, dists: np.ndarray, step: float, rects: np.ndarray,
    radii: np.ndarray, obs: np.ndarray, skip: np.ndarray, bounds: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The straight runs into goal ``g`` from ``d`` behind and ahead of it, and whether free.

    ``u`` = (cos, sin, 0) of the goal's yaw. Run ``2 k + (0 behind, 1 ahead)`` for
    ``dists[k]`` starts at ``g - d u`` / ``g + d u`` and is sampled ``n = ceil(d / step)``
    times, with the arithmetic of ``support.approach_targets``'s former numpy code; it is
    checked as ``CollisionWorld.path_free`` does. Returns ``(runs (R, n_max + 1, 3), count
    (R,) poses, free (R,))``.
    """
    r = 2 * dists.shape[0]
    n_max = 1
    for k in range(dists.shape[0]):
        n_max = max(n_max, int(math.ceil(dists[k] / step - 1e-9)))
    runs, count = np.zeros((r, n_max + 1, 3)), np.zeros(r, dtype=np.int64)
    free = np.zeros(r, dtype=np.bool_)
    for k in range(dists.shape[0]):
        n = max(1, int(math.ceil(dists[k] / step - 1e-9)))
        for half in range(2):
            sd = (2 * half - 1) * dists[k]
            run = runs[2 * k + half, : n + 1]
            for i in range(n + 1):
                for c in range(3):
                    q = g[c] + sd * u[c]
                    run[i, c] = q + (g[c] - q) * (i / n)
            run[n] = g
            count[2 * k + half] = n + 1
            if bounds[4] > 0.0:
                free[2 * k + half] = swept_path_free(run, rects, radii, obs, skip, bounds)
            else:
                free[2 * k + half] = all_free_kernel(run, rects, radii, obs, skip, bounds)
    return runs, count, free
