"""The chunked policy: progress features, windows, the predict contract, specs, take-overs."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3.common.vec_env import DummyVecEnv

from agents.datasets.collect import CollectSpec, collect, merge
from agents.evaluation import run_episode
from agents.imitation.chunk import (
    ChunkPolicy,
    StatefulChunk,
    load_chunk,
    save_chunk,
    with_execution,
)
from agents.imitation.chunk_net import ChunkConfig
from agents.imitation.chunk_pipeline import (
    ChunkSpec,
    ChunkTakeoverSpec,
    run_chunk,
    run_chunk_takeover,
)
from agents.imitation.chunk_train import train_chunk, windows
from agents.imitation.data import Demonstrations, load_datasets
from agents.imitation.progress_features import (
    delivered,
    next_box,
    progress_features,
    progress_size,
)
from agents.imitation.takeover import TakeoverConfig
from agents.policies import BuildContext, parse_policy

ID = "relopush/random1/expert-v0"
TINY = ChunkConfig(history=2, horizon=4, hidden=(32, 32), epochs=12, batch_size=64,
                   val_fraction=0.0)


@pytest.fixture(scope="module")
def root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("minari")
    spec = CollectSpec("ReloPush-Random-v0", 2, ID, str(path), env_kwargs=(("n_boxes", 1),))
    list(collect(spec))
    merge(spec)
    return path


def _env(**extra: int) -> gym.Env:
    kwargs: dict[str, int] = {"n_boxes": 1} | extra
    return gym.make("ReloPush-Random-v0", **kwargs)  # type: ignore[arg-type]


def _obs(car: tuple[float, float, float], boxes: Sequence[tuple[float, ...]]) -> torch.Tensor:
    """A state vector: car (x, y, yaw), boxes (bx, by, byaw, gx, gy, gyaw)."""
    x, y, th = car
    row = [x, y, math.cos(th), math.sin(th), 0.1, 0.0]
    for bx, by, bth, gx, gy, gth in boxes:
        row += [bx, by, math.cos(4 * bth), math.sin(4 * bth),
                gx, gy, math.cos(4 * gth), math.sin(4 * gth)]
    return torch.tensor([row], dtype=torch.float32)


def test_delivered_and_the_nearest_undelivered_box_is_next() -> None:
    boxes = [(1.0, 1.0, 0.0, 1.02, 1.0, math.radians(95)),   # at its goal (yaw mod 90)
             (2.0, 1.0, 0.0, 3.0, 3.0, 0.0),                 # far from its goal, nearer car
             (0.5, 4.0, 0.0, 0.5, 4.0, math.radians(30))]    # on the spot, yaw 30 deg off
    obs = _obs((0.5, 1.0, 0.0), boxes)
    done = delivered(obs)
    assert done.tolist() == [[1.0, 0.0, 0.0]]
    idx, exists = next_box(obs, done)
    assert idx.tolist() == [1] and exists.tolist() == [True]  # box 0 is nearer but delivered
    feats = progress_features(obs)
    assert feats.shape == (1, progress_size(3))
    assert feats[0, -1].item() == pytest.approx(1 / 3) and feats[0, -2].item() == 1.0
    all_done = _obs((0.5, 1.0, 0.0), [boxes[0]])
    assert torch.all(progress_features(all_done)[0, -17:-1] == 0.0)  # nothing is next


def test_progress_block_is_invariant_to_moving_the_whole_scene() -> None:
    boxes = [(1.0, 1.5, 0.2, 2.0, 3.0, 0.5), (2.5, 1.0, -0.3, 1.0, 3.5, 0.1)]
    a = progress_features(_obs((0.7, 0.8, 0.4), boxes))
    turn, shift = math.pi / 3, np.array([0.4, -0.2])
    rot = np.array([[math.cos(turn), -math.sin(turn)], [math.sin(turn), math.cos(turn)]])

    def move(x: float, y: float) -> tuple[float, float]:
        p = rot @ np.array([x, y]) + shift
        return float(p[0]), float(p[1])

    moved = [(*move(b[0], b[1]), b[2] + turn, *move(b[3], b[4]), b[5] + turn) for b in boxes]
    b = progress_features(_obs((*move(0.7, 0.8), 0.4 + turn), moved))
    torch.testing.assert_close(a[0, 6:], b[0, 6:], atol=1e-5, rtol=0.0)  # all but the car's pose


def test_windows_pad_the_history_and_mask_the_future_at_episode_edges() -> None:
    demos = Demonstrations(np.zeros((5, 14), np.float32), np.zeros((5, 2), np.float32),
                           np.array([0, 0, 0, 1, 1]))
    w = windows(demos, history=2, horizon=3)
    assert w.hist.tolist() == [[0, 0], [0, 1], [1, 2], [3, 3], [3, 4]]
    assert w.future.tolist() == [[0, 1, 2], [1, 2, 2], [2, 2, 2], [3, 4, 4], [4, 4, 4]]
    assert w.mask.tolist() == [[1, 1, 1], [1, 1, 0], [1, 0, 0], [1, 1, 0], [1, 0, 0]]


class _Counting(torch.nn.Module):
    """A stub net: chunk j of call c is (c + j) / 10 for every action component."""

    def __init__(self, horizon: int) -> None:
        super().__init__()
        self.h, self.calls = horizon, 0

    def act(self, hist: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
        self.calls += 1
        j = torch.arange(self.h, dtype=torch.float32)
        return ((self.calls + j) / 10).reshape(1, -1, 1).repeat(hist.shape[0], 1, 2)


def test_temporal_ensembling_averages_every_prediction_for_a_step() -> None:
    cfg = ChunkConfig(history=1, horizon=3, execution="ensemble", features="ego")
    policy = ChunkPolicy(_Counting(3), cfg, 14, -np.ones(2), np.ones(2))
    obs, state, got = np.zeros(14, np.float32), None, []
    for t in range(4):
        action, state = policy.predict(obs, state, np.array([t == 0]))
        got.append(float(action[0]))
    # step t averages calls c = t-2..t (c >= 0) at offset j = t - c: (c + 1 + j) / 10
    expected = [np.mean([(c + 1 + t - c) / 10 for c in range(max(0, t - 2), t + 1)])
                for t in range(4)]
    np.testing.assert_allclose(got, expected, rtol=1e-6)


def test_receding_horizon_predicts_every_exec_steps() -> None:
    cfg = ChunkConfig(history=1, horizon=4, execution="receding", exec_steps=2, features="ego")
    net = _Counting(4)
    policy = ChunkPolicy(net, cfg, 14, -np.ones(2), np.ones(2))
    state, got = None, []
    for t in range(5):
        action, state = policy.predict(np.zeros(14, np.float32), state, np.array([t == 0]))
        got.append(round(float(action[0]), 6))
    assert net.calls == 3 and got == [0.1, 0.2, 0.2, 0.3, 0.3]
    ensembling = ChunkPolicy(_Counting(4), replace(cfg, execution="ensemble"), 14,
                             -np.ones(2), np.ones(2))
    again = with_execution(ensembling, "receding", exec_steps=2)
    assert again.config == cfg and again.slot_weight.tolist() == [1.0, 1.0, 0.0, 0.0]


def test_a_trained_chunk_policy_keeps_the_predict_contract_in_a_vecenv(
        root: Path, tmp_path: Path) -> None:
    demos = load_datasets(root, [ID], successful_only=True)
    net, history = train_chunk(demos, TINY, 2)
    assert history.train_loss[-1] < 0.7 * history.train_loss[0]
    policy = ChunkPolicy(net, TINY, 14, -np.ones(2), np.ones(2))  # the action box
    path = save_chunk(policy, tmp_path / "chunk.zip", {"n": len(demos)})
    loaded = load_chunk(path)
    venv = DummyVecEnv([lambda: _env(max_episode_steps=30) for _ in range(2)])
    venv.seed(5)
    obs = np.asarray(venv.reset())
    state, starts = None, np.ones(2, bool)
    for _ in range(12):
        action, state = loaded.predict(obs, state, starts)
        assert action.shape == (2, 2) and np.all(np.abs(action) <= 1.0)
        step = venv.step(action)
        obs, starts = np.asarray(step[0]), step[2]
    assert state is not None and state[0].shape == (2, TINY.history, 14)
    # each row is its own episode: row 1 matches a single-env run on row 1's observation,
    # and a reset row matches a fresh policy
    row = (state[0][1:2], state[1][1:2], state[2][1:2])
    single, _ = loaded.predict(obs[1], row, np.array([False]))
    both, _ = loaded.predict(obs, state, np.array([True, False]))
    np.testing.assert_allclose(both[1], single, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(both[0], loaded.predict(obs[0])[0], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(policy.predict(obs)[0], loaded.predict(obs)[0], atol=1e-6)
    venv.close()


def test_chunk_spec_runs_in_the_harness(root: Path, tmp_path: Path) -> None:
    path, info = run_chunk(ChunkSpec(str(root), (ID,), str(tmp_path), TINY))
    assert path.name == "chunk_ReloPush-Random-v0.zip" and info["n_episodes"] >= 1
    assert json.loads(path.with_suffix(".json").read_text())["config"]["horizon"] == 4
    loader = parse_policy(f"chunk:{path}")
    env = _env(max_episode_steps=25)
    policy = loader.build(env, BuildContext(seed=3))
    assert isinstance(policy, StatefulChunk)
    metrics = run_episode(env, policy, seed=3, policy_name=loader.spec).metrics
    assert metrics.n_steps == 25 and metrics.policy == f"chunk:{path}"
    assert policy.state is not None  # kept between the harness's calls


def test_chunk_takeover_rounds_store_take_overs_and_resume(root: Path, tmp_path: Path) -> None:
    data = ChunkSpec(str(root), (ID,), str(tmp_path / "out"), TINY)
    spec = ChunkTakeoverSpec(data, rounds=1, seeds_per_round=1, seed=7000, max_steps=1500,
                             takeover=TakeoverConfig(success_switches=1, failure_switches=1),
                             dataset_id="relopush/random1/chunk-takeover-v0")
    first = run_chunk_takeover(spec)
    r0 = json.loads((tmp_path / "out" / "round_0.json").read_text())
    assert first.is_file() and r0["learner_success"] == 0.0  # an untrained learner fails
    again = run_chunk_takeover(ChunkTakeoverSpec(data, rounds=2, seeds_per_round=1, seed=7000,
                                                 max_steps=1500, takeover=spec.takeover,
                                                 dataset_id=spec.dataset_id))
    r1 = json.loads((tmp_path / "out" / "round_1.json").read_text())
    assert again.parent.name == "round_1" and r1["seeds"] == [7001, 7001]
    assert r1["shards_end"] >= r0["shards_end"] and r1["n_pairs"] >= r0["n_pairs"]


def test_the_diffusion_head_learns_samples_in_bounds_and_reloads(root: Path,
                                                                 tmp_path: Path) -> None:
    pytest.importorskip("diffusers")
    cfg = ChunkConfig(history=1, horizon=4, hidden=(64, 64), epochs=12, batch_size=64,
                      val_fraction=0.0, head="diffusion", diffusion_steps=20,
                      inference_steps=4, execution="receding", exec_steps=2)
    demos = load_datasets(root, [ID], successful_only=True)
    net, history = train_chunk(demos, cfg, 2)
    assert history.train_loss[-1] < 0.8 * history.train_loss[0]  # noise-prediction MSE from ~1
    env = _env()
    policy = ChunkPolicy(net, cfg, 14, -np.ones(2), np.ones(2))
    loaded = load_chunk(save_chunk(policy, tmp_path / "diffusion.zip"))
    obs = np.stack([env.reset(seed=s)[0] for s in (1, 2)])
    a, _ = policy.predict(obs)
    b, state = loaded.predict(obs)
    assert a.shape == (2, 2) and np.all(np.abs(a) <= 1.0)
    np.testing.assert_allclose(a, b, atol=1e-5)  # deterministic: the same noise draws
    assert state[2][:, 0].tolist() == [1.0, 1.0]  # receding: the chunk's second step is next


def test_imitate_chunk_cli_trains_a_zip_that_eval_loads(root: Path, tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]
                                                        ) -> None:
    from scripts.cli import main

    out = tmp_path / "cli"
    assert main(["imitate-chunk", "--root", str(root), "--dataset", ID, "--out", str(out),
                 "--history", "1", "--horizon", "3", "--hidden", "16", "--epochs", "2",
                 "--batch-size", "64", "--execution", "receding", "--exec-steps", "2"]) == 0
    zip_path = out / "chunk_ReloPush-Random-v0.zip"
    assert f"saved {zip_path}" in capsys.readouterr().out
    policy = load_chunk(zip_path)
    assert policy.config.execution == "receding" and policy.config.exec_steps == 2
