"""Record one episode of any env into a Minari ``EpisodeBuffer`` without jax.

Minari's ``DataCollector`` appends steps with ``jax.tree_util`` (the ``create`` extra); a
:class:`RecordEpisode` wrapper keeps plain lists instead and stacks them once at the end, which
``minari.create_dataset_from_buffers`` and ``MinariStorage.update_episodes`` accept as is.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from minari.data_collector import EpisodeBuffer

__all__ = ["RecordEpisode", "stack"]


def stack(items: list[Any]) -> Any:
    """Stack a list of observations (arrays or dicts of arrays) along a new first axis."""
    if isinstance(items[0], dict):
        return {k: stack([it[k] for it in items]) for k in items[0]}
    return np.stack([np.asarray(it) for it in items])


class RecordEpisode(gym.Wrapper):
    """Keeps the observations, actions, rewards, flags and infos of the current episode.

    Every reset starts a new record. :meth:`buffer` returns it as an ``EpisodeBuffer``
    (observations and infos have one more entry than actions: the reset's).

    Args:
        env: The env to record.
        record_infos: Store the step infos (their keys and shapes must not vary, as Minari
            requires; the push world's do not).
    """

    def __init__(self, env: gym.Env, record_infos: bool = True) -> None:
        super().__init__(env)
        self.record_infos = record_infos
        self._clear()

    def _clear(self) -> None:
        self.observations: list[Any] = []
        self.actions: list[np.ndarray] = []
        self.rewards: list[float] = []
        self.terminations: list[bool] = []
        self.truncations: list[bool] = []
        self.infos: list[dict[str, Any]] = []

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        """Reset the env and start a new record."""
        obs, info = self.env.reset(**kwargs)
        self.restart(obs, info)
        return obs, info

    def restart(self, obs: Any, info: dict[str, Any]) -> None:
        """Start a new record mid-episode from ``obs`` (e.g. where an expert takes over)."""
        self._clear()
        self.observations.append(obs)
        self.infos.append(info)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Step the env and append the transition."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.record(action, obs, float(reward), bool(terminated), bool(truncated), info)
        return obs, float(reward), bool(terminated), bool(truncated), info

    def record(self, action: Any, obs: Any, reward: float, terminated: bool,
               truncated: bool, info: dict[str, Any]) -> None:
        """Append one transition (used by :meth:`step`, and by DAgger to store labels)."""
        self.actions.append(np.asarray(action, dtype=np.float32).copy())
        self.observations.append(obs)
        self.rewards.append(reward)
        self.terminations.append(terminated)
        self.truncations.append(truncated)
        self.infos.append(info)

    @property
    def n_steps(self) -> int:
        """Transitions recorded since the last reset."""
        return len(self.actions)

    def buffer(self, seed: int | None = None, cut: bool = False) -> EpisodeBuffer:
        """The episode as an ``EpisodeBuffer``.

        Args:
            seed: The reset seed to store with it.
            cut: The episode was ended by the caller (e.g. the expert gave up) while the env
                neither terminated nor truncated; the last step is marked truncated, so that
                every stored episode ends with a flag.

        Raises:
            ValueError: No step was recorded (Minari cannot store an empty episode).
        """
        if not self.actions:
            raise ValueError("cannot store an episode without steps")
        truncations = list(self.truncations)
        if cut and not (self.terminations[-1] or truncations[-1]):
            truncations[-1] = True
        infos = stack(self.infos) if self.record_infos else None
        return EpisodeBuffer(seed=seed, observations=stack(self.observations),
                             actions=np.stack(self.actions), rewards=list(self.rewards),
                             terminations=list(self.terminations), truncations=truncations,
                             infos=infos)
