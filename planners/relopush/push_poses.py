"""Pushing poses: box-centre graph vertices and the rear-axle poses that push from them.

A box with yaw ``th`` has K = 4 pushing poses, headings ``th + k * pi / 2``. While pushing, the
box centre sits ``contact_offset = car.front + size / 2`` (0.375 m) ahead of the rear axle, so a
vertex ``(x, y, psi)`` is pushed from the rear-axle contact pose ``contact_offset`` behind it
along ``psi``; the approach goal lies a further ``standoff`` behind.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planners.relopush import _pose_kernels as PK
from relopush_gym.geometry import as_poses, yaw_error_mod
from relopush_gym.specs import BoxSpec, CarSpec, contact_offset

FloatArray = NDArray[np.float64]


def vertex_poses(centres: ArrayLike, n_sides: int = 4) -> FloatArray:
    """Box-centre pushing poses ``(N * n_sides, 3)``: pose ``n * K + k`` heads ``th + 2 pi k / K``.

    Args:
        centres: ``(N, 3)`` box poses.
        n_sides: Pushing sides K per box.
    """
    out: FloatArray = PK.vertex_kernel(np.ascontiguousarray(as_poses(centres)), int(n_sides))
    return out


def _offset(poses: ArrayLike, forward: float) -> FloatArray:
    """``relopush_gym.geometry.offset_poses`` in one kernel call (the same values)."""
    out: FloatArray = PK.offset_kernel(np.ascontiguousarray(as_poses(poses)), float(forward))
    return out


def axle_behind(vertices: ArrayLike, distance: float) -> FloatArray:
    """Rear-axle poses ``distance`` [m] behind each box-centre vertex along its heading."""
    return _offset(vertices, -distance)


def box_ahead(axle_poses: ArrayLike, distance: float) -> FloatArray:
    """Box-centre poses ``distance`` [m] ahead of each rear-axle pose (the box at the bumper)."""
    return _offset(axle_poses, distance)


def straight_poses(start: ArrayLike, length: float, step: float) -> FloatArray:
    """Poses along a straight line from ``start`` (3,) for ``length`` [m] (negative: back).

    Both ends are included; samples are at most ``step`` [m] apart.
    """
    s0 = np.asarray(start, dtype=np.float64).reshape(3)
    n = max(1, int(np.ceil(abs(length) / step - 1e-9)))
    out: FloatArray = PK.straight_kernel(float(s0[0]), float(s0[1]), float(s0[2]),
                                         float(length), n)
    return out


def delivered_mask(
    box_poses: ArrayLike, goal_poses: ArrayLike, tolerance: float, yaw_tolerance: float
) -> NDArray[np.bool_]:
    """Which boxes are within ``tolerance`` [m] and ``yaw_tolerance`` [rad] (mod 90 deg) of goal."""
    b, g = as_poses(box_poses), as_poses(goal_poses)
    if b.shape != g.shape:  # broadcast (one goal for many boxes): the array formula
        dist = np.hypot(b[:, 0] - g[:, 0], b[:, 1] - g[:, 1])
        return np.asarray((dist <= tolerance)
                          & (yaw_error_mod(b[:, 2], g[:, 2]) <= yaw_tolerance))
    out: NDArray[np.bool_] = PK.delivered_kernel(np.ascontiguousarray(b),
                                                 np.ascontiguousarray(g), float(tolerance),
                                                 float(yaw_tolerance))
    return out


def fit_arrivals(vertices: ArrayLike, car: CarSpec, box: BoxSpec, width: float, height: float,
                 margin: float, max_shift: float) -> FloatArray:
    """Shift goal vertices so the car + box footprint at arrival fits inside the walls.

    A goal near a wall can be exact for the box yet unreachable for the wider car behind it
    (``data_2o1r``'s corner goal d1). Each arrival vertex moves by the smallest world-axis
    shift that brings its pushing footprint inside ``[margin, width - margin] x [margin,
    height - margin]``; shifts longer than ``max_shift`` [m] (use the goal tolerance less a
    safety margin) are not applied, so the edge checks reject that arrival instead.
    """
    off = contact_offset(car, box)
    corners = np.array([[-car.back, car.half_width], [-car.back, -car.half_width],
                        [car.front, car.half_width], [car.front, -car.half_width],
                        [car.front + box.size, box.size / 2.0],
                        [car.front + box.size, -box.size / 2.0]]) - [off, 0.0]
    out: FloatArray = PK.fit_kernel(np.ascontiguousarray(as_poses(vertices)), corners, margin,
                                    width - margin, height - margin, max_shift)
    return out
