"""Crash-safe dataset writing: one Minari shard per episode, merged with Minari's tools.

Layout under a Minari datasets root ``DIR`` (``MINARI_DATASETS_PATH=DIR``)::

    DIR/<dataset_id>/data/            the merged dataset (minari.load_dataset(dataset_id))
    DIR/.shards/<dataset_id>/ep_000012/data/   episode 12 as a one-episode Minari dataset

A shard is built in a temporary directory beside its final place and renamed into it
(the rename of a directory is atomic on POSIX), so a shard either exists complete or not
at all: a kill -9 at any point loses at most the episodes being written. The merge runs
``minari.combine_datasets`` into a staging root and swaps the result in; the shards stay, so
every finished episode remains readable through any interruption, and ``--resume`` skips the
episodes whose shard exists.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import minari
from gymnasium.envs.registration import EnvSpec
from minari.data_collector import EpisodeBuffer
from minari.dataset.minari_dataset import parse_dataset_id
from minari.dataset.minari_storage import MinariStorage

from agents.datasets.metadata import flat_metadata
from relopush_gym.files import commit

__all__ = ["DatasetLayout", "ShardWriter", "datasets_root", "merge_shards"]

_SHARDS, _STAGING, _TRASH, _TMP = ".shards", ".staging", ".trash", ".tmp-"


@contextlib.contextmanager
def datasets_root(root: Path) -> Iterator[None]:
    """Point ``MINARI_DATASETS_PATH`` at ``root`` for the block (Minari reads it per call)."""
    old = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(root)
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = old


@dataclass(frozen=True, slots=True)
class DatasetLayout:
    """Where a dataset, its shards and its staging directories live under a datasets root.

    Raises:
        ValueError: ``dataset_id`` is not a Minari id ``(namespace/)name-vN``.
    """

    root: Path
    dataset_id: str

    def __post_init__(self) -> None:
        try:
            parse_dataset_id(self.dataset_id)
        except (TypeError, ValueError):  # minari raises TypeError for a missing version
            raise ValueError(f"Malformed dataset ID {self.dataset_id!r}: it must be "
                             "(namespace/)name-vN, e.g. relopush/m3/expert-v0") from None
        # Absolute: Minari's storage joins relative paths with themselves.
        object.__setattr__(self, "root", Path(self.root).resolve())

    @property
    def final(self) -> Path:
        """The merged dataset's directory (``minari.load_dataset`` reads ``final/data``)."""
        return self.root / self.dataset_id

    @property
    def shard_root(self) -> Path:
        """The directory holding one sub-directory per finished episode."""
        return self.root / _SHARDS / self.dataset_id

    def shard(self, k: int) -> Path:
        """Episode ``k``'s shard directory."""
        return self.shard_root / f"ep_{k:06d}"

    def shard_id(self, k: int) -> str:
        """Episode ``k``'s shard dataset id, e.g. ``relopush/m3/expert-shard000012-v0``."""
        namespace, name, version = parse_dataset_id(self.dataset_id)
        prefix = "" if namespace is None else f"{namespace}/"
        return f"{prefix}{name}-shard{k:06d}-v{version}"

    def finished(self) -> list[int]:
        """Indices of the episodes whose shard is complete, sorted."""
        if not self.shard_root.is_dir():
            return []
        return sorted(int(p.name[3:]) for p in self.shard_root.iterdir()
                      if p.name.startswith("ep_") and (p / "data").is_dir())

    def load_shard(self, k: int) -> minari.MinariDataset:
        """Episode ``k``'s shard as a Minari dataset."""
        return minari.MinariDataset(self.shard(k) / "data")

    def clean(self) -> None:
        """Remove what an interrupted run left half-written (temporary shards, staging)."""
        if self.shard_root.is_dir():
            for p in self.shard_root.iterdir():
                if p.name.startswith(_TMP):
                    shutil.rmtree(p, ignore_errors=True)
        for extra in (_STAGING, _TRASH):
            shutil.rmtree(self.root / extra / self.dataset_id, ignore_errors=True)


def _fsync_tree(path: Path) -> None:
    for p in sorted(path.rglob("*")):
        if p.is_file():
            with open(p, "rb") as f:
                os.fsync(f.fileno())


@dataclass(frozen=True, slots=True)
class ShardWriter:
    """Writes episodes as one-episode Minari datasets, each appearing atomically.

    Attributes:
        layout: Where the shards go.
        env_spec: Spec of the env that produced the data (string entry point).
        observation_space: The env's observation space.
        action_space: The env's action space.
        dataset_metadata: Dataset-level metadata (``metadata.dataset_metadata``).
        jpeg_encoding: JPEG-encode image observations (lossy, small).
    """

    layout: DatasetLayout
    env_spec: EnvSpec
    observation_space: gym.Space[Any]
    action_space: gym.Space[Any]
    dataset_metadata: dict[str, Any]
    jpeg_encoding: bool = True

    def write(self, k: int, buffer: EpisodeBuffer, episode_metadata: dict[str, Any]) -> Path:
        """Store episode ``k``; returns its shard directory.

        Raises:
            FileExistsError: Episode ``k`` already has a shard.
        """
        final = self.layout.shard(k)
        if final.exists():
            raise FileExistsError(f"episode {k} already stored at {final}")
        final.parent.mkdir(parents=True, exist_ok=True)
        tmp = final.parent / f"{_TMP}{final.name}-{os.getpid()}"
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir()
        storage = MinariStorage.new(tmp / "data", self.observation_space, self.action_space,
                                    self.env_spec, "hdf5", jpeg_encoding=self.jpeg_encoding)
        storage.update_metadata({"dataset_id": self.layout.shard_id(k),
                                 "minari_version": minari.__version__} | self.dataset_metadata)
        storage.update_episodes([buffer])
        storage.update_episode_metadata([episode_metadata], [0])
        _fsync_tree(tmp)
        commit(tmp, final)
        return final


_DATASET_KEYS = ("algorithm_name", "author", "author_email", "description", "requirements",
                 "code_permalink", "relopush_source", "relopush_versions")


def merge_shards(layout: DatasetLayout, dataset_metadata: dict[str, Any] | None = None
                 ) -> minari.MinariDataset:
    """Merge every finished shard into ``layout.final`` with ``minari.combine_datasets``.

    The merge is written under ``root/.staging`` and then swapped in; if a kill lands between
    the two renames, the shards still hold every episode and the next merge rebuilds it.
    Episode metadata (which ``combine_datasets`` does not copy) is copied shard by shard;
    the dataset metadata is ``dataset_metadata``, or the first shard's when None.

    Raises:
        FileNotFoundError: There is no finished episode to merge.
    """
    done = layout.finished()
    if not done:
        raise FileNotFoundError(f"no finished episodes of {layout.dataset_id} under "
                                f"{layout.shard_root}")
    layout.clean()
    shards = [layout.load_shard(k) for k in done]
    staging_root = layout.root / _STAGING
    (staging_root / layout.dataset_id).parent.mkdir(parents=True, exist_ok=True)
    with datasets_root(staging_root):
        merged = minari.combine_datasets(shards, layout.dataset_id)
    storage = merged.storage
    if dataset_metadata is None:
        first = shards[0].storage.metadata
        dataset_metadata = {k: first[k] for k in _DATASET_KEYS if k in first}
    storage.update_metadata({k: v for k, v in dataset_metadata.items()
                             if k not in ("dataset_id", "minari_version")})
    storage.update_episode_metadata([_episode_metadata(s) for s in shards], range(len(done)))
    _fsync_tree(staging_root / layout.dataset_id)
    _swap_in(staging_root / layout.dataset_id, layout)
    return minari.MinariDataset(layout.final / "data")


def _episode_metadata(shard: minari.MinariDataset) -> dict[str, Any]:
    """A shard's episode metadata without the keys Minari sets itself (id, steps, options)."""
    md = dict(next(iter(shard.storage.get_episode_metadata([0]))))
    for key in ("id", "total_steps", "options"):
        md.pop(key, None)
    return flat_metadata(md)


def _swap_in(staged: Path, layout: DatasetLayout) -> None:
    final = layout.final
    final.parent.mkdir(parents=True, exist_ok=True)
    if final.exists():
        trash = layout.root / _TRASH / layout.dataset_id / str(time.time_ns())
        trash.parent.mkdir(parents=True, exist_ok=True)
        commit(final, trash)
        commit(staged, final)
        shutil.rmtree(trash, ignore_errors=True)
    else:
        commit(staged, final)
