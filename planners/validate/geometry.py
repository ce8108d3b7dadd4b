"""The validator's own motion and shape geometry (nothing shared with the planners).

The motion between two stored poses is the constant-curvature arc that joins them
(:func:`arcs`), filled in by :func:`fill_in`; footprints are rectangles (:func:`bodies`)
whose overlap depth is a separating-axis test (:func:`sat_depth`). All vectorised numpy on
``(N, 3)`` poses, SI units.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from relopush_gym.geometry import wrap_to_pi
from relopush_gym.specs import contact_offset
from relopush_gym.tasks.scenario import Scenario

FloatArray = NDArray[np.float64]


def arcs(p: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Per step ``(kappa, sigma, dyaw, residual (S, 2))`` of the motion between samples.

    The arc from each pose that turns by the step's heading change over its chord's arc
    length (sigma signed by the direction); the residual is from its end to the next pose.
    """
    d = np.diff(p[:, :2], axis=0)
    dyaw = wrap_to_pi(np.diff(p[:, 2]))
    chord = np.hypot(d[:, 0], d[:, 1])
    half = dyaw / 2.0
    ratio = np.where(np.abs(half) < 1e-9, 1.0, half / np.where(half == 0, 1.0, np.sin(half)))
    length = chord * ratio
    mid = p[:-1, 2] + half
    sign = np.where(d[:, 0] * np.cos(mid) + d[:, 1] * np.sin(mid) < 0.0, -1.0, 1.0)
    sigma = sign * length
    kappa = np.where(length > 1e-12, dyaw / np.where(length > 1e-12, sigma, 1.0), 0.0)
    end = arc_xy(p[:-1], kappa, sigma)
    return kappa, sigma, dyaw, p[1:, :2] - end


def arc_xy(p0: FloatArray, kappa: FloatArray, sigma: FloatArray) -> FloatArray:
    """``(S, 2)`` end points of arcs from the poses ``p0 (S, 3)``.

    Each has curvature ``kappa`` [1/m] and signed length ``sigma`` [m].
    """
    half = kappa * sigma / 2.0
    sinc = np.where(np.abs(half) < 1e-9, 1.0, np.sin(half) / np.where(half == 0, 1.0, half))
    chord = sigma * sinc
    heading = p0[:, 2] + half
    return p0[:, :2] + chord[:, None] * np.stack([np.cos(heading), np.sin(heading)], -1)


def fill_in(path: FloatArray, step: float, yaw_step: float) -> FloatArray:
    """Poses ``(K, 3)`` along the arcs between consecutive poses of ``path``.

    They are <= ``step`` [m] and <= ``yaw_step`` [rad] apart. The residual of each arc
    (``ValidationRules.sideways`` bounds it) is blended in linearly, so the filled-in motion
    passes through every stored pose.
    """
    if len(path) < 2:
        return path.copy()
    kappa, sigma, dyaw, res = arcs(path)
    n = np.maximum(1, np.ceil(np.maximum(np.abs(sigma) / step,
                                         np.abs(dyaw) / yaw_step))).astype(np.int64)
    k = np.repeat(np.arange(len(n)), n)
    t = (np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)) / n[k]
    p0 = path[k]
    xy = arc_xy(p0, kappa[k], sigma[k] * t) + t[:, None] * res[k]
    out = np.column_stack([xy, p0[:, 2] + dyaw[k] * t])
    return np.vstack([out, path[-1:]])


def rect_corners(centres: FloatArray, yaw: FloatArray, hx: float, hy: float) -> FloatArray:
    """``(N, 4, 2)`` corners of rectangles with half extents ``hx``, ``hy`` along their axes."""
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    lx = np.array([1.0, -1.0, -1.0, 1.0]) * hx
    ly = np.array([1.0, 1.0, -1.0, -1.0]) * hy
    return np.stack([centres[:, :1] + c * lx - s * ly, centres[:, 1:2] + s * lx + c * ly], -1)


def sat_depth(ca: FloatArray, ya: FloatArray, cb: FloatArray, yb: FloatArray) -> FloatArray:
    """Penetration depth [m] of K rectangles (corners ``ca``) into M (``cb``): ``(K, M)``.

    The smallest overlap over the 4 candidate separating axes; <= 0 means apart or touching.
    """
    def axes(yaw: FloatArray) -> FloatArray:
        c, s = np.cos(yaw), np.sin(yaw)
        return np.stack([np.stack([c, s], -1), np.stack([-s, c], -1)], 1)

    k, m = len(ca), len(cb)
    ax = np.concatenate([np.broadcast_to(axes(ya)[:, None], (k, m, 2, 2)),
                         np.broadcast_to(axes(yb)[None], (k, m, 2, 2))], axis=2)
    pa = np.einsum("kcd,kmad->kmac", ca, ax)
    pb = np.einsum("mcd,kmad->kmac", cb, ax)
    overlap = np.minimum(pa.max(-1), pb.max(-1)) - np.maximum(pa.min(-1), pb.min(-1))
    return np.asarray(overlap.min(-1))


def bodies(poses: FloatArray, scenario: Scenario, pushing: bool) -> list[FloatArray]:
    """Corners ``(K, 4, 2)`` of the car, and of the box held at the bumper when pushing."""
    car, size = scenario.car, scenario.box_spec.size
    u = np.stack([np.cos(poses[:, 2]), np.sin(poses[:, 2])], -1)
    mid = poses[:, :2] + (car.front - car.back) / 2.0 * u
    out = [rect_corners(mid, poses[:, 2], (car.front + car.back) / 2.0, car.width / 2.0)]
    if pushing:
        centre = poses[:, :2] + contact_offset(car, scenario.box_spec) * u
        out.append(rect_corners(centre, poses[:, 2], size / 2.0, size / 2.0))
    return out
