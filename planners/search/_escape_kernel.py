"""numba kernel of the goal's escape search (private); see :mod:`planners.search.escape`."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planners.geometry.dubins_kernels import wrap_pi
from planners.search._search_kernels import lattice_key, prim_free, prim_start_gap


@njit(cache=True)
def _end(pose: np.ndarray, prim: np.ndarray) -> tuple[float, float, float]:
    """World end pose of body-frame primitive ``prim`` started at ``pose``."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    lx, ly = prim[prim.shape[0] - 1, 0], prim[prim.shape[0] - 1, 1]
    return (pose[0] + c * lx - s * ly, pose[1] + s * lx + c * ly,
            wrap_pi(pose[2] + prim[prim.shape[0] - 1, 2]))


@njit(cache=True)
def n_free(x: float, y: float, th: float, prims: np.ndarray, enough: int,
            coll: tuple) -> int:
    """How many of ``prims`` are free from ``(x, y, th)``, counting up to ``enough``.

    Stops as soon as the count is decided: ``enough`` free, or too few left to get there.
    """
    rects, radii, obs, skip, bounds = coll
    c, s = math.cos(th), math.sin(th)
    g0 = prim_start_gap(x, y, th, rects, radii, obs, skip, bounds)
    origin, n = np.zeros(3), 0
    for p in range(prims.shape[0]):
        if n >= enough or n + prims.shape[0] - p < enough:
            break
        if prim_free(x, y, th, c, s, g0, origin, prims[p], rects, radii, obs, skip, bounds):
            n += 1
    return n


@njit(cache=True)
def _seen(keys: np.ndarray, n: int, k: int) -> bool:
    for i in range(n):
        if keys[i] == k:
            return True
    return False


@njit(cache=True)
def escape_search(goal: np.ndarray, short: np.ndarray, full: np.ndarray, coll: tuple,
                  keyp: tuple, max_nodes: int, want: int, min_free: int) -> tuple:
    """Breadth-first search from ``goal`` over the ``short`` primitives for open poses.

    A pose is open when at least ``min_free`` of the ``full`` (main lattice) primitives are
    free from it; open poses are kept, not expanded. Stops after ``want`` open poses or
    ``max_nodes`` nodes; ``keyp`` are the closed set's :func:`lattice_key` arguments.
    Returns ``(pose (N, 3), parent (N,), prim (N,), open (K,))``: node 0 is the goal,
    ``prim[i]`` the short primitive from ``parent[i]`` to ``i``.
    """
    rects, radii, obs, skip, bounds = coll
    inv_res, ny, bins = keyp
    pose, parent = np.empty((max_nodes, 3)), np.full(max_nodes, -1, np.int64)
    prim, keys = np.full(max_nodes, -1, np.int64), np.empty(max_nodes, np.int64)
    is_open, found = np.zeros(max_nodes, np.bool_), np.empty(want, np.int64)
    pose[0] = goal
    keys[0] = lattice_key(goal[0], goal[1], goal[2], inv_res, ny, bins)
    n, nf, head, origin = 1, 0, 0, np.zeros(3)
    while head < n and nf < want:
        if not is_open[head]:
            px, py, th = pose[head, 0], pose[head, 1], pose[head, 2]
            c, s = math.cos(th), math.sin(th)
            g0 = prim_start_gap(px, py, th, rects, radii, obs, skip, bounds)
            for p in range(short.shape[0]):
                if n >= max_nodes or nf >= want:
                    break
                ex, ey, eth = _end(pose[head], short[p])
                k = lattice_key(ex, ey, eth, inv_res, ny, bins)
                if _seen(keys, n, k) or not prim_free(px, py, th, c, s, g0, origin,
                                                          short[p], rects, radii, obs, skip,
                                                          bounds):
                    continue
                pose[n, 0], pose[n, 1], pose[n, 2] = ex, ey, eth
                parent[n], prim[n], keys[n] = head, p, k
                if n_free(ex, ey, eth, full, min_free, coll) >= min_free:
                    is_open[n], found[nf] = True, n
                    nf += 1
                n += 1
        head += 1
    return pose[:n], parent[:n], prim[:n], found[:nf]
