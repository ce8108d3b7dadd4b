"""Training arrays from Minari datasets: the observations each action was taken in.

A stored episode has ``T + 1`` observations and ``T`` actions; step ``t`` pairs observation
``t`` with action ``t``. For DAgger datasets the stored action is the expert's label for the
state the learner visited (docs/imitation.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import minari
import numpy as np
from numpy.typing import NDArray

from agents.datasets.replay import episode_metadata
from agents.datasets.shards import datasets_root

__all__ = ["Demonstrations", "from_dataset", "load_datasets"]


@dataclass(frozen=True, slots=True)
class Demonstrations:
    """Observation-action pairs with the episode each came from.

    Attributes:
        observations: ``(M, D)`` float32 observations.
        actions: ``(M, A)`` float32 actions.
        episodes: ``(M,)`` int episode number (unique across the datasets combined).
    """

    observations: NDArray[np.float32]
    actions: NDArray[np.float32]
    episodes: NDArray[np.int64]

    def __post_init__(self) -> None:
        if not len(self.observations) == len(self.actions) == len(self.episodes):
            raise ValueError("Demonstrations arrays must have equal lengths, got "
                             f"{len(self.observations)}, {len(self.actions)}, "
                             f"{len(self.episodes)}")

    def __len__(self) -> int:
        return len(self.actions)

    @property
    def n_episodes(self) -> int:
        """Distinct episodes."""
        return int(np.unique(self.episodes).size)

    def first_episodes(self, n: int) -> Demonstrations:
        """The pairs of the first ``n`` distinct episodes (for learning curves)."""
        keep = np.isin(self.episodes, np.unique(self.episodes)[:n])
        return Demonstrations(self.observations[keep], self.actions[keep], self.episodes[keep])

    def __add__(self, other: Demonstrations) -> Demonstrations:
        shift = int(self.episodes.max(initial=-1)) + 1
        return Demonstrations(np.concatenate([self.observations, other.observations]),
                              np.concatenate([self.actions, other.actions]),
                              np.concatenate([self.episodes, other.episodes + shift]))


def from_dataset(dataset: minari.MinariDataset, successful_only: bool = False
                 ) -> Demonstrations:
    """Pairs of every episode of ``dataset`` (optionally only successful ones).

    Raises:
        ValueError: The observations are not flat arrays (e.g. a ``goal`` Dict dataset).
    """
    obs, act, eps = [], [], []
    for i, ep in enumerate(dataset.iterate_episodes()):
        if successful_only and not bool(episode_metadata(dataset, i).get("success", True)):
            continue
        o = ep.observations
        if not isinstance(o, np.ndarray) or o.ndim != 2:
            raise ValueError(f"{dataset.spec.dataset_id}: BC needs flat 'state' observations, "
                             f"got {type(o).__name__}")
        obs.append(o[:-1].astype(np.float32))
        act.append(np.asarray(ep.actions, dtype=np.float32))
        eps.append(np.full(len(ep.actions), i, dtype=np.int64))
    if not obs:
        raise ValueError(f"{dataset.spec.dataset_id}: no episode to learn from")
    return Demonstrations(np.concatenate(obs), np.concatenate(act), np.concatenate(eps))


def load_datasets(root: str | Path, dataset_ids: Sequence[str], successful_only: bool = False
                  ) -> Demonstrations:
    """The pairs of several datasets of one datasets root, concatenated."""
    with datasets_root(Path(root)):
        parts = [from_dataset(minari.load_dataset(d), successful_only) for d in dataset_ids]
    out = parts[0]
    for p in parts[1:]:
        out = out + p
    return out
