"""Reach's optional precision and rest potentials: off by default, bounded, potential-based."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import relopush_gym  # noqa: F401
from relopush_gym.envs.config import ConfigError, EnvConfig
from relopush_gym.envs.reach_env import precision_potentials


def _episode(**kwargs):
    env = gym.make("ReloPush-Reach-v0", max_episode_steps=60, **kwargs)
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    infos = []
    for _ in range(60):
        *_, term, trunc, info = env.step(rng.uniform(-1, 1, 2))
        infos.append(info)
        if term or trunc:
            break
    return env, infos


def test_the_default_env_has_no_precision_terms_and_zero_weights_change_nothing() -> None:
    _, default = _episode()
    _, zero = _episode(precision_weight=0.0, rest_weight=0.0, precision_scale=0.3)
    assert "reward_precision" not in default[0] and "reward_rest" not in default[0]
    assert default == zero


def test_potentials_are_bounded_and_zero_at_the_target_at_rest() -> None:
    cfg = EnvConfig(scenario="reach", precision_weight=5.0, rest_weight=2.0)
    at = precision_potentials(0.0, 0.0, 0.0, cfg)
    assert at == {"reward_precision": 0.0, "reward_rest": 0.0}
    far = precision_potentials(3.0, math.pi, 1.0, cfg)
    assert -5.0 <= far["reward_precision"] < -4.99 and -1e-9 < far["reward_rest"] <= 0.0
    near_moving = precision_potentials(0.0, 0.0, 1.0, cfg)
    assert near_moving["reward_rest"] == pytest.approx(-2.0)
    with pytest.raises(ConfigError):
        EnvConfig(scenario="reach", precision_scale=0.0)
    with pytest.raises(ConfigError):
        EnvConfig(scenario="reach", rest_weight=-1.0)


def test_with_discount_one_the_terms_telescope_to_the_potential_difference() -> None:
    env, infos = _episode(precision_weight=5.0, rest_weight=2.0, discount=1.0)
    cfg = env.unwrapped.config
    final = infos[-1]
    last = precision_potentials(final["target_position_error"], final["target_yaw_error"],
                                float(env.unwrapped._state.speed), cfg)
    for name in ("reward_precision", "reward_rest"):
        total = sum(i[name] for i in infos)
        # Phi(s_T) - Phi(s_0): s_0 is the start at rest, far from the target
        env.reset(seed=3)
        start = env.unwrapped._extra_phi[name]
        assert total == pytest.approx(last[name] - start, abs=1e-9)
