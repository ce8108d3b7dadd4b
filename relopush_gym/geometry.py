"""Pure, vectorised SE(2) geometry on ``(N, 3)`` pose arrays ``(x [m], y [m], yaw [rad])``.

Every function accepts a single pose of shape ``(3,)`` or a batch of shape ``(N, 3)`` and
returns arrays of the matching leading shape. Yaw is counter-clockwise from +x.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def wrap_to_pi(angle: ArrayLike) -> FloatArray:
    """Wrap angles [rad] to the half-open interval [-pi, pi)."""
    a = np.asarray(angle, dtype=np.float64)
    return np.asarray((a + np.pi) % (2.0 * np.pi) - np.pi)


def yaw_error_mod(yaw_a: ArrayLike, yaw_b: ArrayLike, period: float = np.pi / 2) -> FloatArray:
    """Smallest absolute yaw difference [rad] modulo ``period``.

    A cube looks the same every quarter turn, so its yaw error is taken mod 90 degrees.
    """
    d = (np.asarray(yaw_a, dtype=np.float64) - np.asarray(yaw_b, dtype=np.float64)) % period
    return np.asarray(np.minimum(d, period - d))


def as_poses(poses: ArrayLike) -> FloatArray:
    """Return ``poses`` as a float64 array of shape ``(N, 3)``; a single pose becomes ``(1, 3)``."""
    p = np.asarray(poses, dtype=np.float64)
    if p.ndim == 1:
        p = p[None, :]
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"poses must have shape (3,) or (N, 3), got {p.shape}")
    return p


def to_world(poses: ArrayLike, local_xy: ArrayLike) -> FloatArray:
    """Map points given in each pose's body frame to the world frame.

    Args:
        poses: ``(N, 3)`` frames.
        local_xy: ``(M, 2)`` points in the body frame [m].

    Returns:
        ``(N, M, 2)`` world points [m].
    """
    p = as_poses(poses)
    pts = np.asarray(local_xy, dtype=np.float64).reshape(-1, 2)
    c, s = np.cos(p[:, 2])[:, None], np.sin(p[:, 2])[:, None]
    x = p[:, 0:1] + c * pts[None, :, 0] - s * pts[None, :, 1]
    y = p[:, 1:2] + s * pts[None, :, 0] + c * pts[None, :, 1]
    return np.stack([x, y], axis=-1)


def to_local(poses: ArrayLike, world_xy: ArrayLike) -> FloatArray:
    """Map world points into each pose's body frame: ``(N, 3)``, ``(M, 2)`` -> ``(N, M, 2)``."""
    p = as_poses(poses)
    pts = np.asarray(world_xy, dtype=np.float64).reshape(-1, 2)
    dx = pts[None, :, 0] - p[:, 0:1]
    dy = pts[None, :, 1] - p[:, 1:2]
    c, s = np.cos(p[:, 2])[:, None], np.sin(p[:, 2])[:, None]
    return np.stack([c * dx + s * dy, -s * dx + c * dy], axis=-1)


def offset_poses(poses: ArrayLike, forward: float) -> FloatArray:
    """Move each pose ``forward`` metres along its own heading (negative moves back)."""
    p = as_poses(poses).copy()
    yaw = p[:, 2]
    p[:, 0] += forward * np.cos(yaw)
    p[:, 1] += forward * np.sin(yaw)
    return p


def rect_corners(
    poses: ArrayLike, front: float, back: float, half_width: float
) -> FloatArray:
    """Corners of body-fixed rectangles ``x in [-back, front]``, ``|y| <= half_width``.

    Returns:
        ``(N, 4, 2)`` corners in counter-clockwise order [m].
    """
    local = np.array(
        [[front, half_width], [-back, half_width], [-back, -half_width], [front, -half_width]]
    )
    return to_world(poses, local)


def square_corners(centres: ArrayLike, size: float) -> FloatArray:
    """Corners of squares of side ``size`` [m] centred on ``(N, 3)`` poses: ``(N, 4, 2)``."""
    h = size / 2.0
    return rect_corners(centres, h, h, h)


def polygons_overlap_depth(a: ArrayLike, b: ArrayLike) -> float:
    """Penetration depth [m] of two convex polygons by the separating-axis theorem.

    Returns 0.0 when they are separated (or only touch) and otherwise the smallest overlap
    along any edge normal, which is the distance one must move to separate them.
    """
    pa, pb = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    depth = np.inf
    for poly in (pa, pb):
        edges = np.roll(poly, -1, axis=0) - poly
        normals = np.stack([-edges[:, 1], edges[:, 0]], axis=1)
        norms = np.linalg.norm(normals, axis=1)
        # degenerate (zero-length) edges, e.g. a 0.15 m box at 1e9 m, have no normal
        normals = normals[norms > 0.0] / norms[norms > 0.0, None]
        if not len(normals):
            continue
        proj_a, proj_b = pa @ normals.T, pb @ normals.T
        hi = np.minimum(proj_a.max(0), proj_b.max(0))
        overlap = hi - np.maximum(proj_a.min(0), proj_b.min(0))
        depth = min(depth, float(overlap.min()))
        if depth <= 0.0:
            return 0.0
    return depth


def outside_depth(corners: ArrayLike, width: float, height: float) -> FloatArray:
    """How far [m] each polygon in ``(N, K, 2)`` sticks out of ``[0, width] x [0, height]``."""
    c = np.asarray(corners, dtype=np.float64)
    over = np.stack(
        [-c[..., 0], c[..., 0] - width, -c[..., 1], c[..., 1] - height], axis=-1
    ).max(axis=(-1, -2))
    return np.asarray(np.maximum(over, 0.0))
