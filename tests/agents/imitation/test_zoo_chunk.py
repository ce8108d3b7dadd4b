"""Every shipped chunked policy solves its recorded check episode in physics."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import pytest

from agents.evaluation import run_episode
from agents.policies import BuildContext, parse_policy

ZOO = Path(__file__).resolve().parents[3] / "agents" / "zoo"
SHIPPED = sorted(ZOO.glob("chunk*_ReloPush-*.zip"))


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_a_shipped_chunk_policy_solves_its_check_episode(path: Path) -> None:
    """The ``.json`` names one held-out episode (env, seed) that the evaluation solved."""
    check = json.loads(path.with_suffix(".json").read_text())["check_episode"]
    loader = parse_policy(f"chunk:{path}")
    env = gym.make(check["env_id"], **check.get("env_kwargs", {}))
    try:
        policy = loader.build(env, BuildContext(seed=check["seed"]))
        metrics = run_episode(env, policy, seed=check["seed"]).metrics
    finally:
        env.close()
    assert metrics.success, f"{path.name} failed seed {check['seed']} of {check['env_id']}"
    assert metrics.n_steps == check["n_steps"]  # the evaluation's episode, step for step
