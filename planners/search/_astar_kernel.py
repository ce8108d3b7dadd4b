"""The Hybrid A* main loop in numba (private).

The search runs in chunks of expansions so that the Python caller can enforce a wall-clock
deadline between chunks (numba cannot read the clock). All search state lives in the arrays
of :class:`SearchState`-like tuples built by :mod:`planners.search.support`:

    nodes: pose (N, 3), g (N,), parent (N,), prim (N,), h (N,), full (N,), key (N,)
    heap: f (H,), g (H,), idx (H,)  (binary min-heap on f, ties to larger g, then smaller idx)
    closed: (n_keys,) bool
    cnt: int64 [n_nodes, heap_size, expansions, result_node, result_target]

Return codes of :func:`search_chunk`: 0 = budget of this chunk used (call again), 1 = found
(``cnt[3]`` is the node whose analytic shot reaches target ``cnt[4]``), 2 = open set empty, 3 =
expansion cap reached, 5 = the node or heap arrays are nearly full (grow them, call again).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planners.geometry.collision_kernels import pose_free, pose_gap
from planners.geometry.dubins_kernels import (
    ccc,
    csc,
    dubins_point,
    dubins_solve,
    mod2pi,
    wrap_pi,
)
from planners.geometry.edge_kernels import deep_hit, swept_free
from planners.geometry.reeds_shepp import RS_TYPES, rs_advance, rs_all, rs_between
from planners.search._search_kernels import (
    cheap_heuristic,
    lattice_key,
    prim_free,
    prim_start_gap,
)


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
def dubins_word(
    w: int, pose: np.ndarray, goal: np.ndarray, rho: float
) -> tuple[float, float, float]:
    """Unit segment lengths of Dubins word ``w`` from ``pose`` to ``goal`` (inf if infeasible)."""
    dx, dy = goal[0] - pose[0], goal[1] - pose[1]
    d = math.sqrt(dx * dx + dy * dy) / rho
    th = math.atan2(dy, dx)
    a, b = mod2pi(pose[2] - th), mod2pi(goal[2] - th)
    if d < 1e-6 and abs(a - b) < 1e-6:
        return (0.0, d, 0.0) if w == 0 else (math.inf, math.inf, math.inf)
    return csc(w, d, a, b) if w < 4 else ccc(w, d, a, b)


@njit(cache=True)
def _rs_path_free(pose: np.ndarray, ptype: int, seg: np.ndarray, rho: float, step: float,
                  coll: tuple) -> bool:
    """Whether one RS path is free: swept (``bounds[4]`` > 0) or every 4th sample first."""
    rects, radii, obs, skip, bounds = coll
    if bounds[4] > 0.0:
        return _rs_swept(pose, ptype, seg, rho, coll)
    for phase in range(2):
        x, y, phi, k = 0.0, 0.0, pose[2], 0
        for i in range(5):
            letter = RS_TYPES[ptype, i]
            if seg[i] == 0.0 or letter == 3:
                continue
            n = max(1, int(math.ceil(abs(seg[i]) * rho / step - 1e-9)))
            for j in range(n):
                k += 1
                if (k % 4 == 0) != (phase == 0):
                    continue
                xs, ys, ps = rs_advance(x, y, phi, letter, seg[i] * (j + 1) / n)
                if not pose_free(xs * rho + pose[0], ys * rho + pose[1], ps, rects, radii, obs,
                                 skip, bounds):
                    return False
            x, y, phi = rs_advance(x, y, phi, letter, seg[i])
    return True


#: spacing [m] of the deep-collision pre-pass along an analytic shot
SHOT_DEEP_STEP = 0.4


@njit(cache=True)
def _rs_deep(pose: np.ndarray, ptype: int, seg: np.ndarray, rho: float, coll: tuple) -> bool:
    """Whether a sample every <= ``SHOT_DEEP_STEP`` along an RS path is a ``deep_hit``."""
    rects, radii, obs, skip, bounds = coll
    x, y, phi = 0.0, 0.0, pose[2]
    for i in range(5):
        letter = RS_TYPES[ptype, i]
        if seg[i] == 0.0 or letter == 3:
            continue
        n = max(1, int(math.ceil(abs(seg[i]) * rho / SHOT_DEEP_STEP - 1e-9)))
        for j in range(n):
            xs, ys, ps = rs_advance(x, y, phi, letter, seg[i] * (j + 1) / n)
            if deep_hit(xs * rho + pose[0], ys * rho + pose[1], ps, rects, radii, obs, skip,
                        bounds):
                return True
        x, y, phi = rs_advance(x, y, phi, letter, seg[i])
    return False


@njit(cache=True)
def _rs_swept(pose: np.ndarray, ptype: int, seg: np.ndarray, rho: float, coll: tuple) -> bool:
    """Conservative advancement along an RS path, segment by segment (cusps included).

    A coarse deep-collision pre-pass first (``edge_kernels.deep_hit``: the same result,
    most shots collide).
    """
    if _rs_deep(pose, ptype, seg, rho, coll):
        return False
    rects, radii, obs, skip, bounds = coll
    rate, eps = 1.0 + radii[0, 3] / rho, bounds[4]
    g = pose_gap(pose[0], pose[1], pose[2], rects, radii, obs, skip, bounds, 0.3)
    x, y, phi = 0.0, 0.0, pose[2]
    for i in range(5):
        letter = RS_TYPES[ptype, i]
        if seg[i] == 0.0 or letter == 3:
            continue
        length, s = abs(seg[i]) * rho, 0.0
        while g >= 0.0 and s < length:
            s = min(length, s + (g + 2.0 * eps) / rate)
            xs, ys, ps = rs_advance(x, y, phi, letter, math.copysign(s / rho, seg[i]))
            g = pose_gap(xs * rho + pose[0], ys * rho + pose[1], ps, rects, radii, obs, skip,
                         bounds, 0.3)
        if g < 0.0:
            return False
        x, y, phi = rs_advance(x, y, phi, letter, seg[i])
    return True


@njit(cache=True)
def _dubins_path_free(pose: np.ndarray, w: int, dseg: np.ndarray, rho: float, step: float,
                      coll: tuple) -> bool:
    """Whether one Dubins path is free: swept (``bounds[4]`` > 0) or every 4th sample first."""
    rects, radii, obs, skip, bounds = coll
    total = (dseg[0] + dseg[1] + dseg[2]) * rho
    if bounds[4] > 0.0:
        return swept_free(pose[0], pose[1], pose[2], w, dseg, rho, total, rects, radii, obs,
                           skip, bounds)
    n = max(1, int(math.ceil(total / step - 1e-9)))
    for phase in range(2):
        for k in range(1, n + 1):
            if (k % 4 == 0 or k == n) != (phase == 0):
                continue
            x, y, th = dubins_point(pose[0], pose[1], pose[2], w, dseg, rho, total * k / n)
            if not pose_free(x, y, th, rects, radii, obs, skip, bounds):
                return False
    return True


@njit(cache=True)
def shot_choice(pose: np.ndarray, goal: np.ndarray, rho: float, reverse: bool, step: float,
                tries: int, ratio: float, coll: tuple, seg_out: np.ndarray) -> int:
    """The shortest collision-free analytic curve to the goal among the ``tries`` shortest.

    Candidates are all feasible Reeds-Shepp words (reverse allowed) or the six Dubins words,
    shortest first (stable order), up to ``ratio`` times the shortest length. Returns the RS
    path type or Dubins word and writes its unit-radius segments into ``seg_out`` (5,), or
    returns -1 when none is free.
    """
    dx, dy = goal[0] - pose[0], goal[1] - pose[1]
    if reverse:
        c, s = math.cos(pose[2]), math.sin(pose[2])
        types, segs, lens = np.empty(44, np.int64), np.empty((44, 5)), np.empty(44)
        n = rs_all((c * dx + s * dy) / rho, (-s * dx + c * dy) / rho, goal[2] - pose[2],
                   types, segs, lens)
        order = np.argsort(lens[:n], kind="mergesort")
        for j in order[:tries]:
            if lens[j] > ratio * lens[order[0]] + 1e-12:
                break
            if _rs_path_free(pose, types[j], segs[j], rho, step, coll):
                seg_out[:] = segs[j]
                return int(types[j])
        return -1
    lens6, segs6 = np.empty(6), np.empty((6, 3))
    for w in range(6):
        t, p, q = dubins_word(w, pose, goal, rho)
        segs6[w, 0], segs6[w, 1], segs6[w, 2], lens6[w] = t, p, q, t + p + q
    order = np.argsort(lens6, kind="mergesort")
    for j in order[:tries]:
        if math.isinf(lens6[j]) or lens6[j] > ratio * lens6[order[0]] + 1e-12:
            break
        if _dubins_path_free(pose, j, segs6[j], rho, step, coll):
            seg_out[:3] = segs6[j]
            return int(j)
    return -1


@njit(cache=True)
def _expand(i: int, nodes: tuple, heap: tuple, closed: np.ndarray, cnt: np.ndarray,
            prims: np.ndarray, costs: np.ndarray, coll: tuple, heur: tuple,
            keyp: tuple, rho: float) -> None:
    """Push every free, unclosed, grid-reachable child of node ``i``.

    The cheap tests (closed cell, unreachable grid cell) run before the collision check, so
    a child they reject costs no swept check; the children pushed, their order and values
    are those of checking every primitive first (:func:`expand_kernel`).
    """
    pose, g, parent, prim, h, full, key = nodes
    rects, radii, obs, skip, bounds = coll
    grid, hres, slack, goal = heur
    inv_res, ny, bins = keyp
    px, py, th = pose[i, 0], pose[i, 1], pose[i, 2]
    c, s = math.cos(th), math.sin(th)
    last = prims.shape[1] - 1
    g0 = math.nan  # clearance of the start, computed when the first child needs a check
    origin = np.zeros(3)
    for p in range(prims.shape[0]):
        lx, ly = prims[p, last, 0], prims[p, last, 1]
        ex, ey = px + c * lx - s * ly, py + s * lx + c * ly
        eth = wrap_pi(th + prims[p, last, 2])
        k = lattice_key(ex, ey, eth, inv_res, ny, bins)
        if k < 0 or k >= closed.shape[0] or closed[k]:
            continue
        hc = cheap_heuristic(ex, ey, eth, grid, hres, slack, goal, rho)
        if math.isinf(hc):
            continue
        if math.isnan(g0):
            g0 = prim_start_gap(px, py, th, rects, radii, obs, skip, bounds)
        if not prim_free(px, py, th, c, s, g0, origin, prims[p], rects, radii, obs, skip,
                         bounds):
            continue
        n = cnt[0]
        pose[n, 0], pose[n, 1], pose[n, 2] = ex, ey, eth
        g[n] = g[i] + costs[prim[i] + 1, p]
        parent[n], prim[n], h[n], full[n], key[n] = i, p, hc, False, k
        cnt[0] += 1
        heap_push(heap[0], heap[1], heap[2], cnt, g[n] + hc, g[n], n)


@njit(cache=True)
def search_chunk(nodes: tuple, heap: tuple, closed: np.ndarray, cnt: np.ndarray,
                 prims: np.ndarray, costs: np.ndarray, coll: tuple, heur: tuple,
                 keyp: tuple, params: np.ndarray, targets: np.ndarray, max_steps: int) -> int:
    """Run up to ``max_steps`` expansions; see the module docstring for the return codes.

    ``params`` = (rho, reverse, analytic_every, analytic_near, max_expansions, check_step,
    shot_candidates, shot_length_ratio). ``targets`` ``(T, 3)``: the goal first, then
    approach poses from which a checked straight segment reaches the goal; a shot may end at
    any of them (``cnt[4]`` is the one used).
    """
    pose, g, _, _, h, full, key = nodes
    rects, radii, obs, skip, bounds = coll
    goal = heur[3]
    rho, reverse, every = params[0], params[1] > 0.5, int(params[2])
    near, cap, step, tries = params[3], int(params[4]), params[5], int(params[6])
    ratio = params[7]
    seg_buf = np.empty(5)
    steps = 0
    n_p = prims.shape[0]
    while cnt[1] > 0:
        if cnt[0] + n_p > pose.shape[0] or cnt[1] + n_p + 1 > heap[0].shape[0]:
            return 5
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
        if close or cnt[2] % every == 0:
            for t in range(targets.shape[0]):
                if shot_choice(pose[i], targets[t], rho, reverse, step, tries, ratio, coll,
                               seg_buf) >= 0:
                    cnt[3], cnt[4] = i, t
                    return 1
        cnt[2] += 1
        _expand(i, nodes, heap, closed, cnt, prims, costs, coll, heur, keyp, rho)
        steps += 1
        if steps >= max_steps:
            return 0
    return 2
