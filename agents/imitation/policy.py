"""Learned policies as SB3 PPO zips, and running them through the evaluation harness.

BC and DAgger train an ``ActorCriticPolicy``; :func:`save_policy` wraps it in a PPO model and
saves that, so ``PPO.load(path)`` (and ``relopush eval --policy bc:PATH`` once policy specs
exist) loads it, and PPO can fine-tune it. :class:`LearnedPolicy` gives any SB3 model the
few attributes :func:`agents.evaluation.run_episode` reads from the expert, so learned
policies are measured by exactly the same code and JSON records as the expert.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.vec_env import DummyVecEnv

import relopush_gym  # noqa: F401  (registers the env ids)
from agents.datasets.collect import instance_options
from agents.evaluation import EpisodeMetrics, run_episode
from agents.expert.config import ExecutionStats, ExpertConfig
from relopush_gym.files import atomic_path, write_json

__all__ = ["LearnedEval", "LearnedPolicy", "evaluate_learned", "load_policy", "save_policy"]


class _Spaces(gym.Env[Any, Any]):
    """An env that only has spaces: what PPO needs to build (never stepped)."""

    def __init__(self, observation_space: gym.Space[Any], action_space: gym.Space[Any]) -> None:
        self.observation_space, self.action_space = observation_space, action_space


def save_policy(policy: ActorCriticPolicy, path: str | Path, kwargs: dict[str, Any],
                info: dict[str, Any] | None = None) -> Path:
    """Save ``policy`` as a PPO zip at ``path`` (atomically), with ``info`` in a JSON beside.

    Args:
        policy: The trained policy.
        path: Target ``.zip`` path.
        kwargs: The ``policy_kwargs`` it was built with (``bc.policy_kwargs``; an
            :class:`~agents.imitation.ensemble.EnsemblePolicy` adds ``n_members``).
        info: Training facts (dataset, epochs, losses) written to ``<path>.json``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    venv = DummyVecEnv([lambda: _Spaces(policy.observation_space, policy.action_space)])
    model = PPO(type(policy), venv, policy_kwargs=kwargs, device="cpu", n_steps=64,
                batch_size=64, verbose=0)
    model.policy.load_state_dict(policy.state_dict())
    with atomic_path(path, suffix=".zip") as tmp:
        model.save(tmp)
    if info is not None:
        write_json(path.with_suffix(".json"), info, indent=1, default=str)
    return path


def load_policy(path: str | Path) -> ActorCriticPolicy:
    """The policy of a PPO zip (as written by :func:`save_policy`, or any PPO model).

    Raises:
        FileNotFoundError: No such file.
    """
    if not Path(path).is_file():
        raise FileNotFoundError(f"no policy zip at {path}")
    policy: ActorCriticPolicy = PPO.load(path, device="cpu").policy
    policy.set_training_mode(False)
    return policy


class LearnedPolicy:
    """An SB3 model or policy with the expert's attributes that the harness reads.

    A learned policy never gives up and has no plan: ``failed`` and ``finished`` stay false,
    its :class:`ExecutionStats` stay zero (no planning, no re-plans), and ``config`` is the
    default :class:`ExpertConfig` (the harness reads its settle time, used only once a policy
    is finished).
    """

    failed = False
    finished = False

    def __init__(self, model: Any) -> None:
        self.model = model
        self.stats = ExecutionStats()
        self.config = ExpertConfig()

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """SB3 ``predict`` of the wrapped model."""
        action, state = self.model.predict(observation, state, episode_start, deterministic)
        return np.asarray(action, dtype=np.float32), state


@dataclass(frozen=True, slots=True)
class LearnedEval:
    """Evaluation job of a saved policy (picklable for worker processes).

    Attributes:
        policy_path: The policy zip.
        env_id: Registered env id.
        n_episodes: Episodes; episode k resets with ``seed + k`` (and plays instance line k).
        seed: Base seed.
        instances: Instance file or None.
        env_kwargs: Extra ``gym.make`` kwargs.
        algo: What trained it (``bc`` or ``dagger``): the records name the policy
            ``<algo>:<path>``, the spec ``relopush eval --policy`` takes.
    """

    policy_path: str
    env_id: str
    n_episodes: int
    seed: int = 0
    instances: str | None = None
    env_kwargs: tuple[tuple[str, Any], ...] = ()
    algo: str = "bc"


@functools.lru_cache(maxsize=2)
def _loaded(path: str, stamp: tuple[int, int, int]) -> ActorCriticPolicy:
    import torch

    torch.set_num_threads(1)
    return load_policy(path)


def _cached_policy(path: str) -> ActorCriticPolicy:
    """The policy at ``path``, loaded once per version of the file.

    Keyed by the file's inode, modification time and size as well: DAgger replaces its
    zip every round, and a cache keyed by the path alone evaluated round 0 every round.
    """
    st = os.stat(path)
    return _loaded(path, (st.st_ino, st.st_mtime_ns, st.st_size))


def run_learned(job: LearnedEval, k: int) -> EpisodeMetrics:
    """Episode ``k`` of ``job`` through :func:`agents.evaluation.run_episode`."""
    env = gym.make(job.env_id, **dict(job.env_kwargs))
    try:
        policy: Any = LearnedPolicy(_cached_policy(job.policy_path))
        options, _ = instance_options(job.instances, k)
        return run_episode(env, policy, job.seed + k, options, episode=k,
                           policy_name=f"{job.algo}:{job.policy_path}",
                           env_id=job.env_id).metrics
    finally:
        env.close()


def evaluate_learned(job: LearnedEval, workers: int = 1) -> Iterator[EpisodeMetrics]:
    """Run the episodes of ``job``; yields metrics in episode order."""
    if job.instances is not None:
        instance_options(job.instances, job.n_episodes - 1)  # fail fast on a short file
    if workers <= 1:
        for k in range(job.n_episodes):
            yield run_learned(job, k)
        return
    with ProcessPoolExecutor(max_workers=workers) as pool:
        yield from pool.map(run_learned, [job] * job.n_episodes, range(job.n_episodes))
