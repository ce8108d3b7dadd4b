"""numba kernel of the prerelocation candidates of one box (private).

It computes, in one call, what :class:`planners.relopush.prerelocation.PreRelocator` did in
numpy (the rays, then the candidates of the 4 sides), with the same floating-point
operations in the same order, so the candidates are bit-for-bit those of the numpy code:

- ray ``k`` runs along heading ``heads[k]`` from the box in steps of ``pre_step`` up to the
  walls; it is usable when the car can stand ``standoff`` behind the box to push along it,
  and only up to the first blocked pose of the straight push (sampled every
  ``sample_step``);
- the candidates (heading, distance) of all 4 rays, stably sorted by distance, are kept for
  side ``k`` when the car can stand behind the new centre to push along ``heads[k]``, or
  when the candidate lies straight ahead of that side.

Collision arrays use the layouts of :mod:`planners.geometry.collision_kernels`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planners.geometry.collision_kernels import pose_free


@njit(cache=True)
def ray_distances(box: np.ndarray, heading: float, pre_step: float, box_size: float,
                  wall_margin: float, width: float, height: float) -> np.ndarray:
    """Candidate distances [m] along ``heading`` that keep the box inside the walls."""
    u0, u1 = math.cos(heading), math.sin(heading)
    half = box_size / 2.0 * (abs(math.cos(box[2])) + abs(math.sin(box[2]))) + wall_margin
    reach = math.inf
    if abs(u0) != 0.0:
        lim = ((width - half - box[0]) if u0 > 0 else (box[0] - half)) / abs(u0)
        if math.isfinite(lim):
            reach = lim
    if abs(u1) != 0.0:
        lim = ((height - half - box[1]) if u1 > 0 else (box[1] - half)) / abs(u1)
        if math.isfinite(lim) and lim < reach:
            reach = lim
    n = int(math.floor(reach / pre_step + 1e-9))
    out = np.empty(max(n, 0))
    for j in range(n):
        out[j] = float(j + 1) * pre_step
    return out


@njit(cache=True)
def _free_length(sx: float, sy: float, h: float, length: float, step: float,
                 rects: np.ndarray, radii: np.ndarray, obs: np.ndarray, skip: np.ndarray,
                 bounds: np.ndarray) -> float:
    """Distance [m] to the last free sample before the first blocked one (inf: all free)."""
    n = max(1, int(math.ceil(abs(length) / step - 1e-9)))
    dt = length / n
    c, s = math.cos(h), math.sin(h)
    for k in range(n + 1):
        t = length if k == n else float(k) * dt
        if not pose_free(sx + t * c, sy + t * s, h, rects, radii, obs, skip, bounds):
            j = max(k - 1, 0)
            tj = length if j == n else float(j) * dt
            return math.hypot(sx + tj * c - sx, sy + tj * s - sy)
    return math.inf


@njit(cache=True)
def box_candidates_kernel(
    box: np.ndarray, heads: np.ndarray, geo: np.ndarray, car: tuple, push: tuple,
    obs: np.ndarray, skip: np.ndarray, bounds: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Candidates of the 4 sides of one box, side after side.

    ``geo`` = (offset, standoff, sample_step, pre_step, box_size, wall_margin, width,
    height); ``car`` and ``push`` are ``(rects, radii)`` of the car and pushing footprints.
    Returns ``(heading, distance, centre (C, 2), q0 (C, 3), count (4,))``: side ``k``'s
    candidates are the ``count[k]`` rows after those of the sides before it.
    """
    offset, standoff, step, pre_step = geo[0], geo[1], geo[2], geo[3]
    hh, dd = np.empty(0), np.empty(0)
    for k in range(4):
        h = heads[k]
        d = ray_distances(box, h, pre_step, geo[4], geo[5], geo[6], geo[7])
        sx, sy = box[0] + -offset * math.cos(h), box[1] + -offset * math.sin(h)
        stand = pose_free(sx + -standoff * math.cos(h), sy + -standoff * math.sin(h), h,
                          car[0], car[1], obs, skip, bounds)
        free_len = _free_length(sx, sy, h, d[-1] if len(d) else 0.0, step, push[0], push[1],
                                obs, skip, bounds)
        if not stand or len(d) == 0:
            continue
        if not math.isinf(free_len):
            d = d[d <= free_len + 1e-9]
        hh = np.concatenate((hh, np.full(len(d), h)))
        dd = np.concatenate((dd, d))
    order = np.argsort(dd, kind="mergesort")
    hh, dd = hh[order], dd[order]
    c = len(dd)
    out_h, out_d = np.empty(4 * c), np.empty(4 * c)
    out_c, out_q = np.empty((4 * c, 2)), np.empty((4 * c, 3))
    count = np.zeros(4, dtype=np.int64)
    at = 0
    for k in range(4):
        h = heads[k]
        ch, sh = math.cos(h), math.sin(h)
        for j in range(c):
            cx, cy = box[0] + dd[j] * math.cos(hh[j]), box[1] + dd[j] * math.sin(hh[j])
            qx, qy = cx + -offset * ch, cy + -offset * sh
            if not math.cos(hh[j] - h) > 1.0 - 1e-9 and not pose_free(
                    qx + -standoff * ch, qy + -standoff * sh, h, car[0], car[1], obs, skip,
                    bounds):
                continue
            out_h[at], out_d[at] = hh[j], dd[j]
            out_c[at, 0], out_c[at, 1] = cx, cy
            out_q[at, 0], out_q[at, 1], out_q[at, 2] = qx, qy, h
            at += 1
            count[k] += 1
    return out_h[:at], out_d[:at], out_c[:at], out_q[:at], count


@njit(cache=True)
def boxes_candidates_kernel(
    boxes: np.ndarray, idx: np.ndarray, heads: np.ndarray, geo: np.ndarray, car: tuple,
    push: tuple, obs: np.ndarray, bounds: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`box_candidates_kernel` of boxes ``idx`` in one call, concatenated box by box.

    ``heads`` ``(m, 4)``: each box's 4 push headings; box ``idx[r]`` is ignored as an obstacle
    while its own candidates are computed (as ``CollisionWorld.skip_mask([n])``). Returns the
    same arrays, ``count`` ``(4 m,)`` per box and side.
    """
    m = idx.shape[0]
    skip = np.zeros(obs.shape[0], dtype=np.bool_)
    parts = []
    count = np.zeros(4 * m, dtype=np.int64)
    for r in range(m):
        skip[idx[r]] = True
        part = box_candidates_kernel(boxes[idx[r]], heads[r], geo, car, push, obs, skip, bounds)
        skip[idx[r]] = False
        count[4 * r: 4 * r + 4] = part[4]
        parts.append(part)
    total = int(count.sum())
    out_h, out_d = np.empty(total), np.empty(total)
    out_c, out_q = np.empty((total, 2)), np.empty((total, 3))
    at = 0
    for part in parts:
        n = part[0].shape[0]
        out_h[at: at + n], out_d[at: at + n] = part[0], part[1]
        out_c[at: at + n], out_q[at: at + n] = part[2], part[3]
        at += n
    return out_h, out_d, out_c, out_q, count
