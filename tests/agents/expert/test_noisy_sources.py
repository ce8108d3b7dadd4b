"""With ``noisy_state_source`` the expert's state sources read the observation's noisy poses."""

from __future__ import annotations

import gymnasium as gym
import pytest

import relopush_gym  # noqa: F401
from agents.expert.sources import VecEnvStateSource, sources_for


@pytest.mark.parametrize("noisy", [False, True])
def test_sources_follow_the_noisy_state_source_flag(noisy: bool) -> None:
    vec_env = pytest.importorskip("stable_baselines3.common.vec_env")
    kwargs = {"position_noise": 0.01, "noisy_state_source": noisy}
    env = gym.make("ReloPush-m3-v0", **kwargs)
    env.reset(seed=0)
    (local,) = sources_for(env)
    base = env.unwrapped
    assert local.world_state is (base.observed_state if noisy else base.world_state)
    venv = vec_env.DummyVecEnv([lambda: gym.make("ReloPush-m3-v0", **kwargs)])
    venv.seed(0)
    venv.reset()
    remote = VecEnvStateSource(venv, 0)
    inner = venv.envs[0].unwrapped
    assert remote.world_state is (inner.observed_state if noisy else inner.world_state)
    assert (inner.observed_state.boxes != inner.world_state.boxes).any()
