"""Car-relative features: invariant to moving and turning the whole scene."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch

from agents.imitation.features import EgoFeatures, ego_features, ego_size


def _state(robot: np.ndarray, boxes: np.ndarray, goals: np.ndarray) -> np.ndarray:
    row = [robot[0], robot[1], np.cos(robot[2]), np.sin(robot[2]), 0.3, -0.1]
    for b, g in zip(boxes, goals, strict=True):
        row += [b[0], b[1], np.cos(4 * b[2]), np.sin(4 * b[2]),
                g[0], g[1], np.cos(4 * g[2]), np.sin(4 * g[2])]
    return np.asarray(row, dtype=np.float64)


def _moved(poses: np.ndarray, angle: float, shift: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    xy = poses[:, :2] @ np.array([[c, s], [-s, c]]) + shift
    return np.column_stack([xy, poses[:, 2] + angle])


def test_box_features_do_not_depend_on_where_the_scene_is(rng: np.random.Generator) -> None:
    robot = np.array([[1.0, 2.0, 0.3]])
    boxes = rng.uniform([0.5, 0.5, -1], [3.5, 4.5, 1], (3, 3))
    goals = rng.uniform([0.5, 0.5, -1], [3.5, 4.5, 1], (3, 3))
    a = _state(robot[0], boxes, goals)
    angle, shift = 1.1, np.array([0.4, -0.7])
    b = _state(_moved(robot, angle, shift)[0], _moved(boxes, angle, shift),
               _moved(goals, angle, shift))
    fa, fb = (ego_features(torch.tensor(x[None])).numpy()[0] for x in (a, b))
    assert fa.shape == (ego_size(3),)
    np.testing.assert_allclose(fa[6:], fb[6:], atol=1e-9)  # per-box features
    assert not np.allclose(fa[:4], fb[:4])  # the car's own pose is absolute


def test_extractor_rejects_non_state_spaces() -> None:
    with pytest.raises(ValueError, match="flat 'state'"):
        EgoFeatures(gym.spaces.Box(-1, 1, (7,)))
