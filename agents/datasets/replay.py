"""Read stored episodes back: their metadata, and a replay of their actions in the env."""

from __future__ import annotations

from typing import Any

import minari
import numpy as np

__all__ = ["episode_metadata", "replay_observations"]


def episode_metadata(dataset: minari.MinariDataset, index: int) -> dict[str, Any]:
    """Episode ``index``'s metadata (nested dicts for ``a/b`` keys)."""
    return dict(next(iter(dataset.storage.get_episode_metadata([index]))))


def replay_observations(dataset: minari.MinariDataset, index: int) -> Any:
    """Re-run episode ``index``'s actions in the recovered env from its seed and instance.

    A noise-injected (DART) episode stores the expert's labels as its actions; it is replayed
    with what actually ran, ``infos["executed_action"]``.

    Returns:
        The observations of the replay, stacked like the stored ones (``T + 1`` entries).
    """
    from agents.datasets.recorder import stack
    from relopush_gym.tasks.instances import parse_line

    md = episode_metadata(dataset, index)
    episode = dataset[index]
    options = {"scenario": parse_line(md["instance"])} if md.get("instance") else None
    env = dataset.recover_environment()
    try:
        obs, _ = env.reset(seed=int(md["seed"]), options=options)
        out = [obs]
        infos = episode.infos if isinstance(episode.infos, dict) else {}
        executed = infos.get("executed_action")
        actions = np.asarray(episode.actions) if executed is None else np.asarray(executed)[1:]
        for action in actions:
            obs, *_ = env.step(action)
            out.append(obs)
        return stack(out)
    finally:
        env.close()
