"""Kinematic bicycle model of the MuSHR car and its speed / steering rate limits (pure).

The reference point is the rear axle, so the model has no side slip:
``x' = v cos(yaw)``, ``y' = v sin(yaw)``, ``yaw' = v tan(steer) / wheelbase``.
The simulator feeds these velocities to a kinematic *control body* that drags the dynamic car
through force-limited joints; the car itself is never moved kinematically.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from relopush_gym.geometry import FloatArray, as_poses, wrap_to_pi


def approach(current: float, target: float, max_step: float) -> float:
    """Move ``current`` towards ``target`` by at most ``max_step`` (a rate limit per step)."""
    if target > current + max_step:
        return current + max_step
    if target < current - max_step:
        return current - max_step
    return target


def yaw_rate(speed: float, steer: float, wheelbase: float) -> float:
    """Yaw rate [rad/s] of the bicycle model at ``speed`` [m/s] and ``steer`` [rad]."""
    return speed * math.tan(steer) / wheelbase


def bicycle_step(
    poses: ArrayLike, speed: ArrayLike, steer: ArrayLike, wheelbase: float, dt: float
) -> FloatArray:
    """Integrate ``(N, 3)`` rear-axle poses exactly over ``dt`` [s] at constant inputs.

    Constant speed and steering trace a circular arc (or a straight line when ``steer`` is
    0), so the arc is integrated in closed form rather than with Euler steps.

    Args:
        poses: ``(N, 3)`` or ``(3,)`` rear-axle poses.
        speed: Speed [m/s], scalar or ``(N,)``.
        steer: Steering angle [rad], scalar or ``(N,)``.
        wheelbase: Wheelbase [m].
        dt: Duration [s].

    Returns:
        ``(N, 3)`` poses after ``dt``, yaw wrapped to [-pi, pi).
    """
    p = as_poses(poses)
    v = np.broadcast_to(np.asarray(speed, dtype=np.float64), p.shape[:1])
    w = v * np.tan(np.broadcast_to(np.asarray(steer, dtype=np.float64), p.shape[:1])) / wheelbase
    yaw0, dyaw = p[:, 2], w * dt
    straight = np.abs(dyaw) < 1e-9
    safe_w = np.where(straight, 1.0, w)
    arc_x = (np.sin(yaw0 + dyaw) - np.sin(yaw0)) * v / safe_w
    arc_y = (np.cos(yaw0) - np.cos(yaw0 + dyaw)) * v / safe_w
    dx = np.where(straight, v * dt * np.cos(yaw0), arc_x)
    dy = np.where(straight, v * dt * np.sin(yaw0), arc_y)
    return np.stack([p[:, 0] + dx, p[:, 1] + dy, wrap_to_pi(yaw0 + dyaw)], axis=1)
