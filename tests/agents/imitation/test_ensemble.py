"""An ensemble of cloned policies is one SB3 policy whose mean action is its members' mean."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO

from agents.imitation.bc import BCConfig, make_policy, policy_kwargs, policy_mean
from agents.imitation.ensemble import EnsemblePolicy, combine
from agents.imitation.policy import save_policy

CFG = BCConfig(hidden=(32, 32))


def _members(n: int, cfg: BCConfig = CFG) -> list:
    env = gym.make("ReloPush-Push1-v0")
    members = [make_policy(env.observation_space, env.action_space,
                           BCConfig(hidden=cfg.hidden, seed=k)) for k in range(n)]
    env.close()
    return members


def _obs(policy: object, n: int = 16) -> torch.Tensor:
    shape = policy.observation_space.shape  # type: ignore[attr-defined]
    rng = np.random.default_rng(0)
    return torch.as_tensor(rng.normal(size=(n, *shape)).astype(np.float32))


def test_ensemble_mean_is_the_members_mean() -> None:
    members = _members(3)
    ens = combine(members, policy_kwargs(CFG))
    obs = _obs(ens)
    with torch.no_grad():
        want = torch.stack([policy_mean(m, obs) for m in members]).mean(0)
        got = policy_mean(ens, obs)
    torch.testing.assert_close(got, want, rtol=0, atol=1e-6)
    # The members differ (different seeds), so the average is not any one of them.
    assert not torch.allclose(got, policy_mean(members[0], obs), atol=1e-3)


def test_saved_ensemble_loads_with_ppo_and_predicts_the_same(tmp_path: Path) -> None:
    ens = combine(_members(2), policy_kwargs(CFG))
    path = save_policy(ens, tmp_path / "bc.zip", policy_kwargs(CFG) | {"n_members": 2})
    model = PPO.load(path, device="cpu")
    assert isinstance(model.policy, EnsemblePolicy) and model.policy.n_members == 2
    obs = _obs(ens, 4).numpy()
    got, _ = model.predict(obs, deterministic=True)
    want, _ = ens.predict(obs, deterministic=True)
    np.testing.assert_array_equal(got, want)


def test_members_with_other_networks_are_refused() -> None:
    narrow = _members(1, BCConfig(hidden=(16,)))
    with pytest.raises(ValueError, match="member 1's network"):
        combine([*_members(1), *narrow], policy_kwargs(CFG))
    with pytest.raises(ValueError, match="at least one member"):
        combine([], policy_kwargs(CFG))
