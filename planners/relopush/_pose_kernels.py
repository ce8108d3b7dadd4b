"""Small numba kernels for the planner's per-round and per-motion pose arithmetic.

Each replaces a few numpy calls on arrays of 1-100 poses, where numpy's per-call overhead
(about 1 us a call on the 2-core VM) is most of the time. Every kernel does the same IEEE
operations in the same order as the numpy code it replaces, so the values are bit for bit
the same: elementwise ``+ - * /``, Python's float ``%`` (numpy's ``remainder``), exact
minima, and ``cos``/``sin`` from the C library, which numpy also calls for float64 on this
project's x86-64 baseline (no AVX-512; checked on 10^6 angles). ``np.hypot`` in numba is
the same C function as numpy's. The round's Floyd-Warshall pass lives here too (moved
unchanged from ``push_graph``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def offset_kernel(poses: np.ndarray, forward: float) -> np.ndarray:
    """``(N, 3)`` poses moved ``forward`` [m] along their own heading (a new array)."""
    out = poses.copy()
    for i in range(poses.shape[0]):
        yaw = poses[i, 2]
        out[i, 0] = poses[i, 0] + forward * math.cos(yaw)
        out[i, 1] = poses[i, 1] + forward * math.sin(yaw)
    return out


@njit(cache=True)
def straight_kernel(x: float, y: float, yaw: float, length: float, n: int) -> np.ndarray:
    """``(n + 1, 3)`` poses from ``(x, y, yaw)`` along the heading, ``length / n`` apart."""
    out = np.empty((n + 1, 3))
    c, s = math.cos(yaw), math.sin(yaw)
    for i in range(n + 1):
        t = length if i == n else i * (length / n)
        out[i, 0] = x + t * c
        out[i, 1] = y + t * s
        out[i, 2] = yaw
    return out


@njit(cache=True)
def vertex_kernel(centres: np.ndarray, n_sides: int) -> np.ndarray:
    """``(N K, 3)`` pushing poses: each centre K times, headings ``th + 2 pi k / K`` wrapped."""
    n = centres.shape[0]
    out = np.empty((n * n_sides, 3))
    step = 2.0 * np.pi / n_sides
    for i in range(n):
        for k in range(n_sides):
            j = i * n_sides + k
            out[j, 0] = centres[i, 0]
            out[j, 1] = centres[i, 1]
            out[j, 2] = (centres[i, 2] + k * step + np.pi) % (2.0 * np.pi) - np.pi
    return out


@njit(cache=True)
def directions_kernel(path: np.ndarray) -> np.ndarray:
    """Per-step driving direction (+1/-1, int8) of ``path`` (>= 2 poses); last repeated."""
    n = path.shape[0]
    out = np.ones(n, dtype=np.int8)
    for i in range(n - 1):
        yaw = path[i, 2]
        along = (path[i + 1, 0] - path[i, 0]) * math.cos(yaw) \
            + (path[i + 1, 1] - path[i, 1]) * math.sin(yaw)
        if along < 0.0:
            out[i] = -1
    out[n - 1] = out[n - 2]
    return out


@njit(cache=True)
def cost_kernel(weight: np.ndarray, dist: np.ndarray, approachable: np.ndarray,
                prereloc: np.ndarray, m: int) -> np.ndarray:
    """``(m, 4, 4)`` delivery costs: min over first hops ``w[u, k] + dist[k, goal side]``.

    ``w[u, k]`` is the weight where ``u`` is approachable or the edge starts with a
    prerelocation, else inf (``PushGraph.cost_matrices``).
    """
    v = weight.shape[0]
    out = np.full((m, 4, 4), np.inf)
    for r in range(m):
        for i in range(4):
            u = 4 * r + i
            for k in range(v):
                if not (approachable[u] or prereloc[u, k]):
                    continue
                w = weight[u, k]
                for j in range(4):
                    c = w + dist[k, 4 * m + 4 * r + j]
                    if c < out[r, i, j]:
                        out[r, i, j] = c
    return out


@njit(cache=True)
def _at_least_zero(a: float) -> float:
    """``np.maximum(a, 0.0)``: ``a`` when ``a >= 0`` or NaN, else 0."""
    return a if (a >= 0.0 or a != a) else 0.0


@njit(cache=True)
def fit_kernel(vertices: np.ndarray, corners: np.ndarray, lo: float, hi_x: float,
               hi_y: float, max_shift: float) -> np.ndarray:
    """``push_poses.fit_arrivals``: each vertex shifted so its ``corners`` fit the walls.

    ``corners`` ``(K, 2)`` are the footprint corners in the vertex frame; the walls are
    ``[lo, hi_x] x [lo, hi_y]``; shifts longer than ``max_shift`` [m] are not applied.
    """
    out = vertices.copy()
    for i in range(vertices.shape[0]):
        x0, y0, c, s = vertices[i, 0], vertices[i, 1], math.cos(vertices[i, 2]), \
            math.sin(vertices[i, 2])
        x_min = y_min = np.inf
        x_max = y_max = -np.inf
        for k in range(corners.shape[0]):
            x = x0 + c * corners[k, 0] - s * corners[k, 1]
            y = y0 + s * corners[k, 0] + c * corners[k, 1]
            x_min, x_max = min(x_min, x), max(x_max, x)
            y_min, y_max = min(y_min, y), max(y_max, y)
        dx = _at_least_zero(lo - x_min) - _at_least_zero(x_max - hi_x)
        dy = _at_least_zero(lo - y_min) - _at_least_zero(y_max - hi_y)
        if np.hypot(dx, dy) <= max_shift:
            out[i, 0] += dx
            out[i, 1] += dy
    return out


@njit(cache=True)
def retreat_count(back: np.ndarray, retreat: float) -> int:
    """Poses of ``back`` (from the robot) needed to reverse ``retreat`` [m] along it.

    The first ``i`` with arc length ``>= retreat - 1e-12`` at pose ``i`` (chord lengths by
    ``np.hypot``, summed in order as ``np.cumsum``), plus one; ``len(back)`` when none is.
    """
    arc = 0.0
    target = retreat - 1e-12
    for i in range(1, back.shape[0]):
        arc += np.hypot(back[i, 0] - back[i - 1, 0], back[i, 1] - back[i - 1, 1])
        if arc >= target:
            return i + 1
    return back.shape[0]


@njit(cache=True)
def floyd_warshall(weight: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(dist, next hop)`` of all pairs; ``next`` is -1 where unreachable.

    Pivot by pivot, in place (row and column ``k`` do not change while ``k`` is the pivot,
    the weights being >= 0), so the values are those of the vectorised pivot update.
    """
    n = weight.shape[0]
    d = weight.copy()
    nxt = np.full((n, n), -1, dtype=np.int64)
    for i in range(n):
        for j in range(n):
            if np.isfinite(weight[i, j]):
                nxt[i, j] = j
        d[i, i] = 0.0
        nxt[i, i] = i
    for k in range(n):
        for i in range(n):
            dik = d[i, k]
            for j in range(n):
                via = dik + d[k, j]
                if via < d[i, j]:
                    d[i, j] = via
                    nxt[i, j] = nxt[i, k]
    return d, nxt


@njit(cache=True)
def delivered_kernel(boxes: np.ndarray, goals: np.ndarray, tolerance: float,
                     yaw_tolerance: float) -> np.ndarray:
    """``push_poses.delivered_mask``: within ``tolerance`` [m] and, mod 90 deg, the yaw one."""
    period = np.pi / 2
    out = np.empty(boxes.shape[0], dtype=np.bool_)
    for i in range(boxes.shape[0]):
        dist = np.hypot(boxes[i, 0] - goals[i, 0], boxes[i, 1] - goals[i, 1])
        d = (boxes[i, 2] - goals[i, 2]) % period
        out[i] = dist <= tolerance and min(d, period - d) <= yaw_tolerance
    return out


@njit(cache=True)
def round_setup(boxes: np.ndarray, goal_sides: np.ndarray, remaining: np.ndarray,
                src: np.ndarray, dst: np.ndarray, owner: np.ndarray, is_goal: np.ndarray,
                to_contact: float, to_approach: float) -> tuple:
    """A round's vertices and candidate edges in one call (``push_graph.build_graph``).

    Returns ``(verts (V, 3), q0 (E, 3), q1 (E, 3), ignore (E, 2), behind (4 m, 3))``: the
    box sides (as :func:`vertex_kernel`) then the goal sides, each edge's contact poses
    (:func:`offset_kernel` by ``to_contact``), its ignore pair (owner of ``src``, owner of
    ``dst`` or -1 for a goal) and the box sides' approach poses (by ``to_approach``).
    """
    m = remaining.shape[0]
    verts = np.empty((8 * m, 3))
    verts[: 4 * m] = vertex_kernel(boxes[remaining], 4)
    for r in range(m):
        for k in range(4):
            verts[4 * m + 4 * r + k] = goal_sides[4 * remaining[r] + k]
    contact = offset_kernel(verts, to_contact)
    e = src.shape[0]
    q0, q1 = np.empty((e, 3)), np.empty((e, 3))
    ignore = np.empty((e, 2), dtype=np.int64)
    for i in range(e):
        q0[i] = contact[src[i]]
        q1[i] = contact[dst[i]]
        ignore[i, 0] = owner[src[i]]
        ignore[i, 1] = -1 if is_goal[dst[i]] else owner[dst[i]]
    return verts, q0, q1, ignore, offset_kernel(verts[: 4 * m], to_approach)
