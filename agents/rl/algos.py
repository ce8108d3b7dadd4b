"""The algorithm registry: ``ppo`` and ``sac`` from SB3, ``tqc`` from sb3-contrib."""

from __future__ import annotations

from typing import Any

from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

__all__ = ["ALGO_NAMES", "algo_class", "is_off_policy", "replay_buffer_class"]

ALGO_NAMES = ("ppo", "sac", "tqc")


def algo_class(name: str) -> type[BaseAlgorithm]:
    """The SB3 class of ``name`` (one of :data:`ALGO_NAMES`).

    Raises:
        ValueError: Unknown name.
    """
    if name == "ppo":
        return PPO
    if name == "sac":
        return SAC
    if name == "tqc":
        from sb3_contrib import TQC

        return TQC
    raise ValueError(f"algo must be one of {ALGO_NAMES}, got {name!r}")


def is_off_policy(name: str) -> bool:
    """Whether ``name`` keeps a replay buffer (saved with checkpoints)."""
    return issubclass(algo_class(name), OffPolicyAlgorithm)


def replay_buffer_class(name: Any) -> Any:
    """Resolve a zoo ``replay_buffer_class`` string (``HerReplayBuffer``) to the class."""
    if not isinstance(name, str):
        return name
    if name in ("HerReplayBuffer", "stable_baselines3.HerReplayBuffer"):
        from stable_baselines3 import HerReplayBuffer

        return HerReplayBuffer
    raise ValueError(f"replay_buffer_class {name!r} is not supported (use HerReplayBuffer)")
