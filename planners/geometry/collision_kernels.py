"""numba kernels of the exact footprint collision test (private).

Oriented-rectangle vs oriented-square separating-axis test, the wall test, and the batched
per-pose / first-collision / all-free loops used by :mod:`planners.geometry.collision`.

Layouts:
    rects: ``(R, 4)`` body-fixed rectangles ``(x_min, x_max, y_min, y_max)`` [m].
    radii: ``(R, 4)`` per rect: body-frame centre, a bounding reject radius [m] and (the same
        in every row) the footprint's reach: its largest distance from the rear axle [m].
    obs: ``(M, 5)`` obstacle squares ``(x, y, cos yaw, sin yaw, half_side)`` [m].
    skip: ``(M,)`` obstacles to ignore.
    bounds: ``(5,)`` ``(x_min, x_max, y_min, y_max)`` the footprint must stay within [m], then
        ``eps``: the penetration the swept checks allow between checked poses [m]; 0 checks
        the given samples only.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def rect_hits_square(
    px: float, py: float, c: float, s: float, rect: np.ndarray, ob: np.ndarray
) -> bool:
    """Exact SAT: does the body rectangle at pose (px, py, c=cos, s=sin) overlap square ``ob``.

    Touching (zero overlap on some axis) counts as free; only strict overlap collides.
    """
    hx, hy = 0.5 * (rect[1] - rect[0]), 0.5 * (rect[3] - rect[2])
    mx, my = 0.5 * (rect[0] + rect[1]), 0.5 * (rect[2] + rect[3])
    dx, dy = ob[0] - px, ob[1] - py
    rx = c * dx + s * dy - mx
    ry = -s * dx + c * dy - my
    hb = ob[4]
    cp = abs(ob[2] * c + ob[3] * s)  # |cos| of the relative angle
    sp = abs(ob[3] * c - ob[2] * s)
    if abs(rx) >= hx + hb * (cp + sp) or abs(ry) >= hy + hb * (sp + cp):
        return False
    ucp, usp = ob[2] * c + ob[3] * s, ob[3] * c - ob[2] * s
    if abs(rx * ucp + ry * usp) >= hb + hx * cp + hy * sp:
        return False
    return abs(-rx * usp + ry * ucp) < hb + hx * sp + hy * cp


@njit(cache=True)
def rect_inside(
    px: float, py: float, c: float, s: float, rect: np.ndarray, bounds: np.ndarray
) -> bool:
    """Whether all four corners of the body rectangle lie within ``bounds`` (closed)."""
    for i in range(2):
        lx = rect[i]
        for j in range(2):
            ly = rect[2 + j]
            wx = px + c * lx - s * ly
            wy = py + s * lx + c * ly
            if wx < bounds[0] or wx > bounds[1] or wy < bounds[2] or wy > bounds[3]:
                return False
    return True


@njit(cache=True)
def pose_free(
    px: float, py: float, th: float, rects: np.ndarray, radii: np.ndarray,
    obs: np.ndarray, skip: np.ndarray, bounds: np.ndarray,
) -> bool:
    """Whether the footprint at one pose is inside ``bounds`` and clear of unskipped ``obs``.

    ``radii`` holds, per rect, the body-frame centre ``(mx, my)`` and the bounding radius of
    rect plus an obstacle square, used as a cheap reject before the SAT test.
    """
    c, s = math.cos(th), math.sin(th)
    for r in range(rects.shape[0]):
        if not rect_inside(px, py, c, s, rects[r], bounds):
            return False
    for r in range(rects.shape[0]):
        cx = px + c * radii[r, 0] - s * radii[r, 1]
        cy = py + s * radii[r, 0] + c * radii[r, 1]
        lim = radii[r, 2]
        for m in range(obs.shape[0]):
            if skip[m]:
                continue
            dx, dy = obs[m, 0] - cx, obs[m, 1] - cy
            if dx * dx + dy * dy >= lim * lim:
                continue
            if rect_hits_square(px, py, c, s, rects[r], obs[m]):
                return False
    return True


@njit(cache=True)
def poses_free_kernel(
    poses: np.ndarray, rects: np.ndarray, radii: np.ndarray, obs: np.ndarray,
    skip: np.ndarray, bounds: np.ndarray,
) -> np.ndarray:
    """Per-pose freedom ``(N,)`` bool (no early exit)."""
    n = poses.shape[0]
    out = np.empty(n, dtype=np.bool_)
    for i in range(n):
        out[i] = pose_free(poses[i, 0], poses[i, 1], poses[i, 2], rects, radii, obs, skip, bounds)
    return out


@njit(cache=True)
def first_collision_kernel(
    poses: np.ndarray, rects: np.ndarray, radii: np.ndarray, obs: np.ndarray,
    skip: np.ndarray, bounds: np.ndarray,
) -> int:
    """Index of the first pose that is not free, or -1 (early exit)."""
    for i in range(poses.shape[0]):
        if not pose_free(poses[i, 0], poses[i, 1], poses[i, 2], rects, radii, obs, skip, bounds):
            return i
    return -1


@njit(cache=True)
def all_free_kernel(
    poses: np.ndarray, rects: np.ndarray, radii: np.ndarray, obs: np.ndarray,
    skip: np.ndarray, bounds: np.ndarray,
) -> bool:
    """Whether every pose is free, checking every 4th pose and the last first (early exit)."""
    n = poses.shape[0]
    for phase in range(2):
        for i in range(n):
            if (i % 4 == 0 or i == n - 1) != (phase == 0):
                continue
            if not pose_free(poses[i, 0], poses[i, 1], poses[i, 2], rects, radii, obs, skip,
                             bounds):
                return False
    return True


# --- swept checks: conservative advancement (docs/planner_geometry.md, "Between samples") ---


@njit(cache=True)
def rect_square_gap(
    px: float, py: float, c: float, s: float, rect: np.ndarray, ob: np.ndarray
) -> float:
    """Largest separation [m] of the body rectangle and square ``ob`` over the 4 SAT axes.

    Positive: apart by at least this much along some axis (a lower bound on their distance);
    0: touching; negative: overlapping on every axis.
    """
    hx, hy = 0.5 * (rect[1] - rect[0]), 0.5 * (rect[3] - rect[2])
    mx, my = 0.5 * (rect[0] + rect[1]), 0.5 * (rect[2] + rect[3])
    dx, dy = ob[0] - px, ob[1] - py
    rx = c * dx + s * dy - mx
    ry = -s * dx + c * dy - my
    hb = ob[4]
    ucp, usp = ob[2] * c + ob[3] * s, ob[3] * c - ob[2] * s
    cp, sp = abs(ucp), abs(usp)
    g = abs(rx) - hx - hb * (cp + sp)
    g = max(g, abs(ry) - hy - hb * (sp + cp))
    g = max(g, abs(rx * ucp + ry * usp) - hb - hx * cp - hy * sp)
    return max(g, abs(-rx * usp + ry * ucp) - hb - hx * sp - hy * cp)


@njit(cache=True)
def pose_gap(
    px: float, py: float, th: float, rects: np.ndarray, radii: np.ndarray,
    obs: np.ndarray, skip: np.ndarray, bounds: np.ndarray, cap: float,
) -> float:
    """A lower bound [m] on the clearance of the footprint at one pose, at most ``cap``.

    The smallest of: every rectangle corner's distance inside the bounds, and every SAT gap
    to an unskipped obstacle (obstacles whose bounding circles are further than the running
    minimum are skipped). Negative means a collision; the search stops at the first one.
    """
    c, s = math.cos(th), math.sin(th)
    g = cap
    for r in range(rects.shape[0]):
        for i in range(2):
            for j in range(2):
                wx = px + c * rects[r, i] - s * rects[r, 2 + j]
                wy = py + s * rects[r, i] + c * rects[r, 2 + j]
                g = min(g, wx - bounds[0], bounds[1] - wx, wy - bounds[2], bounds[3] - wy)
        if g < 0.0:
            return g
    for r in range(rects.shape[0]):
        cx = px + c * radii[r, 0] - s * radii[r, 1]
        cy = py + s * radii[r, 0] + c * radii[r, 1]
        lim = radii[r, 2]
        for m in range(obs.shape[0]):
            if skip[m]:
                continue
            dx, dy = obs[m, 0] - cx, obs[m, 1] - cy
            if math.sqrt(dx * dx + dy * dy) - lim >= g:
                continue
            g = min(g, rect_square_gap(px, py, c, s, rects[r], obs[m]))
            if g < 0.0:
                return g
    return g


@njit(cache=True)
def arc_pose(x0: float, y0: float, th0: float, kappa: float,
             sigma: float) -> tuple[float, float, float]:
    """Pose after signed arc length ``sigma`` [m] at curvature ``kappa`` [1/m] from a pose."""
    half = 0.5 * kappa * sigma
    chord = sigma if abs(half) < 1e-9 else sigma * math.sin(half) / half
    return (x0 + chord * math.cos(th0 + half), y0 + chord * math.sin(th0 + half),
            th0 + 2.0 * half)


@njit(cache=True)
def pair_arc(p0: np.ndarray, p1: np.ndarray) -> tuple[float, float, float, float]:
    """The motion between two samples: ``(kappa, sigma, rx, ry)``.

    A constant-curvature arc from ``p0`` that turns by the samples' yaw difference over the
    arc length of their chord (signed by the driving direction), plus the residual
    ``(rx, ry)`` [m] from its end to ``p1``, blended in linearly (zero for samples of one arc;
    about ``ds^2 / (8 r)`` where a step spans two pieces of a curve).
    """
    dx, dy = p1[0] - p0[0], p1[1] - p0[1]
    dth = (p1[2] - p0[2] + math.pi) % (2.0 * math.pi) - math.pi
    chord = math.sqrt(dx * dx + dy * dy)
    half = 0.5 * dth
    length = chord if abs(half) < 1e-9 else chord * half / math.sin(half)
    mid = p0[2] + half
    sigma = -length if dx * math.cos(mid) + dy * math.sin(mid) < 0.0 else length
    kappa = 0.0 if length < 1e-12 else dth / sigma
    ex, ey, _ = arc_pose(p0[0], p0[1], p0[2], kappa, sigma)
    return kappa, sigma, p1[0] - ex, p1[1] - ey


@njit(cache=True)
def swept_path_free(
    poses: np.ndarray, rects: np.ndarray, radii: np.ndarray, obs: np.ndarray,
    skip: np.ndarray, bounds: np.ndarray,
) -> bool:
    """Whether the motion through ``poses`` (arcs between samples, :func:`pair_arc`) is free.

    Conservative advancement: a pose with clearance ``g`` vouches for every pose whose points
    moved at most ``g + eps`` (``eps = bounds[4]``), so the next checked pose is that far on,
    plus ``eps`` (it vouches for at least that much back). Penetration anywhere <= eps.
    """
    reach, eps, cap = radii[0, 3], bounds[4], 0.3
    g = pose_gap(poses[0, 0], poses[0, 1], poses[0, 2], rects, radii, obs, skip, bounds, cap)
    if g < 0.0:
        return False
    for k in range(poses.shape[0] - 1):
        kappa, sigma, rx, ry = pair_arc(poses[k], poses[k + 1])
        # points move at most this much per unit of t in [0, 1]
        rate = abs(sigma) * (1.0 + reach * abs(kappa)) + math.sqrt(rx * rx + ry * ry)
        if rate <= 0.0:
            continue
        t = 0.0
        while t < 1.0:
            t = min(1.0, t + (g + 2.0 * eps) / rate)
            x, y, th = arc_pose(poses[k, 0], poses[k, 1], poses[k, 2], kappa, sigma * t)
            g = pose_gap(x + t * rx, y + t * ry, th, rects, radii, obs, skip, bounds, cap)
            if g < 0.0:
                return False
        # g is now the clearance at poses[k + 1] (up to the residual blend, exact at t = 1)
    return True
