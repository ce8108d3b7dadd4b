"""Car-relative features of the ``state`` observation, as an SB3 features extractor.

A behaviour-cloned policy generalises far better when what it sees is expressed in the car's
frame: "the box is 0.4 m ahead and 0.1 m to the left" is the same situation wherever the car
is in the room. :func:`ego_features` maps the ``6 + 8 N`` state vector (docs/env.md) to:

* the car itself: position scaled to the room, heading (cos, sin), speed, steering angle
  (the walls are fixed in the world frame, so absolute pose stays in);
* per box: box and goal position in the car frame, the box-to-goal offset in the car frame,
  the box's and the goal's yaw relative to the car and the goal's yaw relative to the box
  (each as cos/sin of 4x the angle: a cube repeats every quarter turn), the car-box and
  box-goal distances and the distance of the box from the bumper's contact point (0.375 m
  ahead of the rear axle).

Everything is torch, batched, and differentiable-free of parameters, so the saved SB3 zip
rebuilds it by import path.
"""

from __future__ import annotations

import gymnasium as gym
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

__all__ = ["EgoFeatures", "ego_features", "ego_size"]

_CAR, _BOX, _PER_BOX = 6, 8, 15


def ego_size(n_boxes: int, motion: bool = True) -> int:
    """Width of the feature vector for ``n_boxes`` boxes."""
    return _CAR - 2 * (not motion) + _PER_BOX * n_boxes


def _rotate(dx: torch.Tensor, dy: torch.Tensor, c: torch.Tensor, s: torch.Tensor
            ) -> tuple[torch.Tensor, torch.Tensor]:
    """World offsets ``(B, N)`` into the car frame of heading (c, s) ``(B, 1)``."""
    return c * dx + s * dy, -s * dx + c * dy


def _rel4(c4: torch.Tensor, s4: torch.Tensor, rc4: torch.Tensor, rs4: torch.Tensor
          ) -> tuple[torch.Tensor, torch.Tensor]:
    """cos/sin of 4 (a - r) from cos/sin of 4a and of 4r."""
    return c4 * rc4 + s4 * rs4, s4 * rc4 - c4 * rs4


def ego_features(obs: torch.Tensor, width: float = 4.0, height: float = 5.2,
                 motion: bool = True) -> torch.Tensor:
    """Car-relative features ``(B, 6 + 15 N)`` of state observations ``(B, 6 + 8 N)``.

    Args:
        obs: Batched state observations (positions in m, angles as cos/sin).
        width: Room width [m], for scaling the absolute position.
        height: Room height [m].
        motion: Include the car's speed and steering angle. Without them (``(B, 4 + 15 N)``)
            a cloned policy cannot fall back on copying the current command, which the
            expert's rate-limited actions make a good predictor on its own data and a bad
            policy (the "copycat" problem).
    """
    n = (obs.shape[-1] - _CAR) // _BOX
    px, py, c, s = (obs[:, i:i + 1] for i in range(4))
    boxes = obs[:, _CAR:].reshape(-1, n, _BOX)
    # 4 x the car's heading: the car's cos/sin doubled twice.
    c2, s2 = c * c - s * s, 2 * s * c
    c4, s4 = c2 * c2 - s2 * s2, 2 * s2 * c2
    bx, by, bc, bs = (boxes[..., i] for i in range(4))
    gx, gy, gc, gs = (boxes[..., i] for i in range(4, 8))
    bxr, byr = _rotate(bx - px, by - py, c, s)
    gxr, gyr = _rotate(gx - px, gy - py, c, s)
    per_box = [bxr, byr, gxr, gyr, gxr - bxr, gyr - byr,
               *_rel4(bc, bs, c4, s4), *_rel4(gc, gs, c4, s4), *_rel4(gc, gs, bc, bs),
               torch.hypot(bxr, byr), torch.hypot(gxr - bxr, gyr - byr),
               torch.hypot(bxr - 0.375, byr)]
    car = [px / width - 0.5, py / height - 0.5, c, s]
    if motion:
        car += [obs[:, 4:5], obs[:, 5:6]]
    return torch.cat([*car, torch.stack(per_box, dim=-1).reshape(obs.shape[0], -1)], dim=-1)


class EgoFeatures(BaseFeaturesExtractor):
    """SB3 features extractor applying :func:`ego_features` to a flat ``state`` observation.

    Args:
        observation_space: The env's ``state`` observation space ``Box((6 + 8 N,))``.
        width: Room width [m].
        height: Room height [m].
        motion: Include speed and steering (see :func:`ego_features`).

    Raises:
        ValueError: The space is not a flat ``6 + 8 N`` Box.
    """

    def __init__(self, observation_space: gym.spaces.Box, width: float = 4.0,
                 height: float = 5.2, motion: bool = True) -> None:
        shape = observation_space.shape
        if len(shape) != 1 or (shape[0] - _CAR) % _BOX or shape[0] <= _CAR:
            raise ValueError(f"EgoFeatures needs the flat 'state' observation (6 + 8 N,), got "
                             f"shape {shape}")
        super().__init__(observation_space, ego_size((shape[0] - _CAR) // _BOX, motion))
        self.width, self.height, self.motion = width, height, motion

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        """The car-relative features of a batch."""
        return ego_features(observations, self.width, self.height, self.motion)
