"""Frames: the mocap frame -> workspace frame transform and quaternion <-> yaw (pure numpy).

The original's real runs (``fluentrobotics/ReloPush: src/mocap_tf.cpp``) publish a static TF
``map`` -> ``map_mocap`` at translation (2.1, 2.65) and yaw -pi: the mocap origin is at the
workspace centre, axes flipped. A mocap pose ``p_m`` is at ``T * p_m`` in the workspace,
with ``T`` the SE(2) pose of the mocap frame in the workspace frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from relopush_gym.geometry import FloatArray, as_poses, wrap_to_pi


@dataclass(frozen=True, slots=True)
class MocapFrame:
    """The pose of the mocap frame in the workspace frame (SE(2); metres, radians).

    Attributes:
        x: Mocap origin's workspace x [m].
        y: Mocap origin's workspace y [m].
        yaw: Mocap x axis direction in the workspace [rad].
    """

    x: float = 2.1
    y: float = 2.65
    yaw: float = -math.pi

    def __post_init__(self) -> None:
        for name in ("x", "y", "yaw"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"MocapFrame.{name} must be finite, got {getattr(self, name)!r}")

    def to_workspace(self, poses: ArrayLike) -> FloatArray:
        """``(N, 3)`` mocap-frame poses in the workspace frame, yaw in [-pi, pi)."""
        p = as_poses(poses)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        x = self.x + c * p[:, 0] - s * p[:, 1]
        y = self.y + s * p[:, 0] + c * p[:, 1]
        return np.stack([x, y, wrap_to_pi(p[:, 2] + self.yaw)], axis=1)

    def to_mocap(self, poses: ArrayLike) -> FloatArray:
        """The inverse of :meth:`to_workspace`."""
        p = as_poses(poses)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        dx, dy = p[:, 0] - self.x, p[:, 1] - self.y
        return np.stack([c * dx + s * dy, -s * dx + c * dy, wrap_to_pi(p[:, 2] - self.yaw)],
                        axis=1)


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Yaw [rad] (rotation about z, ZYX convention) of a unit quaternion."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quaternion_from_yaw(yaw: float) -> tuple[float, float, float, float]:
    """The ``(x, y, z, w)`` quaternion of a rotation by ``yaw`` [rad] about z."""
    return 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)


def offset_pose(pose: FloatArray, forward: float) -> FloatArray:
    """``pose`` ``(3,)`` moved ``forward`` metres along its heading (marker -> rear axle)."""
    return np.array([pose[0] + forward * math.cos(pose[2]),
                     pose[1] + forward * math.sin(pose[2]), pose[2]])
