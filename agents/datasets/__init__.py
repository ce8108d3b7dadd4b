"""agents.datasets: demonstrations as Minari 0.5 datasets, written without jax.

Owns recording one episode into a Minari ``EpisodeBuffer`` (``recorder``), the per-episode and
per-dataset metadata (``metadata``), crash-safe shards and their merge with Minari's own
``combine_datasets`` (``shards``), expert collection over many episodes with resume
(``collect``) and human teleoperation recorded in the same format (``teleop``). See
docs/imitation.md.

The main names are exported lazily (Minari and h5py load on first use).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from relopush_gym.lazy import lazy_exports

if TYPE_CHECKING:
    from agents.datasets.collect import CollectSpec, collect, merge
    from agents.datasets.noise import NoiseConfig
    from agents.datasets.recorder import RecordEpisode
    from agents.datasets.shards import DatasetLayout, merge_shards

_EXPORTS = {
    "CollectSpec": "agents.datasets.collect",
    "collect": "agents.datasets.collect",
    "merge": "agents.datasets.collect",
    "RecordEpisode": "agents.datasets.recorder",
    "NoiseConfig": "agents.datasets.noise",
    "DatasetLayout": "agents.datasets.shards",
    "merge_shards": "agents.datasets.shards",
}
__all__ = [
    "CollectSpec", "DatasetLayout", "NoiseConfig", "RecordEpisode", "collect", "merge",
    "merge_shards",
]

__getattr__ = lazy_exports(__name__, _EXPORTS)
