"""Goal- and progress-aware features: which boxes are delivered, and which box is next.

The expert knows its progress from its plan (which boxes it has pushed, which one it pushes
now); a policy that sees only the ``state`` observation has to infer it. These features
compute it from the observation alone, by a rule the learner applies itself, so nothing is
read from the planner at run time:

* **delivered** (per box, 0/1): the box's centre is within ``position_tolerance`` of its
  goal and its yaw within ``yaw_tolerance`` modulo 90 degrees (the env's success test
  without its "at rest, clear of the car" part, which one observation cannot tell);
* **the next box** is the *nearest undelivered box* to the bumper's contact point (0.375 m
  ahead of the rear axle). While the car pushes a box, that box is at the bumper and stays
  the next box; once it is delivered and the car backs off, the nearest remaining one is.
  This is a fixed rule, not the expert's order (the planner also relocates boxes that block
  others, which no distance rule sees); the per-box features stay in, so the network can
  still learn other choices;
* for the next box its 15 car-frame features (:func:`agents.imitation.features.ego_features`:
  box, goal, box-to-goal offset, relative yaws, distances) and a flag that one exists (all
  zero once every box is delivered), and the fraction of boxes delivered.

The width is ``ego_size(N) + N + 17``; :func:`progress_features` appends it to the ego
features, so a policy of either kind sees the same per-box block.
"""

from __future__ import annotations

import math

import torch

from agents.imitation.features import ego_features, ego_size

__all__ = ["ProgressTolerance", "delivered", "next_box", "progress_features", "progress_size"]

_CAR, _BOX, _PER_BOX, _BUMPER = 6, 8, 15, 0.375


class ProgressTolerance:
    """The delivered test: centre distance [m] and yaw error modulo 90 degrees [rad].

    The defaults are the env's (``EnvConfig.position_tolerance`` 0.05 m, ``yaw_tolerance``
    10 degrees).
    """

    def __init__(self, position: float = 0.05, yaw: float = math.radians(10.0)) -> None:
        if position <= 0.0 or not 0.0 < yaw < math.pi / 4:
            raise ValueError(f"ProgressTolerance needs position > 0 and 0 < yaw < 45 deg, got "
                             f"{position}, {yaw}")
        self.position, self.yaw = position, yaw


def progress_size(n_boxes: int, motion: bool = True) -> int:
    """Width of :func:`progress_features` for ``n_boxes`` boxes."""
    return ego_size(n_boxes, motion) + n_boxes + _PER_BOX + 2


def _boxes(obs: torch.Tensor) -> torch.Tensor:
    n = (obs.shape[-1] - _CAR) // _BOX
    return obs[:, _CAR:].reshape(-1, n, _BOX)


def delivered(obs: torch.Tensor, tol: ProgressTolerance | None = None) -> torch.Tensor:
    """``(B, N)`` float 0/1: box i is within the tolerance of its goal.

    The yaw enters the observation as ``(cos 4th, sin 4th)``, so ``cos 4 (th_b - th_g)``
    is the dot product of the two pairs, and the yaw test is ``>= cos(4 yaw_tol)``.
    """
    tol = tol or ProgressTolerance()
    b = _boxes(obs)
    dist = torch.hypot(b[..., 0] - b[..., 4], b[..., 1] - b[..., 5])
    cos4 = b[..., 2] * b[..., 6] + b[..., 3] * b[..., 7]
    ok = (dist <= tol.position) & (cos4 >= math.cos(4.0 * tol.yaw))
    return ok.to(obs.dtype)


def next_box(obs: torch.Tensor, done: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Index ``(B,)`` of the nearest undelivered box to the bumper, and ``(B,)`` whether any.

    Distances are in the world frame from the contact point 0.375 m ahead of the rear axle
    along the car's heading; delivered boxes are excluded (index 0 when none is left).
    """
    b = _boxes(obs)
    cx = obs[:, 0:1] + _BUMPER * obs[:, 2:3]
    cy = obs[:, 1:2] + _BUMPER * obs[:, 3:4]
    dist = torch.hypot(b[..., 0] - cx, b[..., 1] - cy)
    dist = torch.where(done > 0.5, torch.full_like(dist, math.inf), dist)
    exists = torch.isfinite(dist).any(dim=1)
    idx = torch.argmin(torch.where(torch.isfinite(dist), dist, torch.full_like(dist, 1e9)),
                       dim=1)
    return idx, exists


def progress_features(obs: torch.Tensor, tol: ProgressTolerance | None = None,
                      motion: bool = True) -> torch.Tensor:
    """Ego features with the progress block appended, ``(B, progress_size(N))``.

    Args:
        obs: Batched ``state`` observations ``(B, 6 + 8 N)``.
        tol: The delivered test (default: the env's tolerances).
        motion: Include the car's speed and steering in the ego part.
    """
    ego = ego_features(obs, motion=motion)
    n = (obs.shape[-1] - _CAR) // _BOX
    done = delivered(obs, tol)
    idx, exists = next_box(obs, done)
    per_box = ego[:, ego.shape[1] - _PER_BOX * n:].reshape(-1, n, _PER_BOX)
    chosen = per_box[torch.arange(obs.shape[0]), idx] * exists[:, None].to(obs.dtype)
    frac = done.mean(dim=1, keepdim=True)
    return torch.cat([ego, done, chosen, exists[:, None].to(obs.dtype), frac], dim=1)
