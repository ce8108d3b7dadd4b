"""Random-action soak: 10^5 control steps over 100 seeds without NaN, escape or deep overlap."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import relopush_gym
from relopush_gym.sim.monitor import penetration

SEEDS, STEPS = 100, 1000


def _env_for(seed: int) -> gym.Env:
    ids = sorted(relopush_gym.EPISODE_STEPS) + sorted(relopush_gym.TASK_IDS)
    env_id = ids[seed % len(ids)]
    kwargs = {"n_boxes": 1 + seed % 9} if env_id == "ReloPush-Random-v0" else {}
    return gym.make(env_id, **kwargs).unwrapped


@pytest.mark.slow
def test_random_action_soak() -> None:
    total, worst = 0, 0.0
    for seed in range(SEEDS):
        env = _env_for(seed)
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        # each random action is held for 1 s so that the car crosses the room and rams things
        actions = np.repeat(rng.uniform(-1, 1, (STEPS // 10, 2)), 10, axis=0).astype(np.float32)
        ws = env.workspace
        for a in actions:
            obs, reward, terminated, _, _ = env.step(a)
            total += 1
            state = env.world_state
            assert np.isfinite(obs).all() and np.isfinite(reward) and state.is_finite()
            assert env.observation_space.contains(obs), (seed, state)
            centres = np.vstack([state.robot[:2], state.boxes[:, :2]])
            assert ((centres > 0).all() and (centres[:, 0] < ws.width).all()
                    and (centres[:, 1] < ws.height).all()), (seed, state)
            pen = penetration(state, env.scenario)
            assert pen.worst <= 0.01, (seed, state.t, pen)
            worst = max(worst, pen.worst)
            if terminated:
                env.reset(seed=seed + 1000)
    assert total >= 100_000
    assert worst > 0.0  # the soak really produced contacts
