"""Shipped models in agents/zoo/: metadata beside each zip, loadable, acting in bounds."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import relopush_gym  # noqa: F401
from agents.policies import BuildContext, parse_policy
from agents.rl.artifacts import PolicyFiles, training_origin

ZOO = Path(__file__).parents[3] / "agents" / "zoo"
MODELS = sorted(ZOO.glob("*.zip"))


@pytest.mark.parametrize("path", MODELS, ids=[p.name for p in MODELS])
def test_shipped_model_loads_and_acts(path) -> None:
    files = PolicyFiles(path)
    meta = files.read_meta()
    kind, env_id = path.stem.split("_", 1)
    # the file name says how it was trained: bcppo_ is PPO fine-tuned from BC, ppo_ from scratch
    assert meta["algo"] == ("ppo" if kind == "bcppo" else kind) and meta["env_id"] == env_id
    assert training_origin(meta) == {"bcppo": "bc-finetune", "ppo": "scratch", "sac": "scratch",
                                     "tqc": "scratch"}.get(kind, "demonstrations")
    if env_id not in gym.registry:
        pytest.skip(f"{env_id} is not registered on this branch yet")
    loader = parse_policy(f"{kind}:{path}")
    env = gym.make(env_id, **loader.env_kwargs)
    policy = loader.build(env, BuildContext())
    obs, _ = env.reset(seed=100_000)
    for _ in range(5):
        action, _ = policy.predict(obs)
        assert action.shape == (2,) and np.all(np.abs(action) <= 1.0)
        obs, *_ = env.step(action)
