from __future__ import annotations

from pathlib import Path

import pytest

HERE = Path(__file__).parent


@pytest.fixture
def tiny_cfg():
    from agents.rl.train import TrainConfig

    def make(algo: str, out: Path, her: bool = False, timesteps: int = 200, **kw):
        config = HERE / ("tiny.yml" if algo == "ppo" else "tiny_off.yml")
        return TrainConfig(algo=algo, env_id="ReloPush-Random-v0", out=str(out), her=her,
                           timesteps=timesteps, config=str(config), eval_freq=100,
                           eval_episodes=1, checkpoint_freq=100, **kw)
    return make
