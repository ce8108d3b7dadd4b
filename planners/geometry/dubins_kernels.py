"""numba Dubins kernels (private): solver, integrator, sampler, Long/Short test.

Everything here works on plain float64 arrays and scalars so that it compiles in nopython
mode; the public wrappers in :mod:`planners.geometry.dubins` validate input and convert types. The
formulas follow OMPL's ``DubinsStateSpace`` exactly (same word order, same ``mod2pi`` guard,
same unit-radius integration) so that lengths and interpolated poses agree with OMPL to
round-off. The fused edge checkers are in :mod:`planners.geometry.edge_kernels`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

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
def csc(word: int, d: float, a: float, b: float) -> tuple[float, float, float]:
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
def ccc(word: int, d: float, a: float, b: float) -> tuple[float, float, float]:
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
            t, p, q = csc(w, d, a, b)
        else:
            t, p, q = ccc(w, d, a, b)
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
def long_path_batch(q0: np.ndarray, q1: np.ndarray, rho: float) -> np.ndarray:
    """Shkel/Lim Long-path test per pair (see :func:`planners.geometry.dubins.is_long_path`)."""
    n = q0.shape[0]
    out = np.empty(n, dtype=np.bool_)
    for i in range(n):
        out[i] = is_long(q0[i, 0], q0[i, 1], q0[i, 2], q1[i, 0], q1[i, 1], q1[i, 2], rho)
    return out
