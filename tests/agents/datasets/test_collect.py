"""Expert collection into Minari: load back, replay, metadata, resume, crash safety."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import minari
import numpy as np
import pytest

from agents.datasets.collect import CollectSpec, collect, merge
from agents.datasets.replay import episode_metadata, replay_observations
from agents.datasets.shards import DatasetLayout, merge_shards

ROOT = Path(__file__).resolve().parents[3]
DATASET_ID = "relopush/random1/expert-v0"


def _spec(root: Path, n: int) -> CollectSpec:
    return CollectSpec("ReloPush-Random-v0", n, DATASET_ID, str(root),
                       env_kwargs=(("n_boxes", 1),))


@pytest.fixture(scope="module")
def collected(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("minari")
    records = list(collect(_spec(root, 3)))
    assert sorted(r["episode_index"] for r in records) == [0, 1, 2]
    merge(_spec(root, 3))
    return root


def test_load_dataset_reads_three_episodes(collected: Path,
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(collected))
    ds = minari.load_dataset(DATASET_ID)
    assert ds.total_episodes == 3
    lengths = [len(ep.actions) for ep in ds.iterate_episodes()]
    assert ds.total_steps == sum(lengths) and min(lengths) > 10
    ep = ds[0]
    assert ep.observations.shape == (len(ep.actions) + 1, 14)
    assert set(ep.infos) >= {"is_success", "box_position_errors", "bumper_contacts"}
    assert bool(ep.terminations[-1] or ep.truncations[-1])


def test_episode_metadata_fields(collected: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(collected))
    ds = minari.load_dataset(DATASET_ID)
    for i in range(3):
        md = episode_metadata(ds, i)
        assert md["episode_index"] == i and md["seed"] == i
        assert md["source"] == "expert" and md["planner"] == "relopush"
        assert md["scenario"].startswith("mo:")
        assert md["versions"]["minari"] == minari.__version__
        assert bool(md["success"]) == bool(md["metrics"]["success"]) != bool(md["failed"])
        assert int(md["metrics"]["n_steps"]) == len(ds[i].actions)
    meta = ds.storage.metadata
    assert meta["algorithm_name"] == "expert" and "description" in meta


def test_steps_match_a_replay_of_the_same_seed(collected: Path,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(collected))
    ds = minari.load_dataset(DATASET_ID)
    env = ds.recover_environment()
    assert env.spec is not None
    assert env.spec.entry_point == "relopush_gym.envs.registration:make_relopush_env"
    for i in range(3):
        np.testing.assert_array_equal(replay_observations(ds, i), ds[i].observations)


def test_existing_data_needs_resume_and_resume_skips_finished(collected: Path) -> None:
    with pytest.raises(FileExistsError, match="resume"):
        next(collect(_spec(collected, 3)))
    assert list(collect(_spec(collected, 3), resume=True)) == []


def test_bad_dataset_id_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="Malformed dataset ID"):
        CollectSpec("ReloPush-Random-v0", 1, "no version", str(tmp_path))


def test_interrupted_merge_and_temporary_shards_are_recovered(collected: Path) -> None:
    layout = DatasetLayout(collected, DATASET_ID)
    junk = layout.shard_root / ".tmp-ep_000003-999"
    (junk / "data").mkdir(parents=True)
    (junk / "data" / "main_data.hdf5").write_bytes(b"half a file")
    (collected / ".staging" / DATASET_ID / "data").mkdir(parents=True, exist_ok=True)
    assert layout.finished() == [0, 1, 2]
    ds = merge_shards(layout, _spec(collected, 3).metadata())
    assert ds.total_episodes == 3 and not junk.exists()


@pytest.mark.slow
def test_kill_minus_9_leaves_every_finished_episode_readable(tmp_path: Path) -> None:
    cmd = [sys.executable, "-m", "scripts.cli", "collect", "--env", "ReloPush-Random-v0",
           "--env-kwargs", '{"n_boxes": 1}', "--episodes", "40", "--out", str(tmp_path),
           "--dataset-id", DATASET_ID]
    layout = DatasetLayout(tmp_path, DATASET_ID)
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120.0
    while len(layout.finished()) < 3 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    done = layout.finished()
    assert 3 <= len(done) < 40
    for k in done:  # every finished shard opens and is whole
        shard = layout.load_shard(k)
        ep = shard[0]
        assert shard.total_episodes == 1 and len(ep.observations) == len(ep.actions) + 1
        assert episode_metadata(shard, 0)["episode_index"] == k
    n = max(done) + 2  # finish a short run from where it stopped
    resumed = subprocess.run([*cmd[:9], str(n), *cmd[10:], "--resume"], cwd=ROOT,
                             capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    assert f"collected {n - len(done)} episodes" in resumed.stdout
    merged = minari.MinariDataset(layout.final / "data")
    assert merged.total_episodes == n
    assert [episode_metadata(merged, i)["episode_index"] for i in range(n)] == list(range(n))


@pytest.mark.parametrize("obs_mode", ["goal", "pixels"])
def test_other_observation_modes_round_trip(tmp_path: Path, obs_mode: str) -> None:
    spec = CollectSpec("ReloPush-Random-v0", 1, f"relopush/random1/expert-{obs_mode}-v0",
                       str(tmp_path), env_kwargs=(("max_episode_steps", 12), ("n_boxes", 1),
                                                  ("obs_mode", obs_mode)))
    (record,) = list(collect(spec))
    assert record["ended_by"] == "truncated" and not record["success"]  # kept and flagged
    ds = merge(spec)
    ep = ds[0]
    if obs_mode == "goal":
        assert set(ep.observations) == {"observation", "achieved_goal", "desired_goal"}
        np.testing.assert_array_equal(replay_observations(ds, 0)["desired_goal"],
                                      ep.observations["desired_goal"])
    else:
        assert ep.observations.shape == (13, 125, 96, 3) and ep.observations.dtype == np.uint8
