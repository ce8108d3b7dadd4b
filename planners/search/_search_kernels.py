"""numba kernels of the Hybrid A* search (private): primitive checks and the grid heuristic."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planners.geometry.collision_kernels import (
    all_free_kernel,
    arc_pose,
    pair_arc,
    pose_free,
    pose_gap,
    swept_path_free,
)
from planners.geometry.dubins_kernels import wrap_pi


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
