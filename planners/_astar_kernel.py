"""The Hybrid A* main loop in numba (private).

The search runs in chunks of expansions so that the Python caller can enforce a wall-clock
deadline between chunks (numba cannot read the clock). All search state lives in the arrays
of :class:`SearchState`-like tuples built by :mod:`planners._hastar_support`:

    nodes: pose (N, 3), g (N,), parent (N,), prim (N,), h (N,), full (N,), key (N,)
    heap: f (H,), g (H,), idx (H,)  (binary min-heap on f, ties to larger g, then smaller idx)
    closed: (n_keys,) bool
    cnt: int64 [n_nodes, heap_size, expansions, result_node]

Return codes of :func:`search_chunk`: 0 = budget of this chunk used (call again), 1 = found
(``cnt[3]`` is the node whose analytic shot reaches the goal), 2 = open set empty, 3 =
expansion cap reached.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planners._kernels import dubins_point, dubins_solve, pose_free
from planners._reeds_shepp import RS_TYPES, _advance, rs_between
from planners._search_kernels import cheap_heuristic, expand_kernel, lattice_key


@njit(cache=True)
def _less(hf: np.ndarray, hg: np.ndarray, hi: np.ndarray, a: int, b: int) -> bool:
    if hf[a] != hf[b]:
        return hf[a] < hf[b]
    if hg[a] != hg[b]:
        return hg[a] > hg[b]
    return hi[a] < hi[b]


@njit(cache=True)
def _swap(hf: np.ndarray, hg: np.ndarray, hi: np.ndarray, a: int, b: int) -> None:
    hf[a], hf[b] = hf[b], hf[a]
    hg[a], hg[b] = hg[b], hg[a]
    hi[a], hi[b] = hi[b], hi[a]


@njit(cache=True)
def heap_push(hf: np.ndarray, hg: np.ndarray, hi: np.ndarray, cnt: np.ndarray, f: float,
              g: float, i: int) -> None:
    """Insert ``(f, g, i)``; ``cnt[1]`` is the heap size."""
    k = cnt[1]
    hf[k], hg[k], hi[k] = f, g, i
    cnt[1] += 1
    while k > 0:
        parent = (k - 1) // 2
        if not _less(hf, hg, hi, k, parent):
            break
        _swap(hf, hg, hi, k, parent)
        k = parent


@njit(cache=True)
def heap_pop(hf: np.ndarray, hg: np.ndarray, hi: np.ndarray, cnt: np.ndarray) -> int:
    """Remove the minimum and return its node index."""
    top = hi[0]
    cnt[1] -= 1
    n = cnt[1]
    _swap(hf, hg, hi, 0, n)
    k = 0
    while True:
        a, b, m = 2 * k + 1, 2 * k + 2, k
        if a < n and _less(hf, hg, hi, a, m):
            m = a
        if b < n and _less(hf, hg, hi, b, m):
            m = b
        if m == k:
            return top
        _swap(hf, hg, hi, k, m)
        k = m


@njit(cache=True)
def curve_length(pose: np.ndarray, goal: np.ndarray, rho: float, reverse: bool) -> float:
    """RS (reverse allowed) or Dubins length [m] from ``pose`` to ``goal``."""
    if reverse:
        seg = np.empty(5)
        return rs_between(pose[0], pose[1], pose[2], goal[0], goal[1], goal[2], rho, seg)[1]
    w, t, p, q = dubins_solve(pose[0], pose[1], pose[2], goal[0], goal[1], goal[2], rho)
    return (t + p + q) * rho


@njit(cache=True)
def shot_free(pose: np.ndarray, goal: np.ndarray, rho: float, reverse: bool, step: float,
              rects: np.ndarray, radii: np.ndarray, obs: np.ndarray, skip: np.ndarray,
              bounds: np.ndarray) -> bool:
    """Whether the analytic RS/Dubins curve to the goal is collision free (early exit)."""
    if reverse:
        seg = np.empty(5)
        ptype, _ = rs_between(pose[0], pose[1], pose[2], goal[0], goal[1], goal[2], rho, seg)
        x, y, phi = 0.0, 0.0, pose[2]
        for i in range(5):
            letter = RS_TYPES[ptype, i]
            if seg[i] == 0.0 or letter == 3:
                continue
            n = max(1, int(math.ceil(abs(seg[i]) * rho / step - 1e-9)))
            for j in range(n):
                xs, ys, ps = _advance(x, y, phi, letter, seg[i] * (j + 1) / n)
                if not pose_free(xs * rho + pose[0], ys * rho + pose[1], ps, rects, radii, obs,
                                 skip, bounds):
                    return False
            x, y, phi = _advance(x, y, phi, letter, seg[i])
        return True
    w, t, p, q = dubins_solve(pose[0], pose[1], pose[2], goal[0], goal[1], goal[2], rho)
    dseg = np.array([t, p, q])
    total = (t + p + q) * rho
    n = max(1, int(math.ceil(total / step - 1e-9)))
    for k in range(1, n + 1):
        x, y, th = dubins_point(pose[0], pose[1], pose[2], w, dseg, rho, total * k / n)
        if not pose_free(x, y, th, rects, radii, obs, skip, bounds):
            return False
    return True


@njit(cache=True)
def _expand(i: int, nodes: tuple, heap: tuple, closed: np.ndarray, cnt: np.ndarray,
            prims: np.ndarray, costs: np.ndarray, coll: tuple, heur: tuple,
            keyp: tuple) -> None:
    """Push every free, unclosed, grid-reachable child of node ``i``."""
    pose, g, parent, prim, h, full, key = nodes
    rects, radii, obs, skip, bounds = coll
    grid, hres, slack, goal = heur
    inv_res, ny, bins = keyp
    free, ends = expand_kernel(pose[i, 0], pose[i, 1], pose[i, 2], prims, rects, radii, obs,
                               skip, bounds)
    for p in range(prims.shape[0]):
        if not free[p]:
            continue
        k = lattice_key(ends[p, 0], ends[p, 1], ends[p, 2], inv_res, ny, bins)
        if k < 0 or k >= closed.shape[0] or closed[k]:
            continue
        hc = cheap_heuristic(ends[p, 0], ends[p, 1], grid, hres, slack, goal[0], goal[1])
        if math.isinf(hc):
            continue
        n = cnt[0]
        pose[n, :] = ends[p]
        g[n] = g[i] + costs[prim[i] + 1, p]
        parent[n], prim[n], h[n], full[n], key[n] = i, p, hc, False, k
        cnt[0] += 1
        heap_push(heap[0], heap[1], heap[2], cnt, g[n] + hc, g[n], n)


@njit(cache=True)
def search_chunk(nodes: tuple, heap: tuple, closed: np.ndarray, cnt: np.ndarray,
                 prims: np.ndarray, costs: np.ndarray, coll: tuple, heur: tuple,
                 keyp: tuple, params: np.ndarray, max_steps: int) -> int:
    """Run up to ``max_steps`` expansions; see the module docstring for the return codes.

    ``params`` = (rho, reverse, analytic_every, analytic_near, max_expansions, check_step).
    """
    pose, g, _, _, h, full, key = nodes
    rects, radii, obs, skip, bounds = coll
    goal = heur[3]
    rho, reverse, every = params[0], params[1] > 0.5, int(params[2])
    near, cap, step = params[3], int(params[4]), params[5]
    steps = 0
    while cnt[1] > 0:
        i = heap_pop(heap[0], heap[1], heap[2], cnt)
        if closed[key[i]]:
            continue
        if not full[i]:  # lazy heuristic: add the curve term, re-queue if f grew
            h[i] = max(h[i], curve_length(pose[i], goal, rho, reverse))
            full[i] = True
            if cnt[1] > 0 and g[i] + h[i] > heap[0][0]:
                heap_push(heap[0], heap[1], heap[2], cnt, g[i] + h[i], g[i], i)
                continue
        closed[key[i]] = True
        if cnt[2] >= cap:
            return 3
        close = math.hypot(goal[0] - pose[i, 0], goal[1] - pose[i, 1]) < near
        if (close or cnt[2] % every == 0) and shot_free(pose[i], goal, rho, reverse, step,
                                                         rects, radii, obs, skip, bounds):
            cnt[3] = i
            return 1
        cnt[2] += 1
        _expand(i, nodes, heap, closed, cnt, prims, costs, coll, heur, keyp)
        steps += 1
        if steps >= max_steps:
            return 0
    return 2
