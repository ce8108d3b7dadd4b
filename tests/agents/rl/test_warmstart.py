"""PPO from a saved (BC-style) policy: same weights at the start, the actor frozen at first."""

from __future__ import annotations

import json
import pickle

import gymnasium as gym
import pytest
import torch
from stable_baselines3 import PPO

import relopush_gym  # noqa: F401
from agents.imitation.bc import BCConfig, make_policy, policy_kwargs
from agents.imitation.policy import save_policy
from agents.rl.train import TrainConfig, train

ENV_KWARGS = {"n_boxes": 1, "max_episode_steps": 40}


@pytest.fixture
def bc_zip(tmp_path):
    env = gym.make("ReloPush-Random-v0", **ENV_KWARGS)
    cfg = BCConfig(hidden=(16, 16), features="flat")
    policy = make_policy(env.observation_space, env.action_space, cfg)
    path = save_policy(policy, tmp_path / "bc.zip", policy_kwargs(cfg),
                       {"env_id": "ReloPush-Random-v0", "env_kwargs": ENV_KWARGS})
    env.close()
    return path


def _params(model: PPO) -> dict[str, torch.Tensor]:
    return {k: v.detach().clone() for k, v in model.policy.state_dict().items()}


def _cfg(tiny_cfg, out, init, timesteps, warmup):
    return tiny_cfg("ppo", out, timesteps=timesteps, init=str(init), critic_warmup=warmup)


def test_warm_start_keeps_the_actor_during_the_critic_warmup(tmp_path, tiny_cfg, bc_zip):
    start = _params(PPO.load(bc_zip, device="cpu"))
    result = train(_cfg(tiny_cfg, tmp_path / "warm", bc_zip, 256, 256))
    after = _params(PPO.load(result.model_path, device="cpu"))
    assert set(after) == set(start)  # the BC network, not the YAML's 16x16 MlpPolicy
    critic = [k for k in start if "value_net" in k]
    actor = [k for k in start if k not in critic]
    assert critic and actor
    assert all(torch.equal(start[k], after[k]) for k in actor)
    assert any(not torch.equal(start[k], after[k]) for k in critic)
    meta = json.loads(result.model_path.with_suffix(".json").read_text())
    assert meta["env_kwargs"]["max_episode_steps"] == 40
    # evaluations ran (every 100 steps), but the start policy is never the run's "best"
    assert (tmp_path / "warm" / "learning.jsonl").read_text().count("\n") >= 2
    assert not (tmp_path / "warm" / "best.zip").exists()


def test_after_the_warmup_the_actor_learns_and_obs_stay_raw(tmp_path, tiny_cfg, bc_zip):
    start = _params(PPO.load(bc_zip, device="cpu"))
    result = train(_cfg(tiny_cfg, tmp_path / "warm", bc_zip, 512, 128))
    after = _params(PPO.load(result.model_path, device="cpu"))
    assert not torch.equal(start["action_net.weight"], after["action_net.weight"])
    best = json.loads((tmp_path / "warm" / "best.json").read_text())
    assert best["num_timesteps"] > 128  # chosen among fine-tuned actors only
    norm = PPO.load(result.model_path, device="cpu").get_vec_normalize_env()
    assert norm is None  # the loaded model alone; the statistics file must not normalise obs
    with open(result.model_path.with_name("model.vecnormalize.pkl"), "rb") as f:
        assert pickle.load(f).norm_obs is False


def test_init_is_ppo_only_and_warmup_needs_init(tmp_path, bc_zip) -> None:
    with pytest.raises(ValueError, match="PPO"):
        TrainConfig("sac", "ReloPush-Random-v0", str(tmp_path), init=str(bc_zip))
    with pytest.raises(ValueError, match="needs --init"):
        TrainConfig("ppo", "ReloPush-Random-v0", str(tmp_path), critic_warmup=10)


def test_a_policy_for_another_observation_is_a_typed_error(tmp_path, tiny_cfg, bc_zip):
    cfg = tiny_cfg("ppo", tmp_path / "bad", init=str(bc_zip), env_kwargs={"obs_mode": "goal"})
    with pytest.raises(ValueError, match="observation_space"):
        train(cfg)
