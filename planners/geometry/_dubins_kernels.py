"""numba Dubins kernels (private): solver, integrator, sampler and the fused edge checker.

Everything here works on plain float64 arrays and scalars so that it compiles in nopython
mode; the public wrappers in :mod:`planners.geometry.dubins` validate input and convert types. The
formulas follow OMPL's ``DubinsStateSpace`` exactly (same word order, same ``mod2pi`` guard,
same unit-radius integration) so that lengths and interpolated poses agree with OMPL to
round-off. Collision arrays use the layouts of :mod:`planners.geometry._collision_kernels`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planners.geometry._collision_kernels import pose_free, pose_gap

# Segment letters per word, in OMPL's order LSL, RSR, RSL, LSR, RLR, LRL (0 = L, 1 = S, 2 = R).
WORD_LETTERS = np.array(
    [[0, 1, 0], [2, 1, 2], [2, 1, 0], [0, 1, 2], [2, 0, 2], [0, 2, 0]], dtype=np.int64
)
_TWO_PI = 2.0 * math.pi
_EPS = 1e-6  # OMPL's DUBINS_EPS
_ZERO = -1e-7  # OMPL's DUBINS_ZERO


@njit(cache=True)
def mod2pi(x: float) -> float:
    """OMPL's ``mod2pi``: map to [0, 2 pi), snapping tiny negatives and near-2pi to 0."""
    if x < 0.0 and x > _ZERO:
        return 0.0
    xm = x - _TWO_PI * math.floor(x / _TWO_PI)
    if _TWO_PI - xm < 0.5 * _EPS:
        xm = 0.0
    return xm


@njit(cache=True)
def _csc(word: int, d: float, a: float, b: float) -> tuple[float, float, float]:
    """Segment lengths (unit radius) of a CSC word; ``t = inf`` when infeasible."""
    ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
    inf = math.inf
    if word == 0:  # LSL
        tmp = 2.0 + d * d - 2.0 * (ca * cb + sa * sb - d * (sa - sb))
        if tmp < _ZERO:
            return inf, inf, inf
        th = math.atan2(cb - ca, d + sa - sb)
        return mod2pi(-a + th), math.sqrt(max(tmp, 0.0)), mod2pi(b - th)
    if word == 1:  # RSR
        tmp = 2.0 + d * d - 2.0 * (ca * cb + sa * sb - d * (sb - sa))
        if tmp < _ZERO:
            return inf, inf, inf
        th = math.atan2(ca - cb, d - sa + sb)
        return mod2pi(a - th), math.sqrt(max(tmp, 0.0)), mod2pi(-b + th)
    if word == 2:  # RSL
        tmp = d * d - 2.0 + 2.0 * (ca * cb + sa * sb - d * (sa + sb))
        if tmp < _ZERO:
            return inf, inf, inf
        p = math.sqrt(max(tmp, 0.0))
        th = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        return mod2pi(a - th), p, mod2pi(b - th)
    tmp = -2.0 + d * d + 2.0 * (ca * cb + sa * sb + d * (sa + sb))  # LSR
    if tmp < _ZERO:
        return inf, inf, inf
    p = math.sqrt(max(tmp, 0.0))
    th = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
    return mod2pi(-a + th), p, mod2pi(-b + th)


@njit(cache=True)
def _ccc(word: int, d: float, a: float, b: float) -> tuple[float, float, float]:
    """Segment lengths (unit radius) of RLR (4) or LRL (5); ``t = inf`` when infeasible."""
    ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
    inf = math.inf
    if word == 4:
        tmp = 0.125 * (6.0 - d * d + 2.0 * (ca * cb + sa * sb + d * (sa - sb)))
        if abs(tmp) >= 1.0:
            return inf, inf, inf
        p = _TWO_PI - math.acos(tmp)
        th = math.atan2(ca - cb, d - sa + sb)
        t = mod2pi(a - th + 0.5 * p)
        return t, p, mod2pi(a - b - t + p)
    tmp = 0.125 * (6.0 - d * d + 2.0 * (ca * cb + sa * sb - d * (sa - sb)))
    if abs(tmp) >= 1.0:
        return inf, inf, inf
    p = _TWO_PI - math.acos(tmp)
    th = math.atan2(-ca + cb, d + sa - sb)
    t = mod2pi(-a + th + 0.5 * p)
    return t, p, mod2pi(b - a - t + p)


@njit(cache=True)
def dubins_solve(
    x0: float, y0: float, th0: float, x1: float, y1: float, th1: float, rho: float
) -> tuple[int, float, float, float]:
    """Shortest Dubins word and its unit-radius segment lengths ``(word, t, p, q)``."""
    dx, dy = x1 - x0, y1 - y0
    d = math.sqrt(dx * dx + dy * dy) / rho
    th = math.atan2(dy, dx)
    a, b = mod2pi(th0 - th), mod2pi(th1 - th)
    if d < _EPS and abs(a - b) < _EPS:
        return 0, 0.0, d, 0.0
    best_w, best_t, best_p, best_q = 0, math.inf, math.inf, math.inf
    best_len = math.inf
    for w in range(6):
        if w < 4:
            t, p, q = _csc(w, d, a, b)
        else:
            t, p, q = _ccc(w, d, a, b)
        length = t + p + q
        if length < best_len:
            best_w, best_t, best_p, best_q, best_len = w, t, p, q, length
    return best_w, best_t, best_p, best_q


@njit(cache=True)
def advance(
    x: float, y: float, phi: float, letter: int, v: float
) -> tuple[float, float, float]:
    """Move a unit-radius state along one segment of (unit) length ``v``, as OMPL does."""
    if letter == 0:
        return x + math.sin(phi + v) - math.sin(phi), y - math.cos(phi + v) + math.cos(phi), phi + v
    if letter == 2:
        return x - math.sin(phi - v) + math.sin(phi), y + math.cos(phi - v) - math.cos(phi), phi - v
    return x + v * math.cos(phi), y + v * math.sin(phi), phi


@njit(cache=True)
def wrap_pi(a: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return (a + math.pi) % _TWO_PI - math.pi


@njit(cache=True)
def dubins_point(
    x0: float, y0: float, th0: float, word: int, seg: np.ndarray, rho: float, s: float
) -> tuple[float, float, float]:
    """World pose at arc length ``s`` [m] along a Dubins path (``seg`` in unit radius)."""
    rem = s / rho
    x, y, phi = 0.0, 0.0, th0
    for i in range(3):
        if rem <= 0.0:
            break
        v = min(rem, seg[i])
        rem -= v
        x, y, phi = advance(x, y, phi, WORD_LETTERS[word, i], v)
    return x * rho + x0, y * rho + y0, wrap_pi(phi)


@njit(cache=True)
def dubins_sample(
    q0: np.ndarray, word: int, seg: np.ndarray, rho: float, step: float
) -> np.ndarray:
    """Poses at uniform spacing <= ``step`` [m], both ends included: ``(K, 3)``."""
    length = (seg[0] + seg[1] + seg[2]) * rho
    n = max(1, int(math.ceil(length / step - 1e-9)))
    out = np.empty((n + 1, 3))
    for k in range(n + 1):
        x, y, th = dubins_point(q0[0], q0[1], q0[2], word, seg, rho, length * k / n)
        out[k, 0], out[k, 1], out[k, 2] = x, y, th
    return out


@njit(cache=True)
def shortest_batch(q0: np.ndarray, q1: np.ndarray, rho: float) -> tuple[np.ndarray, np.ndarray]:
    """Words ``(N,)`` and unit-radius segment lengths ``(N, 3)`` for many pairs."""
    n = q0.shape[0]
    words = np.empty(n, dtype=np.int64)
    segs = np.empty((n, 3))
    for i in range(n):
        w, t, p, q = dubins_solve(q0[i, 0], q0[i, 1], q0[i, 2], q1[i, 0], q1[i, 1], q1[i, 2], rho)
        words[i] = w
        segs[i, 0], segs[i, 1], segs[i, 2] = t, p, q
    return words, segs


@njit(cache=True)
def is_long(x0: float, y0: float, th0: float, x1: float, y1: float, th1: float,
            rho: float) -> bool:
    """Shkel/Lim Long-path test of one pair (see :func:`planners.geometry.dubins.is_long_path`)."""
    dx, dy = x1 - x0, y1 - y0
    d = math.sqrt(dx * dx + dy * dy) / rho
    th = math.atan2(dy, dx)
    a, b = (th0 - th) % _TWO_PI, (th1 - th) % _TWO_PI
    c = math.cos(a) + math.cos(b)
    thres = abs(math.sin(a)) + abs(math.sin(b)) + math.sqrt(max(4.0 - c * c, 0.0))
    return thres - d < 0.0


@njit(cache=True)
def is_long_cs(x0: float, y0: float, c0: float, s0: float, th0: float, x1: float, y1: float,
               c1: float, s1: float, th1: float, rho: float) -> bool:
    """:func:`is_long` with the headings' cosines and sines given (``c0 = cos th0`` etc.).

    The angles to the chord come from dot products instead of atan2, mod and four trig
    calls (about 5x cheaper; the prerelocation search tests millions of candidates). The two
    computations differ by < 1e-6 (the square root near 0 amplifies round-off), so within
    1e-5 of the threshold the exact :func:`is_long` decides: the answer is always its answer.
    """
    dx, dy = x1 - x0, y1 - y0
    dist = math.sqrt(dx * dx + dy * dy)
    if dist == 0.0:
        return is_long(x0, y0, th0, x1, y1, th1, rho)
    ux, uy = dx / dist, dy / dist
    ca, sa = c0 * ux + s0 * uy, s0 * ux - c0 * uy
    cb, sb = c1 * ux + s1 * uy, s1 * ux - c1 * uy
    c = ca + cb
    margin = abs(sa) + abs(sb) + math.sqrt(max(4.0 - c * c, 0.0)) - dist / rho
    if abs(margin) < 1e-5:
        return is_long(x0, y0, th0, x1, y1, th1, rho)
    return margin < 0.0


@njit(cache=True)
def long_path_batch(q0: np.ndarray, q1: np.ndarray, rho: float) -> np.ndarray:
    """Shkel/Lim Long-path test per pair (see :func:`planners.geometry.dubins.is_long_path`)."""
    n = q0.shape[0]
    out = np.empty(n, dtype=np.bool_)
    for i in range(n):
        out[i] = is_long(q0[i, 0], q0[i, 1], q0[i, 2], q1[i, 0], q1[i, 1], q1[i, 2], rho)
    return out


@njit(cache=True)
def edges_free_kernel(
    q0s: np.ndarray, q1s: np.ndarray, rho: float, step: float, rects: np.ndarray,
    radii: np.ndarray, obs: np.ndarray, bounds: np.ndarray, ignore: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Solve, sample (spacing <= step) and check many Dubins edges with early exit."""
    n_e = q0s.shape[0]
    free = np.empty(n_e, dtype=np.bool_)
    length = np.empty(n_e)
    skip = np.zeros(obs.shape[0], dtype=np.bool_)
    seg = np.empty(3)
    for e in range(n_e):
        x0, y0, th0 = q0s[e, 0], q0s[e, 1], q0s[e, 2]
        w, seg[0], seg[1], seg[2] = dubins_solve(x0, y0, th0, q1s[e, 0], q1s[e, 1], q1s[e, 2], rho)
        total = (seg[0] + seg[1] + seg[2]) * rho
        length[e] = total
        for j in range(ignore.shape[1]):
            if ignore[e, j] >= 0:
                skip[ignore[e, j]] = True
        free[e] = _samples_free(x0, y0, th0, w, seg, rho, total, step, rects, radii, obs,
                                skip, bounds)
        skip[:] = False
    return free, length


@njit(cache=True)
def _samples_free(
    x0: float, y0: float, th0: float, w: int, seg: np.ndarray, rho: float, total: float,
    step: float, rects: np.ndarray, radii: np.ndarray, obs: np.ndarray, skip: np.ndarray,
    bounds: np.ndarray,
) -> bool:
    """Check one edge: swept (``bounds[4]`` > 0) or its samples ``k = 0..n``, coarse to fine.

    Swept: conservative advancement along the exact curve (see
    ``_collision_kernels.swept_path_free``). Samples: every 4th sample and the end first,
    then the rest: the same sample set as a sequential scan (identical results), but a
    collision (most edges have one) is met about 4x sooner.
    """
    if bounds[4] > 0.0:
        return _swept_free(x0, y0, th0, w, seg, rho, total, rects, radii, obs, skip, bounds)
    n = max(1, int(math.ceil(total / step - 1e-9)))
    for phase in range(2):
        for k in range(n + 1):
            coarse = k % 4 == 0 or k == n
            if coarse != (phase == 0):
                continue
            x, y, th = dubins_point(x0, y0, th0, w, seg, rho, total * k / n)
            if not pose_free(x, y, th, rects, radii, obs, skip, bounds):
                return False
    return True


#: spacing [m] of the deep-collision pre-pass along an edge (measured best of 0.3-1.2 m)
DEEP_STEP = 0.8


@njit(cache=True)
def deep_hit(x: float, y: float, th: float, rects: np.ndarray, radii: np.ndarray,
             obs: np.ndarray, skip: np.ndarray, bounds: np.ndarray) -> bool:
    """Whether the footprint at one pose penetrates a wall or box by more than 2 eps.

    Such a pose refutes a swept check: the conservative advancement guarantees that every
    pose of a path it passes penetrates by at most ``eps = bounds[4]``, so it would fail on
    that path too. ``pose_gap`` with cap 0 skips every obstacle whose bounding circle is clear.
    """
    return pose_gap(x, y, th, rects, radii, obs, skip, bounds, 0.0) < -2.0 * bounds[4]


@njit(cache=True)
def _deep_on_curve(
    x0: float, y0: float, th0: float, w: int, seg: np.ndarray, rho: float, total: float,
    rects: np.ndarray, radii: np.ndarray, obs: np.ndarray, skip: np.ndarray,
    bounds: np.ndarray,
) -> bool:
    """Whether a sample every <= ``DEEP_STEP`` along the curve is a :func:`deep_hit`."""
    n = max(1, int(math.ceil(total / DEEP_STEP - 1e-9)))
    for k in range(1, n + 1):
        x, y, th = dubins_point(x0, y0, th0, w, seg, rho, total * k / n)
        if deep_hit(x, y, th, rects, radii, obs, skip, bounds):
            return True
    return False


@njit(cache=True)
def _swept_free(
    x0: float, y0: float, th0: float, w: int, seg: np.ndarray, rho: float, total: float,
    rects: np.ndarray, radii: np.ndarray, obs: np.ndarray, skip: np.ndarray,
    bounds: np.ndarray,
) -> bool:
    """Conservative advancement along a Dubins curve (points move <= 1 + reach / rho per m).

    A coarse pre-pass first looks for a deeply colliding sample (:func:`deep_hit`): most
    edges leave the walls, and the advancement would otherwise creep towards the wall in
    ever smaller steps (about 12x the pose checks on the m8 instances). The result is the
    same: such a sample makes the advancement fail too.
    """
    if _deep_on_curve(x0, y0, th0, w, seg, rho, total, rects, radii, obs, skip, bounds):
        return False
    rate, eps = 1.0 + radii[0, 3] / rho, bounds[4]
    g = pose_gap(x0, y0, th0, rects, radii, obs, skip, bounds, 0.3)
    s = 0.0
    while g >= 0.0 and s < total:
        s = min(total, s + (g + 2.0 * eps) / rate)
        x, y, th = dubins_point(x0, y0, th0, w, seg, rho, s)
        g = pose_gap(x, y, th, rects, radii, obs, skip, bounds, 0.3)
    return g >= 0.0


@njit(cache=True)
def first_free_kernel(
    starts: np.ndarray, counts: np.ndarray, cand_q0: np.ndarray, q1s: np.ndarray,
    rho: float, step: float, need_long: bool, rects: np.ndarray, radii: np.ndarray,
    obs: np.ndarray, bounds: np.ndarray, ignore: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Per edge, the first candidate start whose Dubins edge to ``q1s[e]`` is free.

    Edge ``e`` tries ``cand_q0[starts[e] : starts[e] + counts[e]]`` in order (nearest first),
    skipping Short paths when ``need_long``, and stops at the first free one. Returns
    ``(index (E,) or -1, length (E,) [m])``: the same choice as checking all and taking the
    first free, without checking the rest.
    """
    n_e = q1s.shape[0]
    best = np.full(n_e, -1, dtype=np.int64)
    length = np.zeros(n_e)
    skip = np.zeros(obs.shape[0], dtype=np.bool_)
    seg = np.empty(3)
    cos0, sin0 = np.cos(cand_q0[:, 2]), np.sin(cand_q0[:, 2])
    for e in range(n_e):
        for j in range(ignore.shape[1]):
            if ignore[e, j] >= 0:
                skip[ignore[e, j]] = True
        x1, y1, t1 = q1s[e, 0], q1s[e, 1], q1s[e, 2]
        c1, s1 = math.cos(t1), math.sin(t1)
        for i in range(starts[e], starts[e] + counts[e]):
            x0, y0, th0 = cand_q0[i, 0], cand_q0[i, 1], cand_q0[i, 2]
            if need_long and not is_long_cs(x0, y0, cos0[i], sin0[i], th0, x1, y1, c1, s1, t1,
                                            rho):
                continue
            w, seg[0], seg[1], seg[2] = dubins_solve(x0, y0, th0, x1, y1, t1, rho)
            total = (seg[0] + seg[1] + seg[2]) * rho
            if _samples_free(x0, y0, th0, w, seg, rho, total, step, rects, radii, obs, skip,
                             bounds):
                best[e], length[e] = i, total
                break
        skip[:] = False
    return best, length
