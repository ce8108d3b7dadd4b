"""Behaviour and contract tests of training: smoke runs, resume, round trip, CLI errors."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import relopush_gym  # noqa: F401
from agents.policies import BuildContext, parse_policy
from agents.rl.artifacts import PolicyFiles
from agents.rl.train import resume, train


@pytest.mark.parametrize("algo,her", [("ppo", False), ("sac", False), ("tqc", True)])
def test_smoke_training_writes_a_loadable_run(tmp_path, tiny_cfg, algo, her) -> None:
    result = train(tiny_cfg(algo, tmp_path / algo, her=her))
    assert result.num_timesteps >= 200
    files = PolicyFiles(result.model_path)
    meta = files.read_meta()
    assert meta["algo"] == algo and meta["num_timesteps"] == result.num_timesteps
    assert meta["env_kwargs"]["obs_mode" if her else "n_boxes"] == ("goal" if her else 1)
    assert files.normalization.is_file()
    curve = [json.loads(x) for x in (tmp_path / algo / "learning.jsonl").read_text().split("\n")
             if x]
    assert [r["timesteps"] for r in curve][:2] == [100, 200]  # every 100 env steps
    assert all(0.0 <= r["success_rate"] <= 1.0 for r in curve)
    assert any((tmp_path / algo / "tb").rglob("events.out.tfevents.*"))
    ckpt = PolicyFiles(tmp_path / algo / "checkpoints" / "latest.zip")
    assert ckpt.model.is_file() and ckpt.replay_buffer.is_file() == (algo != "ppo")


def test_resume_continues_steps_and_replay_buffer(tmp_path, tiny_cfg) -> None:
    run = tmp_path / "sac"
    first = train(tiny_cfg("sac", run, timesteps=150))
    assert first.num_timesteps == 150
    second = resume(run, timesteps=300)
    assert second.num_timesteps == 300
    state = json.loads((run / "checkpoints" / "latest.state.json").read_text())
    assert state["num_timesteps"] == 300 and state["wall_s"] >= first.wall_s
    from stable_baselines3 import SAC

    model = SAC.load(str(run / "checkpoints" / "latest.zip"))
    model.load_replay_buffer(str(PolicyFiles(run / "checkpoints" / "latest.zip").replay_buffer))
    assert model.replay_buffer.size() == 300  # the first session's transitions were kept
    with pytest.raises(FileExistsError):
        train(tiny_cfg("sac", run))


@pytest.mark.parametrize("algo,her", [("ppo", False), ("tqc", True)])
def test_save_load_predict_round_trip_gives_identical_actions(tmp_path, tiny_cfg, algo,
                                                              her) -> None:
    import pickle

    from stable_baselines3.common.vec_env import DummyVecEnv

    from agents.rl.algos import algo_class

    result = train(tiny_cfg(algo, tmp_path / algo, her=her, timesteps=128))
    loader = parse_policy(f"{algo}:{result.model_path}")
    env = gym.make("ReloPush-Random-v0", **loader.env_kwargs)
    policy = loader.build(env, BuildContext())
    # the reference: SB3's own load with an env (HER needs one), the statistics by hand
    ref_env = DummyVecEnv([lambda: gym.make("ReloPush-Random-v0", **loader.env_kwargs)])
    model = algo_class(algo).load(str(result.model_path), env=ref_env)
    with open(PolicyFiles(result.model_path).normalization, "rb") as f:
        norm = pickle.load(f)
    obs, _ = env.reset(seed=3)
    for _ in range(20):
        a, _ = policy.predict(obs)
        b, _ = model.predict(norm.normalize_obs(obs), deterministic=True)
        assert np.array_equal(a, b)
        obs, *_ = env.step(a)
    again = loader.build(env, BuildContext())
    assert np.array_equal(again.predict(obs)[0], policy.predict(obs)[0])


def test_bad_configs_are_rejected() -> None:
    from agents.rl.train import TrainConfig

    with pytest.raises(ValueError, match="off-policy"):
        TrainConfig(algo="ppo", env_id="ReloPush-Random-v0", out="x", her=True)
    with pytest.raises(ValueError, match="algo"):
        TrainConfig(algo="dqn", env_id="ReloPush-Random-v0", out="x")
    with pytest.raises(ValueError, match="timesteps"):
        TrainConfig(algo="ppo", env_id="ReloPush-Random-v0", out="x", timesteps=0)


def test_her_warm_up_shorter_than_one_episode_per_env_is_refused_up_front() -> None:
    from agents.rl.train import TrainConfig, resolve

    # The shipped entry: 4 envs x 1000-step episodes fit in learning_starts 5000.
    hp = resolve(TrainConfig(algo="sac", env_id="ReloPush-m2-v0", out="x", her=True,
                             n_envs=4))
    assert hp.env_kwargs["max_episode_steps"] == 1000
    # 8 envs would first end an episode after 8000 env steps: SB3 would raise only at its
    # first gradient step, after the whole warm-up.
    with pytest.raises(ValueError, match="no episode has ended"):
        resolve(TrainConfig(algo="sac", env_id="ReloPush-m2-v0", out="x", her=True, n_envs=8))
