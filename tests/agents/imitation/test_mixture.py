"""A mixture head picks one mode of bimodal demonstrations, where MSE averages them to a stall."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO

from agents.imitation.bc import BCConfig, make_policy, policy_kwargs, policy_mean, train_bc
from agents.imitation.data import Demonstrations
from agents.imitation.mixture import MixtureHead, MixturePolicy, mixture_nll
from agents.imitation.pipeline import ImitateSpec
from agents.imitation.policy import save_policy


def _bimodal(n: int = 1500) -> tuple[gym.Env, Demonstrations]:
    """Random states; the speed label is +0.5 or -0.5 at random, the steering 0."""
    env = gym.make("ReloPush-Push1-v0")
    env.observation_space.seed(0)
    obs = np.stack([env.observation_space.sample() for _ in range(n)]).astype(np.float32)
    rng = np.random.default_rng(0)
    speed = np.where(rng.random(n) < 0.5, 0.5, -0.5)
    act = np.stack([speed, np.zeros(n)], axis=1).astype(np.float32)
    return env, Demonstrations(obs, act, np.arange(n) // 15)


def _fit(mixture: int) -> tuple[torch.nn.Module, Demonstrations]:
    env, demos = _bimodal()
    cfg = BCConfig(epochs=200, batch_size=500, hidden=(64, 64), mixture=mixture,
                   val_fraction=0.0)
    policy = make_policy(env.observation_space, env.action_space, cfg)
    train_bc(policy, demos, cfg)
    return policy, demos


def test_mixture_acts_with_one_mode_where_mse_averages_them() -> None:
    torch.manual_seed(0)
    mdn, demos = _fit(3)
    mse, _ = _fit(1)
    obs = torch.as_tensor(demos.observations[:200])
    with torch.no_grad():
        mdn_speed = policy_mean(mdn, obs)[:, 0].abs()  # type: ignore[arg-type]
        mse_speed = policy_mean(mse, obs)[:, 0].abs()  # type: ignore[arg-type]
    # MSE fits the average of +-0.5, near 0; the mixture commits to +-0.5.
    assert float(mse_speed.median()) < 0.2
    assert float(mdn_speed.median()) > 0.4


def test_nll_is_lower_for_labels_at_a_component_mean() -> None:
    head = MixtureHead(4, 2, 2)
    latent = torch.zeros(1, 4)
    means, _, _ = head.parameters_of(latent)
    near = mixture_nll(head, latent, means[:, 0])
    far = mixture_nll(head, latent, means[:, 0] + 3.0)
    assert float(near) < float(far)
    # The mean action is the most probable component's mean.
    _, _, log_w = head.parameters_of(latent)
    torch.testing.assert_close(head(latent), means[:, int(log_w.argmax())])


def test_saved_mixture_loads_with_ppo_and_predicts_the_same(tmp_path: Path) -> None:
    env = gym.make("ReloPush-Push1-v0")
    cfg = BCConfig(hidden=(32, 32), mixture=4)
    policy = make_policy(env.observation_space, env.action_space, cfg)
    path = save_policy(policy, tmp_path / "bc.zip", policy_kwargs(cfg))
    model = PPO.load(path, device="cpu")
    assert isinstance(model.policy, MixturePolicy) and model.policy.n_components == 4
    obs, _ = env.reset(seed=1)
    got, _ = model.predict(obs, deterministic=True)
    want, _ = policy.predict(obs, deterministic=True)
    np.testing.assert_array_equal(got, want)


def test_bad_mixture_settings_are_refused() -> None:
    with pytest.raises(ValueError, match="mixture must be >= 1"):
        BCConfig(mixture=0)
    with pytest.raises(ValueError, match="n_components >= 2"):
        MixtureHead(4, 2, 1)
    with pytest.raises(ValueError, match="cannot combine mixture"):
        ImitateSpec("root", ("d",), "out", bc=BCConfig(mixture=3), ensemble=2)
