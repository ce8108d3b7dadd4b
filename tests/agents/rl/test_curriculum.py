"""The curriculum: padded observations, the promotion rule, stages of one model."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import relopush_gym  # noqa: F401
from agents.rl.curriculum import PadItems, Stage, item_layout, promote, train_curriculum


def test_promotion_rule_needs_a_full_window_above_threshold() -> None:
    assert not promote([True] * 99)
    assert promote([False] * 20 + [True] * 80)
    assert not promote([False] * 21 + [True] * 79)
    assert promote([True, False, True], threshold=0.6, window=3)


def test_padding_keeps_features_and_flags_presence() -> None:
    env = gym.make("ReloPush-Random-v0", n_boxes=2, max_episode_steps=5)
    n, w = item_layout("ReloPush-Random-v0", env.observation_space.shape[0], "state")
    assert (n, w) == (2, 8)
    padded = PadItems(env, n, w, max_items=3, width=13)
    obs, _ = padded.reset(seed=0)
    raw, _ = env.reset(seed=0)
    assert obs.shape == (6 + 3 * 14,)
    slots = obs[6:].reshape(3, 14)
    assert np.array_equal(slots[:2, :8], raw[6:].reshape(2, 8)) and slots[:2, 8:13].sum() == 0
    assert list(slots[:, 13]) == [1.0, 1.0, 0.0] and not slots[2].any()
    with pytest.raises(ValueError, match="cannot split"):
        item_layout("ReloPush-Random-v0", 20, "pixels")


def test_two_stage_curriculum_promotes_and_trains_one_model(tmp_path, tiny_cfg) -> None:
    stages = (Stage("ReloPush-Random-v0", 2000, {"n_boxes": 1, "max_episode_steps": 20}),
              Stage("ReloPush-Random-v0", 2000, {"n_boxes": 2, "max_episode_steps": 20}))
    # threshold 0: a stage is passed as soon as its own window of 4 episodes is complete
    report = train_curriculum(tiny_cfg("ppo", tmp_path / "cur"), stages, threshold=0.0,
                              window=4)
    first, second = report["results"]
    assert first["promoted"] and second["promoted"]
    assert second["start"] == first["end"]
    for r in (first, second):  # 4 episodes of 20 steps on 2 envs, then at most one rollout
        assert 40 <= r["end"] - r["start"] <= 40 + 128
    saved = json.loads((tmp_path / "cur" / "curriculum.json").read_text())
    assert saved["results"] == report["results"]
    assert (tmp_path / "cur" / "model.zip").is_file()
    run = json.loads((tmp_path / "cur" / "run.json").read_text())
    assert run["curriculum"]["window"] == 4 and len(run["curriculum"]["stages"]) == 2


def test_a_stage_that_is_not_passed_stops_the_curriculum(tmp_path, tiny_cfg) -> None:
    stages = (Stage("ReloPush-Random-v0", 128, {"n_boxes": 1, "max_episode_steps": 20}),
              Stage("ReloPush-Random-v0", 128, {"n_boxes": 2, "max_episode_steps": 20}))
    report = train_curriculum(tiny_cfg("ppo", tmp_path / "cur"), stages, threshold=1.01,
                              window=2)
    assert len(report["results"]) == 1 and not report["results"][0]["promoted"]
    assert report["results"][0]["end"] == 128
