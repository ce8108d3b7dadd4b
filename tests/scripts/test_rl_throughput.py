"""The throughput measurement splits a real ``learn`` into env, updates and the rest."""

from __future__ import annotations

import pytest

pytest.importorskip("stable_baselines3")

from scripts.cli.rl_throughput import train_throughput  # noqa: E402


def test_train_throughput_shares_partition_the_wall_clock() -> None:
    ppo = {"n_steps": 32, "batch_size": 32, "n_epochs": 2,
           "policy_kwargs": {"net_arch": [16]}}
    r = train_throughput("ppo", "ReloPush-Reach-v0", {"obs_mode": "ego"}, ppo, 2, 128, 1)
    assert r.steps == 128 and r.wall_s > 0
    # Four rollouts of 64 steps: the env and the updates both took measurable time, and
    # together not more than the whole learn call.
    assert 0.0 < r.env_share < 1.0
    assert 0.0 < r.update_share < 1.0
    assert r.env_share + r.update_share <= 1.0
