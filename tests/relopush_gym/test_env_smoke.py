"""Smoke test: every registered id builds, resets and steps; the shared interface exists."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import relopush_gym
from relopush_gym.sim.state import DriveCommand, WorldState


@pytest.mark.parametrize("env_id", sorted(relopush_gym.EPISODE_STEPS))
def test_make_reset_step(env_id: str) -> None:
    env = gym.make(env_id)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    state = env.unwrapped.world_state
    assert isinstance(state, WorldState)
    assert state.boxes.shape == (env.unwrapped.scenario.n_boxes, 3)
    cmd = DriveCommand(0.5, 0.1)
    obs, reward, terminated, truncated, info = env.step(cmd.to_action(env.unwrapped.car))
    assert env.observation_space.contains(obs)
    assert np.isfinite(reward) and not truncated
    assert env.unwrapped.world_state.t == pytest.approx(env.unwrapped.config.control_dt)
    assert env.unwrapped.world_state.speed > 0.0
    env.close()
