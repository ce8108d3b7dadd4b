"""DART noise injection: clean labels stored, perturbed actions executed, replayable."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import minari
import numpy as np
import pytest

from agents.datasets.collect import CollectSpec, collect, merge
from agents.datasets.noise import ActionNoise, NoiseConfig
from agents.datasets.replay import episode_metadata, replay_observations

DATASET_ID = "relopush/push1/dart-v0"
NOISE = NoiseConfig(sigma=0.1, burst_rate=0.05, burst_steps=(2, 4), burst_scale=0.5)


def test_noise_config_rejects_bad_values() -> None:
    with pytest.raises(ValueError, match="sigma"):
        NoiseConfig(sigma=-0.1)
    with pytest.raises(ValueError, match="burst_steps"):
        NoiseConfig(burst_steps=(3, 2))
    assert not NoiseConfig().active and NoiseConfig(burst_rate=0.1).active


def _executed(seed: int, n: int = 30) -> np.ndarray:
    env = ActionNoise(gym.make("ReloPush-Push1-v0"), NOISE, seed=7)
    _, info = env.reset(seed=seed)
    assert np.all(info["executed_action"] == 0.0)
    out = [env.step(np.array([0.95, -0.2], dtype=np.float32))[4]["executed_action"]
           for _ in range(n)]
    env.close()
    return np.asarray(out)


def test_perturbation_is_clipped_and_depends_only_on_the_reset_seed() -> None:
    a, b, c = _executed(3), _executed(3), _executed(4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert np.all(np.abs(a) <= 1.0) and np.any(a[:, 0] == 1.0)  # 0.95 + noise hits the bound
    assert 0.05 < float(np.std(a[:, 1] + 0.2)) < 0.5


def test_a_paused_noise_executes_the_action_unchanged() -> None:
    env = ActionNoise(gym.make("ReloPush-Push1-v0"), NOISE, seed=7)
    env.reset(seed=3)
    env.paused = True
    action = np.array([0.5, -0.2], dtype=np.float32)
    assert all(np.array_equal(env.step(action)[4]["executed_action"], action) for _ in range(20))
    env.paused = False
    assert not np.array_equal(env.step(action)[4]["executed_action"], action)
    env.close()


@pytest.fixture(scope="module")
def noisy(tmp_path_factory: pytest.TempPathFactory) -> minari.MinariDataset:
    root = tmp_path_factory.mktemp("minari")
    spec = CollectSpec("ReloPush-Push1-v0", 2, DATASET_ID, str(root), noise=NOISE)
    assert len(list(collect(spec))) == 2
    return merge(spec)


def test_stored_actions_are_clean_labels_and_the_executed_ones_replay(
        noisy: minari.MinariDataset) -> None:
    for i in range(2):
        ep = noisy[i]
        executed = np.asarray(ep.infos["executed_action"])[1:]
        assert executed.shape == ep.actions.shape
        assert float(np.abs(executed - ep.actions).mean()) > 0.03  # the noise ran
        np.testing.assert_array_equal(replay_observations(noisy, i), ep.observations)
        md = episode_metadata(noisy, i)
        assert md["actions"] == "expert_labels" and md["source"] == "expert"
        assert float(md["action_noise"]["sigma"]) == pytest.approx(0.1)
    assert "DART" in noisy.storage.metadata["description"]


def test_clean_collection_is_marked_as_executed_actions(tmp_path: Path) -> None:
    spec = CollectSpec("ReloPush-Push1-v0", 1, "relopush/push1/expert-v0", str(tmp_path),
                       env_kwargs=(("max_episode_steps", 5),))
    (record,) = list(collect(spec))
    assert record["actions"] == "executed" and record["action_noise"]["sigma"] == 0.0
    ds = merge(spec)
    assert "executed_action" not in ds[0].infos
