"""The SB3 env factory: monitored envs, Dummy/Subproc vectorisation, optional VecNormalize.

Measured on the shared 2-core machine (docs/rl.md): DummyVecEnv is faster than
SubprocVecEnv for this env, so it is the default.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import (
    DummyVecEnv,
    SubprocVecEnv,
    VecEnv,
    VecNormalize,
)

__all__ = ["VEC_KINDS", "EnvFactory", "load_normalization", "make_vec_env"]

VEC_KINDS = ("dummy", "subproc")


@dataclass(frozen=True)
class EnvFactory:
    """Picklable maker of one monitored env (SubprocVecEnv workers rebuild it).

    Attributes:
        env_id: Registered id.
        env_kwargs: ``gym.make`` keyword arguments (JSON-able).
        seed: Seed of the env's action space (the VecEnv seeds the first reset).
        monitor_file: Monitor CSV path prefix, or None for no file.
        wrapper: Picklable callable applied to the env before the Monitor (curricula pad
            observations with it), or None.
    """

    env_id: str
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    seed: int = 0
    monitor_file: str | None = None
    wrapper: Callable[[gym.Env], gym.Env] | None = None

    def __call__(self) -> gym.Env:
        """A new env in a ``Monitor`` that records ``is_success`` per episode."""
        import relopush_gym  # noqa: F401  (registers the ids in subprocess workers)

        env = gym.make(self.env_id, **self.env_kwargs)
        if self.wrapper is not None:
            env = self.wrapper(env)
        env = Monitor(env, self.monitor_file, info_keywords=("is_success",))
        env.action_space.seed(self.seed)
        return env


def make_vec_env(env_id: str, n_envs: int, seed: int, env_kwargs: dict[str, Any] | None = None,
                 vec: str = "dummy", monitor_dir: Path | None = None,
                 normalize: dict[str, Any] | None = None,
                 wrapper: Callable[[gym.Env], gym.Env] | None = None) -> VecEnv:
    """``n_envs`` envs; env i starts from seed ``seed + i``.

    Args:
        env_id: Registered id.
        n_envs: Number of envs (>= 1).
        seed: Base seed.
        env_kwargs: ``gym.make`` keyword arguments.
        vec: ``"dummy"`` (one process) or ``"subproc"`` (one process per env).
        monitor_dir: Directory for Monitor CSVs (``<i>.monitor.csv``), or None.
        normalize: ``VecNormalize`` keyword arguments, or None for none.
        wrapper: Applied to every env before its Monitor (see :class:`EnvFactory`).

    Raises:
        ValueError: Unknown ``vec`` or ``n_envs < 1``.
    """
    if vec not in VEC_KINDS:
        raise ValueError(f"vec must be one of {VEC_KINDS}, got {vec!r}")
    if n_envs < 1:
        raise ValueError(f"n_envs must be >= 1, got {n_envs}")
    if monitor_dir is not None:
        monitor_dir.mkdir(parents=True, exist_ok=True)
    fns = [EnvFactory(env_id, dict(env_kwargs or {}), seed + i,
                      None if monitor_dir is None else str(monitor_dir / str(i)), wrapper)
           for i in range(n_envs)]
    venv: VecEnv = DummyVecEnv(fns) if vec == "dummy" else SubprocVecEnv(fns)  # type: ignore[arg-type]
    venv.seed(seed)  # env i's first reset uses seed + i; later resets continue its generator
    if normalize is not None:
        venv = VecNormalize(venv, **normalize)
    return venv


def load_normalization(path: Path, venv: VecEnv, training: bool) -> VecNormalize:
    """Wrap ``venv`` with the statistics saved at ``path``.

    Args:
        path: A ``VecNormalize.save`` pickle.
        venv: The env to wrap (not already normalised).
        training: Keep updating the statistics (resume) or freeze them (evaluation).
    """
    norm = VecNormalize.load(str(path), venv)
    norm.training = training
    if not training:
        norm.norm_reward = False
    return norm
