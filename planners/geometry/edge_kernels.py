"""numba kernels of batched Dubins edge checks (private): solve, sample or sweep, early exit.

``edges_free_kernel`` checks many push edges, ``first_free_kernel`` the first free one of each
edge's candidate starts (prerelocation). A coarse deep-collision pre-pass (``deep_hit``)
refutes most swept checks before the conservative advancement runs. Collision arrays use the
layouts of :mod:`planners.geometry.collision_kernels`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planners.geometry.collision_kernels import pose_free, pose_gap
from planners.geometry.dubins_kernels import dubins_point, dubins_solve, is_long


@njit(cache=True)
def is_long_cs(x0: float, y0: float, c0: float, s0: float, th0: float, x1: float, y1: float,
               c1: float, s1: float, th1: float, rho: float) -> bool:
    """:func:`is_long` with the headings' cosines and sines given (``c0 = cos th0`` etc.).

    Shkel/Lim: Long iff ``|sin a| + |sin b| + sqrt(4 - (cos a + cos b)^2) < d / rho``, with
    ``a``, ``b`` the headings' angles to the chord of length ``d``. Multiplied through by
    ``d``, the angles' sines and cosines are dot products with the unnormalised chord, so
    the test needs one square root and no atan2, mod, trig or division (the prerelocation
    search tests millions of candidates, 97 % of them Short). Within ``1e-5 (d^2 + 1)`` of
    the threshold (rounding moves the scaled margin by far less) the exact :func:`is_long`
    decides: the answer is always its answer.
    """
    dx, dy = x1 - x0, y1 - y0
    d2 = dx * dx + dy * dy
    if d2 == 0.0:
        return is_long(x0, y0, th0, x1, y1, th1, rho)
    sa, sb = s0 * dx - c0 * dy, s1 * dx - c1 * dy
    c = c0 * dx + s0 * dy + c1 * dx + s1 * dy
    margin = abs(sa) + abs(sb) + math.sqrt(max(4.0 * d2 - c * c, 0.0)) - d2 / rho
    if abs(margin) < 1e-5 * (d2 + 1.0):
        return is_long(x0, y0, th0, x1, y1, th1, rho)
    return margin < 0.0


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
    ``collision_kernels.swept_path_free``). Samples: every 4th sample and the end first,
    then the rest: the same sample set as a sequential scan (identical results), but a
    collision (most edges have one) is met about 4x sooner.
    """
    if bounds[4] > 0.0:
        return swept_free(x0, y0, th0, w, seg, rho, total, rects, radii, obs, skip, bounds)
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
def swept_free(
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
