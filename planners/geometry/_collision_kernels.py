"""numba kernels of the exact footprint collision test (private).

Oriented-rectangle vs oriented-square separating-axis test, the wall test, and the batched
per-pose / first-collision / all-free loops used by :mod:`planners.geometry.collision`.

Layouts:
    rects: ``(R, 4)`` body-fixed rectangles ``(x_min, x_max, y_min, y_max)`` [m].
    radii: ``(R, 3)`` per rect: body-frame centre and a bounding reject radius [m].
    obs: ``(M, 5)`` obstacle squares ``(x, y, cos yaw, sin yaw, half_side)`` [m].
    skip: ``(M,)`` obstacles to ignore.
    bounds: ``(4,)`` ``(x_min, x_max, y_min, y_max)`` the footprint must stay within [m].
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
