"""Reeds-Shepp curves in numba (private), a port of OMPL's ``ReedsSheppStateSpace``.

Same path families, formulas (Reeds & Shepp 1990, with OMPL's corrections of the paper's
typos), tie-breaking order and unit-radius integration as OMPL, so lengths and poses agree
with OMPL to round-off (checked in tests/planners/search/test_hybrid_astar.py). Unlike OMPL's
Python binding it returns the path type and the signed segment lengths, which give exact
cusps and segment ends when sampling.

A path is ``(ptype, seg)``: ``ptype`` indexes :data:`RS_TYPES` and ``seg`` holds five signed
unit-radius segment lengths (negative = reverse).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planners.geometry.dubins_kernels import wrap_pi

# Segment letters per path type (0 = L, 1 = S, 2 = R, 3 = none), OMPL's reedsSheppPathType.
RS_TYPES = np.array([
    [0, 2, 0, 3, 3], [2, 0, 2, 3, 3], [0, 2, 0, 2, 3], [2, 0, 2, 0, 3], [0, 2, 1, 0, 3],
    [2, 0, 1, 2, 3], [0, 1, 2, 0, 3], [2, 1, 0, 2, 3], [0, 2, 1, 2, 3], [2, 0, 1, 0, 3],
    [2, 1, 2, 0, 3], [0, 1, 0, 2, 3], [0, 1, 2, 3, 3], [2, 1, 0, 3, 3], [0, 1, 0, 3, 3],
    [2, 1, 2, 3, 3], [0, 2, 1, 0, 2], [2, 0, 1, 2, 0],
], dtype=np.int64)
_PI = math.pi
_ZERO = 10.0 * float(np.finfo(np.float64).eps)


@njit(cache=True)
def _mod2pi(x: float) -> float:
    v = x - 2.0 * _PI * float(int(x / (2.0 * _PI)))  # C fmod: keeps the sign of x
    if v < -_PI:
        v += 2.0 * _PI
    elif v > _PI:
        v -= 2.0 * _PI
    return v


@njit(cache=True)
def _tau_omega(u: float, v: float, xi: float, eta: float, phi: float) -> tuple[float, float]:
    delta = _mod2pi(u - v)
    a = math.sin(u) - math.sin(delta)
    b = math.cos(u) - math.cos(delta) - 1.0
    t1 = math.atan2(eta * a - xi * b, xi * a + eta * b)
    t2 = 2.0 * (math.cos(delta) - math.cos(v) - math.cos(u)) + 3.0
    tau = _mod2pi(t1 + _PI) if t2 < 0 else _mod2pi(t1)
    return tau, _mod2pi(tau - u + v - phi)


@njit(cache=True)
def _formula(
    k: int, x: float, y: float, phi: float, sp: float, cp: float
) -> tuple[bool, float, float, float]:
    """The eight base formulas of OMPL (8.1, 8.2, 8.3, 8.7, 8.8, 8.9, 8.10, 8.11).

    ``sp``, ``cp`` are ``sin(phi)``, ``cos(phi)``, computed once by the caller.
    """
    if k == 0:  # LpSpLp
        xi, eta = x - sp, y - 1.0 + cp
        u, t = math.hypot(xi, eta), math.atan2(eta, xi)
        v = _mod2pi(phi - t)
        return t >= -_ZERO and v >= -_ZERO, t, u, v
    if k == 1:  # LpSpRp
        xi, eta = x + sp, y - 1.0 - cp
        u1 = xi * xi + eta * eta
        if u1 < 4.0:
            return False, 0.0, 0.0, 0.0
        u = math.sqrt(u1 - 4.0)
        t = _mod2pi(math.atan2(eta, xi) + math.atan2(2.0, u))
        v = _mod2pi(t - phi)
        return t >= -_ZERO and v >= -_ZERO, t, u, v
    if k == 2:  # LpRmL
        xi, eta = x - sp, y - 1.0 + cp
        u1 = math.hypot(xi, eta)
        if u1 > 4.0:
            return False, 0.0, 0.0, 0.0
        u = -2.0 * math.asin(0.25 * u1)
        t = _mod2pi(math.atan2(eta, xi) + 0.5 * u + _PI)
        v = _mod2pi(phi - t + u)
        return t >= -_ZERO and u <= _ZERO, t, u, v
    return _formula_b(k, x, y, phi, sp, cp)


@njit(cache=True)
def _formula_b(
    k: int, x: float, y: float, phi: float, sp: float, cp: float
) -> tuple[bool, float, float, float]:
    if k == 3:  # LpRupLumRm
        xi, eta = x + sp, y - 1.0 - cp
        rho = 0.25 * (2.0 + math.hypot(xi, eta))
        if rho > 1.0:
            return False, 0.0, 0.0, 0.0
        u = math.acos(rho)
        t, v = _tau_omega(u, -u, xi, eta, phi)
        return t >= -_ZERO and v <= _ZERO, t, u, v
    if k == 4:  # LpRumLumRp
        xi, eta = x + sp, y - 1.0 - cp
        rho = (20.0 - xi * xi - eta * eta) / 16.0
        if rho < 0.0 or rho > 1.0:
            return False, 0.0, 0.0, 0.0
        u = -math.acos(rho)
        if u < -0.5 * _PI:
            return False, 0.0, 0.0, 0.0
        t, v = _tau_omega(u, u, xi, eta, phi)
        return t >= -_ZERO and v >= -_ZERO, t, u, v
    if k == 5:  # LpRmSmLm
        xi, eta = x - sp, y - 1.0 + cp
        rho = math.hypot(xi, eta)
        if rho < 2.0:
            return False, 0.0, 0.0, 0.0
        r = math.sqrt(rho * rho - 4.0)
        u = 2.0 - r
        t = _mod2pi(math.atan2(eta, xi) + math.atan2(r, -2.0))
        v = _mod2pi(phi - 0.5 * _PI - t)
        return t >= -_ZERO and u <= _ZERO and v <= _ZERO, t, u, v
    if k == 6:  # LpRmSmRm
        xi, eta = x + sp, y - 1.0 - cp
        rho = math.hypot(-eta, xi)
        if rho < 2.0:
            return False, 0.0, 0.0, 0.0
        t, u = math.atan2(xi, -eta), 2.0 - rho
        v = _mod2pi(t + 0.5 * _PI - phi)
        return t >= -_ZERO and u <= _ZERO and v <= _ZERO, t, u, v
    xi, eta = x + sp, y - 1.0 - cp  # k == 7: LpRmSLmRp
    rho = math.hypot(xi, eta)
    if rho < 2.0:
        return False, 0.0, 0.0, 0.0
    u = 4.0 - math.sqrt(rho * rho - 4.0)
    if u > _ZERO:
        return False, 0.0, 0.0, 0.0
    t = _mod2pi(math.atan2((4.0 - u) * xi - 2.0 * eta, -2.0 * xi + (u - 4.0) * eta))
    v = _mod2pi(t - phi)
    return t >= -_ZERO and v >= -_ZERO, t, u, v


# Candidate table, in OMPL's evaluation order. Columns: formula, type for (plain, timeflip,
# reflect, timeflip+reflect), backwards (swap t and v, use xb/yb), layout, extra fixed length.
# Layout 0: (t, u, v); 1: CCCC (t, u, -u, v); 2: CCCC (t, u, u, v); 3: CCSC (t, -pi/2, u, v);
# 4: backwards CCSC (v, u, -pi/2, t); 5: CCSCC (t, -pi/2, u, -pi/2, v).
_CANDIDATES = np.array([
    [0, 14, 15, 0, 0], [1, 12, 13, 0, 0],
    [2, 0, 1, 0, 0], [2, 0, 1, 1, 0],
    [3, 2, 3, 0, 1], [4, 2, 3, 0, 2],
    [5, 4, 5, 0, 3], [6, 8, 9, 0, 3], [5, 6, 7, 1, 4], [6, 10, 11, 1, 4],
    [7, 16, 17, 0, 5],
], dtype=np.int64)


@njit(cache=True)
def _layout(lay: int, t: float, u: float, v: float, h: float, out: np.ndarray) -> float:
    """Fill ``out`` with the five signed segments; return OMPL's comparison length ``L``.

    ``h`` is the signed fixed quarter turn of the CCSC/CCSCC families (-pi/2, or +pi/2
    under time flip). ``L`` is summed in OMPL's order, before any backwards swap, so ties
    break exactly as in OMPL.
    """
    out[:] = 0.0
    if lay == 0:
        out[0], out[1], out[2] = t, u, v
        return abs(t) + abs(u) + abs(v)
    if lay == 1 or lay == 2:
        out[0], out[1], out[2], out[3] = t, u, (-u if lay == 1 else u), v
        return abs(t) + 2.0 * abs(u) + abs(v)
    if lay == 3:
        out[0], out[1], out[2], out[3] = t, h, u, v
    elif lay == 4:
        out[0], out[1], out[2], out[3] = v, u, h, t
    else:
        out[0], out[1], out[2], out[3], out[4] = t, h, u, h, v
    return abs(t) + abs(u) + abs(v)


# Family of each candidate row (CSC, CCC, CCCC, CCSC, CCSCC) and its fixed arc length.
_FAMILY = np.array([0, 0, 1, 1, 2, 2, 3, 3, 3, 3, 4], dtype=np.int64)
_FIXED = np.array([0.0, 0.0, 0.0, 0.5 * _PI, _PI])


@njit(cache=True, inline="always")
def _candidate(c: int, m: int, x: float, y: float, xb: float, yb: float, phi: float,
               sphi: float, cphi: float) -> tuple[bool, float, float, float, float]:
    """Candidate row ``c`` under symmetry ``m`` (0-3): ``(ok, t, u, v, h)`` before layout.

    ``m`` combines the time flip (odd ``m``) and the reflection (``m >= 2``); rows marked
    "back" are solved in the backwards frame ``(xb, yb)``.
    """
    bx, by = (xb, yb) if _CANDIDATES[c, 3] == 1 else (x, y)
    sx, sy = (-1.0 if m % 2 == 1 else 1.0), (-1.0 if m >= 2 else 1.0)
    ok, t, u, v = _formula(_CANDIDATES[c, 0], sx * bx, sy * by, sx * sy * phi, sx * sy * sphi,
                           cphi)
    h = -0.5 * _PI
    if m % 2 == 1:  # time flip: every segment, fixed quarter turns included, reverses
        t, u, v, h = -t, -u, -v, -h
    return ok, t, u, v, h


@njit(cache=True)
def rs_solve(x: float, y: float, phi: float, seg: np.ndarray) -> tuple[int, float]:
    """Shortest RS path to ``(x, y, phi)`` from the origin (unit radius).

    Writes the segments into ``seg`` (5,) and returns ``(ptype, length)``. The running
    minimum is kept exactly as OMPL keeps it (per family ``Lmin``), for identical ties.
    """
    best_t, best_total, lmin, fam_prev = -1, math.inf, math.inf, -1
    tmp = np.empty(5)
    sphi, cphi = math.sin(phi), math.cos(phi)
    xb, yb = x * cphi + y * sphi, x * sphi - y * cphi
    for c in range(_CANDIDATES.shape[0]):
        lay, fam = _CANDIDATES[c, 4], _FAMILY[c]
        if fam != fam_prev:
            lmin, fam_prev = best_total - _FIXED[fam], fam
        back = _CANDIDATES[c, 3] == 1
        for m in range(4):
            ok, t, u, v, h = _candidate(c, m, x, y, xb, yb, phi, sphi, cphi)
            if not ok:
                continue
            length = abs(t) + abs(u) + abs(v) if lay != 1 and lay != 2 else (
                abs(t) + 2.0 * abs(u) + abs(v))
            if not lmin > length:
                continue
            if back and lay == 0:
                t, v = v, t
            _layout(lay, t, u, v, h, tmp)
            lmin = length
            best_t = _CANDIDATES[c, 1] if m < 2 else _CANDIDATES[c, 2]
            seg[:] = tmp
            best_total = abs(tmp[0]) + abs(tmp[1]) + abs(tmp[2]) + abs(tmp[3]) + abs(tmp[4])
    return best_t, best_total


@njit(cache=True)
def rs_between(
    x0: float, y0: float, th0: float, x1: float, y1: float, th1: float, rho: float,
    seg: np.ndarray,
) -> tuple[int, float]:
    """Shortest RS path between two poses: ``(ptype, length [m])``, unit segments in ``seg``."""
    dx, dy = x1 - x0, y1 - y0
    c, s = math.cos(th0), math.sin(th0)
    ptype, length = rs_solve((c * dx + s * dy) / rho, (-s * dx + c * dy) / rho, th1 - th0, seg)
    return ptype, length * rho


@njit(cache=True)
def rs_distance(x0: float, y0: float, th0: float, x1: float, y1: float, th1: float,
                rho: float) -> float:
    """Shortest RS path length [m]."""
    seg = np.empty(5)
    return rs_between(x0, y0, th0, x1, y1, th1, rho, seg)[1]


@njit(cache=True)
def rs_advance(x: float, y: float, phi: float, letter: int, v: float
               ) -> tuple[float, float, float]:
    """The unit-radius pose after a signed ``v`` along a letter (0 left, 1 straight, 2 right)."""
    if letter == 0:
        return x + math.sin(phi + v) - math.sin(phi), y - math.cos(phi + v) + math.cos(phi), phi + v
    if letter == 2:
        return x - math.sin(phi - v) + math.sin(phi), y + math.cos(phi - v) - math.cos(phi), phi - v
    if letter == 1:
        return x + v * math.cos(phi), y + v * math.sin(phi), phi
    return x, y, phi


@njit(cache=True)
def rs_sample(
    q0: np.ndarray, ptype: int, seg: np.ndarray, rho: float, step: float
) -> tuple[np.ndarray, np.ndarray]:
    """Poses along an RS path: every segment end (so every cusp) and interior samples.

    Each segment is split uniformly at most ``step`` [m] apart. Returns ``(poses (K, 3),
    directions (K,) int8)`` where ``directions[k]`` drives from pose k to k+1 (the last
    repeats).
    """
    counts = np.zeros(5, dtype=np.int64)
    for i in range(5):
        if seg[i] != 0.0 and RS_TYPES[ptype, i] != 3:
            counts[i] = max(1, int(math.ceil(abs(seg[i]) * rho / step - 1e-9)))
    n = int(counts.sum()) + 1
    poses = np.empty((n, 3))
    dirs = np.ones(n, dtype=np.int8)
    poses[0, 0], poses[0, 1], poses[0, 2] = q0[0], q0[1], wrap_pi(q0[2])
    x, y, phi, k = 0.0, 0.0, q0[2], 1
    for i in range(5):
        for j in range(counts[i]):
            xs, ys, ps = rs_advance(x, y, phi, RS_TYPES[ptype, i], seg[i] * (j + 1) / counts[i])
            poses[k, 0], poses[k, 1], poses[k, 2] = xs * rho + q0[0], ys * rho + q0[1], wrap_pi(ps)
            dirs[k - 1] = 1 if seg[i] > 0.0 else -1
            k += 1
        if counts[i] > 0:
            x, y, phi = rs_advance(x, y, phi, RS_TYPES[ptype, i], seg[i])
    if n > 1:
        dirs[n - 1] = dirs[n - 2]
    return poses, dirs


@njit(cache=True)
def rs_point(q0: np.ndarray, ptype: int, seg: np.ndarray, rho: float, s: float) -> np.ndarray:
    """Pose at driven arc length ``s`` [m] along an RS path (OMPL's ``interpolate``)."""
    rem = s / rho
    x, y, phi = 0.0, 0.0, q0[2]
    for i in range(5):
        if rem <= 0.0:
            break
        v = max(-rem, seg[i]) if seg[i] < 0.0 else min(rem, seg[i])
        rem -= abs(v)
        x, y, phi = rs_advance(x, y, phi, RS_TYPES[ptype, i], v)
    return np.array([x * rho + q0[0], y * rho + q0[1], wrap_pi(phi)])


@njit(cache=True)
def rs_all(x: float, y: float, phi: float, types: np.ndarray, segs: np.ndarray,
           lens: np.ndarray) -> int:
    """Every feasible RS candidate to ``(x, y, phi)`` (unit radius), unsorted.

    Fills ``types`` (44,), ``segs`` (44, 5) and ``lens`` (44,) (total unit lengths) and returns
    the count, in the same evaluation order as :func:`rs_solve`.
    """
    n = 0
    tmp = np.empty(5)
    sphi, cphi = math.sin(phi), math.cos(phi)
    xb, yb = x * cphi + y * sphi, x * sphi - y * cphi
    for c in range(_CANDIDATES.shape[0]):
        lay = _CANDIDATES[c, 4]
        back = _CANDIDATES[c, 3] == 1
        for m in range(4):
            ok, t, u, v, h = _candidate(c, m, x, y, xb, yb, phi, sphi, cphi)
            if not ok:
                continue
            if back and lay == 0:
                t, v = v, t
            _layout(lay, t, u, v, h, tmp)
            types[n] = _CANDIDATES[c, 1] if m < 2 else _CANDIDATES[c, 2]
            segs[n, :] = tmp
            lens[n] = abs(tmp[0]) + abs(tmp[1]) + abs(tmp[2]) + abs(tmp[3]) + abs(tmp[4])
            n += 1
    return n
