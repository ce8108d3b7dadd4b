"""Chunked policies end to end: Minari datasets in, ``chunk_<env id>.zip`` out; take-over DAgger.

:func:`run_chunk` trains a :class:`~agents.imitation.chunk.ChunkPolicy` on datasets and saves
it. :func:`run_chunk_takeover` runs take-over DAgger rounds (:mod:`agents.imitation.takeover`)
with it as the learner: per round the learner drives its seeds, the expert takes over at
random steps, the successful take-overs are stored as shards of a Minari dataset, and a fresh
network is trained on the demonstrations plus every take-over so far. After each round the
policy and ``round_<r>.json`` are written under ``<out>``; a rerun resumes after the last
finished round (a half-finished round's shards are discarded and the round rerun).
"""

from __future__ import annotations

import json
import logging
import shutil
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import minari
import numpy as np

import relopush_gym  # noqa: F401  (registers the env ids)
from agents.datasets.collect import instance_options
from agents.datasets.metadata import dataset_metadata, flat_metadata, package_versions
from agents.datasets.shards import DatasetLayout, ShardWriter, datasets_root, merge_shards
from agents.imitation.chunk import ChunkPolicy, StatefulChunk, load_chunk, save_chunk
from agents.imitation.chunk_net import ChunkConfig
from agents.imitation.chunk_train import ChunkHistory, train_chunk
from agents.imitation.data import Demonstrations, from_dataset, load_datasets
from agents.imitation.takeover import TakeoverConfig, takeover_rollouts
from relopush_gym.files import write_json

logger = logging.getLogger(__name__)

__all__ = ["ChunkSpec", "ChunkTakeoverSpec", "run_chunk", "run_chunk_takeover"]


@dataclass(frozen=True, slots=True)
class ChunkSpec:
    """What to learn from and where to put it.

    Attributes:
        root: Minari datasets root.
        dataset_ids: Datasets of one env spec (only their successful episodes are used).
        out: Output directory of ``chunk_<env id>.zip``.
        config: Network and training settings.
        max_episodes: Use only the first n successful episodes; None: all.
    """

    root: str
    dataset_ids: tuple[str, ...]
    out: str
    config: ChunkConfig = field(default_factory=ChunkConfig)
    max_episodes: int | None = None


@dataclass(frozen=True, slots=True)
class ChunkTakeoverSpec:
    """Take-over DAgger rounds with a chunked learner.

    Attributes:
        data: The demonstrations, settings and output directory.
        init: The round-0 learner's zip (None: train one on ``data`` first).
        rounds: Rounds to run in total (a resumed run continues to this count).
        seeds_per_round: Learner episodes per round; round r uses seeds
            ``seed + r * seeds_per_round ..``.
        seed: First rollout seed (away from every evaluation seed).
        max_steps: Episode step cap of learner and expert together.
        instances: Instance file (episode seed s plays line ``s - seed``), or None.
        takeover: Switches, DART noise and expert settings.
        dataset_id: Minari id of the stored take-overs.
    """

    data: ChunkSpec
    init: str | None = None
    rounds: int = 2
    seeds_per_round: int = 100
    seed: int = 600_000
    max_steps: int = 3000
    instances: str | None = None
    takeover: TakeoverConfig = field(default_factory=TakeoverConfig)
    dataset_id: str = "relopush/chunk-takeover-v0"


def env_spec_of(root: str, dataset_id: str) -> tuple[str, dict[str, Any]]:
    """The env id and ``gym.make`` kwargs stored with a dataset."""
    with datasets_root(Path(root)):
        spec = minari.load_dataset(dataset_id).env_spec
    if spec is None:
        raise ValueError(f"{dataset_id} stores no env spec")
    return spec.id, dict(spec.kwargs)


def _demos(spec: ChunkSpec) -> Demonstrations:
    demos = load_datasets(spec.root, spec.dataset_ids, successful_only=True)
    return demos if spec.max_episodes is None else demos.first_episodes(spec.max_episodes)


def _fit(demos: Demonstrations, config: ChunkConfig, env: gym.Env,
         on_epoch: Callable[[int, ChunkHistory], None] | None) -> tuple[ChunkPolicy,
                                                                        ChunkHistory]:
    space: Any = env.action_space
    net, history = train_chunk(demos, config, int(space.shape[0]), on_epoch=on_epoch)
    obs_dim = int(np.prod(env.observation_space.shape or (0,)))
    return ChunkPolicy(net, config, obs_dim, space.low, space.high), history


def run_chunk(spec: ChunkSpec, on_epoch: Callable[[int, ChunkHistory], None] | None = None
              ) -> tuple[Path, dict[str, Any]]:
    """Train on the datasets and save ``<out>/chunk_<env id>.zip``; returns it and its record."""
    env_id, kwargs = env_spec_of(spec.root, spec.dataset_ids[0])
    demos = _demos(spec)
    env = gym.make(env_id, **kwargs)
    policy, history = _fit(demos, spec.config, env, on_epoch)
    env.close()
    info = {"algo": f"chunk-{spec.config.head}", "env_id": env_id, "env_kwargs": kwargs,
            "datasets": list(spec.dataset_ids), "n_pairs": len(demos),
            "n_episodes": demos.n_episodes, "config": asdict(spec.config),
            "train_loss": history.train_loss, "val_loss": history.val_loss,
            "versions": package_versions()}
    path = Path(spec.out) / f"chunk_{env_id}.zip"
    return save_chunk(policy, path, info), info


class _Store:
    """The take-over dataset: shards numbered in storing order across rounds."""

    def __init__(self, spec: ChunkTakeoverSpec, env_id: str, kwargs: dict[str, Any]) -> None:
        self.layout = DatasetLayout(Path(spec.data.root), spec.dataset_id)
        self.layout.clean()
        env = gym.make(env_id, **kwargs)
        assert env.spec is not None
        self.meta = dataset_metadata("dagger", f"take-over DAgger with a chunked learner on "
                                     f"{env_id}: episodes from the step where the expert "
                                     "took over (switch_step), actions the expert's")
        self.writer = ShardWriter(self.layout, env.spec, env.observation_space,
                                  env.action_space, self.meta)
        env.close()

    def drop_from(self, k: int) -> None:
        """Remove shards ``>= k`` (an interrupted round's)."""
        for j in self.layout.finished():
            if j >= k:
                shutil.rmtree(self.layout.shard(j), ignore_errors=True)

    def demos(self, upto: int) -> Demonstrations | None:
        """The stored take-overs ``< upto`` as training pairs."""
        keep = [k for k in self.layout.finished() if k < upto]
        parts = [from_dataset(self.layout.load_shard(k)) for k in keep]
        if not parts:
            return None
        out = parts[0]
        for p in parts[1:]:
            out = out + p
        return out


def run_chunk_takeover(spec: ChunkTakeoverSpec,
                       on_round: Callable[[dict[str, Any]], None] | None = None) -> Path:
    """Take-over DAgger rounds; resumes after the last round with a ``round_<r>.json``."""
    env_id, kwargs = env_spec_of(spec.data.root, spec.data.dataset_ids[0])
    out = Path(spec.data.out)
    out.mkdir(parents=True, exist_ok=True)
    store, base = _Store(spec, env_id, kwargs), _demos(spec.data)
    done = sorted(int(p.stem.split("_")[1]) for p in out.glob("round_*.json"))
    start = done[-1] + 1 if done else 0
    shards = json.loads((out / f"round_{start - 1}.json").read_text())["shards_end"] \
        if done else 0
    store.drop_from(shards)
    policy = _learner(spec, start, base, env_id, kwargs)
    roll_kwargs: dict[str, Any] = kwargs | {"max_episode_steps": spec.max_steps}
    for r in range(start, spec.rounds):
        seeds = [spec.seed + r * spec.seeds_per_round + k for k in range(spec.seeds_per_round)]
        solved, takeovers, cost = takeover_rollouts(
            gym.make(env_id, **roll_kwargs), StatefulChunk(policy), seeds, spec.takeover,
            np.random.default_rng(spec.seed + r), lambda s: _options(spec, s))
        for t in takeovers:
            md = {"source": "dagger", "policy": "chunk", "seed": t.seed, "round": r,
                  "mixing": "takeover", "switch_step": t.switch, "success": True,
                  "failed": False, "episode_index": shards, "versions": package_versions()}
            store.writer.write(shards, t.recorder.buffer(t.seed, cut=True), flat_metadata(md))
            shards += 1
        extra = store.demos(shards)
        demos = base if extra is None else base + extra
        env = gym.make(env_id, **kwargs)
        policy, history = _fit(demos, spec.data.config, env, None)
        env.close()
        record = {"round": r, "seeds": [seeds[0], seeds[-1]], "learner_success":
                  float(np.mean(solved)), "stored_takeovers": len(takeovers),
                  "shards_end": shards, "n_pairs": len(demos), "labels": cost.labels,
                  "plans": cost.plans, "failed_plans": cost.failed_plans,
                  "val_loss": history.val_loss[-1]}
        save_chunk(policy, out / f"round_{r}" / f"chunk_{env_id}.zip", record)
        write_json(out / f"round_{r}.json", record, indent=1)  # last: marks the round done
        logger.info("chunk take-over round %d: %s", r, record)
        if on_round is not None:
            on_round(record)
    if shards:
        merge_shards(store.layout, store.meta)
    return out / f"round_{spec.rounds - 1}" / f"chunk_{env_id}.zip"


def _options(spec: ChunkTakeoverSpec, seed: int) -> dict[str, Any] | None:
    return instance_options(spec.instances, seed - spec.seed)[0] if spec.instances else None


def _learner(spec: ChunkTakeoverSpec, start: int, base: Demonstrations, env_id: str,
             kwargs: dict[str, Any]) -> ChunkPolicy:
    """The policy round ``start`` begins with: the last round's, the init one, or fresh BC."""
    if start > 0:
        return load_chunk(Path(spec.data.out) / f"round_{start - 1}" / f"chunk_{env_id}.zip")
    if spec.init is not None:
        return load_chunk(spec.init)
    env = gym.make(env_id, **kwargs)
    policy, _ = _fit(base, spec.data.config, env, None)
    env.close()
    return policy
